//! The dense (grey) route's two products over all the pixels: the Gram
//! matrix `G = X Xᵀ` of the centred samples (paper §5.2, the snapshot
//! method) and the components `A = (X − μ)ᵀ V` from its eigenvectors.
//!
//! The samples are k columns of m pixels, read where they lie (the caller's
//! own `f64` buffers, or one copy); m is large and k small. Both products
//! walk the pixels in chunks that fit the L2 cache and subtract the mean
//! from each chunk as they read it, so no centred copy of the data is ever
//! made. Where the CPU has AVX2 + FMA or AVX-512F (checked at run time),
//! the Gram matrix comes from a kernel written for it:
//! - only the upper triangle is computed, half the work of a general matrix
//!   product, as BLAS `syrk` does;
//! - each block of `B` samples is packed lane group by lane group (L pixels
//!   of the B samples after one another): in place the samples lie apart
//!   by m or more, and with m a power of two, as image sizes often are,
//!   their chunks would all fall into the same cache sets;
//! - two blocks are multiplied at once with B² vector accumulators, one per
//!   pair, so each vector loaded feeds B multiply-adds and no sum is
//!   reordered across lanes. The last block is moved back to end at sample
//!   k, overlapping the one before it, and each pair is added from one
//!   block only.
//!
//! Elsewhere the Gram matrix is nalgebra's `gemm` of a centred copy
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

/// The k×k Gram matrix of the columns `cols` (each of m values) less
/// `mean`.
pub(crate) fn centred_gram(cols: &[&[f64]], mean: &[f64]) -> DMatrix<f64> {
    centred_gram_on(Route::detect(), cols, mean)
}

/// [`centred_gram`] on a chosen route; one this CPU does not run, or fewer
/// samples than its block, takes the portable route.
pub(crate) fn centred_gram_on(route: Route, cols: &[&[f64]], mean: &[f64]) -> DMatrix<f64> {
    let (k, m) = (cols.len(), mean.len());
    assert!(cols.iter().all(|c| c.len() == m), "one mean per pixel");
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
            Route::Avx2 => unsafe { avx2::gram(cols, mean, &mut upper) },
            // SAFETY: `runs_here` found AVX-512F on this CPU.
            Route::Avx512 => unsafe { avx512::gram(cols, mean, &mut upper) },
            Route::Portable => return portable_gram(cols, mean),
        }
        DMatrix::from_fn(k, k, |i, j| upper[i.min(j) * k + i.max(j)])
    }
    #[cfg(not(target_arch = "x86_64"))]
    portable_gram(cols, mean)
}

