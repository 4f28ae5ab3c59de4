//! The grasp test of §9: "test motions can be programmed for the grasping
//! hand, e.g. along the normal, orientation and approach vectors. The
//! cameras should monitor the grasp fingers and the object continuously."
//!
//! [`GraspTester::grasp_and_check`] tares the wrist sensor with the
//! gripper empty, closes, and watches the part while it
//! 1. **lifts** a little ([`GraspTestConfig::lift`]): the wrist sensor
//!    must feel a load ([`GraspTestConfig::min_load`]) or the part must
//!    stay where it was in the hand image (the camera rides with the
//!    gripper, so a held part does not move in its image);
//! 2. makes the **test motions**, out and back along the tool's normal
//!    (x), orientation (y) and approach (z) vectors by
//!    [`GraspTestConfig::motion`], at the arm's speed.
//!
//! Throughout, the part's silhouette in the hand image is compared with
//! the one seen just after closing (its centroid shift, in pixels, its
//! turn and its area) and the load with the one felt after the lift. The
//! verdict ([`GraspVerdict`]) comes from those alone, nothing of the
//! simulator's truth: not grasped when nothing came up; lost when the part
//! left the view or its load went; slipping when it moved in the hand
//! beyond [`GraspTestConfig::max_slip`], [`GraspTestConfig::max_turn`] or
//! [`GraspTestConfig::max_area_change`], or lost part of its load; held
//! firmly otherwise.
//!
//! ```no_run
//! use eyeinhand::pick::{ForceTorqueSensor, GraspTestConfig, GraspTester, GraspVerdict, Gripper};
//! use eyeinhand::servo::{Arm, HandCamera};
//! use eyeinhand::vision::Preprocessor;
//! # fn run<R>(cell: &mut R) -> Result<(), eyeinhand::pick::HandError>
//! # where R: Arm + HandCamera + ForceTorqueSensor + Gripper {
//! let tester = GraspTester::new(GraspTestConfig::default(), Preprocessor::default())?;
//! let check = tester.grasp_and_check(cell)?;
//! if check.verdict != GraspVerdict::HeldFirmly {
//!     println!("{:?}: slip {:.1} px", check.verdict, check.slip);
//! }
//! # Ok(()) }
//! ```

use super::hand_error::{HandError, boxed};
use super::{ForceTorqueSensor, Gripper, Wrench};
use crate::servo::{Arm, Dof, HandCamera, ToolMotion};
use crate::vision::{GeometricFeatures, Preprocessor};
use serde::{Deserialize, Serialize};

/// How the grasp is tested and judged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspTestConfig {
    /// Lift after closing, metres. Default 0.01.
    pub lift: f64,
    /// Amplitude of each test motion (out and back along x, y, z),
    /// metres. Default 0.01.
    pub motion: f64,
    /// Sensor readings averaged per measurement. Default 8.
    pub readings: usize,
    /// Least load for the wrist sensor to feel a part, newtons: a lifted
    /// part is felt from twice this, and counts as lost when the load
    /// falls below it. Default 0.008 (0.8 g; about five times the noise of
    /// a mean of the default readings). A nut (some 0.9 g) is too light to
    /// be felt: for it the hand camera alone tells.
    pub min_load: f64,
    /// Most shift of the part's centroid in the hand image for a firm
    /// grasp, pixels. Default 5.
    pub max_slip: f64,
    /// Most turn of the part's silhouette in the hand image for a firm
    /// grasp, radians. Default 0.06 (3.4°: a nut's nearly round
    /// silhouette turns 2–2.7° in a grasp that holds).
    pub max_turn: f64,
    /// Most fraction of the lifted load that may go missing during the
    /// test motions for a firm grasp (and at least
    /// [`min_load`](Self::min_load) must go for it to count). Default 0.3.
    pub max_load_drop: f64,
    /// Least fraction of the silhouette's area after closing still seen
    /// for the part to count as in the hand. Default 0.5.
    pub min_area: f64,
    /// Most relative change of the silhouette's area for a firm grasp (a
    /// part sliding along the approach axis changes its size, not its
    /// place, in the image). Default 0.05.
    pub max_area_change: f64,
}

impl Default for GraspTestConfig {
    fn default() -> Self {
        Self {
            lift: 0.01,
            motion: 0.01,
            readings: 8,
            min_load: 0.008,
            max_slip: 5.0,
            max_turn: 0.06,
            max_load_drop: 0.3,
            min_area: 0.5,
            max_area_change: 0.05,
        }
    }
}

