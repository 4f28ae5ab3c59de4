//! Finding the goal again after the camera's mount changed, without an
//! operator (issue 38, item 2; beyond the paper).
//!
//! The goal is a pose of the tool relative to the part. A changed mount
//! moves every image the servo was taught with, but not that pose; what
//! the arm can still measure of it under any mount is what its own motions
//! do to the part's image. [`Recovery`] measures the part's place and
//! heading *in the tool frame* by eight test motions (±`step` along the
//! tool's x and y, ±`turn` about its axis, ±`tilt` about its x):
//!
//! - the two translations give the image Jacobian J of the part's centroid
//!   (pixels per metre of tool motion, at the part's depth, under whatever
//!   mount the camera now has): the part moves by −δ in the tool frame when
//!   the tool moves by δ, so the image moves by −J·δ;
//! - a turn θ about the tool's axis moves the part at (x, y) in the tool
//!   frame by (R(−θ) − I)(x, y); the difference of the ±θ views,
//!   −J·2 sin θ·(y, −x), gives (x, y);
//! - a tilt β about the tool's x moves it by 2 sin β·(0, h, −y) between the
//!   ±β views: its height h below the tool's origin;
//! - the silhouette's axis (eq. 10), taken back through J⁻¹, its heading in
//!   the tool frame.
//!
//! No camera model enters and nothing depends on the mount but J, which is
//! measured under it: the relation is mount-independent to first order (a
//! changed mount also changes the view's obliqueness, which moves the
//! silhouette's centroid and axis by second-order amounts; what is left is
//! measured in `docs/results/mount.md`). Taught once at the goal
//! ([`Recovery::teach`]), the relation is servoed to after a change
//! ([`Recovery::recover`]): measure, move the tool so the part sits where
//! the taught relation has it, measure again, until the measurement is
//! within [`RecoveryConfig::tolerance`]. A part cut by the image border, a
//! round part (no axis) or a singular J ends it with a typed
//! [`Unrecovered`] reason.
//!
//! [`Recovering`] puts it behind any [`Servo`]: a run that ends
//! [`Outcome::MountChanged`] is recovered; then the servo's mount check is
//! rebased on the recovered goal's view and the servo's own convergence
//! from there learned as an offset (the tool motion from where the servo,
//! taught under the old mount, converges to the recovered goal). Later runs
//! apply that offset after the servo converges and confirm the relation by
//! one measurement before they report a convergence; where it does not
//! hold, they recover again.

use super::super::{
    Arm, GuardKind, Guards, HandCamera, Outcome, Servo, ServoError, ServoReport, ToolMotion,
};
use crate::vision::{Moments, Preprocessor};
use nalgebra::{Isometry3, Matrix2, Rotation2, Vector2, Vector3};

/// How [`Recovery`] measures and servoes the part's relation to the tool.
///
/// ```
/// use eyeinhand::servo::mount::RecoveryConfig;
///
/// assert!(RecoveryConfig::default().validate().is_ok());
/// let still = RecoveryConfig { step: 0.0, ..RecoveryConfig::default() };
/// assert!(still.validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecoveryConfig {
    /// Test translation along the tool's x and y, metres, in (0, 0.02].
    /// Default 3 mm: about 10 pixels of image motion from the default
    /// approach height.
    pub step: f64,
    /// Test turn about the tool's axis, radians, in (0, 15°]. Default 5°.
    pub turn: f64,
    /// Test tilt about the tool's x, radians, in (0, 10°]. Default 4°.
    pub tilt: f64,
    /// Largest distance of the measured relation from the taught one at
    /// which the goal counts as found, metres, finite and > 0 (in height
    /// twice that). Default 0.15 mm.
    pub tolerance: f64,
    /// Largest heading difference at which the goal counts as found,
    /// radians, finite and > 0. Default 0.15°.
    pub turn_tolerance: f64,
    /// Most measure-and-move rounds of one recovery, in 1..=20. Default 6
    /// (nine images a round).
    pub max_rounds: usize,
    /// Farthest the recovery may take the tool from where it began,
    /// metres, finite and > 0; a goal measured beyond it ends the recovery
    /// ([`Unrecovered::TooFar`]). Default 20 mm.
    pub reach: f64,
    /// Largest turn the recovery may make from where it began, radians,
    /// finite and > 0. Default 20°.
    pub turn_reach: f64,
    /// Largest relative change of the image Jacobian from the taught one
    /// (‖J − J_goal‖ / ‖J_goal‖, Frobenius) at which the relation is
    /// trusted, finite and > 0; beyond it the recovery ends
    /// [`Unrecovered::ViewChanged`]. The silhouette's centroid is not the
    /// image of one point of the part: perspective weights its nearer end,
    /// by an amount that changes with the view's obliqueness, which a
    /// changed mount changes to first order. Default 0.045: on the slat's
    /// cell the 20 random mounts of `examples/mount.rs` (up to 1.5 mm and
    /// 1.5° about each axis) change J by at most 0.039 and the relation
    /// found holds within 0.5 mm; half the large bump changes it by 0.05
    /// and leaves the relation 0.7 mm off.
    pub max_view_change: f64,
}

