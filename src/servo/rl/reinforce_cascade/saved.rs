//! The saved form of [`ReinforceCascadeServo`]: every mode's replay memory
//! beside the tables, checked against the configuration on load.

use super::*;
use crate::checked_serde::CheckedLoad;

/// What the servo saves beside its fields.
pub(super) fn memories(s: &ReinforceCascadeServo) -> Vec<Vec<Transition>> {
    saved_learners::memories(modes(&s.learners))
}

impl CheckedLoad for ReinforceCascadeServo {
    type Extra = Vec<Vec<Transition>>;
    type Error = ServoError;

    fn check_loaded(&mut self, memories: Vec<Vec<Transition>>) -> Result<(), ServoError> {
        saved_learners::check_saved(self.config.validate(), self.episodes, &self.goal)?;
        let expected = self.config.learners()?;
        let names = |c: &GraspLearnerCascade| -> Vec<String> {
            c.stages().iter().map(|s| s.name().to_owned()).collect()
        };
        if names(&self.learners) != names(&expected) {
            return Err(ServoError::Corrupt(
                "the subtasks do not match the configuration".into(),
            ));
        }
        saved_learners::restore(
            modes_mut(&mut self.learners).collect(),
            modes(&expected).collect(),
            memories,
        )
    }
}

/// Saved with its taught readings, goal, tables with their replay
/// memories, configuration and episode count; a configuration that fails
/// its checks or tables that do not match it are [`PersistError::Invalid`].
/// Version 0 is the payload written before the envelope, tagged
/// `"format": "eyeinhand.reinforce-cascade.v2"`.
impl Persist for ReinforceCascadeServo {
    const KIND: &'static str = "reinforce-cascade-servo";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::tagged_before_envelope(version, payload, "eyeinhand.reinforce-cascade.v2")
    }
}
