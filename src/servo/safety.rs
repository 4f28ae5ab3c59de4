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

use super::engine::sweep::Sweep;
use super::engine::{GuardKind, Guards};
use super::{
    Arm, Envelope, EnvelopeConfig, HandCamera, MountCheck, MountCheckConfig, MountTeaching,
    NoObserver, ServoError, TaughtRange, ToolMotion, camera_err,
};
use image::RgbImage;
use nalgebra::Vector3;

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

/// The mount check of a servo whose teaching has no sweep over the range
/// (IBVS, the Q-learners): the goal view, where the tool is, and sixteen
/// images out and back to the corners of the coarse range (±5 mm in x and
/// y, ±15 mm in height, ±12° of turn), so that the table and the part
/// move under the fingers and drop out of the template: over n images a
/// texture pixel's consistency is about 1/√n, and with four images some
/// of the table's texture stayed (6 of 6 IBVS runs under the taught mount
/// ended `MountChanged`). `None` where the images show no fingers. The
/// tool is at the goal again afterwards.
pub(crate) fn teach_mount<R: Arm + HandCamera>(
    robot: &mut R,
) -> Result<Option<MountCheck>, ServoError> {
    let goal = robot.grab().map_err(camera_err)?;
    let mut mount = MountSweep::default();
    mount.add(&goal)?;
    let mut observer = NoObserver;
    let mut sweep = Sweep::new(robot, &mut observer, 1, 17);
    for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        for (z, turn) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let motion = ToolMotion {
                translation: Vector3::new(0.005 * x, 0.005 * y, 0.015 * z),
                rotation: Vector3::new(0.0, 0.0, (12f64 * turn).to_radians()),
            };
            mount.add(&sweep.out_and_back(&motion)?)?;
        }
    }
    Ok(mount.finish())
}

/// `guards` after the goal was shown again in `image` (`set_goal_view`),
/// judged by their mount check against the mount it held. Where
/// that mount still holds, the check is [rebased](MountCheck::rebase) on
/// the new view; where it changed, the check is dropped and the servo
/// holds its other guards until taught again: the template holds the old
/// mount's view of the fingers, which a changed mount changes beyond what
/// a rebase follows (rebased after random bumps of up to 10 mm and 0.1
/// rad, the Q-learner's episodes kept ending `MountChanged`,
/// `tests/sim/reinforce.rs`).
pub(crate) fn rebase_mount(guards: &Guards, image: &RgbImage) -> Result<Guards, ServoError> {
    let mut kept = Guards::new();
    for g in guards.iter() {
        match g {
            GuardKind::MountCheck(m) => {
                let mut m = m.clone();
                if !m.rebase(image)?.changed {
                    kept.push(m);
                }
            }
            other => kept.push(other.clone()),
        }
    }
    Ok(kept)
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
