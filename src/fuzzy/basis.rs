//! Uniform B-spline basis functions: the linguistic terms of one input
//! variable (paper §7.1, Fig. 11; Zhang & Knoll, ref. 12).
//!
//! # Conventions
//!
//! * **Order** follows de Boor: order k = polynomial degree + 1. The paper's
//!   "third order splines" are therefore piecewise *quadratic*, and 3 is the
//!   default ([`DEFAULT_ORDER`]). Order 1 gives crisp (piecewise constant)
//!   terms, order 2 the familiar triangular terms.
//! * **Terms** are the basis functions, one per linguistic term. The paper
//!   uses "between 3 and 5 knot points" per variable; here the number of
//!   terms n is the parameter, and n ≥ k.
//! * **Knots** are clamped and equidistant: the interval [lo, hi] is cut
//!   into n − k + 1 equal spans, and lo and hi are repeated k times, so the
//!   knot vector has n + k entries (see [`BSplineBasis::knots`]). Clamping
//!   makes the basis a partition of unity on the whole interval and makes
//!   the outermost terms equal to 1 at the interval ends, so the end rules
//!   of a controller read as "the input is at its extreme". The knots stay
//!   fixed during learning, as in the paper (§7.2).
//! * **Outside the interval** an input is clamped to [lo, hi]: the
//!   controller holds its boundary output instead of extrapolating a
//!   polynomial, which is the safe choice for a motion command. ±∞ clamp
//!   like any other value; NaN is an error ([`FuzzyError::NotFinite`]).
//!   Derivatives are those at the clamped point (one-sided at the ends).
//! * At the interval's upper end the last span is taken as closed, which
//!   is SciPy's `BSpline` convention; inside, spans are half-open
//!   [t<sub>j</sub>, t<sub>j+1</sub>).
//!
//! * **Limits**: at most [`MAX_TERMS`] terms, and knots far enough apart
//!   to be distinct in f64 ([`MIN_RELATIVE_SPACING`], [`MIN_SPACING`]);
//!   both are checked by the constructor and on load, before anything is
//!   allocated.
//!
//! At any point exactly k functions can be non-zero; [`BSplineBasis::active`]
//! evaluates only those, with the triangular de Boor–Cox recursion
//! (Piegl & Tiller, *The NURBS Book*, algorithms A2.2 and A2.3).
//!
//! ```
//! use eyeinhand::fuzzy::BSplineBasis;
//!
//! // Five quadratic ("third order") terms over [-1, 1].
//! let basis = BSplineBasis::new(-1.0, 1.0, 5)?;
//! let active = basis.active(0.3)?;
//! assert_eq!(active.values().len(), 3); // only k = 3 terms fire
//! let sum: f64 = active.values().iter().sum();
//! assert!((sum - 1.0).abs() < 1e-15); // partition of unity
//!
//! // Outside the interval the input is clamped: the last term is fully true.
//! let far = basis.values(7.0)?;
//! assert_eq!(far, vec![0.0, 0.0, 0.0, 0.0, 1.0]);
//! assert!(basis.active(f64::NAN).is_err());
//! # Ok::<(), eyeinhand::fuzzy::FuzzyError>(())
//! ```

use serde::{Deserialize, Serialize};

use super::FuzzyError;

/// The default order, de Boor's convention: 3 = quadratic (the paper's
/// "third order splines").
pub const DEFAULT_ORDER: usize = 3;

/// The largest order supported (degree 7); the active values live on the
/// stack in arrays of this length.
pub const MAX_ORDER: usize = 8;

/// The most terms one basis may have: 2¹⁶.
///
/// It bounds what [`BSplineBasis::values`] and [`BSplineBasis::knots`]
/// allocate and keeps every knot index sum far from overflow; a controller
/// input has a handful of terms (the paper uses 3 to 5), and even one input
/// of this many would exceed [`DEFAULT_MAX_RULES`](super::DEFAULT_MAX_RULES)
/// with a second input of 16 terms.
pub const MAX_TERMS: usize = 1 << 16;

/// The narrowest knot spacing relative to the interval's magnitude: the
/// spacing h = (hi − lo)/(terms − order + 1) must be at least
/// `MIN_RELATIVE_SPACING · max(|lo|, |hi|)`.
///
/// Knots closer than that are barely distinct in f64 (an interval such as
/// [1, 1 + ε] has them coincide), and the de Boor–Cox recursion then
/// divides by zero or by rounding noise.
pub const MIN_RELATIVE_SPACING: f64 = 1e-9;

