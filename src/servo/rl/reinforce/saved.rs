//! The saved form of [`ReinforceServo`]: its tables' replay memories
//! beside them, checked against the configuration on load.

use super::*;

#[derive(Serialize, Deserialize)]
pub(super) struct SavedServo {
    encoder: StateEncoder,
    goal: State,
    learner: GraspLearner,
    config: ReinforceConfig,
    episodes: usize,
    frozen: bool,
    #[serde(default, skip_serializing_if = "Guards::is_empty")]
    guards: Guards,
    /// Each mode's replay memory, oldest first (a table saves without it).
    #[serde(default)]
    memories: Vec<Vec<Transition>>,
}

impl From<ReinforceServo> for SavedServo {
    fn from(s: ReinforceServo) -> Self {
        SavedServo {
            memories: saved_learners::memories(s.learner.learner().modes().iter()),
            encoder: s.encoder,
            goal: s.goal,
            learner: s.learner,
            config: s.config,
            episodes: s.episodes,
            frozen: s.frozen,
            guards: s.guards,
        }
    }
}

impl TryFrom<SavedServo> for ReinforceServo {
    type Error = ServoError;

    fn try_from(d: SavedServo) -> Result<Self, ServoError> {
        saved_learners::check_saved(d.config.validate(), d.episodes, &d.goal)?;
        let expected = d.config.learner()?;
        let mut learner = d.learner;
        saved_learners::restore(
            learner.learner_mut().modes_mut().iter_mut().collect(),
            expected.learner().modes().iter().collect(),
            d.memories,
        )?;
        Ok(ReinforceServo {
            encoder: d.encoder,
            goal: d.goal,
            learner,
            config: d.config,
            episodes: d.episodes,
            frozen: d.frozen,
            guards: d.guards,
        })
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
