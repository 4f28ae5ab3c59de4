//! Placing with the hand camera's second look (§9: "the cameras should
//! monitor the grasp fingers and the object continuously … the grasping
//! hand can actively place the object on the table … the possible large
//! position changes can be found by the hand-camera").
//!
//! [`Placer::place`] puts the held part down force-guarded
//! ([`place()`](super::place())), then brings the open gripper back to the
//! drop-off's grasp pose (the pose at which [`Placer`]'s [`HandView`] was
//! taught, with the part lying at its drop-off) and compares the hand
//! camera's view with the taught one. Where the part lies more than
//! [`PlacerConfig::within`] off, the gripper is moved onto it by the
//! taught image Jacobian ([`HandView::correction`], across only: the
//! height is the table's), closes there at the drop-off's own turn (the
//! fingers align the part's faces with them: following the view's estimate
//! of the turn turned parts further off), measures the part's offset in
//! the closed hand again (closing pushes it up to 2 mm along the closing
//! direction), lifts it [`PlacerConfig::lift`] and places it again by the
//! motion that undoes both: up to [`PlacerConfig::regrasps`] times.
//! Every placing and re-placing is bounded in force as [`place()`](fn@super::place) is; the
//! report keeps each one's.
//!
//! ```no_run
//! use eyeinhand::pick::{ForceTorqueSensor, Gripper, HandError, HandView, Placer, PlacerConfig};
//! use eyeinhand::servo::{Arm, HandCamera, ToolMotion};
//! use eyeinhand::vision::Preprocessor;
//! # fn run<R>(cell: &mut R, view: HandView, hand: Preprocessor, to_drop: ToolMotion,
//! #     to_grasp: ToolMotion) -> Result<(), HandError>
//! # where R: Arm + HandCamera + ForceTorqueSensor + Gripper {
//! // `view` taught with the part at its drop-off, the open gripper at its
//! // grasp there (20 mm jaws).
//! let placer = Placer::new(view, hand, 0.02, PlacerConfig::default())?;
//! let report = placer.place(cell, &to_drop, &to_grasp)?;
//! assert!(report.touched(), "the table was never felt");
//! println!("re-grasped {} times, settled: {}", report.regrasps, report.settled);
//! # Ok(()) }
//! ```

use super::hand_error::{HandError, boxed};
use super::hand_view::{HandView, ViewFeatures};
use super::place::{PlaceConfig, PlaceReport, place_tracked};
use super::{ForceTorqueSensor, Gripper};
use crate::servo::{Arm, Dof, HandCamera, ToolMotion};
use crate::vision::Preprocessor;
use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

/// How a [`Placer`] places and re-grasps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacerConfig {
    /// Each placing and re-placing.
    pub place: PlaceConfig,
    /// Most re-grasps after the first placing. Default 2.
    pub regrasps: usize,
    /// Most offset across (metres) and turn (radians) at which the hand
    /// camera's look counts the part as placed. Default 0.0005 and 0.5°:
    /// a part is re-grasped before it is 1 mm or 1° off, and one within
    /// that is left alone (every re-placing turns a part a little).
    pub within: (f64, f64),
    /// Height above the drop-off's grasp pose the look comes down from,
    /// metres (the open fingers come down around the part). Default 0.02.
    pub look_from: f64,
    /// Lift of a re-grasped part before it is carried back to its
    /// drop-off and placed again, metres (at most
    /// [`PlaceConfig::approach`]). Default 0.001.
    pub lift: f64,
}

impl Default for PlacerConfig {
    fn default() -> Self {
        Self {
            place: PlaceConfig::default(),
            regrasps: 2,
            within: (0.0005, 0.5f64.to_radians()),
            look_from: 0.02,
            lift: 0.001,
        }
    }
}

/// Most re-grasps a [`PlacerConfig`] may ask for: 10.
pub const MAX_REGRASPS: usize = 10;

impl PlacerConfig {
    /// A typed error for a value out of range (the placing's included; at
    /// most [`MAX_REGRASPS`] re-grasps; a look of at most 0.1 m; a lift of
    /// at most [`PlaceConfig::approach`]).
    pub fn validate(&self) -> Result<(), HandError> {
        self.place.validate()?;
        let within = |v: f64| v.is_finite() && v >= 0.0;
        let short = |v: f64| v.is_finite() && v > 0.0 && v <= 0.1;
        let ok = self.regrasps <= MAX_REGRASPS
            && within(self.within.0)
            && within(self.within.1)
            && short(self.look_from)
            && short(self.lift)
            && self.lift <= self.place.approach;
        if ok {
            Ok(())
        } else {
            Err(HandError::InvalidInput {
                what: format!("placer config out of range: {self:?}"),
            })
        }
    }
}

/// Places a held part and re-grasps it where the hand camera sees it off
/// its drop-off (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct Placer {
    view: HandView,
    front_end: Preprocessor,
    open: f64,
    config: PlacerConfig,
}

/// How a [`Placer::place`] went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacerReport {
    /// The first placing, then each re-placing.
    pub placings: Vec<PlaceReport>,
    /// Re-grasps made.
    pub regrasps: usize,
    /// Whether the hand camera's last look saw the part within
    /// [`PlacerConfig::within`] of its drop-off.
    pub settled: bool,
    /// What each look saw (one after each placing that let go): the tool
    /// motion onto the part across (x, y, metres, tool frame) and its turn
    /// (radians); `None` where the view gave none.
    pub looks: Vec<Option<[f64; 3]>>,
}

impl PlacerReport {
    /// Whether the first placing felt the table (and let the part go).
    pub fn touched(&self) -> bool {
        self.placings.first().is_some_and(|p| p.touched)
    }

