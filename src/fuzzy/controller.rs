//! The tensor-product B-spline fuzzy controller (paper §7.1, Fig. 11).
//!
//! Input j has its own [`BSplineBasis`] with n<sub>j</sub> linguistic terms.
//! A rule is one combination of terms, one per input — "IF x₁ is A₁,i₁ AND
//! … AND x<sub>d</sub> is A<sub>d</sub>,i<sub>d</sub> THEN y = c" — so there
//! are n₁ × … × n<sub>d</sub> rules (paper §3: the model's complexity is
//! exponential in the number of inputs). Each rule has one singleton per
//! output, its de Boor point c. With the product as AND and the weighted
//! sum as defuzzification, the output is the tensor-product spline
//!
//! y<sub>o</sub>(x) = Σ<sub>rules</sub> Π<sub>j</sub> B<sub>j,i<sub>j</sub></sub>(x<sub>j</sub>) · c<sub>rule,o</sub>,
//!
//! and since each basis is a partition of unity no normalising division is
//! needed. Only the Π k<sub>j</sub> rules whose terms are all active at x
//! contribute; [`FuzzyController::evaluate`] visits only those.
//!
//! Rule numbering is row-major over the inputs' term indices, the last
//! input varying fastest; de Boor points are stored rule-major
//! (`points[rule * outputs + o]`). They start at zero (paper §7.2).
//!
//! Because the rule count grows exponentially, construction refuses more
//! than [`DEFAULT_MAX_RULES`] rules unless the builder raises the limit
//! ([`FuzzyControllerBuilder::max_rules`]), and at most [`MAX_INPUTS`]
//! inputs.
//!
//! ```
//! use eyeinhand::fuzzy::{BSplineBasis, FuzzyController, FuzzyError};
//!
//! let x = BSplineBasis::new(-1.0, 1.0, 5)?;
//! let y = BSplineBasis::new(0.0, 2.0, 4)?;
//! let mut c = FuzzyController::builder(1).input(x).input(y).build()?;
//! assert_eq!(c.rule_count(), 20);
//! assert_eq!(c.evaluate(&[0.3, 1.0])?, vec![0.0]); // de Boor points start at zero
//!
//! // All de Boor points 1: by the partition of unity the output is 1 everywhere.
//! c.set_de_boor_points(&vec![1.0; 20])?;
//! assert!((c.evaluate(&[0.3, 1.7])?[0] - 1.0).abs() < 1e-15);
//! assert_eq!(c.evaluate(&[0.3]), Err(FuzzyError::InputSize { expected: 2, given: 1 }));
//! # Ok::<(), FuzzyError>(())
//! ```

use serde::{Deserialize, Serialize};

use super::basis::{ActiveBasis, BSplineBasis};
use super::{FuzzyError, TrainingSet};
use crate::persist::{self, Persist, PersistError};

/// The most rules a controller may have unless its builder says otherwise:
/// 2<sup>20</sup> = 1,048,576 (8 MiB of de Boor points per output).
pub const DEFAULT_MAX_RULES: usize = 1 << 20;

/// The most inputs a controller may have; the active terms of every input
/// are held on the stack during an evaluation.
pub const MAX_INPUTS: usize = 16;

/// The largest magnitude of a training target and of a de Boor point:
/// 10¹⁵⁰.
///
/// An output is a convex combination of de Boor points and an error the
/// difference of two such values, so with both bounded by 10¹⁵⁰ the squared
/// errors of training and [`FuzzyController::rms_error`] stay below 10³⁰¹,
/// far inside f64. Targets are checked where they enter
/// ([`TrainingSet::push`], [`FuzzyController::train_step`]), points where
/// they are set or loaded, and a training step or fit that would carry a
/// point past the limit is refused, so a trained controller always saves and
/// loads back.
pub const MAX_MAGNITUDE: f64 = 1e150;

/// Multi-input, multi-output B-spline fuzzy controller. See the
/// [module docs](self).
///
/// Saved and loaded with serde (a file: [`Persist::save`] /
/// [`Persist::load`], in the crate's envelope); a saved controller whose de Boor points do
/// not match its rules and outputs, or are not finite, is rejected on load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ControllerRepr", into = "ControllerRepr")]
pub struct FuzzyController {
    inputs: Vec<BSplineBasis>,
    outputs: usize,
    pub(super) strides: Vec<usize>,
    pub(super) points: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct ControllerRepr {
    inputs: Vec<BSplineBasis>,
    outputs: usize,
    de_boor_points: Vec<f64>,
}

impl TryFrom<ControllerRepr> for FuzzyController {
    type Error = FuzzyError;

