//! Boltzmann action selection (paper §7.4, eq. 13) and its temperature
//! schedule.
//!
//! Eq. 13 gives the probability of action `a` in state `s` as
//! `P(a|s) = exp(Q(s,a)/T) / Σ_a' exp(Q(s,a')/T)` with the exploration
//! temperature `T`. Taken literally it overflows as soon as `Q/T` exceeds
//! about 709, so it is evaluated in log-sum-exp form: subtracting the largest
//! `Q` from every exponent leaves the ratio unchanged, makes the largest term
//! exactly 1 and every other term lie in `[0, 1]`. The result is finite for
//! any finite `Q` and any `T > 0`.
//!
//! ```
//! use eyeinhand::learn::Boltzmann;
//!
//! let q = [1.0, 2.0, 0.5];
//! let mut p = [0.0; 3];
//! Boltzmann::new(0.5)?.probabilities(&q, &mut p)?;
//! // eq. 13 evaluated directly, where it does not overflow:
//! let z: f64 = q.iter().map(|v| (v / 0.5).exp()).sum();
//! for (pa, qa) in p.iter().zip(q) {
//!     assert!((pa - (qa / 0.5).exp() / z).abs() < 1e-15);
//! }
//! // Q of ±1e6 at T = 1e-6 would overflow eq. 13; the stable form does not.
//! Boltzmann::new(1e-6)?.probabilities(&[1e6, -1e6, 1e6], &mut p)?;
//! assert_eq!(p, [0.5, 0.0, 0.5]);
//! # Ok::<(), eyeinhand::learn::LearnError>(())
//! ```

use super::LearnError;
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

/// The Boltzmann (softmax) distribution over actions of eq. 13, with its
/// exploration temperature `T`.
///
/// Deserialisation checks the temperature as [`Boltzmann::new`] does: zero
/// would give NaN probabilities and a negative one an inverted distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BoltzmannData")]
pub struct Boltzmann {
    temperature: f64,
}

/// The serialised form, validated into a [`Boltzmann`] on load.
#[derive(Deserialize)]
struct BoltzmannData {
    temperature: f64,
}

impl TryFrom<BoltzmannData> for Boltzmann {
    type Error = LearnError;
    fn try_from(d: BoltzmannData) -> Result<Self, LearnError> {
        Boltzmann::new(d.temperature)
    }
}

impl Boltzmann {
    /// The distribution at exploration temperature `temperature`, which must
    /// be finite and greater than zero.
    pub fn new(temperature: f64) -> Result<Self, LearnError> {
        if !(temperature.is_finite() && temperature > 0.0) {
            return Err(LearnError::Config {
                field: "temperature",
                reason: "must be finite and > 0",
            });
        }
        Ok(Self { temperature })
    }

    /// The exploration temperature `T`.
    pub fn temperature(&self) -> f64 {
        self.temperature
    }

    /// Writes `P(a|s)` of eq. 13 for every action into `out`.
    ///
    /// `q` must be non-empty and finite and `out` as long as `q`.
    pub fn probabilities(&self, q: &[f64], out: &mut [f64]) -> Result<(), LearnError> {
        let max = checked_max(q)?;
        if out.len() != q.len() {
            return Err(LearnError::OutputSize {
                expected: q.len(),
                given: out.len(),
            });
        }
        let mut sum = 0.0;
        for (o, &v) in out.iter_mut().zip(q) {
            *o = ((v - max) / self.temperature).exp();
            sum += *o;
        }
        // sum ≥ 1: the maximal term is exp(0).
        for o in out.iter_mut() {
            *o /= sum;
        }
        Ok(())
    }

    /// Draws an action from eq. 13 without allocating.
    pub fn sample(&self, q: &[f64], rng: &mut dyn RngCore) -> Result<usize, LearnError> {
        let max = checked_max(q)?;
        let weight = |v: f64| ((v - max) / self.temperature).exp();
        let sum: f64 = q.iter().map(|&v| weight(v)).sum();
        let mut u = rng.random::<f64>() * sum;
        for (a, &v) in q.iter().enumerate() {
            let w = weight(v);
            if u < w {
                return Ok(a);
            }
            u -= w;
        }
        // Rounding can leave a sliver of u past the last weight: it belongs
        // to the last action of positive weight.
        Ok(q.iter().rposition(|&v| weight(v) > 0.0).unwrap_or(0))
    }
}

