//! Recording any run by wrapping the robot: [`Recorded`].

use super::{MOTION, MOTION_KIND, Recorder, SILHOUETTE, motion_msg};
use crate::pick::{ForceTorqueSensor, Workcell, Wrench};
use crate::servo::{Arm, Cycle, HandCamera, Observer, State, ToolMotion};
use crate::vision::Preprocessor;
use std::io::{Seek, Write};

/// What [`Recorded`] calls after each grab, with the robot and the
/// recorder: e.g. `|cell, r| r.testbed(cell.testbed())` to record the
/// simulated cell's transforms at the pose of every image.
pub type AfterGrab<'a, R, W> =
    Box<dyn FnMut(&R, &mut Recorder<W>) -> Result<(), super::RecordError> + 'a>;

/// A robot (an [`Arm`] and its [`HandCamera`]) that records what passes
/// through it: every grabbed image with its silhouette and state (as
/// `front_end` sees it: centroid, area and moment axis), every commanded
/// motion, and whatever [`Recorded::after_grab`] adds.
///
/// Hand it to a servo in place of the robot, or to a
/// [`Picker`](crate::pick::Picker) in place of the [`Workcell`]: the run or
/// the pick is recorded without any change to what it does (the recorder
/// only reads the images and motions that pass). Recording errors do not reach the
/// servo; [`Recorder::finish`] returns them. A servo's own view (its state
/// coding, learner events, stage reports) comes through its
/// `run_observed` with the [`Recorder`] as the [`Observer`].
///
/// ```
/// use eyeinhand::record::{Recorded, Recorder, RecordConfig};
/// use eyeinhand::servo::{Arm, Dof, HandCamera, ToolMotion};
/// use eyeinhand::vision::Preprocessor;
/// use std::io::Cursor;
///
/// /// A stand-in robot: a dark image with a bright square, moves ignored.
/// struct Still;
/// impl Arm for Still {
///     type Error = std::convert::Infallible;
///     fn move_tool(&mut self, _: &ToolMotion) -> Result<(), Self::Error> { Ok(()) }
/// }
/// impl HandCamera for Still {
///     type Error = std::convert::Infallible;
///     fn grab(&mut self) -> Result<eyeinhand::image::RgbImage, Self::Error> {
///         Ok(eyeinhand::image::RgbImage::from_fn(40, 30, |x, y| {
///             let on = (10..20).contains(&x) && (10..20).contains(&y);
///             eyeinhand::image::Rgb(if on { [200, 20, 20] } else { [90, 90, 90] })
///         }))
///     }
/// }
///
/// let mut recorder = Recorder::new(Cursor::new(Vec::new()), RecordConfig::default())?;
/// let mut robot = Still;
/// let mut recorded = Recorded::new(&mut robot, &mut recorder, Preprocessor::default());
/// for _ in 0..3 {
///     recorded.grab()?;
///     recorded.move_tool(&Dof::Tx.motion(1e-3))?;
/// }
/// drop(recorded);
/// let summary = recorder.finish()?;
/// assert_eq!(summary.cycles, 3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Recorded<'a, R, W: Write + Seek> {
    robot: &'a mut R,
    recorder: &'a mut Recorder<W>,
    front_end: Preprocessor,
    index: usize,
    after_grab: Option<AfterGrab<'a, R, W>>,
}

impl<R, W: Write + Seek> std::fmt::Debug for Recorded<'_, R, W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorded")
            .field("index", &self.index)
            .field("recorder", &self.recorder)
            .finish_non_exhaustive()
    }
}

impl<'a, R, W: Write + Seek> Recorded<'a, R, W> {
    /// `robot`, recorded by `recorder`; silhouettes and states are made
    /// with `front_end`.
    pub fn new(robot: &'a mut R, recorder: &'a mut Recorder<W>, front_end: Preprocessor) -> Self {
        Self {
            robot,
            recorder,
            front_end,
            index: 0,
            after_grab: None,
        }
    }

