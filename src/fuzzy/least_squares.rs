//! Batch training: the de Boor points that minimise the squared error over
//! a whole training set, in one linear solve — the fast, exact alternative
//! to the paper's gradient descent (§7.2).
//!
//! The controller's output is linear in its de Boor points: for sample s,
//! ŷ<sub>s,o</sub> = Σ<sub>r</sub> Φ<sub>s,r</sub> c<sub>r,o</sub> with
//! Φ<sub>s,r</sub> the firing strength of rule r. The fit solves the ridge
//! normal equations
//!
//! (ΦᵀΦ + λI) C = ΦᵀY,    λ = ridge · trace(ΦᵀΦ) / rules,
//!
//! by Cholesky factorisation, all outputs at once. Each sample adds only
//! its Π k<sub>j</sub> active rules to ΦᵀΦ, so assembling costs
//! O(samples · (Π k<sub>j</sub>)²) and never forms Φ. Scaling λ by the mean
//! diagonal makes `ridge` independent of the number of samples and of how
//! the inputs are scaled. The small ridge keeps the system solvable when
//! some rules see no sample; such rules get de Boor point zero, exactly
//! what gradient descent leaves them at, so the two methods reach the same
//! fit.
//!
//! ΦᵀΦ is held dense (8 · rules² bytes), so the batch fit refuses more than
//! [`LeastSquaresConfig::max_rules`] rules (default
//! [`DEFAULT_MAX_BATCH_RULES`], 128 MiB); larger controllers train online.
//!
//! ```
//! use eyeinhand::fuzzy::{BSplineBasis, FuzzyController, LeastSquaresConfig, TrainingSet};
//!
//! // A quadratic is a spline of order 3: the fit is exact.
//! let mut set = TrainingSet::new(1, 1)?;
//! for i in 0..20 {
//!     let x = i as f64 / 19.0;
//!     set.push(&[x], &[2.0 * x * x - x])?;
//! }
//! let mut c = FuzzyController::new(vec![BSplineBasis::new(0.0, 1.0, 4)?], 1)?;
//! let report = c.fit_least_squares(&set, &LeastSquaresConfig::default())?;
//! assert!(report.final_rms() < 1e-9);
//! # Ok::<(), eyeinhand::fuzzy::FuzzyError>(())
//! ```

use nalgebra::{DMatrix, linalg::Cholesky};

use super::{FuzzyController, FuzzyError, TrainingReport, TrainingSet};

/// The most rules [`FuzzyController::fit_least_squares`] accepts by
/// default: 4,096 (a 128 MiB normal matrix).
pub const DEFAULT_MAX_BATCH_RULES: usize = 4096;

/// Settings of [`FuzzyController::fit_least_squares`].
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquaresConfig {
    /// Ridge, relative to the mean diagonal of ΦᵀΦ. Default 1e-9; must be
    /// finite and ≥ 0 (0 fails with [`FuzzyError::Singular`] when a rule
    /// sees no sample).
    pub ridge: f64,
    /// The most rules the fit accepts. Default [`DEFAULT_MAX_BATCH_RULES`].
    pub max_rules: usize,
}

impl Default for LeastSquaresConfig {
    fn default() -> Self {
        Self {
            ridge: 1e-9,
            max_rules: DEFAULT_MAX_BATCH_RULES,
        }
    }
}