/// The action of largest Q; ties go to the lowest index, so that greedy runs
/// are reproducible. `q` must be non-empty and finite.
pub fn greedy(q: &[f64]) -> Result<usize, LearnError> {
    checked_max(q)?;
    let mut best = 0;
    for (a, &v) in q.iter().enumerate().skip(1) {
        if v > q[best] {
            best = a;
        }
    }
    Ok(best)
}

fn checked_max(q: &[f64]) -> Result<f64, LearnError> {
    if q.is_empty() {
        return Err(LearnError::Config {
            field: "actions",
            reason: "at least one action is needed",
        });
    }
    let mut max = f64::NEG_INFINITY;
    for &v in q {
        if !v.is_finite() {
            return Err(LearnError::NonFinite { what: "Q value" });
        }
        max = max.max(v);
    }
    Ok(max)
}

/// How a learner picks its action: exploring by eq. 13, or greedy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Selection {
    /// The action of largest Q (ties to the lowest index).
    Greedy,
    /// A draw from the Boltzmann distribution of eq. 13.
    Boltzmann(Boltzmann),
}

impl Selection {
    /// Boltzmann exploration at `temperature` (finite, > 0).
    pub fn explore(temperature: f64) -> Result<Self, LearnError> {
        Boltzmann::new(temperature).map(Selection::Boltzmann)
    }

    /// Picks an action for the Q values `q` (non-empty, finite).
    pub fn select(&self, q: &[f64], rng: &mut dyn RngCore) -> Result<usize, LearnError> {
        match self {
            Selection::Greedy => greedy(q),
            Selection::Boltzmann(b) => b.sample(q, rng),
        }
    }
}

/// The schedule that lowers the exploration temperature over training
/// episodes: `T(k) = max(initial · decay^k, minimum)`.
///
/// The paper lowers `T` without giving a law; an exponential decay to a floor
/// keeps some exploration for the life-long learning of §7.3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TemperatureSchedule {
    /// Temperature of the first episode. Default 1.0.
    pub initial: f64,
    /// Factor applied per episode, in (0, 1]. Default 0.99.
    pub decay: f64,
    /// Floor the temperature never drops below, > 0. Default 0.01.
    pub minimum: f64,
}

impl Default for TemperatureSchedule {
    fn default() -> Self {
        Self {
            initial: 1.0,
            decay: 0.99,
            minimum: 0.01,
        }
    }
}

impl TemperatureSchedule {
    /// Checks that the schedule yields a valid temperature for every episode.
    pub fn validate(&self) -> Result<(), LearnError> {
        if !(self.minimum.is_finite() && self.minimum > 0.0) {
            return Err(LearnError::Config {
                field: "minimum",
                reason: "must be finite and > 0",
            });
        }
        if !(self.initial.is_finite() && self.initial >= self.minimum) {
            return Err(LearnError::Config {
                field: "initial",
                reason: "must be finite and >= minimum",
            });
        }
        if !(self.decay > 0.0 && self.decay <= 1.0) {
            return Err(LearnError::Config {
                field: "decay",
                reason: "must lie in (0, 1]",
            });
        }
        Ok(())
    }

    /// The temperature of episode `episode` (0-based).
    pub fn temperature(&self, episode: usize) -> Result<f64, LearnError> {
        self.validate()?;
        let k = i32::try_from(episode).unwrap_or(i32::MAX);
        Ok((self.initial * self.decay.powi(k)).max(self.minimum))
    }

