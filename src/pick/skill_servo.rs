//! The servo a part skill runs ([`super::PartSkill`]): any servo whose x,
//! y, θ and height are read by a taught supervised servo, so that the pick
//! can turn the part's axis before the run (its orient stage), judge how
//! near a run ended, and see where the fingers will go (its clearance):
//! the [`SupervisedServo`] itself and the six-DOF [`CascadeServo`], whose
//! x/y, θ and height stages are one.

use crate::servo::{
    Arm, CascadeServo, HandCamera, Observer, ServoError, ServoReport, SupervisedServo,
};
use crate::vision::Target;

/// A servo a [`PartSkill`](super::PartSkill) can run (see the [module
/// docs](self)).
pub trait SkillServo {
    /// The taught planar servo: its encoder and image Jacobian read the
    /// hand camera's views for the pick's stages around the run.
    fn planar(&self) -> &SupervisedServo;

    /// Selects the target silhouette by `target` from now on, see
    /// [`SupervisedServo::set_target`].
    fn set_target(&mut self, target: Target) -> Result<(), ServoError>;

    /// One fine-positioning run from the current pose, `observer` watching
    /// (as [`Servo::run_observed`](crate::servo::Servo::run_observed), without changing the servo).
    fn position<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError>;
}

impl SkillServo for SupervisedServo {
    fn planar(&self) -> &SupervisedServo {
        self
    }

    fn set_target(&mut self, target: Target) -> Result<(), ServoError> {
        SupervisedServo::set_target(self, target)
    }

    fn position<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError> {
        self.run_observed(robot, observer)
    }
}

impl SkillServo for CascadeServo {
    fn planar(&self) -> &SupervisedServo {
        CascadeServo::planar(self)
    }

    fn set_target(&mut self, target: Target) -> Result<(), ServoError> {
        CascadeServo::set_target(self, target)
    }

    fn position<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError> {
        self.run_observed(robot, observer).map(|r| r.servo)
    }
}
