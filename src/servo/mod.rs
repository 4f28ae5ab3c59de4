//! Closed loops, hardware-agnostic: the traits an arm and its hand camera
//! implement, and the tool-frame motion the controllers command.
//!
//! Nothing here knows where the camera is: a controller sees images and
//! commands [`ToolMotion`]s, which is what makes the method calibration-free.

mod arm_task;
pub mod cascade;
mod design;
pub mod engine;
mod error;
pub mod ibvs;
mod observer;
pub mod reinforce;
pub mod reinforce_cascade;
mod report;
mod saved_learners;
mod state;
pub mod supervised;
mod trust;

pub use cascade::{CascadeConfig, CascadeLimits, CascadeReport, CascadeServo, Stage};
pub use engine::{Guard, GuardInput, GuardKind, Guards, StepCap};
pub use error::ServoError;
pub use ibvs::{Calibration, CameraIntrinsics, IbvsConfig, IbvsServo};
pub use observer::{Cycle, LearnerEvent, NoObserver, Observer, TeachEvent};
pub use reinforce::{ReinforceConfig, ReinforceServo, WarmStartConfig, WarmStartReport};
pub use reinforce_cascade::{ReinforceCascadeConfig, ReinforceCascadeServo};
pub use report::{Outcome, ServoReport};
pub use state::{EncoderConfig, OrientationSource, Outline, State, StateEncoder};
pub use supervised::{
    Fit, GoalTolerance, ServoLimits, StepLimit, SupervisedConfig, SupervisedServo,
};
pub use trust::{AgreementTeacher, Disagreement, MIN_TRUST_VIEWS, OutlineAgreement, TrustConfig};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Most images one run of any servo may grab, and so most motions it may
/// command: 1,000, some hundred times what a run needs. Every servo's
/// `max_images` (and the Q-learners' `max_rounds` and `max_steps`, which
/// spend those images) is checked against it where it is configured and
/// where it is loaded, so that no configuration or saved model makes a run
/// that does not end.
pub const MAX_RUN_IMAGES: usize = 1_000;

/// Learning episodes a Q-learning servo may have counted (its exploration
/// schedule's clock), as saved: 2³⁰, far beyond any training; a loaded
/// count above it is refused, and the count stops there.
pub const MAX_EPISODES: usize = 1 << 30;

/// One degree of freedom of the tool, in the tool frame (paper §3:
/// t<sub>x</sub>, t<sub>y</sub>, t<sub>z</sub>, r<sub>x</sub>, r<sub>y</sub>, r<sub>z</sub>).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Dof {
    /// Translation along the tool's x axis.
    Tx,
    /// Translation along the tool's y axis.
    Ty,
    /// Translation along the tool's z axis (the approach direction).
    Tz,
    /// Rotation about the tool's x axis.
    Rx,
    /// Rotation about the tool's y axis.
    Ry,
    /// Rotation about the tool's z axis.
    Rz,
}

impl Dof {
    /// All six, in the paper's order.
    pub const ALL: [Dof; 6] = [Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz];

    /// The motion of `amount` (metres or radians) along this degree of freedom.
    pub fn motion(self, amount: f64) -> ToolMotion {
        let mut m = ToolMotion::default();
        match self {
            Dof::Tx => m.translation.x = amount,
            Dof::Ty => m.translation.y = amount,
            Dof::Tz => m.translation.z = amount,
            Dof::Rx => m.rotation.x = amount,
            Dof::Ry => m.rotation.y = amount,
            Dof::Rz => m.rotation.z = amount,
        }
        m
    }
}

/// A relative motion of the tool, expressed in the current tool frame.
///
/// `translation` is in metres; `rotation` is a rotation vector (axis times
/// angle, radians). The motion is applied as one rigid transform: the new
/// tool pose is `current * Isometry3(translation, exp(rotation))`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ToolMotion {
    /// Translation in the tool frame, metres. Default zero.
    pub translation: Vector3<f64>,
    /// Rotation vector in the tool frame, radians. Default zero.
    pub rotation: Vector3<f64>,
}

impl ToolMotion {
    /// The motion as a rigid transform in the tool frame.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_scaled_axis(self.rotation),
        )
    }

    /// The motion of the rigid transform `i` in the tool frame (its
    /// rotation as a rotation vector): the inverse of
    /// [`to_isometry`](Self::to_isometry).
    pub fn from_isometry(i: &Isometry3<f64>) -> Self {
        Self {
            translation: i.translation.vector,
            rotation: i.rotation.scaled_axis(),
        }
    }

    /// Whether every component is finite (no NaN, no infinity).
    pub fn is_finite(&self) -> bool {
        self.translation
            .iter()
            .chain(self.rotation.iter())
            .all(|v| v.is_finite())
    }
}