/// The narrowest knot spacing at all: 10⁻¹⁰⁰. Derivatives scale with 1/h
/// (and a squared derivative with 1/h²), which must stay finite.
pub const MIN_SPACING: f64 = 1e-100;

/// The `order` non-zero basis functions (or their derivatives) at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActiveBasis {
    first: usize,
    len: usize,
    values: [f64; MAX_ORDER],
}

impl ActiveBasis {
    /// Index of the first active term; the values belong to terms
    /// `first()..first() + values().len()`.
    pub fn first(&self) -> usize {
        self.first
    }

    /// The values of the active terms, `order` of them.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// `(term index, value)` of each active term.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.values()
            .iter()
            .enumerate()
            .map(|(j, &v)| (self.first + j, v))
    }
}

/// Uniform clamped B-spline basis of order k with n terms over [lo, hi].
///
/// See the [module docs](self) for the conventions. Saved and loaded with
/// serde as `{order, terms, lo, hi}`; a saved basis that violates the
/// constructor's checks is rejected on load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BasisRepr", into = "BasisRepr")]
pub struct BSplineBasis {
    order: usize,
    terms: usize,
    lo: f64,
    hi: f64,
    spans: usize,
    inv_spacing: f64,
}

#[derive(Serialize, Deserialize)]
struct BasisRepr {
    order: usize,
    terms: usize,
    lo: f64,
    hi: f64,
}

impl TryFrom<BasisRepr> for BSplineBasis {
    type Error = FuzzyError;

    fn try_from(r: BasisRepr) -> Result<Self, FuzzyError> {
        BSplineBasis::with_order(r.order, r.lo, r.hi, r.terms)
    }
}

impl From<BSplineBasis> for BasisRepr {
    fn from(b: BSplineBasis) -> Self {
        BasisRepr {
            order: b.order,
            terms: b.terms,
            lo: b.lo,
            hi: b.hi,
        }
    }
}

impl BSplineBasis {
    /// `terms` quadratic terms (order [`DEFAULT_ORDER`]) over [lo, hi].
    ///
    /// # Errors
    /// As [`BSplineBasis::with_order`].
    pub fn new(lo: f64, hi: f64, terms: usize) -> Result<Self, FuzzyError> {
        Self::with_order(DEFAULT_ORDER, lo, hi, terms)
    }