    fn try_from(r: ControllerRepr) -> Result<Self, FuzzyError> {
        // The file's own length bounds what was allocated, so no rule limit
        // applies here; consistency is what matters.
        let mut c = FuzzyController::with_limit(r.inputs, r.outputs, usize::MAX, false)?;
        c.set_de_boor_points(&r.de_boor_points)?;
        Ok(c)
    }
}

impl From<FuzzyController> for ControllerRepr {
    fn from(c: FuzzyController) -> Self {
        ControllerRepr {
            inputs: c.inputs,
            outputs: c.outputs,
            de_boor_points: c.points,
        }
    }
}

/// Builder for [`FuzzyController`]: one [`BSplineBasis`] per input, in
/// order, and an optional rule limit.
#[derive(Debug, Clone)]
pub struct FuzzyControllerBuilder {
    inputs: Vec<BSplineBasis>,
    outputs: usize,
    max_rules: usize,
}

impl FuzzyControllerBuilder {
    /// Adds the next input with its linguistic terms.
    pub fn input(mut self, basis: BSplineBasis) -> Self {
        self.inputs.push(basis);
        self
    }

    /// Adds several inputs, in order.
    pub fn inputs(mut self, bases: impl IntoIterator<Item = BSplineBasis>) -> Self {
        self.inputs.extend(bases);
        self
    }

    /// The most rules allowed; default [`DEFAULT_MAX_RULES`].
    pub fn max_rules(mut self, limit: usize) -> Self {
        self.max_rules = limit;
        self
    }

    /// The controller, de Boor points all zero.
    ///
    /// # Errors
    /// [`FuzzyError::NoInputs`], [`FuzzyError::NoOutputs`],
    /// [`FuzzyError::TooManyInputs`] past [`MAX_INPUTS`], and
    /// [`FuzzyError::TooManyRules`] when the rules, or rules × outputs
    /// de Boor points, exceed the limit or `usize` — checked before
    /// anything is allocated.
    pub fn build(self) -> Result<FuzzyController, FuzzyError> {
        FuzzyController::with_limit(self.inputs, self.outputs, self.max_rules, true)
    }
}

/// The active terms of every input at one point.
pub(super) struct Activation {
    len: usize,
    bases: [ActiveBasis; MAX_INPUTS],
}

impl FuzzyController {
    /// A builder for a controller with `outputs` outputs.
    pub fn builder(outputs: usize) -> FuzzyControllerBuilder {
        FuzzyControllerBuilder {
            inputs: Vec::new(),
            outputs,
            max_rules: DEFAULT_MAX_RULES,
        }
    }

    /// A controller over `inputs` with `outputs` outputs and the default
    /// rule limit.
    ///
    /// # Errors
    /// As [`FuzzyControllerBuilder::build`].
    pub fn new(inputs: Vec<BSplineBasis>, outputs: usize) -> Result<Self, FuzzyError> {
        Self::builder(outputs).inputs(inputs).build()
    }

    fn with_limit(
        inputs: Vec<BSplineBasis>,
        outputs: usize,
        max_rules: usize,
        allocate: bool,
    ) -> Result<Self, FuzzyError> {
        if inputs.is_empty() {
            return Err(FuzzyError::NoInputs);
        }
        if outputs == 0 {
            return Err(FuzzyError::NoOutputs);
        }
        if inputs.len() > MAX_INPUTS {
            return Err(FuzzyError::TooManyInputs {
                given: inputs.len(),
                max: MAX_INPUTS,
            });
        }
        let rules = inputs
            .iter()
            .try_fold(1usize, |acc, b| acc.checked_mul(b.terms()));
        let too_many = |rules: Option<usize>| FuzzyError::TooManyRules {
            rules: rules.unwrap_or(usize::MAX),
            limit: max_rules,
        };
        let rules = match rules {
            Some(r) if r <= max_rules => r,
            other => return Err(too_many(other)),
        };
        let params = rules.checked_mul(outputs).ok_or(too_many(Some(rules)))?;
        let mut strides = vec![1usize; inputs.len()];
        for j in (0..inputs.len() - 1).rev() {
            strides[j] = strides[j + 1] * inputs[j + 1].terms();
        }
        Ok(Self {
            inputs,
            outputs,
            strides,
            points: if allocate {
                vec![0.0; params]
            } else {
                Vec::new()
            },
        })
    }

