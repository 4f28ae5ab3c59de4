//! Saving and loading the learners of the reinforcement-learning servos:
//! the tables must match the configuration they are loaded with, and the
//! replay memories (saved beside the tables) must fit them.

use crate::learn::{Axis, Mode, QLearner, QLearnerEr, Transition};
use crate::servo::{MAX_EPISODES, ServoError, State};

/// Checks what every saved servo carries besides its tables: the
/// configuration's validation, the episode count (at most
/// [`MAX_EPISODES`]) and the goal state; each failure is
/// [`ServoError::Corrupt`].
pub(super) fn check_saved(
    config: Result<(), ServoError>,
    episodes: usize,
    goal: &State,
) -> Result<(), ServoError> {
    if episodes > MAX_EPISODES {
        return Err(ServoError::Corrupt(format!(
            "{episodes} episodes, more than {MAX_EPISODES}"
        )));
    }
    config.map_err(|e| ServoError::Corrupt(format!("config: {e}")))?;
    goal.check_goal()
        .map_err(|e| ServoError::Corrupt(format!("goal: {e}")))
}

/// Each mode's replay memory, oldest first.
pub(super) fn memories<'a>(modes: impl Iterator<Item = &'a Mode>) -> Vec<Vec<Transition>> {
    modes
        .map(|m| m.table().memory().iter().cloned().collect())
        .collect()
}

/// Task mode, state dimensions, actions and axes of each mode.
fn shapes<'a>(modes: impl Iterator<Item = &'a Mode>) -> Vec<(usize, usize, usize, Vec<Axis>)> {
    modes
        .map(|m| {
            (
                m.task_mode(),
                m.table().discretiser().dims(),
                m.table().action_count(),
                m.table().discretiser().axes().to_vec(),
            )
        })
        .collect()
}

/// Checks that the `found` modes have the shapes of the `expected` ones
/// (a fresh learner of the saved configuration), then gives each its saved
/// replay memory; [`ServoError::Corrupt`] where they differ or an
/// experience does not fit its table.
pub(super) fn restore(
    found: Vec<&mut Mode>,
    expected: Vec<&Mode>,
    saved: Vec<Vec<Transition>>,
) -> Result<(), ServoError> {
    let corrupt = |why: &str| Err(ServoError::Corrupt(why.to_owned()));
    if shapes(found.iter().map(|m| &**m)) != shapes(expected.into_iter()) {
        return corrupt("the tables do not match the configuration");
    }
    if saved.len() > found.len() {
        return corrupt("more replay memories than modes");
    }
    for (m, memory) in found.into_iter().zip(saved) {
        let table = m.table_mut();
        for t in memory {
            let dims = table.discretiser().dims();
            let bad = t.state.len() != dims
                || t.next_state.len() != dims
                || t.action >= table.action_count()
                || !t.reward.is_finite()
                || table.discretiser().cell(&t.state).is_err()
                || table.discretiser().cell(&t.next_state).is_err();
            if bad {
                return corrupt("a replayed experience does not fit its table");
            }
            table.memory_mut().record(t);
        }
    }
    Ok(())
}
