//! Angles reduced to one period about zero. An orientation code is
//! periodic (2π/n for a part with n-fold symmetry, π for a moment axis,
//! 2π for a joint), and differences of angles are compared modulo that
//! period everywhere in the crate; the two reductions differ only in
//! which end of the period holds the half-period itself.

/// `x` reduced into [−period/2, period/2).
pub(crate) fn wrap(x: f64, period: f64) -> f64 {
    (x + period / 2.0).rem_euclid(period) - period / 2.0
}

/// `x` reduced into (−period/2, period/2].
pub(crate) fn wrap_upper(x: f64, period: f64) -> f64 {
    let r = x.rem_euclid(period);
    if r > period / 2.0 { r - period } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    /// Naive reference: whole periods added or taken away one at a time.
    fn stepped(mut x: f64, period: f64, upper: bool) -> f64 {
        let half = period / 2.0;
        let above = |x: f64| if upper { x > half } else { x >= half };
        let below = |x: f64| if upper { x <= -half } else { x < -half };
        while above(x) {
            x -= period;
        }
        while below(x) {
            x += period;
        }
        x
    }

    proptest! {
        #[test]
        fn both_reductions_equal_the_stepped_reference(
            x in -40.0f64..40.0,
            period in prop::sample::select(vec![TAU, PI, PI / 2.0, TAU / 6.0]),
        ) {
            // rem_euclid rounds once; the stepped sum rounds per step.
            let tol = 64.0 * f64::EPSILON * 40.0;
            let (a, b) = (wrap(x, period), wrap_upper(x, period));
            prop_assert!((a - stepped(x, period, false)).abs() <= tol);
            prop_assert!((b - stepped(x, period, true)).abs() <= tol);
            prop_assert!((-period / 2.0..period / 2.0).contains(&a));
            prop_assert!(b > -period / 2.0 && b <= period / 2.0);
        }
    }

    #[test]
    fn the_half_period_goes_to_one_end_each() {
        assert_eq!(wrap(PI, TAU), -PI);
        assert_eq!(wrap_upper(PI, TAU), PI);
        assert_eq!(wrap(-PI, TAU), -PI);
        assert_eq!(wrap_upper(-PI, TAU), PI);
        assert!((wrap(PI / 4.0 + 0.1, PI / 2.0) - (-PI / 4.0 + 0.1)).abs() < 1e-15);
    }
}
