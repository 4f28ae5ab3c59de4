//! The l leading eigenpairs of the Gram matrix by subspace iteration with
//! Rayleigh–Ritz projection (Rutishauser 1970; Saad, *Numerical Methods for
//! Large Eigenvalue Problems*, §5.2).
//!
//! The eigenspace keeps l components of k, and the full symmetric
//! eigen-decomposition (O(k³), with the eigenvectors accumulated) costs as
//! much as the Gram matrix itself at k = 200. Iterating a block of
//! p = 2l + 8 vectors costs O(k²p) a step, and the leading l Ritz pairs
//! converge as (λ_{p+1}/λ_l)^steps; a rotation sequence's spectrum falls
//! off fast enough that a dozen steps reach rounding. Each result is
//! accepted only when every kept Ritz pair's residual ‖G x − θ x‖ is at
//! rounding level relative to the largest eigenvalue; otherwise (a flat
//! spectrum, or eigenvalues tied across the cut at l) the caller takes the
//! full decomposition. Start vectors are fixed, so a Gram matrix always
//! gives the same result.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Steps before giving up to the full decomposition.
const MAX_STEPS: usize = 60;

/// A Ritz pair is converged when its residual is below this times the
/// largest eigenvalue (rounding in G·x is about √k·ε of it).
const RESIDUAL: f64 = 1e-12;

/// The l largest eigenvalues of the symmetric positive semi-definite `g`,
/// in decreasing order, and their unit eigenvectors as the columns of a
/// k×l matrix; `None` where the block method would not pay (k < 4p) or did
/// not converge.
pub(crate) fn leading_eigenpairs(g: &DMatrix<f64>, l: usize) -> Option<(Vec<f64>, DMatrix<f64>)> {
    let k = g.nrows();
    let p = 2 * l + 8;
    if l == 0 || k < 4 * p {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let start = DMatrix::from_fn(k, p, |_, _| rng.random_range(-1.0..1.0));
    let mut q = (g * start).qr().q();
    for _ in 0..MAX_STEPS {
        let z = g * &q;
        let h = q.tr_mul(&z);
        let h = (&h + h.transpose()) * 0.5;
        let eig = h.try_symmetric_eigen(f64::EPSILON, 100 * p)?;
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let w = DMatrix::from_fn(p, p, |i, c| eig.eigenvectors[(i, order[c])]);
        let theta: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i]).collect();
        let x = &q * &w;
        let gx = &z * &w;
        let largest = theta[0].abs();
        let converged = (0..l).all(|c| {
            let residual = (gx.column(c) - x.column(c) * theta[c]).norm();
            residual <= RESIDUAL * largest
        });
        if converged {
            return Some((theta[..l].to_vec(), x.columns(0, l).into_owned()));
        }
        q = gx.qr().q();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric matrix with a chosen spectrum (pairs, as rotation
    /// sequences give) and a random orthogonal basis.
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

    #[test]
    fn the_leading_pairs_equal_the_full_decomposition() {
        let k = 150;
        let values: Vec<f64> = (0..k).map(|i| 0.7f64.powi((i / 2) as i32)).collect();
        let g = with_spectrum(&values, 3);
        let (theta, x) = leading_eigenpairs(&g, 8).expect("converges");
        for (t, v) in theta.iter().zip(&values) {
            assert!((t - v).abs() <= 1e-13, "{t} vs {v}");
        }
        // Same subspace as the full solver's leading 8 eigenvectors.
        let full = g.clone().symmetric_eigen();
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| full.eigenvalues[b].total_cmp(&full.eigenvalues[a]));
        let u = DMatrix::from_fn(k, 8, |i, c| full.eigenvectors[(i, order[c])]);
        let sine = (&x - &u * (u.transpose() * &x)).norm();
        assert!(sine <= 1e-10, "{sine}");
        let gram = x.transpose() * &x;
        assert!((gram - DMatrix::identity(8, 8)).abs().max() <= 1e-13);
    }

    #[test]
    fn a_slow_spectrum_or_a_small_matrix_goes_to_the_full_solver() {
        // λ₉/λ₈ = 0.999: the block barely separates the leading eight.
        let slow: Vec<f64> = (0..120).map(|i| if i < 8 { 1.0 } else { 0.999 }).collect();
        assert!(leading_eigenpairs(&with_spectrum(&slow, 4), 8).is_none());
        let small = with_spectrum(&(1..=40).map(f64::from).collect::<Vec<_>>(), 5);
        assert!(leading_eigenpairs(&small, 8).is_none());
    }
}
