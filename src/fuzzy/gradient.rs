//! Online training: the paper's gradient descent on the de Boor points
//! (§7.2, "modified by the rapid gradient descent method", ref. 12).
//!
//! For one sample (x, y) with active rule weights w<sub>r</sub> = Π B(x) and
//! output error e<sub>o</sub> = y<sub>o</sub> − ŷ<sub>o</sub>(x), the squared
//! error ½ e² has gradient −e<sub>o</sub> w<sub>r</sub> with respect to
//! c<sub>r,o</sub>, and the step is
//!
//! c<sub>r,o</sub> ← c<sub>r,o</sub> + η · e<sub>o</sub> · w<sub>r</sub> / S,   S = 1.
//!
//! # The normalisation
//!
//! S normalises the step by the largest value Σ<sub>r</sub> w<sub>r</sub>²
//! can take, which is 1 because the weights are non-negative and sum to 1
//! (partition of unity). The weights are B-spline values in [0, 1] whatever
//! the inputs' units and ranges, so the step is independent of the input
//! scaling, and it is linear in the error, so the relative convergence is
//! independent of the output scaling: no learning rate to tune per
//! application. After a step the sample's error is
//! (1 − η Σ w²) e with Σ w² in [1 / Π k<sub>j</sub>, 1], so for 0 < η < 2
//! every step shrinks it. Only the Π k<sub>j</sub> active rules change, so a
//! step costs O(Π k<sub>j</sub>) — the CMAC property that makes B-spline
//! learning "rapid".
//!
//! Normalising by each sample's own Σ w² instead (normalised LMS, which
//! fits every sample exactly at η = 1) was tried and rejected: its fixed
//! point is the least-squares fit *weighted* by 1 / Σ w², which on a smooth
//! 3-D function stayed 1.7 % above the least-squares RMS however long it
//! ran. With the constant S the fixed point is the least-squares fit of
//! [`FuzzyController::fit_least_squares`].
//!
//! A constant η leaves the de Boor points jittering around that optimum
//! when the data are not exactly representable; the step therefore decays
//! per epoch as η / (1 + decay · epoch).
//!
//! ```
//! use eyeinhand::fuzzy::{BSplineBasis, FuzzyController, GradientDescentConfig, TrainingSet};
//!
//! let mut set = TrainingSet::new(1, 1)?;
//! for i in 0..50 {
//!     let x = i as f64 / 49.0;
//!     set.push(&[x], &[(3.0 * x).sin()])?;
//! }
//! let mut c = FuzzyController::new(vec![BSplineBasis::new(0.0, 1.0, 5)?], 1)?;
//! let report = c.train_gradient_descent(&set, &GradientDescentConfig::default())?;
//! assert_eq!(report.epoch_rms.len(), 200);
//! assert!(report.final_rms() < 0.01);
//! assert!(report.final_rms() < report.epoch_rms[0]);
//! # Ok::<(), eyeinhand::fuzzy::FuzzyError>(())
//! ```

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::controller::{Activation, MAX_MAGNITUDE};
use super::training_set::check_targets;
use super::{FuzzyController, FuzzyError, TrainingSet};

/// Settings of [`FuzzyController::train_gradient_descent`].
#[derive(Debug, Clone, PartialEq)]
pub struct GradientDescentConfig {
    /// Passes over the training set. Default 200; at least 1.
    pub epochs: usize,
    /// Step η of the first epoch, in (0, 2). Default 1.
    pub rate: f64,
    /// Decay of the step: epoch e (from 0) uses η / (1 + decay · e).
    /// Default 0.05; 0 keeps η constant. Must be finite and ≥ 0.
    pub decay: f64,
    /// Training stops after the first epoch whose RMS error is at most
    /// this. Default 0 (always run all epochs).
    pub target_rms: f64,
    /// Seed of the shuffle of the sample order, new every epoch. Default 0.
    pub seed: u64,
}

impl Default for GradientDescentConfig {
    fn default() -> Self {
        Self {
            epochs: 200,
            rate: 1.0,
            decay: 0.05,
            target_rms: 0.0,
            seed: 0,
        }
    }
}

/// The training error after each epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingReport {
    /// RMS error over all samples and outputs (as
    /// [`FuzzyController::rms_error`]) after each epoch; a batch fit has
    /// one entry.
    pub epoch_rms: Vec<f64>,
}

impl TrainingReport {
    /// The RMS error at the end of training (infinite for an empty report,
    /// which no training method returns).
    pub fn final_rms(&self) -> f64 {
        self.epoch_rms.last().copied().unwrap_or(f64::INFINITY)
    }
}

fn check_rate(rate: f64) -> Result<(), FuzzyError> {
    if rate > 0.0 && rate < 2.0 {
        Ok(())
    } else {
        Err(FuzzyError::Parameter {
            name: "rate",
            value: rate,
            expected: "in (0, 2)",
        })
    }
}

