//! What each action does to the state coding, learned from the task's own
//! motions: the direction of a projected variable step (§7.3, extended).
//!
//! The paper's variable step is proportional to the coding distance from
//! the goal, `‖s − g‖`. When a mode moves several degrees of freedom with
//! one action each (the translation-learner: `±x`, `±y`), a step as long as
//! the whole distance along one axis overshoots that axis whenever the
//! offset lies mostly along the other; the next image then pays for it.
//! [`ActionEffects`] keeps, for every action, the mean change of the coding
//! per unit of step that the action has caused, `e_a`; the projected step
//! ([`StepSize::Projected`](super::StepSize::Projected)) moves by the
//! distance *along that action's effect*, `−e_a · (s − g) / ‖e_a‖²`,
//! clamped — the part of the offset this action can remove.
//!
//! No camera model and no calibration: the effects are measured from the
//! arm's own motions, step by step, as the tables are; an exponential mean
//! (weight at least [`EFFECT_WEIGHT`]) follows a changed mapping, a bumped
//! camera for example, within a few steps. Steps shorter than a tenth of the
//! maximal step are not measured: near the goal the coding's noise would
//! swamp them.
//!
//! ```
//! use eyeinhand::learn::ActionEffects;
//!
//! // Two actions on a 2-D coding; action 0 moved the coding by (2, 1) per
//! // unit of step.
//! let mut effects = ActionEffects::new(2, 2)?;
//! effects.record(0, &[4.0, 0.0], &[5.0, 0.5], 0.5)?;
//! assert_eq!(effects.effect(0), Some(&[2.0, 1.0][..]));
//! // From (−4, −2) the goal (0, 0) lies 2 units of step along action 0,
//! // straight ahead.
//! let along = effects.step_to_goal(0, &[-4.0, -2.0], &[0.0, 0.0])?.unwrap();
//! assert!((along.step - 2.0).abs() < 1e-12 && (along.alignment - 1.0).abs() < 1e-12);
//! assert_eq!(effects.step_to_goal(1, &[1.0, 0.0], &[0.0, 0.0])?, None); // never seen
//! # Ok::<(), eyeinhand::learn::LearnError>(())
//! ```

use super::LearnError;
use serde::{Deserialize, Serialize};

/// The least weight of a new measurement in an action's mean effect: the
/// mean of the first four, then an exponential mean that forgets a changed
/// mapping within a few steps.
pub const EFFECT_WEIGHT: f64 = 0.25;

/// The most actions or coding dimensions an [`ActionEffects`] may have
/// (the tables of this crate have at most a few of each).
pub const MAX_EFFECT_SIZE: usize = 1 << 10;

/// Mean change of the coding per unit of step, per action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "EffectsData")]
pub struct ActionEffects {
    dims: usize,
    /// Per action: the mean effect (`dims` values) and how many steps
    /// measured it.
    actions: Vec<(Vec<f64>, u64)>,
}

#[derive(Deserialize)]
struct EffectsData {
    dims: usize,
    actions: Vec<(Vec<f64>, u64)>,
}

impl TryFrom<EffectsData> for ActionEffects {
    type Error = LearnError;

    fn try_from(d: EffectsData) -> Result<Self, LearnError> {
        let mut effects = ActionEffects::new(d.actions.len(), d.dims)?;
        for (slot, (mean, count)) in effects.actions.iter_mut().zip(d.actions) {
            if mean.len() != d.dims {
                return Err(LearnError::StateSize {
                    expected: d.dims,
                    given: mean.len(),
                });
            }
            if !mean.iter().all(|v| v.is_finite()) {
                return Err(LearnError::NonFinite {
                    what: "action effect",
                });
            }
            *slot = (mean, count);
        }
        Ok(effects)
    }
}

impl ActionEffects {
    /// No effect known yet, for `actions` actions on a `dims`-dimensional
    /// coding (each in `1..=`[`MAX_EFFECT_SIZE`]).
    pub fn new(actions: usize, dims: usize) -> Result<Self, LearnError> {
        for (field, n) in [("actions", actions), ("dims", dims)] {
            if !(1..=MAX_EFFECT_SIZE).contains(&n) {
                return Err(LearnError::Config {
                    field,
                    reason: "must lie in 1..=MAX_EFFECT_SIZE",
                });
            }
        }
        Ok(Self {
            dims,
            actions: vec![(vec![0.0; dims], 0); actions],
        })
    }

    /// Number of actions.
    pub fn actions(&self) -> usize {
        self.actions.len()
    }

    /// Coding dimensions.
    pub fn dims(&self) -> usize {
        self.dims
    }

    fn check(&self, action: usize, codings: &[&[f64]]) -> Result<(), LearnError> {
        if action >= self.actions.len() {
            return Err(LearnError::ActionOutOfRange {
                action,
                actions: self.actions.len(),
            });
        }
        for c in codings {
            if c.len() != self.dims {
                return Err(LearnError::StateSize {
                    expected: self.dims,
                    given: c.len(),
                });
            }
            if !c.iter().all(|v| v.is_finite()) {
                return Err(LearnError::NonFinite { what: "coding" });
            }
        }
        Ok(())
    }

