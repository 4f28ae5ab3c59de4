//! The B-spline fuzzy controller (paper §7.1, §7.2, Fig. 11 and 12).
//!
//! The paper maps the compact state vector — geometric features plus the
//! orientation code — to the tool's correction motion with a fuzzy
//! controller built on B-spline basis functions (Zhang & Knoll, ref. 12),
//! an ideal implementation of Albus' CMAC (ref. 1):
//!
//! * each input variable is covered by linguistic terms, uniform B-spline
//!   basis functions of "third order" (de Boor's order 3, i.e. quadratic)
//!   on 3 to 5 equidistant knots that stay fixed — [`BSplineBasis`];
//! * the rules are the tensor product of the inputs' terms, each with one
//!   singleton output (de Boor point) per motion component, initially zero —
//!   [`FuzzyController`];
//! * the de Boor points are learnt from samples recorded by systematic
//!   perturbation motions — [`TrainingSet`] — by the paper's gradient
//!   descent ([`FuzzyController::train_gradient_descent`], normalised so
//!   that it converges for any input scaling) or, as a fast exact
//!   alternative, by one ridge least-squares solve
//!   ([`FuzzyController::fit_least_squares`]).
//!
//! The number of rules is exponential in the number of inputs (paper §3,
//! "curse of dimensionality"), which is why the controller takes the
//! compact state coding and not the image: [`FuzzyController::rule_count`]
//! and [`FuzzyController::memory_bytes`] make the cost visible, and
//! construction past [`DEFAULT_MAX_RULES`] rules fails with
//! [`FuzzyError::TooManyRules`] instead of allocating gigabytes.
//!
//! # Tutorial: learning a 2-D correction
//!
//! A toy version of §7.2: the "features" are an image offset (u, v) and the
//! correction is a motion (t<sub>x</sub>, r<sub>z</sub>) that depends on
//! them non-linearly.
//!
//! ```
//! use eyeinhand::fuzzy::{
//!     BSplineBasis, FuzzyController, GradientDescentConfig, LeastSquaresConfig, TrainingSet,
//! };
//!
//! let motion = |u: f64, v: f64| [0.01 * u + 0.002 * v * v, 0.3 * (u * v).sin()];
//!
//! // Off-line phase: samples on a grid of perturbations.
//! let mut set = TrainingSet::new(2, 2)?;
//! for i in 0..15 {
//!     for j in 0..15 {
//!         let (u, v) = (-1.0 + i as f64 / 7.0, -1.0 + j as f64 / 7.0);
//!         set.push(&[u, v], &motion(u, v))?;
//!     }
//! }
//!
//! // Five quadratic terms per input: 25 rules, 9 of them active at a time.
//! let term = BSplineBasis::new(-1.0, 1.0, 5)?;
//! let mut online = FuzzyController::builder(2).input(term.clone()).input(term).build()?;
//! assert_eq!((online.rule_count(), online.active_rule_count()), (25, 9));
//! let mut batch = online.clone();
//!
//! let report = online.train_gradient_descent(&set, &GradientDescentConfig::default())?;
//! let exact = batch.fit_least_squares(&set, &LeastSquaresConfig::default())?;
//! assert!(report.epoch_rms[0] > report.final_rms()); // error per epoch, falling
//! assert!(report.final_rms() < 1.01 * exact.final_rms()); // both reach the same fit
//!
//! // On-line phase: features in, correction motion out.
//! let m = batch.evaluate(&[0.4, -0.3])?;
//! let truth = motion(0.4, -0.3);
//! assert!((m[0] - truth[0]).abs() < 1e-3 && (m[1] - truth[1]).abs() < 1e-2);
//!
//! // Save and load.
//! let restored = FuzzyController::from_json(&batch.to_json()?)?;
//! assert_eq!(restored, batch);
//! # Ok::<(), eyeinhand::fuzzy::FuzzyError>(())
//! ```

pub mod basis;
pub mod controller;
mod error;
pub mod gradient;
pub mod least_squares;
pub mod training_set;

pub use basis::{
    ActiveBasis, BSplineBasis, DEFAULT_ORDER, MAX_ORDER, MAX_TERMS, MIN_RELATIVE_SPACING,
    MIN_SPACING,
};
pub use controller::{
    DEFAULT_MAX_RULES, FuzzyController, FuzzyControllerBuilder, MAX_INPUTS, MAX_MAGNITUDE,
};
pub use error::FuzzyError;
pub use gradient::{GradientDescentConfig, TrainingReport};
pub use least_squares::{DEFAULT_MAX_BATCH_RULES, LeastSquaresConfig};
pub use training_set::TrainingSet;
