//! Experience replay, reward distance reduction and backstep punishment
//! (paper §7.3, §7.4, Fig. 13: `qlearnerER`).
//!
//! - **Experience replay** keeps a bounded memory of past transitions and
//!   learns from them again, so that each expensive camera image (§7.3) is
//!   used many times. The paper names the memory and its record and recall
//!   methods but no policy; here recall draws uniformly at random (seeded)
//!   and the oldest experience is forgotten first.
//! - **Reward distance reduction** rewards a step by how far it brought the
//!   state coding towards the goal coding, which is meaningful because the
//!   codings of §4–5 map similar states to similar codings. It is applied in
//!   the potential-based form `k (d(s) − γ d(s'))` (Ng, Harada and Russell,
//!   1999): with the goal at distance 0 this shaping cannot change which
//!   policy is optimal, only how fast it is found. The paper gives no
//!   formula; this choice is what lets `tests/algorithms/learn_gridworld.rs` compare the
//!   learned policy with value iteration on the unshaped task.
//! - **Backstep punishment** subtracts a penalty when an action undoes the
//!   one before it (`+x` after `−x`), the typical oscillation of a learner
//!   near its goal. Actions come in pairs for this (see [`inverse_action`]).
//!
//! ```
//! use eyeinhand::learn::{ReplayMemory, RewardShaping, Transition};
//! use rand::SeedableRng;
//!
//! let mut memory = ReplayMemory::new(2);
//! for a in 0..3 {
//!     memory.record(Transition::new(vec![0.0], a, 0.0, vec![1.0], false));
//! }
//! // The oldest experience was forgotten.
//! assert_eq!(memory.iter().map(|t| t.action).collect::<Vec<_>>(), [1, 2]);
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! assert!(memory.recall(&mut rng).unwrap().action >= 1);
//!
//! let shaping = RewardShaping::default();
//! // A step from coding distance 0.5 to 0.2 that reached the goal:
//! let r = shaping.reward(0.5, 0.2, 0.9, true, false);
//! assert!((r - (shaping.goal_reward - shaping.step_cost + shaping.distance_gain * (0.5 - 0.9 * 0.2))).abs() < 1e-15);
//! # Ok::<(), eyeinhand::learn::LearnError>(())
//! ```

use super::{LearnError, QLearner, Transition};
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

/// The action that undoes `action`: actions `2k` and `2k + 1` are the `+`
/// and `−` motion along a learner's `k`-th degree of freedom.
pub fn inverse_action(action: usize) -> usize {
    action ^ 1
}

/// A bounded memory of experiences; when full, a new record replaces the
/// oldest.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayMemory {
    capacity: usize,
    items: Vec<Transition>,
    // Index of the oldest item once the memory is full.
    head: usize,
}

impl ReplayMemory {
    /// An empty memory for `capacity` experiences (0 turns replay off).
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity,
            items: Vec::with_capacity(capacity.min(1 << 16)),
            head: 0,
        }
    }

    /// How many experiences the memory holds at most.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// How many experiences it holds now.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Stores an experience, forgetting the oldest if the memory is full.
    pub fn record(&mut self, transition: Transition) {
        if self.capacity == 0 {
            return;
        }
        if self.items.len() < self.capacity {
            self.items.push(transition);
        } else {
            self.items[self.head] = transition;
            self.head = (self.head + 1) % self.capacity;
        }
    }

    /// One stored experience drawn uniformly at random; `None` when empty.
    pub fn recall(&self, rng: &mut dyn RngCore) -> Option<&Transition> {
        if self.items.is_empty() {
            return None;
        }
        Some(&self.items[rng.random_range(0..self.items.len())])
    }

    /// The stored experiences, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &Transition> {
        let (newer, older) = self.items.split_at(self.head);
        older.iter().chain(newer)
    }

    /// Forgets every experience.
    pub fn clear(&mut self) {
        self.items.clear();
        self.head = 0;
    }
}

/// The shaped reward of one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardShaping {
    /// Reward for reaching the goal. Default 1.0.
    pub goal_reward: f64,
    /// Cost of every step (an image grabbed, a motion made), ≥ 0.
    /// Default 0.05: large enough that a detour's cost stands out of the
    /// reward noise of a coarse cell.
    pub step_cost: f64,
    /// Gain `k` of reward distance reduction, ≥ 0 (0 turns it off).
    /// Default 1.0.
    pub distance_gain: f64,
    /// Penalty for an action that undoes the previous one, ≥ 0 (0 turns it
    /// off). Default 0.05.
    pub backstep_punishment: f64,
    /// The factor on the distance after the step, in [0, 1]; `None` (the
    /// default) takes the table's discount `γ`, which makes the shaping
    /// potential-based, `k · (d − γ d′)`. With coarse cells far from the
    /// goal that form favours moving away (it pays `(1 − γ) k d′` for
    /// being far, and a far cell's Q values alias over a wide range of
    /// distances); `Some(1.0)` rewards the plain distance reduction
    /// `k · (d − d′)`, under which an action pays by how much nearer it
    /// brings the coding now.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_discount: Option<f64>,
}