impl FuzzyController {
    /// Replaces the de Boor points by the ridge least-squares fit to `set`;
    /// the report holds the resulting RMS error as its single entry.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`] / [`FuzzyError::OutputSize`] for a set of
    /// other sizes, [`FuzzyError::EmptyTrainingSet`],
    /// [`FuzzyError::Parameter`] for a negative or non-finite ridge,
    /// [`FuzzyError::TooManyRules`] past `config.max_rules`,
    /// [`FuzzyError::OutOfRange`] if a fitted point lies beyond
    /// [`MAX_MAGNITUDE`](super::MAX_MAGNITUDE), and
    /// [`FuzzyError::Singular`] if the system cannot be factorised. The
    /// controller is unchanged on error.
    pub fn fit_least_squares(
        &mut self,
        set: &TrainingSet,
        config: &LeastSquaresConfig,
    ) -> Result<TrainingReport, FuzzyError> {
        self.check_set(set)?;
        if !(config.ridge.is_finite() && config.ridge >= 0.0) {
            return Err(FuzzyError::Parameter {
                name: "ridge",
                value: config.ridge,
                expected: "finite and ≥ 0",
            });
        }
        let p = self.rule_count();
        if p > config.max_rules {
            return Err(FuzzyError::TooManyRules {
                rules: p,
                limit: config.max_rules,
            });
        }
        let o = self.output_count();
        let mut gram = DMatrix::<f64>::zeros(p, p);
        let mut rhs = DMatrix::<f64>::zeros(p, o);
        let mut active = Vec::with_capacity(self.active_rule_count());
        for (x, y) in set.iter() {
            active.clear();
            let act = self.activate(x)?;
            self.for_each_rule(&act, |r, w| active.push((r, w)));
            let g = gram.as_mut_slice();
            for &(ra, wa) in &active {
                for &(rb, wb) in &active {
                    // Column-major, lower triangle only: Cholesky reads no more.
                    if ra >= rb {
                        g[rb * p + ra] += wa * wb;
                    }
                }
            }
            for &(r, w) in &active {
                for (k, yk) in y.iter().enumerate() {
                    rhs[(r, k)] += w * yk;
                }
            }
        }
        let lambda = config.ridge * gram.trace() / p as f64;
        for i in 0..p {
            gram[(i, i)] += lambda;
        }
        let chol = Cholesky::new(gram).ok_or(FuzzyError::Singular)?;
        chol.solve_mut(&mut rhs);
        if !rhs.iter().all(|v| v.is_finite()) {
            return Err(FuzzyError::Singular);
        }
        // An ill-conditioned fit can land far beyond its targets; such
        // points would not load back (see `MAX_MAGNITUDE`).
        if rhs.iter().any(|v| v.abs() > super::MAX_MAGNITUDE) {
            return Err(FuzzyError::OutOfRange {
                what: "fitted de Boor point",
                max: super::MAX_MAGNITUDE,
            });
        }
        for r in 0..p {
            for k in 0..o {
                self.points[r * o + k] = rhs[(r, k)];
            }
        }
        Ok(TrainingReport {
            epoch_rms: vec![self.rms_error(set)?],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::BSplineBasis;
    use crate::fuzzy::basis::reference;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    proptest! {
        /// The sparse normal equations equal a dense ridge solve of the
        /// augmented system [Φ; √λ I] c = [y; 0] by QR.
        #[test]
        fn sparse_fit_equals_dense_qr(seed in any::<u64>(), dims in 1usize..=3, outputs in 1usize..=2) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let inputs: Vec<BSplineBasis> = (0..dims)
                .map(|_| {
                    let k = rng.random_range(1..=3);
                    BSplineBasis::with_order(k, -1.0, 1.0, k + rng.random_range(0..3)).unwrap()
                })
                .collect();
            let mut c = FuzzyController::new(inputs.clone(), outputs).unwrap();
            let n = 30;
            let mut set = TrainingSet::new(dims, outputs).unwrap();
            for _ in 0..n {
                let x: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.2..1.2)).collect();
                let y: Vec<f64> = (0..outputs).map(|_| rng.random_range(-1.0..1.0)).collect();
                set.push(&x, &y).unwrap();
            }
            let ridge = 1e-3;
            c.fit_least_squares(&set, &LeastSquaresConfig { ridge, ..Default::default() }).unwrap();

            let p = c.rule_count();
            let mut phi = DMatrix::<f64>::zeros(n + p, p);
            let mut y = DMatrix::<f64>::zeros(n + p, outputs);
            for (s, (x, t)) in set.iter().enumerate() {
                let full: Vec<Vec<f64>> = inputs.iter().zip(x).map(|(b, &v)| reference::values(b, v)).collect();
                for rule in 0..p {
                    let mut w = 1.0;
                    let mut rest = rule;
                    for j in (0..dims).rev() {
                        w *= full[j][rest % inputs[j].terms()];
                        rest /= inputs[j].terms();
                    }
                    phi[(s, rule)] = w;
                }
                for k in 0..outputs {
                    y[(s, k)] = t[k];
                }
            }
            let gram_trace: f64 = phi.rows(0, n).iter().map(|v| v * v).sum();
            let lambda = ridge * gram_trace / p as f64;
            for i in 0..p {
                phi[(n + i, i)] = lambda.sqrt();
            }
            let qr = phi.qr();
            let qty = qr.q().transpose() * &y;
            let dense = qr.r().solve_upper_triangular(&qty).unwrap();
            // κ(ΦᵀΦ + λI) ≤ (trace + λ) / λ = rules / ridge + 1.
            let kappa = p as f64 / ridge + 1.0;
            let scale = dense.amax().max(1.0);
            for r in 0..p {
                for k in 0..outputs {
                    let fast = c.de_boor_points()[r * outputs + k];
                    prop_assert!((fast - dense[(r, k)]).abs() <= 10.0 * kappa * p as f64 * f64::EPSILON * scale,
                        "rule {r}: {fast} vs {}", dense[(r, k)]);
                }
            }
        }
    }

    #[test]
    fn unexcited_rules_stay_zero_and_zero_ridge_is_singular() {
        let b = BSplineBasis::new(0.0, 1.0, 6).unwrap();
        let mut c = FuzzyController::new(vec![b], 1).unwrap();
        let mut set = TrainingSet::new(1, 1).unwrap();
        for i in 0..10 {
            // Only the first span [0, 0.25) is sampled.
            let x = i as f64 * 0.02;
            set.push(&[x], &[1.0 + x]).unwrap();
        }
        c.fit_least_squares(&set, &LeastSquaresConfig::default())
            .unwrap();
        assert!(c.de_boor_points()[3..].iter().all(|&v| v == 0.0));
        let before = c.clone();
        let zero = LeastSquaresConfig {
            ridge: 0.0,
            ..Default::default()
        };
        assert_eq!(c.fit_least_squares(&set, &zero), Err(FuzzyError::Singular));
        assert_eq!(c, before);
    }

    #[test]
    fn limits_and_parameters_are_checked() {
        let b = BSplineBasis::new(0.0, 1.0, 10).unwrap();
        let mut c = FuzzyController::new(vec![b.clone(), b.clone(), b.clone(), b], 1).unwrap();
        let mut set = TrainingSet::new(4, 1).unwrap();
        set.push(&[0.5; 4], &[1.0]).unwrap();
        assert_eq!(
            c.fit_least_squares(&set, &LeastSquaresConfig::default()),
            Err(FuzzyError::TooManyRules {
                rules: 10_000,
                limit: DEFAULT_MAX_BATCH_RULES
            })
        );
        let neg = LeastSquaresConfig {
            ridge: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            c.fit_least_squares(&set, &neg),
            Err(FuzzyError::Parameter { .. })
        ));
        assert_eq!(
            c.fit_least_squares(
                &TrainingSet::new(4, 1).unwrap(),
                &LeastSquaresConfig::default()
            ),
            Err(FuzzyError::EmptyTrainingSet)
        );
    }
}
