//! The saved form of [`ReinforceServo`]: its tables' replay memories
//! beside them, checked against the configuration on load.

use super::*;
use crate::checked_serde::CheckedLoad;

/// What the servo saves beside its fields.
pub(super) fn memories(s: &ReinforceServo) -> Vec<Vec<Transition>> {
    saved_learners::memories(s.learner.learner().modes().iter())
}

impl CheckedLoad for ReinforceServo {
    type Extra = Vec<Vec<Transition>>;
    type Error = ServoError;

    fn check_loaded(&mut self, memories: Vec<Vec<Transition>>) -> Result<(), ServoError> {
        saved_learners::check_saved(self.config.validate(), self.episodes, &self.goal)?;
        let expected = self.config.learner()?;
        saved_learners::restore(
            self.learner.learner_mut().modes_mut().iter_mut().collect(),
            expected.learner().modes().iter().collect(),
            memories,
        )
    }
}

/// Saved with its encoder, goal state, tables and their replay memories,
/// configuration and episode count; a configuration that fails its checks
/// or tables that do not match it are [`PersistError::Invalid`]. Version 0
/// is the payload written before the envelope, tagged
/// `"format": "eyeinhand.reinforce.v1"`.
impl Persist for ReinforceServo {
    const KIND: &'static str = "reinforce-servo";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::tagged_before_envelope(version, payload, "eyeinhand.reinforce.v1")
    }
}