    /// Adds `hook`, called after each recorded grab (see [`AfterGrab`]).
    pub fn after_grab(
        mut self,
        hook: impl FnMut(&R, &mut Recorder<W>) -> Result<(), super::RecordError> + 'a,
    ) -> Self {
        self.after_grab = Some(Box::new(hook));
        self
    }

    /// The robot.
    pub fn robot(&self) -> &R {
        self.robot
    }

    /// The robot, mutably (what is done through it is not recorded).
    pub fn robot_mut(&mut self) -> &mut R {
        self.robot
    }

    /// The recorder.
    pub fn recorder(&mut self) -> &mut Recorder<W> {
        self.recorder
    }
}

impl<R: HandCamera, W: Write + Seek> HandCamera for Recorded<'_, R, W> {
    type Error = R::Error;

    fn grab(&mut self) -> Result<image::RgbImage, R::Error> {
        let image = self.robot.grab()?;
        let mask = self.front_end.silhouette(&image);
        let margin = self.front_end.config().border_margin();
        let state = mask.as_ref().ok().and_then(|m| {
            self.front_end.features(m).map(|f| State {
                centroid: f.centroid,
                area: f.area,
                orientation: f.orientation.unwrap_or(0.0),
                touches_border: m.touches_border(margin),
            })
        });
        match &mask {
            Ok(mask) => self.recorder.cycle(&Cycle {
                index: self.index,
                image: &image,
                silhouette: mask,
                state: state.as_ref(),
                motion: None,
            }),
            Err(e) => self.recorder.guarded(|_| {
                Err(super::RecordError::Encode {
                    topic: SILHOUETTE.to_owned(),
                    reason: e.to_string(),
                })
            }),
        }
        self.index += 1;
        if let Some(hook) = self.after_grab.as_mut() {
            let robot = &*self.robot;
            self.recorder.guarded(|r| hook(robot, r));
        }
        Ok(image)
    }
}

impl<R: Arm, W: Write + Seek> Arm for Recorded<'_, R, W> {
    type Error = R::Error;

    /// Records the motion (at the time of the latest image) and makes it.
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), R::Error> {
        let cycle = self.recorder.cycles().saturating_sub(1);
        self.recorder
            .guarded(|r| r.json(MOTION, MOTION_KIND, &motion_msg(cycle, motion)));
        self.robot.move_tool(motion)
    }

    fn joint_positions(&self) -> Option<Vec<f64>> {
        self.robot.joint_positions()
    }
}

/// The wrist sensor passes through unrecorded: a grasp test's tared
/// readings go in with its verdict ([`Recorder::grasp_check`]).
impl<R: ForceTorqueSensor, W: Write + Seek> ForceTorqueSensor for Recorded<'_, R, W> {
    type Error = R::Error;

    fn wrench(&mut self) -> Result<Wrench, R::Error> {
        self.robot.wrench()
    }
}

/// A recorded [`Workcell`]: a pick ([`crate::pick::Picker::pick`]) through
/// it is recorded as a servo's run is, every hand-camera image (the first
/// look after the coarse motion, the servo's cycles, the clearance views)
/// with [`Recorded::after_grab`]'s additions and every tool motion. The
/// survey, the overview image and the gripper pass through unrecorded.
impl<R: Workcell, W: Write + Seek> Workcell for Recorded<'_, R, W> {
    type CellError = R::CellError;

    fn survey(&mut self) -> Result<(), R::CellError> {
        self.robot.survey()
    }

    fn overview(&mut self) -> Result<image::RgbImage, R::CellError> {
        self.robot.overview()
    }

    fn open_gripper(&mut self, width: f64) -> Result<(), R::CellError> {
        self.robot.open_gripper(width)
    }

    fn grasp(&mut self) -> Result<bool, R::CellError> {
        self.robot.grasp()
    }

    fn put_away(&mut self) -> Result<(), R::CellError> {
        self.robot.put_away()
    }
}