/// A robot arm that can move its tool relative to the current tool frame.
///
/// The real PUMA 260 and the simulated testbed both implement it; the
/// controllers need nothing else of the arm.
pub trait Arm {
    /// Why a motion failed (unreachable, joint limit, hardware fault, …).
    type Error: std::error::Error + Send + Sync + 'static;

    /// Moves the tool by `motion`, in the current tool frame, and waits until
    /// the arm has settled.
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), Self::Error>;

    /// The current joint positions (radians for revolute joints), where
    /// the arm reports them; no servo needs them. Default `None`.
    fn joint_positions(&self) -> Option<Vec<f64>> {
        None
    }
}

/// The camera in the hand.
pub trait HandCamera {
    /// Why a frame could not be grabbed.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Grabs one RGB frame.
    fn grab(&mut self) -> Result<image::RgbImage, Self::Error>;
}

/// A taught visual servo: from a coarse start, it moves the tool by
/// hand-camera images alone until the image shows the goal view, and
/// reports how the run ended ([`ServoReport::outcome`]: [`Outcome::Converged`]
/// only when the last image's state is the goal view's within the servo's
/// tolerance).
///
/// Every servo of this crate implements it: [`SupervisedServo`],
/// [`CascadeServo`], [`ReinforceServo`], [`ReinforceCascadeServo`] (both
/// learning from each run unless frozen) and the calibrated [`IbvsServo`];
/// code that runs servos (a batch, a scoring loop, a pick) takes any
/// `S: Servo`. A servo of several stages reports each stage to
/// [`Observer::stage`], a learner each action to [`Observer::learner`].
///
/// ```no_run
/// use eyeinhand::servo::{Arm, HandCamera, Servo, ServoError, ServoReport};
///
/// /// Runs `servo` once from each start that `place` sets up.
/// fn runs<S: Servo, R: Arm + HandCamera>(
///     servo: &mut S,
///     robot: &mut R,
///     mut place: impl FnMut(&mut R, usize),
///     starts: usize,
/// ) -> Result<Vec<ServoReport>, ServoError> {
///     (0..starts)
///         .map(|i| {
///             place(robot, i);
///             servo.run(robot)
///         })
///         .collect()
/// }
/// ```
pub trait Servo {
    /// One run from the current pose, `observer` watching every cycle.
    fn run_observed<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError>;

    /// [`run_observed`](Self::run_observed) with nothing watching.
    fn run<R: Arm + HandCamera>(&mut self, robot: &mut R) -> Result<ServoReport, ServoError> {
        self.run_observed(robot, &mut NoObserver)
    }

    /// The checks every run of this servo makes ([`Guards`], saved with
    /// the model): the honesty guard its teaching learned
    /// ([`OutlineAgreement`]) for the supervised servo and the cascade with
    /// the thresholded outline, none by default otherwise.
    fn guards(&self) -> &Guards;

    /// The guards, to add one.
    fn guards_mut(&mut self) -> &mut Guards;
}

/// The servos whose own `run_observed` gives a [`ServoReport`]: the trait
/// is theirs as it stands.
macro_rules! servo_by_own_run {
    ($($servo:ident),*) => {$(
        impl Servo for $servo {
            fn run_observed<R: Arm + HandCamera>(
                &mut self,
                robot: &mut R,
                observer: &mut dyn Observer,
            ) -> Result<ServoReport, ServoError> {
                $servo::run_observed(self, robot, observer)
            }

            fn guards(&self) -> &Guards {
                &self.guards
            }

            fn guards_mut(&mut self) -> &mut Guards {
                &mut self.guards
            }
        }
    )*};
}

servo_by_own_run!(
    SupervisedServo,
    ReinforceServo,
    ReinforceCascadeServo,
    IbvsServo
);

/// The run as one servo run; the stages go to [`Observer::stage`] (and
/// [`CascadeServo::run_observed`] also gives the per-image trace).
impl Servo for CascadeServo {
    fn run_observed<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError> {
        CascadeServo::run_observed(self, robot, observer).map(|r| r.servo)
    }

    fn guards(&self) -> &Guards {
        &self.guards
    }

    fn guards_mut(&mut self) -> &mut Guards {
        &mut self.guards
    }
}

pub(crate) fn arm_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> ServoError {
    ServoError::Arm(Box::new(e))
}

pub(crate) fn camera_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> ServoError {
    ServoError::Camera(Box::new(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dof_motion_moves_only_that_dof() {
        for (i, dof) in Dof::ALL.into_iter().enumerate() {
            let m = dof.motion(0.25);
            let all: Vec<f64> = m
                .translation
                .iter()
                .chain(m.rotation.iter())
                .copied()
                .collect();
            for (j, v) in all.into_iter().enumerate() {
                assert_eq!(v, if i == j { 0.25 } else { 0.0 });
            }
        }
    }
}