    /// Number of inputs d.
    pub fn input_count(&self) -> usize {
        self.inputs.len()
    }

    /// Number of outputs.
    pub fn output_count(&self) -> usize {
        self.outputs
    }

    /// The inputs' bases, in order.
    pub fn inputs(&self) -> &[BSplineBasis] {
        &self.inputs
    }

    /// Number of rules, Π n<sub>j</sub>.
    pub fn rule_count(&self) -> usize {
        self.strides[0] * self.inputs[0].terms()
    }

    /// Number of rules that fire at any one point, Π k<sub>j</sub>.
    pub fn active_rule_count(&self) -> usize {
        self.inputs.iter().map(BSplineBasis::order).product()
    }

    /// Bytes held by the de Boor points: rules × outputs × 8.
    pub fn memory_bytes(&self) -> usize {
        self.points.len() * std::mem::size_of::<f64>()
    }

    /// The de Boor points, rule-major: `points[rule * outputs + o]`.
    pub fn de_boor_points(&self) -> &[f64] {
        &self.points
    }

    /// Replaces all de Boor points (rule-major), for example with rules
    /// written by hand from expert knowledge.
    ///
    /// # Errors
    /// [`FuzzyError::Corrupt`] for the wrong length (no change made),
    /// [`FuzzyError::NotFinite`] for a NaN or infinite point,
    /// [`FuzzyError::OutOfRange`] for a point beyond [`MAX_MAGNITUDE`].
    pub fn set_de_boor_points(&mut self, points: &[f64]) -> Result<(), FuzzyError> {
        let expected = self.rule_count() * self.outputs;
        if points.len() != expected {
            return Err(FuzzyError::Corrupt {
                message: format!("{} de Boor points given, {expected} needed", points.len()),
            });
        }
        if !points.iter().all(|p| p.is_finite()) {
            return Err(FuzzyError::NotFinite {
                what: "de Boor point",
            });
        }
        if points.iter().any(|p| p.abs() > MAX_MAGNITUDE) {
            return Err(FuzzyError::OutOfRange {
                what: "de Boor point",
                max: MAX_MAGNITUDE,
            });
        }
        self.points.clear();
        self.points.extend_from_slice(points);
        Ok(())
    }

    /// The rule with the given term index for each input.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`] for the wrong number of indices,
    /// [`FuzzyError::Parameter`] for a term index past its basis.
    pub fn rule_index(&self, terms: &[usize]) -> Result<usize, FuzzyError> {
        self.check_inputs(terms.len())?;
        let mut rule = 0;
        for ((&t, b), s) in terms.iter().zip(&self.inputs).zip(&self.strides) {
            if t >= b.terms() {
                return Err(FuzzyError::Parameter {
                    name: "term index",
                    value: t as f64,
                    expected: "below the input's term count",
                });
            }
            rule += t * s;
        }
        Ok(rule)
    }

    fn check_inputs(&self, given: usize) -> Result<(), FuzzyError> {
        if given == self.inputs.len() {
            Ok(())
        } else {
            Err(FuzzyError::InputSize {
                expected: self.inputs.len(),
                given,
            })
        }
    }

    pub(super) fn check_set(&self, set: &TrainingSet) -> Result<(), FuzzyError> {
        self.check_inputs(set.input_count())?;
        if set.output_count() != self.outputs {
            return Err(FuzzyError::OutputSize {
                expected: self.outputs,
                given: set.output_count(),
            });
        }
        if set.is_empty() {
            return Err(FuzzyError::EmptyTrainingSet);
        }
        Ok(())
    }

    pub(super) fn activate(&self, x: &[f64]) -> Result<Activation, FuzzyError> {
        self.check_inputs(x.len())?;
        let mut bases = [ActiveBasis::default(); MAX_INPUTS];
        for ((slot, b), &xj) in bases.iter_mut().zip(&self.inputs).zip(x) {
            *slot = b.active(xj)?;
        }
        Ok(Activation {
            len: x.len(),
            bases,
        })
    }

