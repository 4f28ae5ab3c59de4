//! Closed loops, hardware-agnostic: the traits an arm and its hand camera
//! implement, and the tool-frame motion the controllers command.
//!
//! Nothing here knows where the camera is: a controller sees images and
//! commands [`ToolMotion`]s, which is what makes the method calibration-free.

pub mod cascade;
pub mod engine;
pub mod envelope;
mod error;
pub mod ibvs;
mod invalid_config;
pub mod mount;
pub mod parallax;
mod rl;
mod safety;
mod state;
pub mod supervised;
mod trust;

pub use cascade::{CascadeConfig, CascadeLimits, CascadeReport, CascadeServo, Stage};
pub use engine::observer::{Cycle, LearnerEvent, NoObserver, Observer, TeachEvent};
pub use engine::report::{Outcome, ServoReport};
pub use engine::{Guard, GuardInput, GuardKind, Guards, StepCap};
pub use envelope::{Envelope, EnvelopeConfig, TaughtRange};
pub use error::ServoError;
pub use ibvs::{Calibration, CameraIntrinsics, IbvsConfig, IbvsServo};
pub use mount::{MountCheck, MountCheckConfig, MountReading, MountTeaching};
pub use parallax::{ParallaxCheck, ParallaxConfig, ParallaxTeacher, YawReading};
pub use reinforce::{ReinforceConfig, ReinforceServo, WarmStartConfig, WarmStartReport};
pub use reinforce_cascade::{ReinforceCascadeConfig, ReinforceCascadeServo};
pub use rl::{reinforce, reinforce_cascade};
pub use state::{EncoderConfig, OrientationSource, Outline, State, StateEncoder};
pub use supervised::{
    Fit, GoalTolerance, MAX_ORIENTATION_RESIDUAL, ServoLimits, StepLimit, SupervisedConfig,
    SupervisedServo,
};
pub use trust::{AgreementTeacher, Disagreement, MIN_TRUST_VIEWS, OutlineAgreement, TrustConfig};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

mod motion;
mod robot;

pub use motion::*;
pub use robot::*;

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
    /// the model), as its teaching learned them: every servo holds the
    /// [`Envelope`] and, where its images show the gripper's fingers, the
    /// [`MountCheck`]; the supervised servo and the
    /// cascade also the [`ParallaxCheck`] (unless
    /// [`SupervisedConfig::parallax`] is `None`) and, with the thresholded
    /// outline, the [`OutlineAgreement`].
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
