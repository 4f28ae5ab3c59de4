//! The Gram matrix `G = X Xᵀ` of dense (grey) samples, centred on the fly
//! (paper §5.2, the snapshot method).
//!
//! The samples are the k columns of an m×k column-major matrix, each one
//! contiguous; m (pixels) is large and k (samples) small, so the product is
//! k(k+1)/2 long dot products. Where the CPU has AVX2 + FMA or AVX-512F
//! (checked at run time), a kernel written for it:
//! - computes only the upper triangle, half the work of a general matrix
//!   product, as BLAS `syrk` does;
//! - walks the pixels in chunks that keep every sample's chunk in the L2
//!   cache, and centres each chunk (subtracts the mean) as it packs it, so
//!   the centring costs no pass of its own over memory;
//! - packs each block of `B` samples lane group by lane group (L pixels of
//!   the B samples after one another): in place the samples lie m apart,
//!   and with m a power of two, as image sizes often are, their chunks would
//!   all fall into the same cache sets;
//! - multiplies two blocks at once with B² vector accumulators, one per
//!   pair, so that each vector loaded feeds B multiply-adds and no sum is
//!   reordered across lanes. The last block is moved back to end at sample
//!   k, overlapping the one before it, and each pair is added from one
//!   block only.
//!
//! Elsewhere the samples are centred and multiplied by nalgebra's `gemm`
//! (matrixmultiply, with kernels of its own per CPU). Every route sums each
//! pair in a fixed order, so a CPU gives the same result on every run;
//! routes differ from one another only by rounding.

use nalgebra::{DMatrix, DMatrixView};

/// Bytes of sample data one pixel chunk may span (all k samples), sized for
/// the L2 cache of current x86 cores (≥ 1 MiB).
#[cfg(target_arch = "x86_64")]
const CHUNK_BYTES: usize = 512 * 1024;

/// Below this order nalgebra's `gemm` does not go to matrixmultiply.
const SMALL: usize = 8;

/// A build of the product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Route {
    /// Centre, then nalgebra's general matrix product.
    Portable,
    /// x86-64 AVX2 with FMA: 4 lanes, blocks of 3 samples.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// x86-64 AVX-512F: 8 lanes, blocks of 4 samples.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Route {
    /// The fastest route this CPU runs.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if Self::Avx512.runs_here() {
                return Self::Avx512;
            }
            if Self::Avx2.runs_here() {
                return Self::Avx2;
            }
        }
        Self::Portable
    }

    /// Whether this CPU has the route's instructions.
    pub(crate) fn runs_here(self) -> bool {
        match self {
            Self::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
        }
    }
}

/// Centres the k columns of `data` (m×k, column-major) in place by
/// subtracting `mean`, and returns their k×k Gram matrix.
pub(crate) fn centre_and_gram(data: &mut [f64], mean: &[f64], m: usize, k: usize) -> DMatrix<f64> {
    centre_and_gram_on(Route::detect(), data, mean, m, k)
}

/// [`centre_and_gram`] on a chosen route; one this CPU does not run, or
/// fewer samples than its block, takes the portable route.
pub(crate) fn centre_and_gram_on(
    route: Route,
    data: &mut [f64],
    mean: &[f64],
    m: usize,
    k: usize,
) -> DMatrix<f64> {
    assert_eq!(data.len(), m * k, "data is m×k");
    assert_eq!(mean.len(), m, "one mean per pixel");
    let route = if route.runs_here() && k >= 4 {
        route
    } else {
        Route::Portable
    };
    #[cfg(target_arch = "x86_64")]
    {
        let mut upper = vec![0.0; k * k];
        match route {
            // SAFETY: `runs_here` found AVX2 and FMA on this CPU.
            Route::Avx2 => unsafe { avx2::gram(data, mean, m, k, &mut upper) },
            // SAFETY: `runs_here` found AVX-512F on this CPU.
            Route::Avx512 => unsafe { avx512::gram(data, mean, m, k, &mut upper) },
            Route::Portable => return portable_gram(data, mean, m, k),
        }
        DMatrix::from_fn(k, k, |i, j| upper[i.min(j) * k + i.max(j)])
    }
    #[cfg(not(target_arch = "x86_64"))]
    portable_gram(data, mean, m, k)
}