    /// `terms` terms of order `order` over [lo, hi].
    ///
    /// # Errors
    /// [`FuzzyError::Order`] unless 1 ≤ order ≤ [`MAX_ORDER`];
    /// [`FuzzyError::TooFewTerms`] if terms < order;
    /// [`FuzzyError::TooManyTerms`] past [`MAX_TERMS`];
    /// [`FuzzyError::Interval`] unless lo and hi are finite with lo < hi
    /// (and hi − lo is finite), and the knot spacing is at least
    /// [`MIN_SPACING`] and [`MIN_RELATIVE_SPACING`] · max(|lo|, |hi|).
    pub fn with_order(order: usize, lo: f64, hi: f64, terms: usize) -> Result<Self, FuzzyError> {
        if order == 0 || order > MAX_ORDER {
            return Err(FuzzyError::Order {
                order,
                max: MAX_ORDER,
            });
        }
        if terms < order {
            return Err(FuzzyError::TooFewTerms { terms, order });
        }
        if terms > MAX_TERMS {
            return Err(FuzzyError::TooManyTerms {
                terms,
                max: MAX_TERMS,
            });
        }
        // `!(lo < hi)` also catches NaN.
        if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && lo < hi) {
            return Err(FuzzyError::Interval { lo, hi });
        }
        let spans = terms - order + 1;
        let spacing = (hi - lo) / spans as f64;
        if !(spacing >= MIN_SPACING && spacing >= MIN_RELATIVE_SPACING * lo.abs().max(hi.abs())) {
            return Err(FuzzyError::Interval { lo, hi });
        }
        Ok(Self {
            order,
            terms,
            lo,
            hi,
            spans,
            inv_spacing: spans as f64 / (hi - lo),
        })
    }

    /// The order k (degree + 1).
    pub fn order(&self) -> usize {
        self.order
    }

    /// The number of terms (basis functions) n.
    pub fn terms(&self) -> usize {
        self.terms
    }

    /// The input interval `(lo, hi)`.
    pub fn interval(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }

    /// The knot `t_j`, `j` in `0..terms + order`.
    fn knot(&self, j: usize) -> f64 {
        let inner = j.saturating_sub(self.order - 1).min(self.spans);
        if inner == self.spans {
            // Exactly `hi`, not `lo + spans * h` with its rounding error.
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * (inner as f64 / self.spans as f64)
        }
    }

    /// The full clamped knot vector, `terms + order` values: lo repeated
    /// `order` times, the interior knots, hi repeated `order` times.
    pub fn knots(&self) -> Vec<f64> {
        (0..self.terms + self.order).map(|j| self.knot(j)).collect()
    }

    /// `x` clamped to the interval.
    ///
    /// # Errors
    /// [`FuzzyError::NotFinite`] if `x` is NaN.
    pub fn clamp(&self, x: f64) -> Result<f64, FuzzyError> {
        if x.is_nan() {
            return Err(FuzzyError::NotFinite { what: "input" });
        }
        Ok(x.clamp(self.lo, self.hi))
    }

    /// The span of clamped `x`: index of the first active term.
    fn span(&self, x: f64) -> usize {
        // `as usize` saturates, and `min` closes the last span at `hi`.
        let s = ((x - self.lo) * self.inv_spacing).floor() as usize;
        let s = s.min(self.spans - 1);
        // Rounding in the product can land one span off near a knot; the
        // knots themselves decide.
        if s > 0 && x < self.knot(s + self.order - 1) {
            s - 1
        } else if s + 1 < self.spans && x >= self.knot(s + self.order) {
            s + 1
        } else {
            s
        }
    }

    /// The de Boor–Cox triangle at clamped `x` in span `first`: fills
    /// `n[..order]` with the order-k values, and `lower[..order - 1]` with
    /// the order-(k−1) values when asked for.
    fn triangle(
        &self,
        x: f64,
        first: usize,
        n: &mut [f64; MAX_ORDER],
        mut lower: Option<&mut [f64; MAX_ORDER]>,
    ) {
        let mu = first + self.order - 1;
        let mut left = [0.0; MAX_ORDER];
        let mut right = [0.0; MAX_ORDER];
        n[0] = 1.0;
        for j in 1..self.order {
            if j == self.order - 1
                && let Some(low) = lower.as_deref_mut()
            {
                *low = *n;
            }
            left[j] = x - self.knot(mu + 1 - j);
            right[j] = self.knot(mu + j) - x;
            let mut saved = 0.0;
            for r in 0..j {
                let temp = n[r] / (right[r + 1] + left[j - r]);
                n[r] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            n[j] = saved;
        }
    }

    /// The `order` non-zero terms at `x` (clamped to the interval).
    ///
    /// # Errors
    /// [`FuzzyError::NotFinite`] if `x` is NaN.
    pub fn active(&self, x: f64) -> Result<ActiveBasis, FuzzyError> {
        let x = self.clamp(x)?;
        let first = self.span(x);
        let mut values = [0.0; MAX_ORDER];
        self.triangle(x, first, &mut values, None);
        Ok(ActiveBasis {
            first,
            len: self.order,
            values,
        })
    }

    /// The non-zero terms at `x` and their first derivatives d/dx (per
    /// metre or radian of input), both at the clamped point. Order 1 has
    /// derivative zero.
    ///
    /// # Errors
    /// [`FuzzyError::NotFinite`] if `x` is NaN.
    pub fn active_with_derivatives(
        &self,
        x: f64,
    ) -> Result<(ActiveBasis, ActiveBasis), FuzzyError> {
        let x = self.clamp(x)?;
        let first = self.span(x);
        let mut values = [0.0; MAX_ORDER];
        let mut lower = [0.0; MAX_ORDER];
        self.triangle(x, first, &mut values, Some(&mut lower));
        let mut derivs = [0.0; MAX_ORDER];
        let p = self.order - 1;
        if p > 0 {
            // N'_{i,p} = p/(t_{i+p} − t_i) N_{i,p−1} − p/(t_{i+p+1} − t_{i+1}) N_{i+1,p−1},
            // i = first + r; `lower[r]` holds N_{first+1+r, p−1}. The
            // denominators are positive on a non-empty span.
            let pf = p as f64;
            for (r, d) in derivs.iter_mut().enumerate().take(self.order) {
                let i = first + r;
                let mut v = 0.0;
                if r >= 1 {
                    v += pf / (self.knot(i + p) - self.knot(i)) * lower[r - 1];
                }
                if r < p {
                    v -= pf / (self.knot(i + p + 1) - self.knot(i + 1)) * lower[r];
                }
                *d = v;
            }
        }
        let wrap = |values| ActiveBasis {
            first,
            len: self.order,
            values,
        };
        Ok((wrap(values), wrap(derivs)))
    }

    /// All `terms` values at `x` (clamped), zeros included.
    ///
    /// # Errors
    /// [`FuzzyError::NotFinite`] if `x` is NaN.
    pub fn values(&self, x: f64) -> Result<Vec<f64>, FuzzyError> {
        let mut all = vec![0.0; self.terms];
        for (i, v) in self.active(x)?.iter() {
            all[i] = v;
        }
        Ok(all)
    }
}

