//! The l leading eigenpairs of the Gram matrix through its tridiagonal
//! form, as LAPACK's `dsyevx` finds a few of them: Householder reduction
//! to a tridiagonal T = Qᵀ G Q (Golub & Van Loan, *Matrix Computations*,
//! §8.3.1), the l largest eigenvalues of T by bisection on Sturm counts
//! (`dstebz`), their eigenvectors by inverse iteration (`dstein`), and
//! back through Q.
//!
//! The reduction costs about 4k³/3 flops, bisection and inverse iteration
//! O(k·l) a step, and the back-transformation 2k²l: no eigenvector of T is
//! formed that is not kept, and the cost does not depend on the spectrum
//! (subspace iteration needs one that falls off fast, which random or
//! noisy samples do not have). Each result is accepted only when every
//! kept pair's residual ‖G u − λ u‖ is at rounding level relative to the
//! largest eigenvalue; otherwise the caller takes the full decomposition.
//! Every step runs in a fixed order from fixed start vectors, so a Gram
//! matrix always gives the same result.

use nalgebra::DMatrix;

/// A pair is accepted when its residual is below this times the largest
/// eigenvalue (rounding in G·u is about √k·ε of it).
const RESIDUAL: f64 = 1e-12;

/// Inverse-iteration solves per eigenvector: each shrinks the share of
/// every other eigenvector by the bisection's error (a few ε‖T‖) over that
/// eigenvector's distance from λ, so a gap of 10⁻⁶‖T‖ is passed at 10⁻⁹ a
/// solve; closer eigenvalues form a cluster (below), and the residual
/// check catches what is left.
const SOLVES: usize = 3;

/// Eigenvalues closer than this times ‖T‖₁ count as one cluster, whose
/// vectors are orthogonalised against each other (`dstein`'s threshold).
const CLUSTER: f64 = 1e-3;

/// Whether k samples are enough for this route: below 4(2l + 8) the full
/// decomposition costs about as much, and the caller takes it.
fn worth_it(k: usize, l: usize) -> bool {
    k >= 4 * (2 * l + 8)
}

/// The l largest eigenvalues of the symmetric positive semi-definite `g`,
/// in decreasing order, and their unit eigenvectors as the columns of a
/// k×l matrix; `None` for a small matrix (k < 4(2l + 8)) or where a
/// residual is not at rounding level.
pub(crate) fn leading_eigenpairs(g: &DMatrix<f64>, l: usize) -> Option<(Vec<f64>, DMatrix<f64>)> {
    let k = g.nrows();
    if l == 0 || !worth_it(k, l) {
        return None;
    }
    let reduced = Tridiagonal::new(g);
    let norm = reduced.one_norm();
    let values = reduced.largest(l, norm);
    // Row-major k×l: each reflector is applied to all l vectors at once.
    let mut rows = vec![0.0; k * l];
    let mut found: Vec<Vec<f64>> = Vec::with_capacity(l);
    for (c, &value) in values.iter().enumerate() {
        // The vectors of the eigenvalues above this one and within the
        // cluster threshold of their neighbours.
        let cluster = (0..c)
            .rev()
            .take_while(|&d| values[d] - values[d + 1] <= CLUSTER * norm)
            .last()
            .unwrap_or(c);
        let y = reduced.eigenvector(value, norm, c as u64, &found[cluster..])?;
        for (row, &yi) in rows.chunks_exact_mut(l).zip(&y) {
            row[c] = yi;
        }
        found.push(y);
    }
    reduced.back_transform(&mut rows, l);
    let vectors = DMatrix::from_fn(k, l, |i, c| rows[i * l + c]);
    let largest = values[0].abs();
    let gu = g * &vectors;
    let converged = (0..l).all(|c| {
        let residual = (gu.column(c) - vectors.column(c) * values[c]).norm();
        residual <= RESIDUAL * largest
    });
    converged.then_some((values, vectors))
}