impl GraspTestConfig {
    /// A typed error for a value out of range.
    pub fn validate(&self) -> Result<(), HandError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let ok = pos(self.lift)
            && self.lift <= 0.05
            && pos(self.motion)
            && self.motion <= 0.05
            && (1..=100).contains(&self.readings)
            && pos(self.min_load)
            && pos(self.max_slip)
            && pos(self.max_turn)
            && (0.0..1.0).contains(&self.max_load_drop)
            && (0.0..1.0).contains(&self.min_area)
            && pos(self.max_area_change);
        if ok {
            Ok(())
        } else {
            Err(HandError::InvalidInput {
                what: format!("grasp test config out of range: {self:?}"),
            })
        }
    }
}

/// How a grasp went, as the hand camera and the wrist sensor saw it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GraspVerdict {
    /// The part came up and stayed put in the hand through the test
    /// motions.
    HeldFirmly,
    /// The part came up but moved in the hand (or lost load) during the
    /// test: it may drop on the way.
    Slipping,
    /// The part came up and was lost during the test.
    Lost,
    /// Nothing came up: the fingers met nothing, or the part stayed on
    /// the table.
    NotGrasped,
}

impl std::fmt::Display for GraspVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            GraspVerdict::HeldFirmly => "held firmly",
            GraspVerdict::Slipping => "slipping",
            GraspVerdict::Lost => "lost",
            GraspVerdict::NotGrasped => "not grasped",
        })
    }
}

/// What the grasp test measured, and its verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspCheck {
    /// The verdict.
    pub verdict: GraspVerdict,
    /// Largest shift of the part's centroid in the hand image against the
    /// view just after closing, pixels (the measured slip); infinite when
    /// the part left the view.
    pub slip: f64,
    /// Largest turn of its silhouette, radians (0 for a round one).
    pub turn: f64,
    /// Largest relative change of its silhouette's area.
    pub area_change: f64,
    /// The load felt after the lift (magnitude of the tared force),
    /// newtons.
    pub load: f64,
    /// The least load felt during the test motions, newtons.
    pub least_load: f64,
    /// Every tared reading (mean of [`GraspTestConfig::readings`]), in
    /// order: after closing, after the lift, after each test motion.
    pub wrenches: Vec<Wrench>,
    /// The part's silhouette features just after closing (the view every
    /// later one is compared with); `None` when it was not in view.
    pub seen: Option<GeometricFeatures>,
}

/// The grasp test: the configuration and the front end that finds the
/// part in the hand image (one selecting the part, e.g. by its colour).
#[derive(Debug, Clone)]
pub struct GraspTester {
    config: GraspTestConfig,
    front_end: Preprocessor,
}

/// One look at the hand: the part's features (none when not in view)
/// and the tared load.
struct Look {
    features: Option<GeometricFeatures>,
    wrench: Wrench,
}

impl GraspTester {
    /// A tester; a typed error for an invalid configuration.
    pub fn new(config: GraspTestConfig, front_end: Preprocessor) -> Result<Self, HandError> {
        config.validate()?;
        Ok(Self { config, front_end })
    }

    /// Its configuration.
    pub fn config(&self) -> &GraspTestConfig {
        &self.config
    }

    /// The mean of [`GraspTestConfig::readings`] sensor readings.
    pub fn read<R: ForceTorqueSensor>(&self, robot: &mut R) -> Result<Wrench, HandError> {
        let mut all = Vec::with_capacity(self.config.readings);
        for _ in 0..self.config.readings {
            let w = robot.wrench().map_err(|e| HandError::Sensor(boxed(e)))?;
            if !w.is_finite() {
                return Err(HandError::InvalidInput {
                    what: "wrist sensor read a non-finite value".into(),
                });
            }
            all.push(w);
        }
        Ok(Wrench::mean(&all))
    }

    fn look<R: HandCamera + ForceTorqueSensor>(
        &self,
        robot: &mut R,
        tare: &Wrench,
    ) -> Result<Look, HandError> {
        let image = robot.grab().map_err(|e| HandError::Camera(boxed(e)))?;
        let mask = self.front_end.silhouette(&image)?;
        Ok(Look {
            features: self.front_end.features(&mask),
            wrench: self.read(robot)?.minus(tare),
        })
    }

    /// Tares the sensor (gripper open, nothing held), closes, lifts,
    /// makes the test motions and judges (see the [module docs](self)).
    /// The gripper stays closed and lifted by [`GraspTestConfig::lift`]
    /// (less where the arm refused it) whatever the verdict.
    pub fn grasp_and_check<R>(&self, robot: &mut R) -> Result<GraspCheck, HandError>
    where
        R: Arm + HandCamera + ForceTorqueSensor + Gripper,
    {
        let tare = self.read(robot)?;
        let closed = robot.close().map_err(|e| HandError::Gripper(boxed(e)))?;
        let first = self.look(robot, &tare)?;
        let wrenches = vec![first.wrench];
        let Some(seen) = first.features.filter(|_| closed) else {
            return Ok(GraspCheck {
                verdict: GraspVerdict::NotGrasped,
                slip: f64::INFINITY,
                turn: 0.0,
                area_change: 0.0,
                load: 0.0,
                least_load: 0.0,
                wrenches,
                seen: first.features,
            });
        };
        self.move_by(robot, &Dof::Tz.motion(-self.config.lift))?;
        let lifted = self.look(robot, &tare)?;
        self.judge(robot, &tare, &seen, lifted, wrenches)
    }