impl Default for RecoveryConfig {
    fn default() -> Self {
        Self {
            step: 3e-3,
            turn: 5f64.to_radians(),
            tilt: 4f64.to_radians(),
            tolerance: 0.15e-3,
            turn_tolerance: 0.15f64.to_radians(),
            max_rounds: 6,
            reach: 20e-3,
            turn_reach: 20f64.to_radians(),
            max_view_change: 0.045,
        }
    }
}

impl RecoveryConfig {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), ServoError> {
        let bad = |name, value: f64, expected| {
            Err(ServoError::InvalidConfig {
                name,
                value,
                expected,
            })
        };
        let within = |v: f64, hi: f64| v.is_finite() && v > 0.0 && v <= hi;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !within(self.step, 0.02) {
            return bad("recovery step", self.step, "in (0, 0.02]");
        }
        if !within(self.turn, 15f64.to_radians()) {
            return bad("recovery turn", self.turn, "in (0, 15°]");
        }
        if !within(self.tilt, 10f64.to_radians()) {
            return bad("recovery tilt", self.tilt, "in (0, 10°]");
        }
        if !positive(self.tolerance) {
            return bad("recovery tolerance", self.tolerance, "finite and > 0");
        }
        if !positive(self.turn_tolerance) {
            return bad(
                "recovery turn_tolerance",
                self.turn_tolerance,
                "finite and > 0",
            );
        }
        if !(1..=20).contains(&self.max_rounds) {
            return bad("recovery max_rounds", self.max_rounds as f64, "in 1..=20");
        }
        if !positive(self.reach) {
            return bad("recovery reach", self.reach, "finite and > 0");
        }
        if !positive(self.turn_reach) {
            return bad("recovery turn_reach", self.turn_reach, "finite and > 0");
        }
        if !positive(self.max_view_change) {
            return bad(
                "recovery max_view_change",
                self.max_view_change,
                "finite and > 0",
            );
        }
        Ok(())
    }
}

/// The part's place and heading in the tool frame, as the test motions
/// measure them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relation {
    /// The part's centroid in the tool frame (x, y, and its height below
    /// the tool's origin along the tool's axis), metres.
    pub position: Vector3<f64>,
    /// The part's axis in the tool frame, radians in (−π/2, π/2].
    pub heading: f64,
    /// The image Jacobian of the part's centroid: pixels per metre of tool
    /// motion along the tool's x (first column) and y.
    pub jacobian: Matrix2<f64>,
}

/// Why a recovery did not find the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Unrecovered {
    /// No part in view, or its silhouette touches the image border.
    #[error("the part is not wholly in view")]
    PartLost,
    /// The part's silhouette has no distinct axis: its heading cannot be
    /// measured.
    #[error("the part in view has no distinct axis")]
    NoAxis,
    /// The test translations moved the part's image along one line.
    #[error("the test motions' image Jacobian is singular")]
    Singular,
    /// The goal measured lies beyond [`RecoveryConfig::reach`] or
    /// [`RecoveryConfig::turn_reach`] from where the recovery began.
    #[error("the goal measured lies beyond the recovery's reach")]
    TooFar,
    /// [`RecoveryConfig::max_rounds`] rounds did not bring the relation
    /// within tolerance.
    #[error("the relation did not come within tolerance")]
    NotConverged,
    /// The image Jacobian changed beyond
    /// [`RecoveryConfig::max_view_change`]: the view is too different from
    /// the taught one for the relation to be trusted.
    #[error("the view changed too much for the relation to be trusted")]
    ViewChanged,
}

/// How one [`Recovery::recover`] went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecoveryReport {
    /// `Ok(())` where the last measurement had the taught relation within
    /// tolerance (and no motion followed it), else why not.
    pub result: Result<(), Unrecovered>,
    /// Images grabbed.
    pub images: usize,
    /// Measure-and-move rounds.
    pub rounds: usize,
    /// The last relation measured minus the taught one: position (metres)
    /// and heading (radians); `None` where none was measured.
    pub residual: Option<(Vector3<f64>, f64)>,
    /// The image Jacobian's relative change from the taught one at the
    /// first measurement; `None` where none was measured.
    pub view_change: Option<f64>,
}

