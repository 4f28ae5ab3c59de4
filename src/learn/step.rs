//! Variable learning steps (paper §7.3).
//!
//! Every camera image is expensive, so the learner should reach its goal in
//! few steps: far from the goal a step is long, near it short. The paper sets
//! the step proportional to the estimated Euclidean distance of the state
//! from the goal, between a minimal and a maximal step size. The distance is
//! estimated in the state coding (the codings of §4–5 keep similar states
//! close), so no metric model of the arm or camera is needed:
//! `step = clamp(gain · ‖s − g‖, min, max)`.
//!
//! ```
//! use eyeinhand::learn::{StepSize, VariableStep};
//!
//! let step = StepSize::Variable(VariableStep { min: 0.001, max: 0.02, gain: 0.05 });
//! assert_eq!(step.size(1.0)?, 0.02);   // far: clamped to the maximum
//! assert!((step.size(0.1)? - 0.005).abs() < 1e-15); // proportional
//! assert_eq!(step.size(0.0)?, 0.001);  // at the goal: the minimum
//! assert_eq!(StepSize::Fixed(0.001).size(1.0)?, 0.001);
//! # Ok::<(), eyeinhand::learn::LearnError>(())
//! ```

use super::{LearnError, Projection};
use serde::{Deserialize, Serialize};

/// The least alignment ([`Projection::alignment`], the cosine of the angle
/// between an action's effect and the way to the goal) at which a
/// [`StepSize::Projected`] step follows the projection: 0.5, within 60°.
pub const MIN_ALIGNMENT: f64 = 0.5;

/// The proportional, clamped step of §7.3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VariableStep {
    /// The minimal step (metres or radians), > 0. Default 0.001.
    pub min: f64,
    /// The maximal step, ≥ `min`. Default 0.02.
    pub max: f64,
    /// Step per unit of coding distance, > 0. Default 0.02.
    pub gain: f64,
}

impl Default for VariableStep {
    fn default() -> Self {
        Self {
            min: 0.001,
            max: 0.02,
            gain: 0.02,
        }
    }
}

/// How long a learner's steps are.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StepSize {
    /// Every step the same length (metres or radians), > 0.
    Fixed(f64),
    /// Proportional to the estimated distance from the goal (§7.3).
    Variable(VariableStep),
    /// The distance from the goal *along the chosen action's measured
    /// effect* ([`ActionEffects::step_to_goal`](super::ActionEffects::step_to_goal)),
    /// clamped to `min..=max`, where the action points at the goal (within
    /// 60°: alignment ≥ [`MIN_ALIGNMENT`]); elsewhere, and until the
    /// action's effect is measured, the variable step (`gain · distance`,
    /// clamped). For a mode whose actions move different degrees of
    /// freedom: a step along one of them does not overshoot by the others'
    /// share of the distance, and an action that cannot bring the state
    /// nearer moves as far as the paper's step would, so that its reward
    /// shows it (a short sideways step would look like progress under the
    /// discounted distance reward).
    Projected(VariableStep),
}

impl Default for StepSize {
    /// Variable steps with [`VariableStep::default`].
    fn default() -> Self {
        StepSize::Variable(VariableStep::default())
    }
}