impl Default for RewardShaping {
    fn default() -> Self {
        Self {
            goal_reward: 1.0,
            step_cost: 0.05,
            distance_gain: 1.0,
            backstep_punishment: 0.05,
            distance_discount: None,
        }
    }
}

impl RewardShaping {
    /// Checks that every field is finite and the costs are non-negative.
    pub fn validate(&self) -> Result<(), LearnError> {
        if !self.goal_reward.is_finite() {
            return Err(LearnError::Config {
                field: "goal_reward",
                reason: "must be finite",
            });
        }
        for (field, v) in [
            ("step_cost", self.step_cost),
            ("distance_gain", self.distance_gain),
            ("backstep_punishment", self.backstep_punishment),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(LearnError::Config {
                    field,
                    reason: "must be finite and >= 0",
                });
            }
        }
        if let Some(g) = self.distance_discount
            && !(0.0..=1.0).contains(&g)
        {
            return Err(LearnError::Config {
                field: "distance_discount",
                reason: "must be in [0, 1]",
            });
        }
        Ok(())
    }

    /// The reward of a step that moved the state coding from distance
    /// `distance_before` to `distance_after` from the goal coding, under
    /// discount `discount`; `reached_goal` and `backstep` say whether it
    /// reached the goal and whether it undid the previous action.
    pub fn reward(
        &self,
        distance_before: f64,
        distance_after: f64,
        discount: f64,
        reached_goal: bool,
        backstep: bool,
    ) -> f64 {
        let g = self.distance_discount.unwrap_or(discount);
        let mut r = -self.step_cost + self.distance_gain * (distance_before - g * distance_after);
        if reached_goal {
            r += self.goal_reward;
        }
        if backstep {
            r -= self.backstep_punishment;
        }
        r
    }
}

/// Experience replay, reward distance reduction and backstep punishment on
/// top of a [`QLearner`] (paper: `qlearnerER`).
pub trait QLearnerEr: QLearner {
    /// The memory of experiences.
    fn memory(&self) -> &ReplayMemory;

    /// The memory of experiences, to record into.
    fn memory_mut(&mut self) -> &mut ReplayMemory;

    /// How the learner's rewards are shaped.
    fn shaping(&self) -> &RewardShaping;

    /// The discount `γ` of future reward.
    fn discount(&self) -> f64;

    /// How many recalled experiences to learn from after every real step.
    fn replays_per_step(&self) -> usize;

    /// Learns from an experience and records it for replay.
    fn experience(&mut self, transition: Transition) -> Result<f64, LearnError> {
        let td = self.learn(&transition)?;
        self.memory_mut().record(transition);
        Ok(td)
    }

    /// Learns again from `count` experiences recalled from memory; returns
    /// how many were replayed (0 when the memory is empty).
    fn replay(&mut self, count: usize, rng: &mut dyn RngCore) -> Result<usize, LearnError> {
        // The memory is lent out while the learner updates itself from it.
        let memory = std::mem::replace(self.memory_mut(), ReplayMemory::new(0));
        let mut done = 0;
        let mut result = Ok(());
        for _ in 0..count {
            let Some(t) = memory.recall(rng) else { break };
            if let Err(e) = self.learn(t) {
                result = Err(e);
                break;
            }
            done += 1;
        }
        *self.memory_mut() = memory;
        result.map(|()| done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::collections::VecDeque;

    fn t(a: usize) -> Transition {
        Transition::new(vec![a as f64], a, 0.0, vec![0.0], false)
    }

    proptest! {
        #[test]
        fn ring_memory_equals_a_naive_queue(capacity in 0usize..9, n in 0usize..40) {
            let mut memory = ReplayMemory::new(capacity);
            let mut naive = VecDeque::new();
            for a in 0..n {
                memory.record(t(a));
                if capacity > 0 {
                    if naive.len() == capacity {
                        naive.pop_front();
                    }
                    naive.push_back(t(a));
                }
            }
            prop_assert_eq!(memory.len(), naive.len());
            prop_assert!(memory.iter().eq(naive.iter()));
        }
    }

    #[test]
    fn recall_draws_every_stored_experience() {
        let mut memory = ReplayMemory::new(4);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        assert!(memory.recall(&mut rng).is_none());
        for a in 0..6 {
            memory.record(t(a));
        }
        let mut seen = [false; 6];
        for _ in 0..200 {
            seen[memory.recall(&mut rng).unwrap().action] = true;
        }
        assert_eq!(seen, [false, false, true, true, true, true]);
        memory.clear();
        assert!(memory.is_empty());
    }

    #[test]
    fn backstep_and_goal_terms() {
        let s = RewardShaping::default();
        let base = s.reward(0.3, 0.3, 1.0, false, false);
        assert!((base + s.step_cost).abs() < 1e-15);
        assert!(
            (s.reward(0.3, 0.3, 1.0, false, true) - (base - s.backstep_punishment)).abs() < 1e-15
        );
        assert!((s.reward(0.3, 0.3, 1.0, true, false) - (base + s.goal_reward)).abs() < 1e-15);
        assert_eq!(inverse_action(0), 1);
        assert_eq!(inverse_action(5), 4);
        let bad = RewardShaping {
            step_cost: -1.0,
            ..s
        };
        assert!(bad.validate().is_err());
    }
}