    /// Records that `action` with `step` (> 0) moved the coding from
    /// `before` to `after`.
    pub fn record(
        &mut self,
        action: usize,
        before: &[f64],
        after: &[f64],
        step: f64,
    ) -> Result<(), LearnError> {
        self.check(action, &[before, after])?;
        if !(step.is_finite() && step > 0.0) {
            return Err(LearnError::NonFinite {
                what: "step (finite and > 0)",
            });
        }
        let measured: Vec<f64> = before
            .iter()
            .zip(after)
            .map(|(b, a)| (a - b) / step)
            .collect();
        if !measured.iter().all(|v| v.is_finite()) {
            return Err(LearnError::NonFinite {
                what: "action effect",
            });
        }
        let (mean, count) = &mut self.actions[action];
        *count = count.saturating_add(1);
        let weight = (1.0 / *count as f64).max(EFFECT_WEIGHT);
        for (m, v) in mean.iter_mut().zip(measured) {
            *m += weight * (v - *m);
        }
        Ok(())
    }

    /// The mean effect of `action` per unit of step, once measured.
    pub fn effect(&self, action: usize) -> Option<&[f64]> {
        self.actions
            .get(action)
            .filter(|(_, count)| *count > 0)
            .map(|(mean, _)| mean.as_slice())
    }

    /// The step along `action`'s mean effect that comes nearest to `goal`
    /// from `state`, `−e · (s − g) / ‖e‖²`, with how well the action points
    /// at the goal. `None` until the action's effect is measured, when it
    /// moved nothing, or at the goal.
    pub fn step_to_goal(
        &self,
        action: usize,
        state: &[f64],
        goal: &[f64],
    ) -> Result<Option<Projection>, LearnError> {
        self.check(action, &[state, goal])?;
        let Some(e) = self.effect(action) else {
            return Ok(None);
        };
        let norm2: f64 = e.iter().map(|v| v * v).sum();
        let offset2: f64 = state.iter().zip(goal).map(|(s, g)| (s - g) * (s - g)).sum();
        let along: f64 = e
            .iter()
            .zip(state.iter().zip(goal))
            .map(|(e, (s, g))| e * (s - g))
            .sum();
        let projection = Projection {
            step: -along / norm2,
            alignment: (-along / (norm2 * offset2).sqrt()).clamp(-1.0, 1.0),
        };
        let finite = projection.step.is_finite() && projection.alignment.is_finite();
        Ok((norm2 > 0.0 && offset2 > 0.0 && finite).then_some(projection))
    }
}

/// An action's step to the goal along its measured effect
/// ([`ActionEffects::step_to_goal`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// The step (in the action's units) that comes nearest to the goal;
    /// negative when the action leads away.
    pub step: f64,
    /// Cosine of the angle between the action's effect and the direction
    /// to the goal, in [−1, 1]: 1 when the action leads straight there, 0
    /// when it only moves sideways.
    pub alignment: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_follows_a_changed_mapping() {
        let mut e = ActionEffects::new(1, 1).unwrap();
        for _ in 0..4 {
            e.record(0, &[0.0], &[1.0], 1.0).unwrap();
        }
        assert_eq!(e.effect(0), Some(&[1.0][..]));
        // The mapping doubles: within 12 steps the mean is within 5 %.
        for _ in 0..12 {
            e.record(0, &[0.0], &[2.0], 1.0).unwrap();
        }
        assert!((e.effect(0).unwrap()[0] - 2.0).abs() < 0.05 * 2.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut e = ActionEffects::new(2, 2).unwrap();
        assert!(e.record(2, &[0.0, 0.0], &[1.0, 0.0], 1.0).is_err());
        assert!(e.record(0, &[0.0], &[1.0, 0.0], 1.0).is_err());
        assert!(e.record(0, &[0.0, f64::NAN], &[1.0, 0.0], 1.0).is_err());
        assert!(e.record(0, &[0.0, 0.0], &[1.0, 0.0], 0.0).is_err());
        assert!(e.record(0, &[0.0, 0.0], &[1e300, 0.0], 1e-300).is_err());
        assert!(ActionEffects::new(0, 1).is_err());
        assert!(ActionEffects::new(1, MAX_EFFECT_SIZE + 1).is_err());
        // Nothing moved: no direction to step along.
        e.record(1, &[1.0, 1.0], &[1.0, 1.0], 1.0).unwrap();
        assert_eq!(e.step_to_goal(1, &[1.0, 0.0], &[0.0, 0.0]).unwrap(), None);
    }

    #[test]
    fn a_saved_model_loads_back_and_a_corrupt_one_does_not() {
        let mut e = ActionEffects::new(2, 2).unwrap();
        e.record(1, &[0.5, 0.0], &[0.25, 0.125], 0.1).unwrap();
        let json = serde_json::to_string(&e).unwrap();
        assert_eq!(serde_json::from_str::<ActionEffects>(&json).unwrap(), e);
        for bad in [
            r#"{"dims":2,"actions":[[[0.0],1]]}"#,
            r#"{"dims":0,"actions":[]}"#,
            r#"{"dims":1,"actions":[[[1e999],1]]}"#,
        ] {
            assert!(serde_json::from_str::<ActionEffects>(bad).is_err(), "{bad}");
        }
    }
}