impl StepSize {
    /// Checks that every length is finite and positive and `min ≤ max`.
    pub fn validate(&self) -> Result<(), LearnError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        match *self {
            StepSize::Fixed(s) if !positive(s) => Err(LearnError::Config {
                field: "step",
                reason: "must be finite and > 0",
            }),
            StepSize::Variable(v) | StepSize::Projected(v)
                if !(positive(v.min) && positive(v.gain)) =>
            {
                Err(LearnError::Config {
                    field: "min/gain",
                    reason: "must be finite and > 0",
                })
            }
            StepSize::Variable(v) | StepSize::Projected(v)
                if !(v.max.is_finite() && v.max >= v.min) =>
            {
                Err(LearnError::Config {
                    field: "max",
                    reason: "must be finite and >= min",
                })
            }
            _ => Ok(()),
        }
    }

    /// The step for a state at estimated coding distance `distance` (finite,
    /// ≥ 0) from the goal.
    pub fn size(&self, distance: f64) -> Result<f64, LearnError> {
        self.validate()?;
        if !(distance.is_finite() && distance >= 0.0) {
            return Err(LearnError::NonFinite {
                what: "distance to the goal",
            });
        }
        Ok(match *self {
            StepSize::Fixed(s) => s,
            StepSize::Variable(v) | StepSize::Projected(v) => {
                (v.gain * distance).clamp(v.min, v.max)
            }
        })
    }

    /// The step for an action whose projection on the goal is `along`
    /// ([`ActionEffects::step_to_goal`](super::ActionEffects::step_to_goal);
    /// `None` while unmeasured), `distance` from it: the projected step,
    /// clamped, for [`StepSize::Projected`] and an action that points at
    /// the goal; [`size`](Self::size) otherwise.
    pub fn size_along(&self, distance: f64, along: Option<Projection>) -> Result<f64, LearnError> {
        match (*self, along) {
            (StepSize::Projected(v), Some(p)) if p.alignment >= MIN_ALIGNMENT => {
                self.validate()?;
                if !p.step.is_finite() {
                    return Err(LearnError::NonFinite {
                        what: "step along the action's effect",
                    });
                }
                Ok(p.step.clamp(v.min, v.max))
            }
            _ => self.size(distance),
        }
    }

    /// The step `step` of an action that undoes the previous one, of
    /// length `previous`, which took the coding from `before` to `after`
    /// from the goal (it overshot): at most the step that, at the rate the
    /// previous one measured, lands on the goal, `previous · after /
    /// (before + after)` (exact for a coding linear along the action), not
    /// below the minimal step; a fixed step stays fixed.
    pub fn after_backstep(&self, step: f64, previous: f64, before: f64, after: f64) -> f64 {
        match *self {
            StepSize::Fixed(_) => step,
            StepSize::Variable(v) | StepSize::Projected(v) => {
                let secant = previous * after / (before + after);
                if secant.is_finite() {
                    step.min(secant).max(v.min)
                } else {
                    step
                }
            }
        }
    }

    /// Whether a step of this length is long enough to measure the action's
    /// effect: at least a tenth of the maximal step (any fixed step), so
    /// that the coding's noise near the goal does not swamp it.
    pub fn measures(&self, step: f64) -> bool {
        match *self {
            StepSize::Fixed(_) => true,
            StepSize::Variable(v) | StepSize::Projected(v) => step >= 0.1 * v.max,
        }
    }
}

/// The Euclidean distance of a state coding from the goal coding.
pub fn coding_distance(state: &[f64], goal: &[f64]) -> Result<f64, LearnError> {
    if state.len() != goal.len() {
        return Err(LearnError::StateSize {
            expected: goal.len(),
            given: state.len(),
        });
    }
    let d2: f64 = state.iter().zip(goal).map(|(a, b)| (a - b) * (a - b)).sum();
    let d = d2.sqrt();
    if d.is_finite() {
        Ok(d)
    } else {
        Err(LearnError::NonFinite {
            what: "state coding",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_steps_are_typed_errors() {
        assert!(StepSize::Fixed(0.0).size(1.0).is_err());
        let v = VariableStep::default();
        assert!(
            StepSize::Variable(VariableStep {
                max: v.min / 2.0,
                ..v
            })
            .size(1.0)
            .is_err()
        );
        assert!(
            StepSize::Variable(VariableStep {
                gain: f64::NAN,
                ..v
            })
            .size(1.0)
            .is_err()
        );
        assert!(StepSize::default().size(f64::NAN).is_err());
        assert!(StepSize::default().size(-1.0).is_err());
    }

    #[test]
    fn a_step_back_lands_where_the_overshoot_crossed_the_goal() {
        let v = StepSize::Projected(VariableStep::default());
        // From 3 before to 1 beyond with 0.012: the goal lay 0.009 along.
        assert!((v.after_backstep(0.01, 0.012, 3.0, 1.0) - 0.003).abs() < 1e-15);
        assert_eq!(v.after_backstep(0.002, 0.012, 1.0, 1.0), 0.002);
        assert_eq!(v.after_backstep(0.01, 0.0012, 3.0, 1.0), 0.001);
        assert_eq!(v.after_backstep(0.01, 0.012, 0.0, 0.0), 0.01);
        assert_eq!(
            StepSize::Fixed(0.01).after_backstep(0.01, 0.01, 3.0, 1.0),
            0.01
        );
    }

    #[test]
    fn distance_is_euclidean_and_checks_its_input() {
        assert_eq!(coding_distance(&[3.0, 0.0], &[0.0, 4.0]).unwrap(), 5.0);
        assert!(coding_distance(&[1.0], &[0.0, 0.0]).is_err());
        assert!(coding_distance(&[f64::NAN], &[0.0]).is_err());
        // Large but finite codings must not overflow to infinity unnoticed.
        assert!(coding_distance(&[1e200], &[-1e200]).is_err());
    }
}