    /// The test motions and the verdict for a part already closed on and
    /// lifted (e.g. by [`super::Workcell::grasp`]): the view now is the
    /// reference, `tare` the reading with the gripper empty (taken
    /// before the grasp). A part not in view is not grasped.
    pub fn check_lifted<R>(&self, robot: &mut R, tare: &Wrench) -> Result<GraspCheck, HandError>
    where
        R: Arm + HandCamera + ForceTorqueSensor,
    {
        let now = self.look(robot, tare)?;
        let Some(seen) = now.features else {
            return Ok(GraspCheck {
                verdict: GraspVerdict::NotGrasped,
                slip: f64::INFINITY,
                turn: 0.0,
                area_change: 0.0,
                load: now.wrench.force.norm(),
                least_load: now.wrench.force.norm(),
                wrenches: vec![now.wrench],
                seen: None,
            });
        };
        self.judge(robot, tare, &seen, now, Vec::new())
    }

    /// From the lifted look on: not grasped, or the test motions and the
    /// verdict (see the [module docs](self)).
    fn judge<R>(
        &self,
        robot: &mut R,
        tare: &Wrench,
        seen: &GeometricFeatures,
        lifted: Look,
        mut wrenches: Vec<Wrench>,
    ) -> Result<GraspCheck, HandError>
    where
        R: Arm + HandCamera + ForceTorqueSensor,
    {
        wrenches.push(lifted.wrench);
        let c = &self.config;
        let load = lifted.wrench.force.norm();
        let (shift, turn, area) = self.compare(seen, lifted.features.as_ref());
        // Came up: felt by the wrist (twice the least load, so that a
        // load lost later stands out from the noise), or seen to stay with
        // the fingers.
        let felt = load >= 2.0 * c.min_load;
        let steady = shift <= c.max_slip && turn <= c.max_turn && area <= c.max_area_change;
        if !(felt || steady) {
            return Ok(GraspCheck {
                verdict: GraspVerdict::NotGrasped,
                slip: shift,
                turn,
                area_change: area,
                load,
                least_load: load,
                wrenches,
                seen: Some(*seen),
            });
        }
        let (mut slip, mut most_turn, mut most_area, mut least_load) = (shift, turn, area, load);
        let a = c.motion;
        for (dof, out) in [(Dof::Tx, a), (Dof::Ty, a), (Dof::Tz, -a)] {
            self.move_by(robot, &dof.motion(out))?;
            self.move_by(robot, &dof.motion(-out))?;
            let l = self.look(robot, tare)?;
            wrenches.push(l.wrench);
            let (s, t, ar) = self.compare(seen, l.features.as_ref());
            slip = slip.max(s);
            most_turn = most_turn.max(t);
            most_area = most_area.max(ar);
            least_load = least_load.min(l.wrench.force.norm());
        }
        // Lost: out of the hand's view, or a load felt at the lift gone.
        let verdict = if !slip.is_finite() || (felt && least_load < c.min_load) {
            GraspVerdict::Lost
        } else if slip > c.max_slip
            || most_turn > c.max_turn
            || most_area > c.max_area_change
            || load - least_load > (c.max_load_drop * load).max(c.min_load)
        {
            GraspVerdict::Slipping
        } else {
            GraspVerdict::HeldFirmly
        };
        Ok(GraspCheck {
            verdict,
            slip,
            turn: most_turn,
            area_change: most_area,
            load,
            least_load,
            wrenches,
            seen: Some(*seen),
        })
    }

    /// Centroid shift (pixels), turn (radians) and relative area change
    /// of `now` against `seen`; an infinite shift when the part is out of
    /// view or shows less than [`GraspTestConfig::min_area`] of its area.
    fn compare(
        &self,
        seen: &GeometricFeatures,
        now: Option<&GeometricFeatures>,
    ) -> (f64, f64, f64) {
        let Some(now) = now.filter(|n| n.area >= self.config.min_area * seen.area) else {
            return (f64::INFINITY, 0.0, 1.0);
        };
        let shift = (now.centroid - seen.centroid).norm();
        let turn = match (seen.orientation, now.orientation) {
            (Some(a), Some(b)) => crate::angle::wrap_upper(b - a, std::f64::consts::PI).abs(),
            _ => 0.0,
        };
        (shift, turn, (now.area / seen.area - 1.0).abs())
    }

    fn move_by<R: Arm>(&self, robot: &mut R, motion: &ToolMotion) -> Result<(), HandError> {
        robot
            .move_tool(motion)
            .map_err(|e| HandError::Arm(boxed(e)))
    }
}