/// The recovery of a servo's goal: see the [module](self).
#[derive(Debug, Clone)]
pub struct Recovery {
    config: RecoveryConfig,
    front_end: Preprocessor,
    goal: Relation,
}

/// The part's centroid in an image, pixels, and its axis where it has one.
type Sighting = (Vector2<f64>, Option<f64>);

/// Images one relation measurement grabs.
const IMAGES_PER_MEASUREMENT: usize = 9;

impl Recovery {
    /// Measures the relation at the goal, the tool at the goal pose under
    /// the taught mount; the arm ends where it started.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: RecoveryConfig,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let mut r = Self {
            config,
            front_end,
            goal: Relation {
                position: Vector3::zeros(),
                heading: 0.0,
                jacobian: Matrix2::identity(),
            },
        };
        r.goal = r.measure(robot)?.map_err(|why| match why {
            Unrecovered::NoAxis => ServoError::NoAxis,
            Unrecovered::PartLost => ServoError::OutOfView,
            _ => ServoError::SingularInteraction,
        })?;
        Ok(r)
    }

    /// Its configuration.
    pub fn config(&self) -> &RecoveryConfig {
        &self.config
    }

    /// The relation taught at the goal.
    pub fn goal(&self) -> Relation {
        self.goal
    }

    /// Servoes the tool until the measured relation is the taught one.
    pub fn recover<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
    ) -> Result<RecoveryReport, ServoError> {
        let c = &self.config;
        let mut report = RecoveryReport {
            result: Err(Unrecovered::NotConverged),
            images: 0,
            rounds: 0,
            residual: None,
            view_change: None,
        };
        // Where the tool is against where the recovery began.
        let mut net = Isometry3::identity();
        for _ in 0..=c.max_rounds {
            report.images += IMAGES_PER_MEASUREMENT;
            let now = match self.measure(robot)? {
                Ok(r) => r,
                Err(why) => {
                    report.result = Err(why);
                    return Ok(report);
                }
            };
            let change = (now.jacobian - self.goal.jacobian).norm() / self.goal.jacobian.norm();
            if report.view_change.is_none() {
                report.view_change = Some(change);
            }
            if change.is_nan() || change > c.max_view_change {
                report.result = Err(Unrecovered::ViewChanged);
                return Ok(report);
            }
            let dp = now.position - self.goal.position;
            let turn = fold(now.heading - self.goal.heading);
            report.residual = Some((dp, turn));
            if dp.xy().norm() <= c.tolerance
                && dp.z.abs() <= 2.0 * c.tolerance
                && turn.abs() <= c.turn_tolerance
            {
                report.result = Ok(());
                return Ok(report);
            }
            if report.rounds == c.max_rounds {
                break;
            }
            // Turn the tool by `turn` about its axis and move it so that the
            // part then sits at the taught place: R^T (X − t) = X_goal.
            let rotation = nalgebra::UnitQuaternion::from_scaled_axis(Vector3::z() * turn);
            let t = now.position - rotation * self.goal.position;
            let motion = Isometry3::from_parts(t.into(), rotation);
            let after = net * motion;
            if after.translation.vector.norm() > c.reach || after.rotation.angle() > c.turn_reach {
                report.result = Err(Unrecovered::TooFar);
                return Ok(report);
            }
            robot
                .move_tool(&ToolMotion::from_isometry(&motion))
                .map_err(|e| ServoError::Arm(Box::new(e)))?;
            net = after;
            report.rounds += 1;
        }
        Ok(report)
    }

    /// The part's relation to the tool, by the eight test motions of the
    /// [module](self); the arm ends where it started.
    pub fn measure<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
    ) -> Result<Result<Relation, Unrecovered>, ServoError> {
        let c = &self.config;
        let Some((_, axis)) = self.look(robot)? else {
            return Ok(Err(Unrecovered::PartLost));
        };
        let x = Vector3::x();
        let y = Vector3::y();
        let zero = Vector3::zeros();
        let mut pair =
            |t: Vector3<f64>, r: Vector3<f64>| -> Result<Option<Vector2<f64>>, ServoError> {
                let plus = self.probe(robot, t, r)?;
                let minus = self.probe(robot, -t, -r)?;
                Ok(plus.zip(minus).map(|(p, m)| p - m))
            };
        let along_x = pair(x * c.step, zero)?;
        let along_y = pair(y * c.step, zero)?;
        let turned = pair(zero, Vector3::z() * c.turn)?;
        let tilted = pair(zero, x * c.tilt)?;
        let (Some(dx), Some(dy), Some(turned), Some(tilted)) = (along_x, along_y, turned, tilted)
        else {
            return Ok(Err(Unrecovered::PartLost));
        };
        let Some(axis) = axis else {
            return Ok(Err(Unrecovered::NoAxis));
        };
        let jacobian = Matrix2::from_columns(&[dx, dy]) / (2.0 * c.step);
        let Some(inverse) = jacobian
            .try_inverse()
            .filter(|i| i.iter().all(|v| v.is_finite()))
        else {
            return Ok(Err(Unrecovered::Singular));
        };
        // −J·2 sin θ·(y, −x) = turned.
        let w = -(inverse * turned) / (2.0 * c.turn.sin());
        // −J·(0, 2 sin β·h) = tilted (the part's depth change, −2 sin β·y,
        // left out: y is small near the goal and the same at teaching).
        let h = -(inverse * tilted)[1] / (2.0 * c.tilt.sin());
        let d = inverse * Vector2::new(axis.cos(), axis.sin());
        let relation = Relation {
            position: Vector3::new(-w[1], w[0], h),
            heading: fold(d[1].atan2(d[0])),
            jacobian,
        };
        if relation.position.iter().all(|v| v.is_finite()) && relation.heading.is_finite() {
            Ok(Ok(relation))
        } else {
            Ok(Err(Unrecovered::Singular))
        }
    }

    /// The part's centroid in the view after the test motion (`t`, `r`),
    /// the arm then back; `None` where the part is not wholly in view.
    fn probe<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
        t: Vector3<f64>,
        r: Vector3<f64>,
    ) -> Result<Option<Vector2<f64>>, ServoError> {
        let motion = ToolMotion {
            translation: t,
            rotation: r,
        };
        let back = ToolMotion::from_isometry(&motion.to_isometry().inverse());
        robot
            .test_motion(&motion)
            .map_err(|e| ServoError::Arm(Box::new(e)))?;
        let seen = self.look(robot)?;
        robot
            .test_motion(&back)
            .map_err(|e| ServoError::Arm(Box::new(e)))?;
        Ok(seen.map(|(c, _)| c))
    }

    /// The part's centroid and axis in the current view; `None` where no
    /// part is seen or it touches the border.
    fn look<R: HandCamera>(&self, robot: &mut R) -> Result<Option<Sighting>, ServoError> {
        let image = robot.grab().map_err(|e| ServoError::Camera(Box::new(e)))?;
        let mask = self.front_end.silhouette(&image)?;
        if mask.count() == 0 || mask.touches_border(1) {
            return Ok(None);
        }
        let m = Moments::of(&mask);
        let tolerance = self.front_end.config().round_tolerance;
        Ok(m.centroid()
            .map(|c| (Vector2::new(c.x, c.y), m.orientation(tolerance))))
    }
}