    /// Calls `f(rule, weight)` for each of the Π k<sub>j</sub> active rules,
    /// weight = Π B<sub>j</sub>(x<sub>j</sub>). An odometer over the active
    /// terms keeps the prefix products, so each rule costs about one
    /// multiplication.
    pub(super) fn for_each_rule(&self, act: &Activation, f: impl FnMut(usize, f64)) {
        Self::visit_rules(&self.strides, act, f);
    }

    /// [`FuzzyController::for_each_rule`] borrowing only the strides, so
    /// that `f` may change the de Boor points.
    pub(super) fn visit_rules(strides: &[usize], act: &Activation, mut f: impl FnMut(usize, f64)) {
        let d = act.len;
        let bases = &act.bases[..d];
        let mut digit = [0usize; MAX_INPUTS];
        let mut weight = [1.0f64; MAX_INPUTS + 1];
        let mut index = [0usize; MAX_INPUTS + 1];
        let mut from = 0;
        loop {
            for j in from..d {
                let b = &bases[j];
                weight[j + 1] = weight[j] * b.values()[digit[j]];
                index[j + 1] = index[j] + (b.first() + digit[j]) * strides[j];
            }
            f(index[d], weight[d]);
            let mut j = d;
            loop {
                if j == 0 {
                    return;
                }
                j -= 1;
                digit[j] += 1;
                if digit[j] < bases[j].values().len() {
                    break;
                }
                digit[j] = 0;
            }
            from = j;
        }
    }

    /// The active rules at `x` and their firing strengths Π B<sub>j</sub>(x<sub>j</sub>),
    /// which sum to 1.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`], or [`FuzzyError::NotFinite`] for a NaN input.
    pub fn active_rules(&self, x: &[f64]) -> Result<Vec<(usize, f64)>, FuzzyError> {
        let act = self.activate(x)?;
        let mut rules = Vec::with_capacity(self.active_rule_count());
        self.for_each_rule(&act, |r, w| rules.push((r, w)));
        Ok(rules)
    }

    /// Writes the outputs at `x` into `out` without allocating.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`], [`FuzzyError::OutputSize`] for an `out` of
    /// the wrong length, [`FuzzyError::NotFinite`] for a NaN input.
    pub fn evaluate_into(&self, x: &[f64], out: &mut [f64]) -> Result<(), FuzzyError> {
        if out.len() != self.outputs {
            return Err(FuzzyError::OutputSize {
                expected: self.outputs,
                given: out.len(),
            });
        }
        let act = self.activate(x)?;
        self.accumulate(&act, out);
        Ok(())
    }

    pub(super) fn accumulate(&self, act: &Activation, out: &mut [f64]) {
        out.fill(0.0);
        let o = self.outputs;
        self.for_each_rule(act, |r, w| {
            for (y, c) in out.iter_mut().zip(&self.points[r * o..(r + 1) * o]) {
                *y += w * c;
            }
        });
    }

    /// The outputs at `x`.
    ///
    /// # Errors
    /// As [`FuzzyController::evaluate_into`].
    pub fn evaluate(&self, x: &[f64]) -> Result<Vec<f64>, FuzzyError> {
        let mut out = vec![0.0; self.outputs];
        self.evaluate_into(x, &mut out)?;
        Ok(out)
    }

    /// Root-mean-square error of each output over `set`.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`] / [`FuzzyError::OutputSize`] for a set of
    /// other sizes, [`FuzzyError::EmptyTrainingSet`].
    pub fn rms_per_output(&self, set: &TrainingSet) -> Result<Vec<f64>, FuzzyError> {
        self.check_set(set)?;
        let mut sq = vec![0.0; self.outputs];
        let mut y = vec![0.0; self.outputs];
        for (x, t) in set.iter() {
            self.accumulate(&self.activate(x)?, &mut y);
            for ((s, yo), to) in sq.iter_mut().zip(&y).zip(t) {
                *s += (yo - to) * (yo - to);
            }
        }
        Ok(sq.iter().map(|s| (s / set.len() as f64).sqrt()).collect())
    }

    /// Root-mean-square error over all outputs and samples of `set`.
    ///
    /// # Errors
    /// As [`FuzzyController::rms_per_output`].
    pub fn rms_error(&self, set: &TrainingSet) -> Result<f64, FuzzyError> {
        let per = self.rms_per_output(set)?;
        Ok((per.iter().map(|r| r * r).sum::<f64>() / per.len() as f64).sqrt())
    }

