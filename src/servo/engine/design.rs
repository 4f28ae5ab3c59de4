//! Space-filling perturbation designs around the goal: the teaching poses
//! of the supervised servo (x, y, θ, z) and of the six-DOF cascade.
//!
//! A Halton sequence in the first prime bases fills the box far more evenly
//! than random draws of the same count, so a few dozen perturbations cover
//! the taught range (the paper's "between ten and one hundred" images); a
//! Cranley–Patterson shift drawn from the seed makes each seed its own
//! design, and the same seed the same one.

/// The first prime bases, one per dimension.
const BASES: [u64; 8] = [2, 3, 5, 7, 11, 13, 17, 19];

/// The i-th point of the Halton sequence in base `b`, in [0, 1).
fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// `n` points of a `D`-dimensional Halton design in [−1, 1]^D (D ≤ 8),
/// Cranley–Patterson shifted by SplitMix64 draws from `seed ^ salt`: the
/// salt keeps two designers' sequences apart for the same seed.
pub(crate) fn halton<const D: usize>(n: usize, seed: u64, salt: u64) -> Vec<[f64; D]> {
    const { assert!(D <= BASES.len()) };
    let mut state = seed ^ salt;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    let shift: [f64; D] = std::array::from_fn(|_| next());
    (1..=n as u64)
        .map(|i| {
            std::array::from_fn(|k| 2.0 * (radical_inverse(i, BASES[k]) + shift[k]).fract() - 1.0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radical_inverses_are_the_digit_reversals() {
        assert_eq!(radical_inverse(1, 2), 0.5);
        assert_eq!(radical_inverse(6, 2), 0.375);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
    }

    #[test]
    fn designs_fill_the_box_and_follow_the_seed() {
        let d = halton::<4>(64, 3, 1);
        assert_eq!(d, halton::<4>(64, 3, 1));
        assert_ne!(d, halton::<4>(64, 4, 1));
        assert_ne!(d, halton::<4>(64, 3, 2));
        for k in 0..4 {
            assert!(d.iter().all(|p| p[k].abs() <= 1.0));
            // Every quarter of each axis holds about a quarter of the points.
            for q in 0..4 {
                let lo = -1.0 + 0.5 * q as f64;
                let inside = d.iter().filter(|p| (lo..lo + 0.5).contains(&p[k])).count();
                assert!(
                    (12..=20).contains(&inside),
                    "axis {k}, quarter {q}: {inside}"
                );
            }
        }
    }
}