#[cfg(test)]
pub(crate) mod reference {
    //! The textbook recursive definition over the whole knot vector, as the
    //! naive reference for the fast paths.

    use super::BSplineBasis;

    fn cox_de_boor(t: &[f64], i: usize, k: usize, x: f64, last: usize) -> f64 {
        if k == 1 {
            // Half-open spans, except that the last non-empty span is
            // closed at the upper end (SciPy's convention).
            let inside = t[i] <= x && x < t[i + 1];
            let at_end = i == last && x == t[i + 1];
            return if inside || at_end { 1.0 } else { 0.0 };
        }
        let mut v = 0.0;
        let d1 = t[i + k - 1] - t[i];
        if d1 > 0.0 {
            v += (x - t[i]) / d1 * cox_de_boor(t, i, k - 1, x, last);
        }
        let d2 = t[i + k] - t[i + 1];
        if d2 > 0.0 {
            v += (t[i + k] - x) / d2 * cox_de_boor(t, i + 1, k - 1, x, last);
        }
        v
    }

    /// All basis values at `x` (clamped) by the recursive definition.
    pub(crate) fn values(basis: &BSplineBasis, x: f64) -> Vec<f64> {
        let x = x.clamp(basis.lo, basis.hi);
        let t = basis.knots();
        let last = basis.terms - 1;
        (0..basis.terms)
            .map(|i| cox_de_boor(&t, i, basis.order, x, last))
            .collect()
    }