    /// The controller as bare JSON, without kind or version (a file is
    /// [`Persist::save`]'s, in the envelope).
    ///
    /// # Errors
    /// [`FuzzyError::Corrupt`] if serialisation fails (it does not for a
    /// valid controller).
    pub fn to_json(&self) -> Result<String, FuzzyError> {
        serde_json::to_string(self).map_err(|e| FuzzyError::Corrupt {
            message: e.to_string(),
        })
    }

    /// A controller from JSON written by [`FuzzyController::to_json`].
    ///
    /// # Errors
    /// [`FuzzyError::Corrupt`] for text that does not parse or describes an
    /// inconsistent controller.
    pub fn from_json(json: &str) -> Result<Self, FuzzyError> {
        serde_json::from_str(json).map_err(|e| FuzzyError::Corrupt {
            message: e.to_string(),
        })
    }
}

/// Saved as its serde form; de Boor points that do not match the rules
/// and outputs, or are not finite, are [`PersistError::Invalid`]. Version 0
/// is the bare JSON of [`FuzzyController::to_json`], which `save` wrote
/// before the envelope.
impl Persist for FuzzyController {
    const KIND: &'static str = "fuzzy-controller";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::basis::reference;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Sum over *all* rules of the product of full basis vectors.
    fn naive_evaluate(c: &FuzzyController, x: &[f64]) -> Vec<f64> {
        let full: Vec<Vec<f64>> = c
            .inputs
            .iter()
            .zip(x)
            .map(|(b, &xj)| reference::values(b, xj))
            .collect();
        let mut out = vec![0.0; c.outputs];
        for rule in 0..c.rule_count() {
            let mut w = 1.0;
            let mut rest = rule;
            for j in (0..c.inputs.len()).rev() {
                let n = c.inputs[j].terms();
                w *= full[j][rest % n];
                rest /= n;
            }
            for (o, y) in out.iter_mut().enumerate() {
                *y += w * c.points[rule * c.outputs + o];
            }
        }
        out
    }

    fn random_controller(seed: u64, dims: usize, outputs: usize) -> FuzzyController {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let inputs = (0..dims)
            .map(|_| {
                let k = rng.random_range(1..=4);
                let lo = rng.random_range(-3.0..3.0);
                BSplineBasis::with_order(
                    k,
                    lo,
                    lo + rng.random_range(0.1..5.0),
                    k + rng.random_range(0..3),
                )
                .unwrap()
            })
            .collect();
        let mut c = FuzzyController::new(inputs, outputs).unwrap();
        let pts: Vec<f64> = (0..c.points.len())
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        c.set_de_boor_points(&pts).unwrap();
        c
    }

    proptest! {
        #[test]
        fn evaluation_equals_the_sum_over_all_rules(seed in any::<u64>(), dims in 1usize..=4, outputs in 1usize..=3,
                                                   u in proptest::collection::vec(-0.2..1.2f64, 4)) {
            let c = random_controller(seed, dims, outputs);
            let x: Vec<f64> = c.inputs.iter().zip(&u).map(|(b, u)| {
                let (lo, hi) = b.interval();
                lo + u * (hi - lo)
            }).collect();
            let fast = c.evaluate(&x).unwrap();
            let naive = naive_evaluate(&c, &x);
            for (f, n) in fast.iter().zip(&naive) {
                prop_assert!((f - n).abs() <= 256.0 * f64::EPSILON * 2.0, "{fast:?} vs {naive:?}");
            }
            let rules = c.active_rules(&x).unwrap();
            prop_assert_eq!(rules.len(), c.active_rule_count());
            let total: f64 = rules.iter().map(|r| r.1).sum();
            prop_assert!((total - 1.0).abs() <= 64.0 * f64::EPSILON);
        }
    }

