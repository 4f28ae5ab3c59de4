//! The saved form of [`ReinforceCascadeServo`]: every mode's replay memory
//! beside the tables, checked against the configuration on load.

use super::*;

#[derive(Serialize, Deserialize)]
pub(super) struct SavedCascade {
    perspective: CascadeServo,
    goal: State,
    learners: GraspLearnerCascade,
    config: ReinforceCascadeConfig,
    episodes: usize,
    frozen: bool,
    #[serde(default, skip_serializing_if = "Guards::is_empty")]
    guards: Guards,
    /// Every mode's replay memory, in stage and mode order.
    #[serde(default)]
    memories: Vec<Vec<Transition>>,
}

impl From<ReinforceCascadeServo> for SavedCascade {
    fn from(s: ReinforceCascadeServo) -> Self {
        SavedCascade {
            memories: saved_learners::memories(modes(&s.learners)),
            perspective: s.perspective,
            goal: s.goal,
            learners: s.learners,
            config: s.config,
            episodes: s.episodes,
            frozen: s.frozen,
            guards: s.guards,
        }
    }
}

impl TryFrom<SavedCascade> for ReinforceCascadeServo {
    type Error = ServoError;

    fn try_from(d: SavedCascade) -> Result<Self, ServoError> {
        saved_learners::check_saved(d.config.validate(), d.episodes, &d.goal)?;
        let expected = d.config.learners()?;
        let mut learners = d.learners;
        let names = |c: &GraspLearnerCascade| -> Vec<String> {
            c.stages().iter().map(|s| s.name().to_owned()).collect()
        };
        if names(&learners) != names(&expected) {
            return Err(ServoError::Corrupt(
                "the subtasks do not match the configuration".into(),
            ));
        }
        saved_learners::restore(
            modes_mut(&mut learners).collect(),
            modes(&expected).collect(),
            d.memories,
        )?;
        Ok(Self {
            perspective: d.perspective,
            goal: d.goal,
            learners,
            config: d.config,
            episodes: d.episodes,
            frozen: d.frozen,
            guards: d.guards,
        })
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