/// An axis angle folded into (−π/2, π/2].
fn fold(a: f64) -> f64 {
    let r = Rotation2::new(2.0 * a).angle() / 2.0;
    if r <= -std::f64::consts::FRAC_PI_2 {
        r + std::f64::consts::PI
    } else {
        r
    }
}

/// A servo with the [`Recovery`] of its goal behind it: see the
/// [module](self).
#[derive(Debug, Clone)]
pub struct Recovering<S> {
    servo: S,
    recovery: Recovery,
    /// Set once a mount change was recovered from: later convergences are
    /// the servo's under a mount it was not taught with.
    recovered: bool,
    /// The tool motion from the servo's convergence to the recovered goal,
    /// where the servo converged from there.
    offset: Option<ToolMotion>,
}

/// How one [`Recovering::run`] went.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveringReport {
    /// The servo's own run.
    pub servo: ServoReport,
    /// The recovery, where one ran (the last, where two did).
    pub recovery: Option<RecoveryReport>,
    /// Whether the run ended at the goal: the servo's convergence under the
    /// taught mount, else a recovery's or a confirmation's measurement.
    pub at_goal: bool,
    /// Images grabbed in all.
    pub images: usize,
}

impl<S: Servo> Recovering<S> {
    /// `servo` with `recovery` behind it.
    pub fn new(servo: S, recovery: Recovery) -> Self {
        Self {
            servo,
            recovery,
            recovered: false,
            offset: None,
        }
    }

    /// The servo.
    pub fn servo(&self) -> &S {
        &self.servo
    }

    /// The learned offset, where a recovery learned one.
    pub fn offset(&self) -> Option<ToolMotion> {
        self.offset
    }