impl FuzzyController {
    /// One gradient step on the sample (x, y) with step `rate` (see the
    /// [module docs](self) for its normalisation); returns the sample's RMS
    /// error over the outputs *before* the step.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`], [`FuzzyError::OutputSize`],
    /// [`FuzzyError::NotFinite`] for NaN or infinite x or y,
    /// [`FuzzyError::OutOfRange`] for a target beyond [`MAX_MAGNITUDE`] or a
    /// step that would carry a de Boor point past it,
    /// [`FuzzyError::Parameter`] unless 0 < rate < 2. Nothing changes on error.
    pub fn train_step(&mut self, x: &[f64], y: &[f64], rate: f64) -> Result<f64, FuzzyError> {
        check_rate(rate)?;
        if y.len() != self.output_count() {
            return Err(FuzzyError::OutputSize {
                expected: self.output_count(),
                given: y.len(),
            });
        }
        if !x.iter().chain(y).all(|v| v.is_finite()) {
            return Err(FuzzyError::NotFinite {
                what: "training sample",
            });
        }
        check_targets(y)?;
        let act = self.activate(x)?;
        let mut error = vec![0.0; self.output_count()];
        self.step(&act, y, rate, &mut error)
    }

    /// The step itself on a checked sample; `error` is scratch of output
    /// length. A step that would carry a de Boor point past
    /// [`MAX_MAGNITUDE`] is refused before anything changes.
    fn step(
        &mut self,
        act: &Activation,
        y: &[f64],
        rate: f64,
        error: &mut [f64],
    ) -> Result<f64, FuzzyError> {
        self.accumulate(act, error);
        let mut sq = 0.0;
        for (e, t) in error.iter_mut().zip(y) {
            *e = t - *e;
            sq += *e * *e;
        }
        // S = 1: see the module docs.
        let gain = rate;
        let o = self.output_count();
        let mut in_range = true;
        FuzzyController::visit_rules(&self.strides, act, |r, w| {
            for (c, e) in self.points[r * o..(r + 1) * o].iter().zip(error.iter()) {
                in_range &= (c + gain * w * e).abs() <= MAX_MAGNITUDE;
            }
        });
        if !in_range {
            return Err(FuzzyError::OutOfRange {
                what: "de Boor point after a training step",
                max: MAX_MAGNITUDE,
            });
        }
        let points = &mut self.points;
        FuzzyController::visit_rules(&self.strides, act, |r, w| {
            for (c, e) in points[r * o..(r + 1) * o].iter_mut().zip(error.iter()) {
                *c += gain * w * e;
            }
        });
        Ok((sq / o as f64).sqrt())
    }

