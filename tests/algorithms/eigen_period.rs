//! `period_count` (paper Fig. 7) on synthetic atan2 graphs.

use eyeinhand::eigen::{KeyFigures, MonotonousDirection, period_count};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};

fn wrap(a: f64) -> f64 {
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r == -PI { PI } else { r }
}

/// The atan2 graph of `n` views over one turn of a pair with `periods`
/// periods: steps jittered by ±`jitter` of their mean, values disturbed by
/// ±`noise` of the smallest step, in the direction `sign`.
fn graph(
    periods: u32,
    n: usize,
    phase: f64,
    sign: f64,
    jitter: f64,
    noise: f64,
    seed: u64,
) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let raw: Vec<f64> = (0..n)
        .map(|_| 1.0 + rng.random_range(-jitter..=jitter))
        .collect();
    let total: f64 = raw.iter().sum();
    let steps: Vec<f64> = raw
        .iter()
        .map(|s| s / total * TAU * f64::from(periods))
        .collect();
    let smallest = steps.iter().copied().fold(f64::INFINITY, f64::min);
    let mut unwrapped = phase;
    let mut out = Vec::with_capacity(n);
    for step in &steps {
        let disturbance = noise * smallest * rng.random_range(-0.5..=0.5);
        out.push(wrap(sign * unwrapped + disturbance));
        unwrapped += step;
    }
    out
}

/// Fig. 7 exactly as printed, as the naive reference.
fn literal_fig7(array: &[f64]) -> Option<u32> {
    let up = array.windows(2).filter(|w| w[1] > w[0]).count();
    let down = array.windows(2).filter(|w| w[1] < w[0]).count();
    if up == down {
        return None;
    }
    let increasing = up > down;
    let (mut z, mut s, mut t) = (0i64, 0i64, 0i64);
    let a1 = array[0];
    for w in array.windows(2) {
        let (l, r) = (w[0], w[1]);
        if increasing {
            if l > r {
                s += 1
            }
            if l < 0.0 && r > 0.0 {
                z += 1
            }
            if l < a1 && r > a1 {
                t += 1
            }
        } else {
            if l < r {
                s += 1
            }
            if l > 0.0 && r < 0.0 {
                z += 1
            }
            if l > a1 && r < a1 {
                t += 1
            }
        }
    }
    let figures = [z, s, t];
    let spread = figures.iter().max().unwrap() - figures.iter().min().unwrap();
    if spread > 1 {
        None
    } else if z != s {
        Some(z.max(s) as u32)
    } else {
        Some((t + 1) as u32)
    }
}

#[test]
fn periods_1_2_3_5_with_noise_and_jitter() {
    for periods in [1, 2, 3, 5] {
        for (seed, &sign) in [1.0, -1.0, 1.0, -1.0].iter().enumerate() {
            let phase = 0.3 + seed as f64;
            let g = graph(periods, 72, phase, sign, 0.3, 0.4, seed as u64);
            assert_eq!(
                period_count(&g),
                Some(periods),
                "{periods} periods, sign {sign}"
            );
            let f = KeyFigures::of(&g).unwrap();
            let want = if sign > 0.0 {
                MonotonousDirection::Increasing
            } else {
                MonotonousDirection::Decreasing
            };
            assert_eq!(f.direction, want);
        }
    }
}

#[test]
fn random_sequences_have_no_circular_structure() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..200 {
        let n = rng.random_range(36..=144);
        let g: Vec<f64> = (0..n).map(|_| rng.random_range(-PI..PI)).collect();
        assert_eq!(period_count(&g), None, "{g:?}");
    }
}

#[test]
fn regression_start_passage_inside_a_spring_is_counted() {
    // The first value sits just below π; every turn's passage of it falls
    // into the same step as the spring. Fig. 7's literal test misses them.
    let n = 72;
    let step = TAU * 2.0 / n as f64;
    let g: Vec<f64> = (0..n)
        .map(|i| wrap(PI - 0.3 * step + step * i as f64))
        .collect();
    assert_eq!(literal_fig7(&g), None);
    assert_eq!(period_count(&g), Some(2));
}

proptest! {
    #[test]
    fn period_over_length_and_phase(
        periods in prop::sample::select(vec![1u32, 2, 3, 4, 5, 7]),
        extra in 0usize..200,
        phase in -PI..PI,
        decreasing in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let n = 12 * periods as usize + extra;
        let sign = if decreasing { -1.0 } else { 1.0 };
        let g = graph(periods, n, phase, sign, 0.25, 0.3, seed);
        prop_assert_eq!(period_count(&g), Some(periods));
    }

    #[test]
    fn equals_literal_fig7_away_from_the_wrap(
        periods in 1u32..6,
        n in 40usize..200,
        phase in -2.5f64..2.5,
        decreasing in any::<bool>(),
        seed in any::<u64>(),
    ) {
        // Start values more than a step away from ±π: no start passage can
        // fall into a spring, and the two readings of Fig. 7 agree.
        let sign = if decreasing { -1.0 } else { 1.0 };
        let g = graph(periods, n, phase, sign, 0.2, 0.2, seed);
        prop_assume!(PI - g[0].abs() > 1.5 * TAU * f64::from(periods) / n as f64);
        prop_assert_eq!(period_count(&g), literal_fig7(&g));
    }

    #[test]
    fn any_input_gives_no_count_or_one_its_passages_can_hold(
        g in prop::collection::vec(-10.0f64..10.0, 0..50),
    ) {
        // Each passage or spring lies between two neighbours, so a graph of
        // n values holds at most n periods (t + 1 start passages).
        if let Some(periods) = period_count(&g) {
            prop_assert!(periods >= 1 && periods as usize <= g.len(), "{periods} of {}", g.len());
        }
    }
}

#[test]
fn regression_exact_repeats_of_a_symmetric_part_are_passages() {
    // A 4-fold symmetric part repeats its 18 views exactly: each turn lands
    // on the first value itself, which Fig. 7's strict test never counts.
    let base: Vec<f64> = (0..18)
        .map(|i| wrap(-1.5 + TAU * i as f64 / 18.0))
        .collect();
    let g: Vec<f64> = (0..72).map(|i| base[i % 18]).collect();
    assert_eq!(literal_fig7(&g), None);
    assert_eq!(period_count(&g), Some(4));
}