/// T = Qᵀ G Q with Q = H₀ H₁ ⋯ H_{k−3}, each `Hᵢ = I − τᵢ vᵢ vᵢᵀ` acting on
/// the entries after i.
struct Tridiagonal {
    diagonal: Vec<f64>,
    /// `off[i]` = T[i + 1, i].
    off: Vec<f64>,
    /// The reflectors' vectors, `reflectors[i]` of length k − i − 1 with a
    /// leading 1, and their factors τ.
    reflectors: Vec<(f64, Vec<f64>)>,
}

impl Tridiagonal {
    fn new(g: &DMatrix<f64>) -> Self {
        let k = g.nrows();
        // Row-major copy: row r of the trailing block is contiguous, and by
        // symmetry it is also column r.
        let mut a: Vec<f64> = (0..k * k).map(|i| g[(i / k, i % k)]).collect();
        let mut diagonal = Vec::with_capacity(k);
        let mut off = Vec::with_capacity(k - 1);
        let mut reflectors = Vec::with_capacity(k.saturating_sub(2));
        let mut p = vec![0.0; k];
        for i in 0..k - 2 {
            diagonal.push(a[i * k + i]);
            let n = k - i - 1;
            let mut v: Vec<f64> = (0..n).map(|r| a[(i + 1 + r) * k + i]).collect();
            let alpha = v[0];
            let tail: f64 = v[1..].iter().map(|x| x * x).sum();
            if tail == 0.0 {
                off.push(alpha);
                v.iter_mut().skip(1).for_each(|x| *x = 0.0);
                v[0] = 1.0;
                reflectors.push((0.0, v));
                continue;
            }
            let beta = -alpha.signum() * (alpha * alpha + tail).sqrt();
            let tau = (beta - alpha) / beta;
            let scale = 1.0 / (alpha - beta);
            v[0] = 1.0;
            v[1..].iter_mut().for_each(|x| *x *= scale);
            off.push(beta);
            // p = τ A₂₂ v, as a sum of A₂₂'s rows (= columns) so that it
            // vectorises without reordering any sum.
            let p = &mut p[..n];
            p.fill(0.0);
            for (s, &vs) in v.iter().enumerate() {
                let row = &a[(i + 1 + s) * k + i + 1..(i + 2 + s) * k];
                for (pr, &ars) in p.iter_mut().zip(row) {
                    *pr += ars * vs;
                }
            }
            p.iter_mut().for_each(|x| *x *= tau);
            let pv: f64 = p.iter().zip(&v).map(|(x, y)| x * y).sum();
            let half = 0.5 * tau * pv;
            // w = p − (τ/2)(pᵀv) v, in p.
            for (pr, &vr) in p.iter_mut().zip(&v) {
                *pr -= half * vr;
            }
            // A₂₂ −= v wᵀ + w vᵀ; entry (r, s) and (s, r) get the same sum.
            for r in 0..n {
                let (vr, wr) = (v[r], p[r]);
                let row = &mut a[(i + 1 + r) * k + i + 1..(i + 2 + r) * k];
                for ((ars, &vs), &ws) in row.iter_mut().zip(&v).zip(p.iter()) {
                    *ars -= vr * ws + wr * vs;
                }
            }
            reflectors.push((tau, v));
        }
        diagonal.push(a[(k - 2) * k + k - 2]);
        diagonal.push(a[(k - 1) * k + k - 1]);
        off.push(a[(k - 1) * k + k - 2]);
        Self {
            diagonal,
            off,
            reflectors,
        }
    }

    /// ‖T‖₁, the largest absolute column sum.
    fn one_norm(&self) -> f64 {
        let k = self.diagonal.len();
        (0..k)
            .map(|i| {
                let below = self.off.get(i).map_or(0.0, |e| e.abs());
                let above = if i > 0 { self.off[i - 1].abs() } else { 0.0 };
                self.diagonal[i].abs() + below + above
            })
            .fold(0.0, f64::max)
    }

