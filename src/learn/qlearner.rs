//! The interface of every Q-learner (paper §7.4, Fig. 13: `qlearner`).
//!
//! A Q-learner estimates `Q̂(s, a)`, the discounted return of taking action
//! `a` in state `s`; it picks actions by the Boltzmann distribution of
//! eq. 13 (or greedily) and learns from one transition
//! `(s, a, r, s')` at a time by the one-step Q-learning rule
//! `Q̂(s,a) ← Q̂(s,a) + α (r + γ max_a' Q̂(s',a') − Q̂(s,a))`, with the
//! bootstrap term left out when `s'` is a goal.
//!
//! ```
//! use eyeinhand::learn::{Axis, Discretiser, QLearner, QTable, QTableConfig, Selection, Transition};
//! use rand::SeedableRng;
//!
//! let disc = Discretiser::new(vec![Axis::new(-1.0, 1.0, 4)?])?;
//! let mut q = QTable::new(disc, 2, QTableConfig { initial_q: 0.0, ..QTableConfig::default() })?;
//! // Action 1 in state −0.9 reached the goal and earned reward 1.
//! q.learn(&Transition::new(vec![-0.9], 1, 1.0, vec![-0.4], true))?;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! assert_eq!(q.choose(&[-0.9], Selection::Greedy, &mut rng)?, 1);
//! # Ok::<(), eyeinhand::learn::LearnError>(())
//! ```

use super::{LearnError, Selection};
use rand::RngCore;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// One experience: in `state` the learner took `action`, received `reward`
/// and observed `next_state`; `terminal` says `next_state` is the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// State coding before the action.
    pub state: Vec<f64>,
    /// The action taken.
    pub action: usize,
    /// The (shaped) reward received.
    pub reward: f64,
    /// State coding after the action.
    pub next_state: Vec<f64>,
    /// Whether `next_state` is the goal (no bootstrap beyond it).
    pub terminal: bool,
}

impl Transition {
    /// A transition from its parts.
    pub fn new(
        state: Vec<f64>,
        action: usize,
        reward: f64,
        next_state: Vec<f64>,
        terminal: bool,
    ) -> Self {
        Self {
            state,
            action,
            reward,
            next_state,
            terminal,
        }
    }
}

/// The interface of every Q-learning learner (paper: `qlearner`).
///
/// Object safe: learners of different kinds can sit behind `dyn QLearner`.
pub trait QLearner {
    /// Length of the state vectors the learner accepts.
    fn state_dims(&self) -> usize;

    /// Size of the action set `A`.
    fn action_count(&self) -> usize;

    /// `Q̂(s, a)` for every action `a` in `state`.
    fn q_values(&self, state: &[f64]) -> Result<Cow<'_, [f64]>, LearnError>;

    /// Learns from one transition; returns the temporal-difference error
    /// `r + γ max Q̂(s',·) − Q̂(s,a)` before the update.
    fn learn(&mut self, transition: &Transition) -> Result<f64, LearnError>;

    /// Picks an action in `state` by `selection` (eq. 13 or greedy).
    fn choose(
        &self,
        state: &[f64],
        selection: Selection,
        rng: &mut dyn RngCore,
    ) -> Result<usize, LearnError> {
        selection.select(&self.q_values(state)?, rng)
    }
}