fn portable_gram(cols: &[&[f64]], mean: &[f64]) -> DMatrix<f64> {
    let (k, m) = (cols.len(), mean.len());
    let mut data = Vec::with_capacity(m * k);
    for col in cols {
        data.extend(col.iter().zip(mean).map(|(v, mu)| v - mu));
    }
    let d = DMatrixView::from_slice(&data, m, k);
    // Xᵀ as a strided view costs no copy, and gemm hands both to
    // matrixmultiply. nalgebra's own loop for matrices of 5 or fewer rows or
    // columns mis-indexes such views, so small inputs take the dot products.
    let mut g = if k.min(m) > SMALL {
        let dt = DMatrixView::from_slice_with_strides(&data, k, m, m, 1);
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

/// Pixels per chunk of the projection: its k×l weights and l·CHUNK sums stay
/// in L1 beside one chunk of a sample.
const PROJECTION_CHUNK: usize = 256;

/// `A = Σⱼ (xʲ − μ) vⱼᵀ`, pixel-major (m rows of l), for the columns
/// `cols` and the k×l eigenvectors `v`.
pub(crate) fn project_centred(cols: &[&[f64]], mean: &[f64], v: &DMatrix<f64>) -> Vec<f64> {
    let (m, l) = (mean.len(), v.ncols());
    let mut a = vec![0.0; m * l];
    #[cfg(target_arch = "x86_64")]
    {
        if Route::Avx512.runs_here() {
            // SAFETY: `runs_here` found AVX-512F on this CPU.
            unsafe { avx512::project(cols, mean, v, &mut a) };
            return a;
        }
        if Route::Avx2.runs_here() {
            // SAFETY: `runs_here` found AVX2 and FMA on this CPU.
            unsafe { avx2::project(cols, mean, v, &mut a) };
            return a;
        }
    }
    project_into(cols, mean, v, &mut a);
    a
}

/// The body of [`project_centred`]: per chunk, the l sums of each pixel
/// are kept component-major, so that every update is a contiguous
/// `y += w·x` the compiler vectorises for the target it is built for.
#[inline(always)]
fn project_into(cols: &[&[f64]], mean: &[f64], v: &DMatrix<f64>, a: &mut [f64]) {
    let (m, l) = (mean.len(), v.ncols());
    let mut centred = [0.0; PROJECTION_CHUNK];
    let mut sums = vec![0.0; l * PROJECTION_CHUNK];
    let mut first = 0;
    while first < m {
        let n = PROJECTION_CHUNK.min(m - first);
        sums.fill(0.0);
        for (j, col) in cols.iter().enumerate() {
            for ((c, x), mu) in centred
                .iter_mut()
                .zip(&col[first..first + n])
                .zip(&mean[first..])
            {
                *c = x - mu;
            }
            for (comp, row) in sums.chunks_exact_mut(PROJECTION_CHUNK).enumerate() {
                let w = v[(j, comp)];
                for (s, x) in row[..n].iter_mut().zip(&centred[..n]) {
                    *s += w * x;
                }
            }
        }
        for (p, out) in a[first * l..(first + n) * l]
            .chunks_exact_mut(l)
            .enumerate()
        {
            for (comp, o) in out.iter_mut().enumerate() {
                *o = sums[comp * PROJECTION_CHUNK + p];
            }
        }
        first += n;
    }
}

/// Accumulates the upper triangle of `G` into `upper` (row-major k×k),
/// chunk by chunk of pixels, in blocks of `B` samples (k ≥ B), with `block`
/// the route's kernel for the B² dot products of two packed blocks.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn gram_blocked<const L: usize, const B: usize>(
    cols: &[&[f64]],
    mean: &[f64],
    upper: &mut [f64],
    block: impl Fn(&[[[f64; L]; B]], &[[[f64; L]; B]]) -> [[f64; B]; B],
) {
    let (k, m) = (cols.len(), mean.len());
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
        let mu = &mean[first..end];
        for b in 0..blocks {
            let dst = &mut packed[b * groups..b * groups + used];
            for a in 0..B {
                let col = &cols[start(b) + a][first..end];
                let (whole, tail) = col.as_chunks::<L>();
                let (mu_whole, mu_tail) = mu.as_chunks::<L>();
                for ((group, pixels), means) in dst.iter_mut().zip(whole).zip(mu_whole) {
                    for ((slot, x), m) in group[a].iter_mut().zip(pixels).zip(means) {
                        *slot = x - m;
                    }
                }
                if let Some(last) = dst.get_mut(whole.len()) {
                    // Zeros beyond the end add nothing to any sum.
                    last[a] = [0.0; L];
                    for ((slot, x), m) in last[a].iter_mut().zip(tail).zip(mu_tail) {
                        *slot = x - m;
                    }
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

/// One module per instruction set: the route's Gram and projection entry
/// points under its target features, and its block kernel, `B × B` pairs of
/// `L`-lane vectors. The kernels differ only in their intrinsics, so one
/// definition makes both.
#[cfg(target_arch = "x86_64")]
macro_rules! kernel {
    (
        $name:ident, $features:literal, lanes: $l:literal, block: $b:literal,
        $setzero:ident, $load:ident, $fmadd:ident, $sums:path
    ) => {
        mod $name {
            use nalgebra::DMatrix;
            use std::arch::x86_64::{$fmadd, $load, $setzero};

            const L: usize = $l;
            const B: usize = $b;

            #[target_feature(enable = $features)]
            pub(super) fn gram(cols: &[&[f64]], mean: &[f64], upper: &mut [f64]) {
                super::gram_blocked::<L, B>(cols, mean, upper, |rows, cols| block(rows, cols));
            }

            #[target_feature(enable = $features)]
            pub(super) fn project(cols: &[&[f64]], mean: &[f64], v: &DMatrix<f64>, a: &mut [f64]) {
                super::project_into(cols, mean, v, a);
            }

            #[target_feature(enable = $features)]
            fn block(rows: &[[[f64; L]; B]], cols: &[[[f64; L]; B]]) -> [[f64; B]; B] {
                let mut acc = [[$setzero(); B]; B];
                for (x, y) in rows.iter().zip(cols) {
                    // A closure (`array::from_fn`) would not inherit the
                    // target features and would be called for every load.
                    let mut xv = [$setzero(); B];
                    for (v, lanes) in xv.iter_mut().zip(x) {
                        // SAFETY: each `[f64; L]` is L readable f64.
                        *v = unsafe { $load(lanes.as_ptr()) };
                    }
                    for c in 0..B {
                        // SAFETY: as above.
                        let yv = unsafe { $load(y[c].as_ptr()) };
                        for a in 0..B {
                            acc[a][c] = $fmadd(xv[a], yv, acc[a][c]);
                        }
                    }
                }
                $sums(&acc)
            }
        }
    };
}

// Block sizes fill the vector registers: B² accumulators, B row vectors
// and one column vector (13 of AVX2's 16, 21 of AVX-512's 32).
#[cfg(target_arch = "x86_64")]
kernel!(
    avx2, "avx2,fma", lanes: 4, block: 3,
    _mm256_setzero_pd, _mm256_loadu_pd, _mm256_fmadd_pd, super::lane_sums::avx2
);
#[cfg(target_arch = "x86_64")]
kernel!(
    avx512, "avx512f,avx2,fma", lanes: 8, block: 4,
    _mm512_setzero_pd, _mm512_loadu_pd, _mm512_fmadd_pd, super::lane_sums::avx512
);

/// The lane sums of a block's accumulators, once per pair of blocks and
/// chunk of pixels. With short chunks (many samples share the cache) this
/// was a third of the kernel's time when each vector was stored and summed
/// lane by lane, so the AVX-512 route sums eight vectors at once in
/// registers.
#[cfg(target_arch = "x86_64")]
mod lane_sums {
    use std::arch::x86_64::{
        __m256d, __m512d, _mm256_storeu_pd, _mm512_add_pd, _mm512_shuffle_f64x2, _mm512_storeu_pd,
        _mm512_unpackhi_pd, _mm512_unpacklo_pd,
    };

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn avx2(acc: &[[__m256d; 3]; 3]) -> [[f64; 3]; 3] {
        let mut sums = [[0.0; 3]; 3];
        for (sum_row, acc_row) in sums.iter_mut().zip(acc) {
            for (sum, v) in sum_row.iter_mut().zip(acc_row) {
                let mut lanes = [0.0; 4];
                // SAFETY: `lanes` holds 4 writable f64.
                unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), *v) };
                *sum = lanes.iter().sum();
            }
        }
        sums
    }

    /// Lane j of the result is the sum of the lanes of `v[j]`: pairs of
    /// lanes, then pairs of 128-bit lanes, then of 256-bit halves, each
    /// level adding two shuffles of the one before (a transposing sum).
    /// The levels are functions, not closures, which would not inherit the
    /// target features.
    #[target_feature(enable = "avx512f")]
    fn eight(v: [__m512d; 8]) -> __m512d {
        let (p0, p1) = (pairs(v[0], v[1]), pairs(v[2], v[3]));
        let (p2, p3) = (pairs(v[4], v[5]), pairs(v[6], v[7]));
        halves(halves(p0, p1), halves(p2, p3))
    }

    /// Per 128-bit lane: the sum of `a`'s two values, then of `b`'s.
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn pairs(a: __m512d, b: __m512d) -> __m512d {
        _mm512_add_pd(_mm512_unpacklo_pd(a, b), _mm512_unpackhi_pd(a, b))
    }

    /// 128-bit lanes 0 + 1 and 2 + 3 of `a`, then the same of `b`.
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn halves(a: __m512d, b: __m512d) -> __m512d {
        _mm512_add_pd(
            _mm512_shuffle_f64x2::<0b10_00_10_00>(a, b),
            _mm512_shuffle_f64x2::<0b11_01_11_01>(a, b),
        )
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn avx512(acc: &[[__m512d; 4]; 4]) -> [[f64; 4]; 4] {
        let mut sums = [[0.0; 4]; 4];
        for (out, rows) in sums.chunks_exact_mut(2).zip(acc.chunks_exact(2)) {
            let total = eight([
                rows[0][0], rows[0][1], rows[0][2], rows[0][3], rows[1][0], rows[1][1], rows[1][2],
                rows[1][3],
            ]);
            // SAFETY: two rows of four are eight contiguous writable f64.
            unsafe { _mm512_storeu_pd(out.as_mut_ptr().cast(), total) };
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

    fn means(samples: &[Vec<f64>]) -> Vec<f64> {
        let k = samples.len() as f64;
        (0..samples[0].len())
            .map(|p| samples.iter().map(|s| s[p]).sum::<f64>() / k)
            .collect()
    }

    proptest! {
        #[test]
        fn every_route_equals_the_naive_product(samples in samples_strategy()) {
            let m = samples[0].len();
            let mean = means(&samples);
            let reference = naive(&samples, &mean);
            let cols: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
            // Each product is below 64 and m of them are summed.
            let tol = 64.0 * 4.0 * f64::EPSILON * m as f64;
            for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
                let fast = centred_gram_on(route, &cols, &mean);
                for (a, b) in fast.iter().zip(reference.iter()) {
                    prop_assert!((a - b).abs() <= tol, "{route:?}: {a} vs {b}");
                }
                prop_assert_eq!(&fast, &fast.transpose());
            }
        }

        #[test]
        fn the_projection_equals_the_naive_product(
            samples in samples_strategy(),
            l in 1usize..10,
        ) {
            let (k, m) = (samples.len(), samples[0].len());
            let mean = means(&samples);
            let v = DMatrix::from_fn(k, l, |j, c| ((j * 7 + c * 3) % 11) as f64 / 11.0 - 0.5);
            let cols: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
            let fast = project_centred(&cols, &mean, &v);
            let tol = 4.0 * f64::EPSILON * (4.0 * k as f64);
            for p in 0..m {
                for c in 0..l {
                    let naive: f64 = (0..k).map(|j| (samples[j][p] - mean[p]) * v[(j, c)]).sum();
                    prop_assert!((fast[p * l + c] - naive).abs() <= tol, "{} vs {naive}", fast[p * l + c]);
                }
            }
        }
    }

    #[test]
    fn a_long_chunked_product_matches_to_rounding() {
        // Several chunks of pixels at k = 9 (an overlapping end block).
        let (m, k) = (70_001, 9);
        let samples: Vec<Vec<f64>> = (0..k)
            .map(|j| (0..m).map(|p| ((p * (j + 3)) % 17) as f64 / 17.0).collect())
            .collect();
        let mean = vec![0.5; m];
        let reference = naive(&samples, &mean);
        let cols: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
        for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
            let fast = centred_gram_on(route, &cols, &mean);
            let scale = reference.diagonal().max();
            let err = (&fast - &reference).abs().max();
            assert!(err <= 1e-12 * scale, "{route:?}: {err}");
        }
    }
}
