//! Planning from the measured action effects (Dyna-Q, Sutton 1990).
//!
//! A mode with [`StepSize::Projected`] steps keeps, per action, the mean
//! change of its coding per unit of step that the action caused on the
//! arm ([`ActionEffects`](super::ActionEffects)). That is a model of the
//! task learned from the learner's own experience, and Dyna's idea is to
//! learn from it as well as from the world: [`Mode::plan`] draws states
//! over the table's range, predicts what each action with the step the mode
//! would take there does to the coding (linearly, by its mean effect), and
//! updates the table from these imagined transitions with the same reward
//! as a real one. A real image teaches one cell; a planning sweep spreads
//! what the effects say over all of them, so the tables need far fewer
//! episodes on the arm, and they keep following the world because the
//! effects do (a bumped camera changes the effects within a few steps).
//!
//! Imagined transitions are not kept in the replay memory: it holds only
//! what happened.

use super::{LearnError, Mode, QLearner, QLearnerEr, StepSize, Transition, coding_distance};
use rand::{Rng, RngCore};

impl Mode {
    /// Learns from `sweeps` imagined transitions per action: a state drawn
    /// over the table's range (uniformly per bin of each axis), the step
    /// [`step_for`](Self::step_for) would take there towards `goal`, the
    /// coding it leads to by the action's measured effect, rewarded as the
    /// table rewards a real one, terminal when `reached` says the imagined
    /// coding is at the goal. Actions without a measured effect (and modes
    /// without projected steps) are not planned; returns how many
    /// transitions were learned.
    pub fn plan(
        &mut self,
        goal: &[f64],
        sweeps: usize,
        reached: &dyn Fn(&[f64]) -> bool,
        rng: &mut dyn RngCore,
    ) -> Result<usize, LearnError> {
        let Some(effects) = self.effects().cloned() else {
            return Ok(0);
        };
        if !matches!(self.step(), StepSize::Projected(_)) {
            return Ok(0);
        }
        let axes = self.table().discretiser().axes().to_vec();
        if goal.len() != axes.len() {
            return Err(LearnError::StateSize {
                expected: axes.len(),
                given: goal.len(),
            });
        }
        let (shaping, discount) = (*self.table().shaping(), self.table().discount());
        let mut learned = 0;
        for _ in 0..sweeps {
            let state: Vec<f64> = axes
                .iter()
                .map(|a| {
                    a.value_at(
                        (rng.random_range(0..a.bins()) as f64 + rng.random::<f64>())
                            / a.bins() as f64,
                    )
                })
                .collect();
            if reached(&state) {
                continue;
            }
            let distance = coding_distance(&state, goal)?;
            for action in 0..self.table().action_count() {
                let Some(e) = effects.effect(action) else {
                    continue;
                };
                let step = self.step_for(action, &state, goal)?;
                let next: Vec<f64> = state.iter().zip(e).map(|(s, e)| s + e * step).collect();
                let done = reached(&next);
                let reward = shaping.reward(
                    distance,
                    coding_distance(&next, goal)?,
                    discount,
                    done,
                    false,
                );
                self.table_mut().learn(&Transition::new(
                    state.clone(),
                    action,
                    reward,
                    next,
                    done,
                ))?;
                learned += 1;
            }
        }
        Ok(learned)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::{
        Axis, Discretiser, QTable, QTableConfig, RewardShaping, VariableStep, greedy,
    };
    use rand::SeedableRng;

    /// A point in the plane whose actions move it along rotated axes: the
    /// greedy policy planned from the measured effects alone takes, in every
    /// cell away from the goal, an action that brings it nearer.
    #[test]
    fn planning_from_measured_effects_alone_gives_a_policy_that_approaches_the_goal() {
        let axis = Axis::asinh(-48.0, 48.0, 16, 0.5).unwrap();
        let table = QTable::new(
            Discretiser::new(vec![axis, axis]).unwrap(),
            4,
            QTableConfig {
                initial_q: 0.0,
                shaping: RewardShaping {
                    distance_gain: 0.1,
                    distance_discount: Some(1.0),
                    ..RewardShaping::default()
                },
                ..QTableConfig::default()
            },
        )
        .unwrap();
        let step = VariableStep {
            min: 0.05e-3,
            max: 4e-3,
            gain: 0.5e-3,
        };
        let mut mode = Mode::new(0, table)
            .with_step(StepSize::Projected(step))
            .unwrap();
        // +x, −x, +y, −y of the tool move the coding along a rotated frame.
        let (s, c) = 2.0f64.sin_cos();
        let effect = |a: usize| -> [f64; 2] {
            let k = 1700.0 * if a.is_multiple_of(2) { 1.0 } else { -1.0 };
            if a < 2 {
                [k * c, k * s]
            } else {
                [-k * s, k * c]
            }
        };
        for a in 0..4 {
            let e = effect(a);
            mode.record_effect(a, &[0.0, 0.0], &[e[0] * 1e-3, e[1] * 1e-3], 1e-3)
                .unwrap();
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let reached = |v: &[f64]| v[0].hypot(v[1]) <= 0.5;
        let learned = mode.plan(&[0.0, 0.0], 5000, &reached, &mut rng).unwrap();
        assert!(learned > 15_000, "{learned}");
        let mut wrong = Vec::new();
        for &(x, y) in &[
            (-10.0, -7.0),
            (20.0, 3.0),
            (-3.0, 30.0),
            (5.0, -5.0),
            (1.5, 1.0),
        ] {
            let q = mode.table().q_values(&[x, y]).unwrap();
            let a = greedy(&q).unwrap();
            let e = effect(a);
            if e[0] * x + e[1] * y >= 0.0 {
                wrong.push((x, y, a, q));
            }
        }
        assert!(wrong.is_empty(), "{wrong:?}");
    }
}