    /// The l largest eigenvalues, decreasing, by bisection of Gershgorin's
    /// interval on Sturm counts, all l at once so that their divisions
    /// overlap.
    fn largest(&self, l: usize, norm: f64) -> Vec<f64> {
        let k = self.diagonal.len();
        let squares: Vec<f64> = self.off.iter().map(|e| e * e).collect();
        let pivmin = f64::MIN_POSITIVE * squares.iter().fold(1.0, |m: f64, &s| m.max(s));
        let (mut low, mut high) = (f64::MAX, f64::MIN);
        for i in 0..k {
            let radius = self.off.get(i).map_or(0.0, |e| e.abs())
                + if i > 0 { self.off[i - 1].abs() } else { 0.0 };
            low = low.min(self.diagonal[i] - radius);
            high = high.max(self.diagonal[i] + radius);
        }
        // Widened as `dstebz` does, so that both ends count strictly.
        let margin = 2.0 * f64::EPSILON * norm + 2.0 * pivmin;
        let (low, high) = (low - margin, high + margin);
        // Lane c seeks the eigenvalue with k − 1 − c below it.
        let mut lo = vec![low; l];
        let mut hi = vec![high; l];
        let mut mid = vec![0.0; l];
        let mut q = vec![0.0; l];
        let mut below = vec![0usize; l];
        for _ in 0..2 * f64::MANTISSA_DIGITS + 64 {
            let mut open = false;
            for c in 0..l {
                mid[c] = 0.5 * (lo[c] + hi[c]);
                let width = hi[c] - lo[c];
                if width > 2.0 * f64::EPSILON * lo[c].abs().max(hi[c].abs()) + 2.0 * pivmin
                    && mid[c] > lo[c]
                    && mid[c] < hi[c]
                {
                    open = true;
                }
            }
            if !open {
                break;
            }
            below.fill(0);
            for c in 0..l {
                q[c] = self.diagonal[0] - mid[c];
            }
            for c in 0..l {
                if q[c].abs() <= pivmin {
                    q[c] = -pivmin;
                }
                below[c] += usize::from(q[c] < 0.0);
            }
            for i in 1..k {
                let (d, e2) = (self.diagonal[i], squares[i - 1]);
                for c in 0..l {
                    let mut t = d - mid[c] - e2 / q[c];
                    if t.abs() <= pivmin {
                        t = -pivmin;
                    }
                    q[c] = t;
                    below[c] += usize::from(t < 0.0);
                }
            }
            for c in 0..l {
                if below[c] > k - 1 - c {
                    hi[c] = mid[c];
                } else {
                    lo[c] = mid[c];
                }
            }
        }
        let mut values: Vec<f64> = (0..l).map(|c| 0.5 * (lo[c] + hi[c])).collect();
        // Tied eigenvalues bisect to the same interval; keep the order
        // exact where rounding of the midpoints might not.
        for c in 1..l {
            values[c] = values[c].min(values[c - 1]);
        }
        values
    }

    /// The unit eigenvector of T for the eigenvalue `value`, by inverse
    /// iteration from a fixed start vector (seeded by `seed`), orthogonal
    /// to the vectors `cluster` of the nearby eigenvalues; `None` where the
    /// iteration breaks down.
    fn eigenvector(
        &self,
        value: f64,
        norm: f64,
        seed: u64,
        cluster: &[Vec<f64>],
    ) -> Option<Vec<f64>> {
        let k = self.diagonal.len();
        let lu = ShiftedLu::new(&self.diagonal, &self.off, value, norm);
        // A fixed, dense start vector (an LCG, as `dlarnv` is a generator).
        let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ seed.wrapping_mul(0xD1B5_4A32_D192_ED03);
        let mut x: Vec<f64> = (0..k)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        for _ in 0..SOLVES {
            lu.solve(&mut x);
            for y in cluster {
                let dot: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
                x.iter_mut().zip(y).for_each(|(a, b)| *a -= dot * b);
            }
            let n = x.iter().map(|a| a * a).sum::<f64>().sqrt();
            if !(n > 0.0 && n.is_finite()) {
                return None;
            }
            x.iter_mut().for_each(|a| *a /= n);
        }
        Some(x)
    }