    #[test]
    fn rule_limit_is_enforced_before_allocation() {
        let b = BSplineBasis::new(0.0, 1.0, 10).unwrap();
        let err = FuzzyController::new(vec![b.clone(); 7], 6).unwrap_err();
        assert_eq!(
            err,
            FuzzyError::TooManyRules {
                rules: 10_000_000,
                limit: DEFAULT_MAX_RULES
            }
        );
        let err = FuzzyController::new(vec![b.clone(); 16], 1).unwrap_err();
        assert_eq!(
            err,
            FuzzyError::TooManyRules {
                rules: 10usize.pow(16),
                limit: DEFAULT_MAX_RULES
            }
        );
        let err = FuzzyController::builder(1)
            .inputs(vec![b.clone(); 3])
            .max_rules(999)
            .build()
            .unwrap_err();
        assert_eq!(
            err,
            FuzzyError::TooManyRules {
                rules: 1000,
                limit: 999
            }
        );
        let err = FuzzyController::new(vec![b.clone(); 17], 1).unwrap_err();
        assert_eq!(
            err,
            FuzzyError::TooManyInputs {
                given: 17,
                max: MAX_INPUTS
            }
        );
        let err = FuzzyController::builder(usize::MAX)
            .input(b.clone())
            .max_rules(usize::MAX)
            .build()
            .unwrap_err();
        assert!(matches!(err, FuzzyError::TooManyRules { rules: 10, .. }));
        assert_eq!(FuzzyController::new(vec![], 1), Err(FuzzyError::NoInputs));
        assert_eq!(
            FuzzyController::new(vec![b.clone()], 0),
            Err(FuzzyError::NoOutputs)
        );
        let c = FuzzyController::new(vec![b; 3], 6).unwrap();
        assert_eq!(
            (c.rule_count(), c.active_rule_count(), c.memory_bytes()),
            (1000, 27, 48_000)
        );
    }

    #[test]
    fn rule_index_is_row_major() {
        let c = random_controller(1, 3, 1);
        let n: Vec<usize> = c.inputs.iter().map(BSplineBasis::terms).collect();
        assert_eq!(c.rule_index(&[0, 0, 1]).unwrap(), 1);
        assert_eq!(c.rule_index(&[0, 1, 0]).unwrap(), n[2]);
        assert_eq!(c.rule_index(&[1, 0, 0]).unwrap(), n[1] * n[2]);
        assert!(matches!(
            c.rule_index(&[n[0], 0, 0]),
            Err(FuzzyError::Parameter { .. })
        ));
        assert!(matches!(
            c.rule_index(&[0, 0]),
            Err(FuzzyError::InputSize { .. })
        ));
    }

    #[test]
    fn bad_inputs_and_points_are_typed_errors() {
        let mut c = random_controller(2, 2, 2);
        assert_eq!(
            c.evaluate(&[0.0, f64::NAN]),
            Err(FuzzyError::NotFinite { what: "input" })
        );
        let mut out = [0.0; 3];
        assert_eq!(
            c.evaluate_into(&[0.0, 0.0], &mut out),
            Err(FuzzyError::OutputSize {
                expected: 2,
                given: 3
            })
        );
        let before = c.points.clone();
        assert!(matches!(
            c.set_de_boor_points(&[1.0]),
            Err(FuzzyError::Corrupt { .. })
        ));
        let mut nan = before.clone();
        nan[0] = f64::NAN;
        assert!(matches!(
            c.set_de_boor_points(&nan),
            Err(FuzzyError::NotFinite { .. })
        ));
        assert_eq!(c.points, before);
        let huge = c.evaluate(&[1e300, -1e300]).unwrap();
        assert!(huge.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn save_load_round_trip_and_corrupt_files() {
        let c = random_controller(3, 3, 2);
        let json = c.to_json().unwrap();
        assert_eq!(FuzzyController::from_json(&json).unwrap(), c);

        let mut file = Vec::new();
        c.save(&mut file).unwrap();
        assert_eq!(FuzzyController::load(file.as_slice()).unwrap(), c);
        assert!(matches!(
            FuzzyController::load(&file[..file.len() / 2]),
            Err(PersistError::Malformed(_))
        ));

        assert!(matches!(
            FuzzyController::from_json(&json[..json.len() / 2]),
            Err(FuzzyError::Corrupt { .. })
        ));
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["de_boor_points"].as_array_mut().unwrap().pop();
        assert!(matches!(
            FuzzyController::from_json(&v.to_string()),
            Err(FuzzyError::Corrupt { .. })
        ));
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["outputs"] = serde_json::json!(0);
        assert!(matches!(
            FuzzyController::from_json(&v.to_string()),
            Err(FuzzyError::Corrupt { .. })
        ));
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["inputs"][0]["terms"] = serde_json::json!(0);
        assert!(matches!(
            FuzzyController::from_json(&v.to_string()),
            Err(FuzzyError::Corrupt { .. })
        ));
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["de_boor_points"][0] = serde_json::Value::Null;
        assert!(matches!(
            FuzzyController::from_json(&v.to_string()),
            Err(FuzzyError::Corrupt { .. })
        ));
    }
}
