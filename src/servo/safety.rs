//! The guards every taught servo holds by default: the mount check and the
//! safety envelope.
//!
//! [`MountCheck`] ends a run with [`Outcome::MountChanged`](super::Outcome)
//! before any motion when the gripper's fingers are no longer where the
//! teaching images had them; [`Envelope`] refuses a motion that would take
//! the tool beyond the taught range plus a margin around the run's start
//! ([`Outcome::OutsideEnvelope`](super::Outcome)). A servo whose images show
//! no fingers (a camera that does not see the gripper) holds the envelope
//! alone.

use super::engine::{GuardKind, Guards};
use super::{
    Envelope, EnvelopeConfig, MountCheck, MountCheckConfig, MountTeaching, ServoError, TaughtRange,
};
use image::RgbImage;

/// The teaching images of a sweep, gathered into a [`MountCheck`].
#[derive(Debug, Default)]
pub(crate) struct MountSweep(Option<MountTeaching>);

impl MountSweep {
    /// Adds one teaching image (the first starts the check).
    pub(crate) fn add(&mut self, image: &RgbImage) -> Result<(), ServoError> {
        match &mut self.0 {
            Some(t) => t.add(image),
            None => {
                self.0 = Some(MountCheck::teaching(image, MountCheckConfig::default())?);
                Ok(())
            }
        }
    }

    /// The check, or `None` where no image was added or the images show no
    /// fingers.
    pub(crate) fn finish(self) -> Option<MountCheck> {
        self.0.and_then(|t| t.finish().ok())
    }
}

/// The range of the coarse positioning that precedes fine-positioning
/// (§2): ±5 mm in x and y, ±15 mm in height, no tilt. The taught range of
/// the servos that teach no sweep over a range of their own (the
/// Q-learners, IBVS): the starts they are run from.
pub(crate) fn coarse_range() -> Result<TaughtRange, ServoError> {
    TaughtRange::new(nalgebra::Vector3::new(0.005, 0.005, 0.015), 0.0)
}

/// The range a Q-learner is let explore in: the coarse range widened by
/// its exploration (±10 mm in x and y, ±20 mm in height, no tilt). An
/// ε-greedy learner takes random steps of up to its largest step (4 mm)
/// on the way to the goal, and cutting those off inside the coarse range
/// would punish the exploration §7 relies on; a walk away (tens of
/// millimetres) still leaves it.
pub(crate) fn learning_range() -> Result<TaughtRange, ServoError> {
    TaughtRange::new(nalgebra::Vector3::new(0.010, 0.010, 0.020), 0.0)
}

/// The mount check among `guards`, if any.
pub(crate) fn mount_of(guards: &Guards) -> Option<MountCheck> {
    guards.iter().find_map(|g| match g {
        GuardKind::MountCheck(m) => Some(m.clone()),
        _ => None,
    })
}

/// `guards` without their mount check.
pub(crate) fn without_mount(guards: &Guards) -> Guards {
    let mut kept = Guards::new();
    for g in guards
        .iter()
        .filter(|g| !matches!(g, GuardKind::MountCheck(_)))
    {
        kept.push(g.clone());
    }
    kept
}

/// The default guards of a servo taught over `range`: the mount check
/// (where there is one), then the envelope with the default margins.
pub(crate) fn default_guards(
    mount: Option<MountCheck>,
    range: TaughtRange,
) -> Result<Guards, ServoError> {
    let mut guards = Guards::new();
    if let Some(m) = mount {
        guards.push(m);
    }
    guards.push(Envelope::new(range, EnvelopeConfig::default())?);
    Ok(guards)
}