    /// `rows` (row-major k×l) ← Q `rows`: the reflectors applied last to
    /// first, each to the l columns at once; every column's sums run over
    /// the rows in order.
    fn back_transform(&self, rows: &mut [f64], l: usize) {
        let mut dots = vec![0.0; l];
        for (i, (tau, v)) in self.reflectors.iter().enumerate().rev() {
            let part = &mut rows[(i + 1) * l..];
            dots.fill(0.0);
            for (row, &vr) in part.chunks_exact(l).zip(v) {
                for (d, &x) in dots.iter_mut().zip(row) {
                    *d += vr * x;
                }
            }
            dots.iter_mut().for_each(|d| *d *= tau);
            for (row, &vr) in part.chunks_exact_mut(l).zip(v) {
                for (x, &d) in row.iter_mut().zip(&dots) {
                    *x -= d * vr;
                }
            }
        }
    }
}

/// The LU factors, with partial pivoting, of the tridiagonal T − λI
/// (LAPACK `dlagtf`): U has two diagonals above its own, and a pivot
/// smaller than ε‖T‖ is replaced by that, so that the solve of a singular
/// shift still gives a large, finite vector along the eigenvector.
struct ShiftedLu {
    u0: Vec<f64>,
    u1: Vec<f64>,
    u2: Vec<f64>,
    multiplier: Vec<f64>,
    swapped: Vec<bool>,
}

impl ShiftedLu {
    fn new(diagonal: &[f64], off: &[f64], value: f64, norm: f64) -> Self {
        let k = diagonal.len();
        let tiny = f64::EPSILON * norm.max(f64::MIN_POSITIVE);
        let mut u0 = vec![0.0; k];
        let mut u1 = vec![0.0; k];
        let mut u2 = vec![0.0; k];
        let mut multiplier = vec![0.0; k];
        let mut swapped = vec![false; k];
        let mut diag = diagonal[0] - value;
        let mut sup = off.first().copied().unwrap_or(0.0);
        for i in 0..k - 1 {
            let sub = off[i];
            let next_diag = diagonal[i + 1] - value;
            let next_sup = off.get(i + 1).copied().unwrap_or(0.0);
            if diag.abs() >= sub.abs() {
                let pivot = if diag.abs() < tiny {
                    tiny.copysign(diag)
                } else {
                    diag
                };
                let m = sub / pivot;
                u0[i] = pivot;
                u1[i] = sup;
                multiplier[i] = m;
                diag = next_diag - m * sup;
                sup = next_sup;
            } else {
                let m = diag / sub;
                u0[i] = sub;
                u1[i] = next_diag;
                u2[i] = next_sup;
                multiplier[i] = m;
                swapped[i] = true;
                diag = sup - m * next_diag;
                sup = -m * next_sup;
            }
        }
        u0[k - 1] = if diag.abs() < tiny {
            tiny.copysign(diag)
        } else {
            diag
        };
        Self {
            u0,
            u1,
            u2,
            multiplier,
            swapped,
        }
    }