    /// All first derivatives at `x` by central differences of the
    /// recursive definition, away from knots.
    pub(crate) fn derivatives(basis: &BSplineBasis, x: f64, h: f64) -> Vec<f64> {
        let up = values(basis, x + h);
        let down = values(basis, x - h);
        up.iter()
            .zip(&down)
            .map(|(u, d)| (u - d) / (2.0 * h))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn rejects_bad_configurations() {
        assert_eq!(
            BSplineBasis::with_order(0, 0.0, 1.0, 3),
            Err(FuzzyError::Order {
                order: 0,
                max: MAX_ORDER
            })
        );
        assert_eq!(
            BSplineBasis::with_order(MAX_ORDER + 1, 0.0, 1.0, 20),
            Err(FuzzyError::Order {
                order: MAX_ORDER + 1,
                max: MAX_ORDER
            })
        );
        assert_eq!(
            BSplineBasis::new(0.0, 1.0, 2),
            Err(FuzzyError::TooFewTerms { terms: 2, order: 3 })
        );
        assert!(matches!(
            BSplineBasis::new(1.0, 1.0, 3),
            Err(FuzzyError::Interval { .. })
        ));
        assert!(matches!(
            BSplineBasis::new(2.0, 1.0, 3),
            Err(FuzzyError::Interval { .. })
        ));
        assert!(matches!(
            BSplineBasis::new(f64::NAN, 1.0, 3),
            Err(FuzzyError::Interval { .. })
        ));
        assert!(matches!(
            BSplineBasis::new(0.0, f64::INFINITY, 3),
            Err(FuzzyError::Interval { .. })
        ));
        assert!(matches!(
            BSplineBasis::new(-f64::MAX, f64::MAX, 3),
            Err(FuzzyError::Interval { .. })
        ));
    }

    #[test]
    fn nan_is_an_error_and_infinities_clamp() {
        let b = BSplineBasis::new(-2.0, 3.0, 4).unwrap();
        assert_eq!(
            b.active(f64::NAN),
            Err(FuzzyError::NotFinite { what: "input" })
        );
        assert!(b.active_with_derivatives(f64::NAN).is_err());
        assert_eq!(
            b.values(f64::NEG_INFINITY).unwrap(),
            vec![1.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(b.values(f64::INFINITY).unwrap(), vec![0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn knot_vector_is_clamped_and_equidistant() {
        let b = BSplineBasis::with_order(3, 0.0, 3.0, 5).unwrap();
        assert_eq!(b.knots(), vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0]);
        let b = BSplineBasis::with_order(1, 0.0, 1.0, 2).unwrap();
        assert_eq!(b.knots(), vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn serde_round_trip_and_corrupt_basis() {
        let b = BSplineBasis::with_order(4, -0.5, 2.0, 6).unwrap();
        let s = serde_json::to_string(&b).unwrap();
        assert_eq!(serde_json::from_str::<BSplineBasis>(&s).unwrap(), b);
        let bad = r#"{"order":3,"terms":2,"lo":0.0,"hi":1.0}"#;
        assert!(serde_json::from_str::<BSplineBasis>(bad).is_err());
    }

    fn basis_strategy() -> impl Strategy<Value = BSplineBasis> {
        (1..=MAX_ORDER, 0usize..6, -10.0..10.0f64, 0.01..20.0f64).prop_map(
            |(k, extra, lo, width)| BSplineBasis::with_order(k, lo, lo + width, k + extra).unwrap(),
        )
    }

    proptest! {
        #[test]
        fn active_values_equal_the_recursive_definition(b in basis_strategy(), u in -0.2..1.2f64) {
            let (lo, hi) = b.interval();
            let x = lo + u * (hi - lo);
            let fast = b.values(x).unwrap();
            let naive = reference::values(&b, x);
            for (f, n) in fast.iter().zip(&naive) {
                prop_assert!((f - n).abs() <= 64.0 * f64::EPSILON, "{fast:?} vs {naive:?}");
            }
            let sum: f64 = fast.iter().sum();
            prop_assert!((sum - 1.0).abs() <= 16.0 * f64::EPSILON);
            prop_assert!(fast.iter().all(|&v| v >= 0.0));
        }

        #[test]
        fn exact_knots_give_the_recursive_definition(b in basis_strategy(), j in 0usize..20) {
            let t = b.knots();
            let x = t[j % t.len()];
            let fast = b.values(x).unwrap();
            let naive = reference::values(&b, x);
            for (f, n) in fast.iter().zip(&naive) {
                prop_assert!((f - n).abs() <= 64.0 * f64::EPSILON, "x={x}: {fast:?} vs {naive:?}");
            }
        }

        #[test]
        fn derivatives_match_differences(b in basis_strategy(), u in 0.0..1.0f64) {
            let (lo, hi) = b.interval();
            let x = lo + u * (hi - lo);
            // Central differences are valid only away from knots, where
            // low orders have kinks.
            let h = (hi - lo) * 1e-6;
            let t = b.knots();
            prop_assume!(t.iter().all(|k| (k - x).abs() > 4.0 * h));
            let (vals, ders) = b.active_with_derivatives(x).unwrap();
            prop_assert_eq!(vals, b.active(x).unwrap());
            let mut fast = vec![0.0; b.terms()];
            for (i, d) in ders.iter() {
                fast[i] = d;
            }
            let naive = reference::derivatives(&b, x, h);
            let scale = b.terms() as f64 / (hi - lo) * (b.order() as f64);
            for (f, n) in fast.iter().zip(&naive) {
                prop_assert!((f - n).abs() <= 1e-5 * scale.max(1.0), "{fast:?} vs {naive:?}");
            }
            let dsum: f64 = fast.iter().sum();
            prop_assert!(dsum.abs() <= 1e3 * f64::EPSILON * scale.max(1.0));
        }
    }
}