    /// The largest sensed press of all the placings, newtons.
    pub fn press(&self) -> f64 {
        self.placings.iter().map(|p| p.press).fold(0.0, f64::max)
    }

    /// Whether any placing pressed beyond [`PlaceConfig::max_press`].
    pub fn overpressed(&self) -> bool {
        self.placings.iter().any(|p| p.overpressed)
    }

    /// Placings that felt the table already after the one move
    /// ([`PlaceReport::early`]).
    pub fn early(&self) -> usize {
        self.placings.iter().filter(|p| p.early).count()
    }
}

impl Placer {
    /// A placer looking with `view` (taught with the part at its drop-off,
    /// the open gripper at the grasp there, `front_end` finding the part)
    /// and opening to `open` metres between the fingers for the look and
    /// the re-grasp (the width `view` was taught at). A typed error for an
    /// invalid `config` or a width that is not positive and finite.
    pub fn new(
        view: HandView,
        front_end: Preprocessor,
        open: f64,
        config: PlacerConfig,
    ) -> Result<Self, HandError> {
        config.validate()?;
        if !(open.is_finite() && open > 0.0) {
            return Err(HandError::InvalidInput {
                what: format!("placer open width must be positive and finite, got {open}"),
            });
        }
        Ok(Self {
            view,
            front_end,
            open,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PlacerConfig {
        &self.config
    }

    /// Places the held part by `to_drop` (as [`place()`](super::place())
    /// does), then looks, re-grasps and places again where it lies off
    /// (see the [module docs](self)). `to_grasp` is the tool motion from
    /// the current pose to the drop-off's grasp pose, where the view was
    /// taught. Both are from the arm's own kinematics; the placer tracks
    /// the tool by the motions it commands.
    pub fn place<R>(
        &self,
        robot: &mut R,
        to_drop: &ToolMotion,
        to_grasp: &ToolMotion,
    ) -> Result<PlacerReport, HandError>
    where
        R: Arm + HandCamera + ForceTorqueSensor + Gripper,
    {
        if !to_grasp.is_finite() {
            return Err(HandError::InvalidInput {
                what: "drop-off grasp motion not finite".into(),
            });
        }
        let c = &self.config;
        let (first, end) = place_tracked(robot, to_drop, &c.place)?;
        // The drop-off's grasp pose in the current tool frame.
        let mut grasp = end.inverse() * to_grasp.to_isometry();
        let mut report = PlacerReport {
            placings: vec![first],
            regrasps: 0,
            settled: false,
            looks: Vec::new(),
        };
        if !report.touched() {
            return Ok(report);
        }
        loop {
            let seen = self.look(robot, &grasp)?;
            report
                .looks
                .push(seen.map(|m| [m.translation.x, m.translation.y, m.rotation.z]));
            let Some(m) = seen else { break };
            let (across, turn) = c.within;
            if m.translation.xy().norm() <= across && m.rotation.z.abs() <= turn {
                report.settled = true;
                break;
            }
            if report.regrasps == c.regrasps {
                break;
            }
            // Onto the part across; the height is the table's, the turn
            // the drop-off's.
            let onto = ToolMotion {
                translation: Vector3::new(m.translation.x, m.translation.y, 0.0),
                rotation: Vector3::zeros(),
            };
            if robot.move_tool(&onto).is_err() {
                break;
            }
            if !robot.close().map_err(|e| HandError::Gripper(boxed(e)))? {
                break;
            }
            report.regrasps += 1;
            // Closing pushed the part across the fingers: its offset in
            // the closed hand now, across only.
            let held = self
                .seen(robot)?
                .and_then(|f| self.view.correction(&self.view.closed, &f))
                .map(|mut e| {
                    e.translation.z = 0.0;
                    e.rotation.z = 0.0;
                    e.to_isometry()
                })
                .unwrap_or_else(Isometry3::identity);
            move_by(robot, &Dof::Tz.motion(-c.lift))?;
            // From the drop-off's grasp pose (where the look left the tool)
            // to where the held part sits at its drop-off.
            let start = onto.to_isometry() * Translation3::new(0.0, 0.0, -c.lift);
            let back = start.inverse() * held.inverse();
            let (again, end) = place_tracked(robot, &ToolMotion::from_isometry(&back), &c.place)?;
            let touched = again.touched;
            report.placings.push(again);
            if !touched {
                break;
            }
            grasp = end.inverse() * start.inverse();
        }
        Ok(report)
    }

    /// The open gripper at the drop-off's grasp pose (`grasp`, in the tool
    /// frame; from above), a look: the motion that would bring the view to
    /// the taught one (`None` where the view gives none).
    fn look<R>(
        &self,
        robot: &mut R,
        grasp: &Isometry3<f64>,
    ) -> Result<Option<ToolMotion>, HandError>
    where
        R: Arm + HandCamera + Gripper,
    {
        robot
            .open(self.open)
            .map_err(|e| HandError::Gripper(boxed(e)))?;
        let above = grasp * Translation3::new(0.0, 0.0, -self.config.look_from);
        move_by(robot, &ToolMotion::from_isometry(&above))?;
        move_by(robot, &Dof::Tz.motion(self.config.look_from))?;
        Ok(self
            .seen(robot)?
            .and_then(|f| self.view.correction(&self.view.open, &f)))
    }

    fn seen<R: HandCamera>(&self, robot: &mut R) -> Result<Option<ViewFeatures>, HandError> {
        let image = robot.grab().map_err(|e| HandError::Camera(boxed(e)))?;
        Ok(self
            .view
            .features(&self.front_end.silhouette(&image)?, &self.front_end))
    }
}

fn move_by<R: Arm>(robot: &mut R, motion: &ToolMotion) -> Result<(), HandError> {
    robot
        .move_tool(motion)
        .map_err(|e| HandError::Arm(boxed(e)))
}