    /// Online training: `config.epochs` passes over `set` in a freshly
    /// shuffled order each, one [step](FuzzyController::train_step)
    /// per sample, continuing from the current de Boor points.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`] / [`FuzzyError::OutputSize`] for a set of
    /// other sizes, [`FuzzyError::EmptyTrainingSet`], and
    /// [`FuzzyError::Parameter`] for zero epochs, a rate outside (0, 2), or a
    /// negative or non-finite decay or target.
    pub fn train_gradient_descent(
        &mut self,
        set: &TrainingSet,
        config: &GradientDescentConfig,
    ) -> Result<TrainingReport, FuzzyError> {
        self.check_set(set)?;
        if config.epochs == 0 {
            return Err(FuzzyError::Parameter {
                name: "epochs",
                value: 0.0,
                expected: "at least 1",
            });
        }
        check_rate(config.rate)?;
        for (name, value) in [("decay", config.decay), ("target_rms", config.target_rms)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FuzzyError::Parameter {
                    name,
                    value,
                    expected: "finite and ≥ 0",
                });
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let rows: Vec<(&[f64], &[f64])> = set.iter().collect();
        let mut order: Vec<usize> = (0..rows.len()).collect();
        let mut error = vec![0.0; self.output_count()];
        // The report grows one entry an epoch; its capacity is reserved only
        // up to a modest count, as `epochs` is a caller's number.
        let mut epoch_rms = Vec::with_capacity(config.epochs.min(1 << 12));
        // Restored if a step fails, so that an error leaves the controller
        // as it was.
        let saved = self.points.clone();
        let mut run = || -> Result<(), FuzzyError> {
            for epoch in 0..config.epochs {
                order.shuffle(&mut rng);
                let rate = config.rate / (1.0 + config.decay * epoch as f64);
                for &i in &order {
                    let (x, y) = rows[i];
                    let act = self.activate(x)?;
                    self.step(&act, y, rate, &mut error)?;
                }
                let rms = self.rms_error(set)?;
                epoch_rms.push(rms);
                if rms <= config.target_rms {
                    break;
                }
            }
            Ok(())
        };
        if let Err(e) = run() {
            self.points = saved;
            return Err(e);
        }
        Ok(TrainingReport { epoch_rms })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::BSplineBasis;
    use proptest::prelude::*;

    fn controller(scale: f64) -> FuzzyController {
        let b = BSplineBasis::new(-scale, scale, 5).unwrap();
        FuzzyController::new(vec![b.clone(), b], 2).unwrap()
    }

    proptest! {
        /// A step shrinks the sample's error by exactly (1 − η Σ w²),
        /// whatever the input and output scales.
        #[test]
        fn step_shrinks_the_error_by_the_rule_weights(scale in 1e-6..1e6f64, yscale in 1e-6..1e6f64,
                                                      u in -1.0..1.0f64, v in -1.0..1.0f64, rate in 0.01..1.99f64) {
            let mut c = controller(scale);
            let x = [u * scale, v * scale];
            let y = [yscale, -0.5 * yscale];
            c.train_step(&[0.3 * scale, -0.2 * scale], &[yscale, yscale], 1.0).unwrap();
            let before = c.evaluate(&x).unwrap();
            let sq: f64 = c.active_rules(&x).unwrap().iter().map(|(_, w)| w * w).sum();
            prop_assert!((1.0 / 9.0..=1.0).contains(&sq));
            let err0 = c.train_step(&x, &y, rate).unwrap();
            let after = c.evaluate(&x).unwrap();
            for o in 0..2 {
                let expected = (1.0 - rate * sq) * (y[o] - before[o]);
                prop_assert!(((y[o] - after[o]) - expected).abs() <= 1e-12 * yscale);
                prop_assert!((y[o] - after[o]).abs() < (y[o] - before[o]).abs() || y[o] == before[o]);
            }
            let e2 = ((y[0] - before[0]).powi(2) + (y[1] - before[1]).powi(2)) / 2.0;
            prop_assert!((err0 - e2.sqrt()).abs() <= 1e-12 * yscale);
        }
    }

    #[test]
    fn bad_steps_change_nothing() {
        let mut c = controller(1.0);
        let before = c.clone();
        assert!(matches!(
            c.train_step(&[0.0, 0.0], &[1.0, 1.0], 2.0),
            Err(FuzzyError::Parameter { .. })
        ));
        assert!(matches!(
            c.train_step(&[0.0, 0.0], &[1.0, 1.0], 0.0),
            Err(FuzzyError::Parameter { .. })
        ));
        assert!(matches!(
            c.train_step(&[0.0, 0.0], &[1.0], 1.0),
            Err(FuzzyError::OutputSize { .. })
        ));
        assert!(matches!(
            c.train_step(&[0.0], &[1.0, 1.0], 1.0),
            Err(FuzzyError::InputSize { .. })
        ));
        assert!(matches!(
            c.train_step(&[f64::NAN, 0.0], &[1.0, 1.0], 1.0),
            Err(FuzzyError::NotFinite { .. })
        ));
        assert!(matches!(
            c.train_step(&[0.0, 0.0], &[f64::INFINITY, 1.0], 1.0),
            Err(FuzzyError::NotFinite { .. })
        ));
        assert_eq!(c, before);
    }

    #[test]
    fn training_is_seeded_and_validated() {
        let mut set = TrainingSet::new(2, 2).unwrap();
        for i in 0..40 {
            let (a, b) = ((i as f64 * 0.37).sin(), (i as f64 * 0.91).cos());
            set.push(&[a, b], &[a * b, a - b * b]).unwrap();
        }
        let cfg = GradientDescentConfig {
            epochs: 5,
            ..Default::default()
        };
        let (mut c1, mut c2, mut c3) = (controller(1.0), controller(1.0), controller(1.0));
        let r1 = c1.train_gradient_descent(&set, &cfg).unwrap();
        let r2 = c2.train_gradient_descent(&set, &cfg).unwrap();
        c3.train_gradient_descent(
            &set,
            &GradientDescentConfig {
                seed: 9,
                ..cfg.clone()
            },
        )
        .unwrap();
        assert_eq!((&r1, &c1), (&r2, &c2));
        assert_ne!(c1, c3);
        assert_eq!(r1.epoch_rms.len(), 5);

        let mut c = controller(1.0);
        let stop = GradientDescentConfig {
            target_rms: 1e3,
            ..Default::default()
        };
        assert_eq!(
            c.train_gradient_descent(&set, &stop)
                .unwrap()
                .epoch_rms
                .len(),
            1
        );
        for bad in [
            GradientDescentConfig {
                epochs: 0,
                ..Default::default()
            },
            GradientDescentConfig {
                rate: f64::NAN,
                ..Default::default()
            },
            GradientDescentConfig {
                decay: -1.0,
                ..Default::default()
            },
            GradientDescentConfig {
                target_rms: f64::NAN,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                c.train_gradient_descent(&set, &bad),
                Err(FuzzyError::Parameter { .. })
            ));
        }
        let other = TrainingSet::new(2, 1).unwrap();
        assert!(matches!(
            c.train_gradient_descent(&other, &cfg),
            Err(FuzzyError::OutputSize { .. })
        ));
        let empty = TrainingSet::new(2, 2).unwrap();
        assert_eq!(
            c.train_gradient_descent(&empty, &cfg),
            Err(FuzzyError::EmptyTrainingSet)
        );
    }
}