fn portable_gram(data: &mut [f64], mean: &[f64], m: usize, k: usize) -> DMatrix<f64> {
    for col in data.chunks_exact_mut(m) {
        for (v, mu) in col.iter_mut().zip(mean) {
            *v -= mu;
        }
    }
    let d = DMatrixView::from_slice(data, m, k);
    // Xᵀ as a strided view costs no copy, and gemm hands both to
    // matrixmultiply. nalgebra's own loop for matrices of 5 or fewer rows or
    // columns mis-indexes such views, so small inputs take the dot products.
    let mut g = if k.min(m) > SMALL {
        let dt = DMatrixView::from_slice_with_strides(data, k, m, m, 1);
        let mut g = DMatrix::zeros(k, k);
        g.gemm(1.0, &dt, &d, 0.0);
        g
    } else {
        d.tr_mul(&d)
    };
    // gemm sums in a blocked order, so G_ij and G_ji can differ in the last
    // bit; the eigen-solver reads only one triangle, but callers compare.
    for j in 0..k {
        for i in (j + 1)..k {
            let v = 0.5 * (g[(i, j)] + g[(j, i)]);
            g[(i, j)] = v;
            g[(j, i)] = v;
        }
    }
    g
}

/// Accumulates the upper triangle of `G` into `upper` (row-major k×k),
/// chunk by chunk of pixels, in blocks of `B` samples (k ≥ B), with `block`
/// the route's kernel for the B² dot products of two packed blocks.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn gram_blocked<const L: usize, const B: usize>(
    data: &mut [f64],
    mean: &[f64],
    m: usize,
    k: usize,
    upper: &mut [f64],
    block: impl Fn(&[[[f64; L]; B]], &[[[f64; L]; B]]) -> [[f64; B]; B],
) {
    let groups = (CHUNK_BYTES / (8 * L * k)).clamp(1, 1 << 12);
    let chunk = groups * L;
    let blocks = k.div_ceil(B);
    let start = |b: usize| (b * B).min(k - B);
    let home = |j: usize| (j / B).min(blocks - 1);
    let mut packed = vec![[[0.0f64; L]; B]; blocks * groups];
    let mut first = 0;
    while first < m {
        let end = (first + chunk).min(m);
        let used = (end - first).div_ceil(L);
        for b in 0..blocks {
            let dst = &mut packed[b * groups..b * groups + used];
            for a in 0..B {
                let j = start(b) + a;
                let col = &mut data[j * m + first..j * m + end];
                if home(j) == b {
                    for (v, mu) in col.iter_mut().zip(&mean[first..end]) {
                        *v -= mu;
                    }
                }
                let (whole, tail) = col.as_chunks::<L>();
                for (group, pixels) in dst.iter_mut().zip(whole) {
                    group[a] = *pixels;
                }
                if let Some(last) = dst.get_mut(whole.len()) {
                    // Zeros beyond the end add nothing to any sum.
                    last[a] = [0.0; L];
                    last[a][..tail.len()].copy_from_slice(tail);
                }
            }
        }
        for bi in 0..blocks {
            for bj in bi..blocks {
                let sums = block(
                    &packed[bi * groups..bi * groups + used],
                    &packed[bj * groups..bj * groups + used],
                );
                for (a, row) in sums.iter().enumerate() {
                    for (c, sum) in row.iter().enumerate() {
                        let (i, j) = (start(bi) + a, start(bj) + c);
                        if i <= j && home(i) == bi && home(j) == bj {
                            upper[i * k + j] += sum;
                        }
                    }
                }
            }
        }
        first = end;
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::{
        _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_setzero_pd, _mm256_storeu_pd,
    };

    const L: usize = 4;
    // 9 accumulators, 3 row vectors and 1 column vector: 13 of the 16
    // registers.
    const B: usize = 3;

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn gram(data: &mut [f64], mean: &[f64], m: usize, k: usize, upper: &mut [f64]) {
        super::gram_blocked::<L, B>(data, mean, m, k, upper, |rows, cols| block(rows, cols));
    }

    #[target_feature(enable = "avx2,fma")]
    fn block(rows: &[[[f64; L]; B]], cols: &[[[f64; L]; B]]) -> [[f64; B]; B] {
        let mut acc = [[_mm256_setzero_pd(); B]; B];
        for (x, y) in rows.iter().zip(cols) {
            // SAFETY: each `[f64; L]` is L = 4 readable f64.
            // A closure (`array::from_fn`) would not inherit the target
            // features and would be called for every load.
            let mut xv = [_mm256_setzero_pd(); B];
            for (v, lanes) in xv.iter_mut().zip(x) {
                *v = unsafe { _mm256_loadu_pd(lanes.as_ptr()) };
            }
            for c in 0..B {
                // SAFETY: as above.
                let yv = unsafe { _mm256_loadu_pd(y[c].as_ptr()) };
                for a in 0..B {
                    acc[a][c] = _mm256_fmadd_pd(xv[a], yv, acc[a][c]);
                }
            }
        }
        let mut sums = [[0.0; B]; B];
        for (sum_row, acc_row) in sums.iter_mut().zip(&acc) {
            for (sum, v) in sum_row.iter_mut().zip(acc_row) {
                let mut lanes = [0.0; L];
                // SAFETY: `lanes` holds L = 4 writable f64.
                unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), *v) };
                *sum = lanes.iter().sum();
            }
        }
        sums
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::{
        _mm512_fmadd_pd, _mm512_loadu_pd, _mm512_reduce_add_pd, _mm512_setzero_pd,
    };

    const L: usize = 8;
    // 16 accumulators, 4 row vectors and 1 column vector: 21 of the 32
    // registers.
    const B: usize = 4;

    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(super) fn gram(data: &mut [f64], mean: &[f64], m: usize, k: usize, upper: &mut [f64]) {
        super::gram_blocked::<L, B>(data, mean, m, k, upper, |rows, cols| block(rows, cols));
    }

    #[target_feature(enable = "avx512f,avx2,fma")]
    fn block(rows: &[[[f64; L]; B]], cols: &[[[f64; L]; B]]) -> [[f64; B]; B] {
        let mut acc = [[_mm512_setzero_pd(); B]; B];
        for (x, y) in rows.iter().zip(cols) {
            // SAFETY: each `[f64; L]` is L = 8 readable f64.
            // A closure (`array::from_fn`) would not inherit the target
            // features and would be called for every load.
            let mut xv = [_mm512_setzero_pd(); B];
            for (v, lanes) in xv.iter_mut().zip(x) {
                *v = unsafe { _mm512_loadu_pd(lanes.as_ptr()) };
            }
            for c in 0..B {
                // SAFETY: as above.
                let yv = unsafe { _mm512_loadu_pd(y[c].as_ptr()) };
                for a in 0..B {
                    acc[a][c] = _mm512_fmadd_pd(xv[a], yv, acc[a][c]);
                }
            }
        }
        let mut sums = [[0.0; B]; B];
        for (sum_row, acc_row) in sums.iter_mut().zip(&acc) {
            for (sum, v) in sum_row.iter_mut().zip(acc_row) {
                *sum = _mm512_reduce_add_pd(*v);
            }
        }
        sums
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[cfg(target_arch = "x86_64")]
    const ROUTES: [Route; 3] = [Route::Portable, Route::Avx2, Route::Avx512];
    #[cfg(not(target_arch = "x86_64"))]
    const ROUTES: [Route; 1] = [Route::Portable];

    /// Naive reference: centre, then every inner product by a plain loop.
    fn naive(samples: &[Vec<f64>], mean: &[f64]) -> DMatrix<f64> {
        let k = samples.len();
        DMatrix::from_fn(k, k, |i, j| {
            samples[i]
                .iter()
                .zip(&samples[j])
                .zip(mean)
                .map(|((a, b), mu)| (a - mu) * (b - mu))
                .sum()
        })
    }

    fn samples_strategy() -> impl Strategy<Value = Vec<Vec<f64>>> {
        // k from 2 (below every block size) past the blocks' multiples; m
        // past a chunk, so chunk and lane tails are both exercised.
        (1usize..700, 2usize..14).prop_flat_map(|(m, k)| {
            prop::collection::vec(prop::collection::vec(-4.0f64..4.0, m), k)
        })
    }

    proptest! {
        #[test]
        fn every_route_equals_the_naive_product(samples in samples_strategy()) {
            let (k, m) = (samples.len(), samples[0].len());
            let mean: Vec<f64> = (0..m)
                .map(|p| samples.iter().map(|s| s[p]).sum::<f64>() / k as f64)
                .collect();
            let reference = naive(&samples, &mean);
            // Each product is below 64 and m of them are summed.
            let tol = 64.0 * 4.0 * f64::EPSILON * m as f64;
            for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
                let mut data: Vec<f64> = samples.concat();
                let fast = centre_and_gram_on(route, &mut data, &mean, m, k);
                for (a, b) in fast.iter().zip(reference.iter()) {
                    prop_assert!((a - b).abs() <= tol, "{route:?}: {a} vs {b}");
                }
                prop_assert_eq!(&fast, &fast.transpose());
                for (j, col) in data.chunks_exact(m).enumerate() {
                    for (p, v) in col.iter().enumerate() {
                        prop_assert_eq!(*v, samples[j][p] - mean[p]);
                    }
                }
            }
        }
    }

    #[test]
    fn a_long_chunked_product_matches_to_rounding() {
        // 3 chunks of pixels at k = 9 (an overlapping end block).
        let (m, k) = (70_001, 9);
        let samples: Vec<Vec<f64>> = (0..k)
            .map(|j| (0..m).map(|p| ((p * (j + 3)) % 17) as f64 / 17.0).collect())
            .collect();
        let mean = vec![0.5; m];
        let reference = naive(&samples, &mean);
        for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
            let mut data = samples.concat();
            let fast = centre_and_gram_on(route, &mut data, &mean, m, k);
            let scale = reference.diagonal().max();
            let err = (&fast - &reference).abs().max();
            assert!(err <= 1e-12 * scale, "{route:?}: {err}");
        }
    }
}