    /// x ← (T − λI)⁻¹ x.
    fn solve(&self, x: &mut [f64]) {
        let k = x.len();
        for i in 0..k - 1 {
            if self.swapped[i] {
                x.swap(i, i + 1);
            }
            x[i + 1] -= self.multiplier[i] * x[i];
        }
        for i in (0..k).rev() {
            let mut t = x[i];
            if i + 1 < k {
                t -= self.u1[i] * x[i + 1];
            }
            if i + 2 < k {
                t -= self.u2[i] * x[i + 2];
            }
            x[i] = t / self.u0[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A symmetric matrix with a chosen spectrum and a random orthogonal
    /// basis.
    fn with_spectrum(values: &[f64], seed: u64) -> DMatrix<f64> {
        let k = values.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let basis = DMatrix::from_fn(k, k, |_, _| rng.random_range(-1.0..1.0))
            .qr()
            .q();
        &basis
            * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(values))
            * basis.transpose()
    }

    /// The reference: nalgebra's full decomposition, leading l pairs.
    fn full(g: &DMatrix<f64>, l: usize) -> (Vec<f64>, DMatrix<f64>) {
        let k = g.nrows();
        let eig = g.clone().symmetric_eigen();
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        (
            order[..l].iter().map(|&i| eig.eigenvalues[i]).collect(),
            DMatrix::from_fn(k, l, |i, c| eig.eigenvectors[(i, order[c])]),
        )
    }

    /// Checks the pairs against the full decomposition: eigenvalues to
    /// `value_tol` of the largest, the subspace to `sine_tol`, the vectors
    /// orthonormal.
    fn assert_matches(g: &DMatrix<f64>, l: usize, value_tol: f64, sine_tol: f64) {
        let (theta, x) = leading_eigenpairs(g, l).expect("converges");
        let (values, u) = full(g, l);
        for (t, v) in theta.iter().zip(&values) {
            assert!((t - v).abs() <= value_tol * values[0], "{t} vs {v}");
        }
        assert!(theta.windows(2).all(|w| w[0] >= w[1]));
        let sine = (&x - &u * (u.transpose() * &x)).norm();
        assert!(sine <= sine_tol, "{sine}");
        let gram = x.transpose() * &x;
        assert!((gram - DMatrix::identity(l, l)).abs().max() <= 1e-13);
    }

    #[test]
    fn the_leading_pairs_equal_the_full_decomposition() {
        // Pairs falling off geometrically, as a rotation sequence gives.
        let values: Vec<f64> = (0..150).map(|i| 0.7f64.powi(i / 2)).collect();
        assert_matches(&with_spectrum(&values, 3), 8, 1e-13, 1e-10);
    }

    #[test]
    fn a_flat_spectrum_is_solved_too() {
        // λ₉/λ₈ = 0.999: the cost does not depend on the gap, the accuracy
        // of the subspace does (ε‖G‖ / gap).
        let slow: Vec<f64> = (0..120).map(|i| if i < 8 { 1.0 } else { 0.999 }).collect();
        assert_matches(&with_spectrum(&slow, 4), 8, 1e-13, 1e-10);
    }

    #[test]
    fn a_small_matrix_goes_to_the_full_solver() {
        let small = with_spectrum(&(1..=40).map(f64::from).collect::<Vec<_>>(), 5);
        assert!(leading_eigenpairs(&small, 8).is_none());
    }

    #[test]
    fn one_gram_matrix_gives_one_result() {
        let values: Vec<f64> = (0..100).map(|i| 1.0 / f64::from(i + 1)).collect();
        let g = with_spectrum(&values, 6);
        assert_eq!(leading_eigenpairs(&g, 8), leading_eigenpairs(&g, 8));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Random spectra with clusters (values drawn from a few levels)
        /// and a gap at the cut, against the full decomposition.
        #[test]
        fn random_spectra_equal_the_full_decomposition(
            k in 96usize..160,
            l in 1usize..9,
            levels in prop::collection::vec(0.1f64..1.0, 1..6),
            seed in any::<u64>(),
        ) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut values: Vec<f64> = (0..k)
                .map(|i| {
                    let level = levels[rng.random_range(0..levels.len())];
                    if i < l { 2.0 + level } else { level }
                })
                .collect();
            values.sort_by(|a, b| b.total_cmp(a));
            let g = with_spectrum(&values, seed);
            let (theta, x) = leading_eigenpairs(&g, l).expect("converges");
            let (reference, u) = full(&g, l);
            for (t, v) in theta.iter().zip(&reference) {
                prop_assert!((t - v).abs() <= 1e-13 * reference[0], "{t} vs {v}");
            }
            // The gap at the cut is at least 1 of about 3.
            let sine = (&x - &u * (u.transpose() * &x)).norm();
            prop_assert!(sine <= 1e-12, "{sine}");
        }
    }
}