    /// The exploring selection of episode `episode`.
    pub fn selection(&self, episode: usize) -> Result<Selection, LearnError> {
        Selection::explore(self.temperature(episode)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn direct(q: &[f64], t: f64) -> Vec<f64> {
        let z: f64 = q.iter().map(|v| (v / t).exp()).sum();
        q.iter().map(|v| (v / t).exp() / z).collect()
    }

    proptest! {
        #[test]
        fn stable_form_equals_eq13_where_eq13_does_not_overflow(
            q in prop::collection::vec(-50.0f64..50.0, 1..12),
            t in 0.5f64..20.0,
        ) {
            let mut p = vec![0.0; q.len()];
            Boltzmann::new(t).unwrap().probabilities(&q, &mut p).unwrap();
            let reference = direct(&q, t);
            // Rounding the exponent (|Q/T| ≤ 100) costs up to that many ulps
            // of relative error in each exp; the sums add n more.
            let scale = 1.0 + q.iter().fold(0.0f64, |m, v| m.max(v.abs())) / t;
            let tol = 8.0 * (q.len() as f64 + scale) * f64::EPSILON;
            for (a, b) in p.iter().zip(&reference) {
                prop_assert!((a - b).abs() <= tol * b, "{a} vs {b}");
            }
        }

        #[test]
        fn probabilities_stay_finite_for_extreme_q_and_t(
            q in prop::collection::vec(-1e6f64..1e6, 1..12),
            t_exp in -6.0f64..6.0,
        ) {
            let t = 10f64.powf(t_exp);
            let mut p = vec![0.0; q.len()];
            let b = Boltzmann::new(t).unwrap();
            b.probabilities(&q, &mut p).unwrap();
            prop_assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0 && *v <= 1.0));
            let sum: f64 = p.iter().sum();
            prop_assert!((sum - 1.0).abs() <= 2.0 * q.len() as f64 * f64::EPSILON);
            let mut rng = ChaCha8Rng::seed_from_u64(q.len() as u64);
            let a = b.sample(&q, &mut rng).unwrap();
            prop_assert!(a < q.len() && p[a] > 0.0);
        }

        #[test]
        fn greedy_picks_the_first_maximum(q in prop::collection::vec(-1e3f64..1e3, 1..12)) {
            let a = greedy(&q).unwrap();
            let max = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            prop_assert_eq!(q[a], max);
            prop_assert!(q[..a].iter().all(|&v| v < max));
        }
    }

    #[test]
    fn samples_follow_eq13() {
        let q = [0.3, -0.2, 1.0, 0.0];
        let b = Boltzmann::new(0.7).unwrap();
        let mut p = [0.0; 4];
        b.probabilities(&q, &mut p).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 200_000;
        let mut counts = [0usize; 4];
        for _ in 0..n {
            counts[b.sample(&q, &mut rng).unwrap()] += 1;
        }
        for (c, pa) in counts.iter().zip(p) {
            let f = *c as f64 / n as f64;
            // Five binomial standard deviations.
            let sd = (pa * (1.0 - pa) / n as f64).sqrt();
            assert!((f - pa).abs() < 5.0 * sd, "{f} vs {pa}");
        }
    }

    #[test]
    fn same_seed_same_draws() {
        let q = [0.1, 0.2, 0.3];
        let b = Boltzmann::new(1.0).unwrap();
        let draw = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..50)
                .map(|_| b.sample(&q, &mut rng).unwrap())
                .collect::<Vec<_>>()
        };
        assert_eq!(draw(3), draw(3));
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        assert!(matches!(
            Boltzmann::new(0.0),
            Err(LearnError::Config { .. })
        ));
        assert!(matches!(
            Boltzmann::new(f64::NAN),
            Err(LearnError::Config { .. })
        ));
        let b = Boltzmann::new(1.0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        assert!(matches!(
            b.sample(&[], &mut rng),
            Err(LearnError::Config { .. })
        ));
        assert_eq!(
            b.sample(&[0.0, f64::NAN], &mut rng),
            Err(LearnError::NonFinite { what: "Q value" })
        );
        assert!(greedy(&[f64::INFINITY]).is_err());
        let mut p = [0.0; 1];
        assert!(b.probabilities(&[0.0, 1.0], &mut p).is_err());
    }

    #[test]
    fn the_schedule_decays_to_its_floor() {
        let s = TemperatureSchedule::default();
        assert_eq!(s.temperature(0).unwrap(), 1.0);
        assert!((s.temperature(10).unwrap() - 0.99f64.powi(10)).abs() < 1e-15);
        assert_eq!(s.temperature(100_000).unwrap(), 0.01);
        let bad = TemperatureSchedule { decay: 1.5, ..s };
        assert!(bad.temperature(0).is_err());
    }
}
