//! What a servo run reports: how it ended, judged from the images alone.
//!
//! Every closed loop of [`crate::servo`] ends with a [`ServoReport`]. Its
//! [`Outcome`] is decided from the hand-camera image, never from the size
//! of the last commanded step: [`Outcome::Converged`] means the state of
//! the last image matched the goal view's state within the servo's stated
//! tolerance. A part that left the view, a silhouette clipped by the image
//! border and a state outside what was taught are outcomes of their own,
//! so a caller can re-teach, keep learning or give up.

use crate::servo::{MountReading, State};
use serde::{Deserialize, Serialize};

/// How a servo run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Outcome {
    /// The last image's state matched the goal view's state within the
    /// servo's tolerance.
    Converged,
    /// The image budget ran out with the state still away from the goal
    /// view.
    NotConverged,
    /// The state left the range taught around the goal by more than the
    /// allowed margin: a correction would be an extrapolation, so none was
    /// made.
    OutOfRange,
    /// No part in the image any more.
    Lost,
    /// The part's silhouette touches the image border: its moments no
    /// longer describe the whole part, so no correction was made.
    AtBorder,
    /// The servo's own judgement was [`Outcome::Converged`], but a check of
    /// the reading itself (its consistency with what was taught) says the
    /// state cannot be trusted there: the tool may be off the goal although
    /// the state matches, so no success is claimed.
    Untrusted,
    /// The hand camera's mount has moved since teaching (the gripper's
    /// fingers, fixed to the flange, are no longer where the taught view
    /// has them): the taught goal view no longer marks the grasp pose.
    MountChanged,
    /// The next motion would take the tool out of the safety envelope around
    /// the run's start (the taught range plus a margin); it was not made.
    OutsideEnvelope,
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Outcome::Converged => "converged",
            Outcome::NotConverged => "not converged",
            Outcome::OutOfRange => "out of the taught range",
            Outcome::Lost => "part lost from view",
            Outcome::AtBorder => "part touches the image border",
            Outcome::Untrusted => "at the goal view, but the reading is not trusted",
            Outcome::MountChanged => "the camera mount has changed",
            Outcome::OutsideEnvelope => "refused: the motion leaves the safety envelope",
        })
    }
}

/// What one servo run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ServoReport {
    /// How the run ended.
    pub outcome: Outcome,
    /// Images grabbed, the last one included.
    pub images: usize,
    /// Images grabbed at the test motions that confirmed a convergence
    /// (a guard's [`probes`](crate::servo::Guard::probes)), besides
    /// `images`; 0 where there were none.
    #[serde(default)]
    pub probe_images: usize,
    /// Motions commanded.
    pub motions: usize,
    /// The state of the last image, where a part was seen in it.
    pub last_state: Option<State>,
    /// The largest translation commanded in one step, metres.
    pub largest_translation: f64,
    /// The largest rotation commanded in one step, radians.
    pub largest_rotation: f64,
    /// Where the run ended [`Outcome::MountChanged`]: what the mount check
    /// read in that image (the fingers' shift and turn); `None` otherwise.
    #[serde(default)]
    pub mount: Option<MountReading>,
}

impl ServoReport {
    /// Whether the run ended at the goal view ([`Outcome::Converged`]).
    pub fn converged(&self) -> bool {
        self.outcome == Outcome::Converged
    }

    /// An empty report, to be filled while the run goes.
    pub(crate) fn start() -> Self {
        Self {
            outcome: Outcome::NotConverged,
            images: 0,
            probe_images: 0,
            motions: 0,
            last_state: None,
            largest_translation: 0.0,
            largest_rotation: 0.0,
            mount: None,
        }
    }

    /// Counts one commanded motion.
    pub(crate) fn record_motion(&mut self, motion: &crate::servo::ToolMotion) {
        self.motions += 1;
        self.largest_translation = self.largest_translation.max(motion.translation.norm());
        self.largest_rotation = self.largest_rotation.max(motion.rotation.norm());
    }
}
