//! The one run loop of every servo: observe → encode → decide → bound →
//! move → judge.
//!
//! Each cycle grabs one image, has the servo encode it (its silhouette,
//! its state and whatever else the servo reads), lets the servo's
//! [`Guards`] end the run before anything is decided, has the servo decide
//! (a bounded motion or the [`Outcome`] that ends the run), judges that
//! decision the same way for every servo (`judge`: the guards
//! confirm a convergence and bound a motion, and the budget's last image is
//! only judged, never acted on; a guard may confirm a convergence by test
//! motions, whose images the report counts apart), tells the [`Observer`], and
//! makes the motion. [`SupervisedServo`](super::SupervisedServo),
//! [`CascadeServo`](super::CascadeServo) (every stage) and
//! [`IbvsServo`](super::IbvsServo) run in it; the Q-learning servos,
//! whose learners drive the cycles, make the same guard calls and the same
//! judgement from their task (`arm_task`). The servos that teach by
//! perturbation visit their designs with the one teaching sweep.

pub(crate) mod design;
mod guard;
mod judgement;
pub(crate) mod observer;
mod probe;
pub(crate) mod report;
mod step_cap;
pub(crate) mod sweep;
#[cfg(test)]
mod tests;

pub use guard::{Guard, GuardInput, GuardKind, Guards};
pub(crate) use judgement::judge;
pub use step_cap::StepCap;

use super::{
    Arm, Cycle, HandCamera, Observer, Outcome, ServoError, ServoReport, State, StateEncoder,
    ToolMotion, arm_err, camera_err,
};
use crate::vision::Mask;
use image::RgbImage;
use nalgebra::Isometry3;

/// A cycle's decision: the motion to make, or the outcome that ends the
/// run.
pub(crate) type Decision = Result<ToolMotion, Outcome>;

/// What a servo made of one image.
pub(crate) struct Observation<T> {
    /// The silhouette the front end made of it.
    pub silhouette: Mask,
    /// The state coded from it; `None` when no part was seen.
    pub state: Option<State>,
    /// What else the servo read from it, for its decision.
    pub reading: T,
}

impl Observation<()> {
    /// The silhouette and state `encoder` makes of `image`, nothing else.
    pub(crate) fn encoded(encoder: &StateEncoder, image: &RgbImage) -> Result<Self, ServoError> {
        let (silhouette, state) = encoder.observe(image)?;
        Ok(Self {
            silhouette,
            state,
            reading: (),
        })
    }
}

/// What one servo does in the run loop: encode an image, decide on it.
pub(crate) trait Policy {
    /// What the servo reads from an image besides silhouette and state.
    type Reading;

    /// The observation of `image`.
    fn observe(&mut self, image: &RgbImage) -> Result<Observation<Self::Reading>, ServoError>;

    /// The servo's own decision on `seen` (`last`: the budget's last
    /// image, whose motion would not be made).
    fn decide(
        &mut self,
        image: &RgbImage,
        seen: &Observation<Self::Reading>,
        last: bool,
    ) -> Result<Decision, ServoError>;

    /// The cycle's final decision, before the observer hears of it and the
    /// motion is made (a servo of stages reports them here).
    fn judged(
        &mut self,
        _decision: &Decision,
        _state: Option<&State>,
        _observer: &mut dyn Observer,
    ) {
    }
}

/// One run of `policy` from the current pose, at most `max_images`
/// images, `guards` (a fresh copy) checking every cycle and `observer`
/// watching.
pub(crate) fn run<R: Arm + HandCamera, P: Policy>(
    robot: &mut R,
    policy: &mut P,
    guards: &Guards,
    max_images: usize,
    observer: &mut dyn Observer,
) -> Result<ServoReport, ServoError> {
    let mut guards = guards.clone();
    let mut report = ServoReport::start();
    let mut travelled = Isometry3::identity();
    for index in 0..max_images {
        let image = robot.grab().map_err(camera_err)?;
        report.images = index + 1;
        let seen = policy.observe(&image)?;
        report.last_state = seen.state;
        let input = GuardInput {
            index,
            image: &image,
            silhouette: &seen.silhouette,
            state: seen.state.as_ref(),
            travelled: &travelled,
        };
        let decision = match guards.before_decision(&input) {
            Some(outcome) => {
                report.mount = guards.changed_mount(outcome, &image);
                Err(outcome)
            }
            None => policy.decide(&image, &seen, index + 1 == max_images)?,
        };
        let decision = match judge(&mut guards, &input, decision, report.images, max_images) {
            // A convergence the guards would confirm by test motions.
            Err(Outcome::Converged) => {
                Err(
                    probe::verify(robot, policy, &mut guards, &input, &mut report.probe_images)?
                        .unwrap_or(Outcome::Converged),
                )
            }
            decision => decision,
        };
        policy.judged(&decision, seen.state.as_ref(), observer);
        observer.cycle(&Cycle {
            index,
            image: &image,
            silhouette: &seen.silhouette,
            state: seen.state.as_ref(),
            motion: decision.as_ref().ok(),
        });
        match decision {
            Ok(step) => {
                robot.move_tool(&step).map_err(arm_err)?;
                report.record_motion(&step);
                travelled *= step.to_isometry();
            }
            Err(outcome) => {
                report.outcome = outcome;
                return Ok(report);
            }
        }
    }
    Ok(report)
}