    /// One run: the servo's, then, where the mount changed or the servo
    /// now runs under a recovered mount, the recovery.
    pub fn run<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
    ) -> Result<RecoveringReport, ServoError> {
        let mut recorder = Recorder {
            robot,
            net: Isometry3::identity(),
        };
        let servo = self.servo.run(&mut recorder)?;
        let (robot, net) = (recorder.robot, recorder.net);
        let mut images = servo.images + servo.probe_images;
        let converged = servo.outcome == Outcome::Converged;
        if !self.recovered && servo.outcome != Outcome::MountChanged {
            return Ok(RecoveringReport {
                at_goal: converged,
                servo,
                recovery: None,
                images,
            });
        }
        let mut net = net;
        if converged && let Some(offset) = self.offset {
            robot
                .move_tool(&offset)
                .map_err(|e| ServoError::Arm(Box::new(e)))?;
            net *= offset.to_isometry();
        }
        // The relation holds no tilt: take back any the servo made (the
        // six-DOF cascade's), keeping its turn about the tool's axis.
        let level = ToolMotion::from_isometry(&(net.inverse() * untilted(&net)));
        if level.rotation.norm() > 0.0 {
            robot
                .move_tool(&level)
                .map_err(|e| ServoError::Arm(Box::new(e)))?;
        }
        let mut recovery = self.recovery.recover(robot)?;
        images += recovery.images;
        if recovery.result.is_ok() && !self.recovered {
            self.recovered = true;
            images += self.rebase(robot)?;
            if let Some(learned) = self.learn_offset(robot)? {
                images += learned.0;
                self.offset = Some(learned.1);
                // Back at the goal by the servo's inverse motion: confirm.
                recovery = self.recovery.recover(robot)?;
                images += recovery.images;
            }
        }
        Ok(RecoveringReport {
            at_goal: recovery.result.is_ok(),
            servo,
            recovery: Some(recovery),
            images,
        })
    }

    /// Rebases the servo's mount check on the view at the recovered goal;
    /// the images grabbed.
    fn rebase<R: Arm + HandCamera>(&mut self, robot: &mut R) -> Result<usize, ServoError> {
        let image = robot.grab().map_err(|e| ServoError::Camera(Box::new(e)))?;
        let mut guards = Guards::new();
        for g in self.servo.guards().iter() {
            let mut g = g.clone();
            if let GuardKind::MountCheck(m) = &mut g {
                m.rebase(&image)?;
            }
            guards.push(g);
        }
        *self.servo.guards_mut() = guards;
        Ok(1)
    }

    /// Runs the servo from the recovered goal; where it converges, the
    /// motion back to the goal (the offset), made. Returns the images
    /// grabbed and the offset.
    fn learn_offset<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
    ) -> Result<Option<(usize, ToolMotion)>, ServoError> {
        let mut recorder = Recorder {
            robot,
            net: Isometry3::identity(),
        };
        let report = self.servo.run(&mut recorder)?;
        let back = ToolMotion::from_isometry(&recorder.net.inverse());
        recorder
            .robot
            .move_tool(&back)
            .map_err(|e| ServoError::Arm(Box::new(e)))?;
        let images = report.images + report.probe_images;
        Ok(report.converged().then_some((images, back)))
    }
}

/// `pose` with its tilt taken out: the same place, turned only about the
/// axis of the frame it is given in (the twist of its rotation about z).
fn untilted(pose: &Isometry3<f64>) -> Isometry3<f64> {
    let q = pose.rotation.quaternion();
    let twist = 2.0 * q.k.atan2(q.w);
    Isometry3::from_parts(
        pose.translation,
        nalgebra::UnitQuaternion::from_scaled_axis(Vector3::z() * twist),
    )
}

/// An arm that adds up the motions made through it.
struct Recorder<'a, R> {
    robot: &'a mut R,
    /// The tool's pose against where the recording began.
    net: Isometry3<f64>,
}

impl<R: Arm> Arm for Recorder<'_, R> {
    type Error = R::Error;

    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), Self::Error> {
        self.robot.move_tool(motion)?;
        self.net *= motion.to_isometry();
        Ok(())
    }

    fn test_motion(&mut self, motion: &ToolMotion) -> Result<(), Self::Error> {
        self.robot.test_motion(motion)?;
        self.net *= motion.to_isometry();
        Ok(())
    }
}

impl<R: HandCamera> HandCamera for Recorder<'_, R> {
    type Error = R::Error;

    fn grab(&mut self) -> Result<image::RgbImage, Self::Error> {
        self.robot.grab()
    }
}

#[cfg(test)]
mod tests;
