//! The dense (grey) route's two products over all the pixels: the Gram
//! matrix `G = X Xᵀ` of the centred samples (paper §5.2, the snapshot
//! method) and the components `A = (X − μ)ᵀ V` from its eigenvectors.
//!
//! The samples are k columns of m pixels, read where they lie (the caller's
//! own `f64` buffers, or one copy); m is large and k small. Both products
//! walk the pixels in chunks that fit the L2 cache, packing each chunk of
//! all k samples centred, so no centred copy of the whole data is ever
//! made. The data is read from memory twice in all, once per product: the
//! Gram pass also sums the chunk's mean and checks its values (finite,
//! within bounds) as it packs the raw chunk, then centres it in cache. The
//! projection keeps the sums of up to 8 components of a group of pixels in
//! vector registers over the k samples. Where the CPU has AVX2 + FMA or
//! AVX-512F (checked at run time), the Gram matrix comes from a kernel
//! written for it:
//! - only the upper triangle is computed, half the work of a general matrix
//!   product, as BLAS `syrk` does;
//! - each chunk of a sample is packed contiguously, an odd number of
//!   cache lines after the one before: in place the samples lie apart by m
//!   or more, and with m a power of two, as image sizes often are, their
//!   chunks would all fall into the same cache sets;
//! - tiles of R row samples by C column samples are multiplied with R·C
//!   vector accumulators, one per pair, so each column vector loaded (the
//!   stream from L2; the rows stay in L1) feeds R multiply-adds and no sum
//!   is reordered across lanes; the lanes of all R·C accumulators are
//!   summed together in registers. The last tile of each kind is moved back
//!   to end at sample k, overlapping the one before it, and each pair is
//!   added from one tile only.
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
    /// x86-64 AVX2 with FMA: 4 lanes, tiles of 3 × 3 samples.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// x86-64 AVX-512F: 8 lanes, tiles of 6 × 4 samples.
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

    /// The fewest samples the route's tiles take.
    fn least_samples(self) -> usize {
        match self {
            Self::Portable => 1,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => avx2::SAMPLES,
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => avx512::SAMPLES,
        }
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
/// their mean, and that mean (each pixel summed over the samples in
/// order); `None` where a value is not finite or exceeds `bound` in
/// magnitude. The tiled routes sum the mean and check the values chunk by
/// chunk as they pack the samples, so the data is read from memory once
/// for all three.
pub(crate) fn centred_gram(cols: &[&[f64]], bound: f64) -> Option<(DMatrix<f64>, Vec<f64>)> {
    centred_gram_on(Route::detect(), cols, bound)
}

/// [`centred_gram`] on a chosen route; one this CPU does not run, or fewer
/// samples than its tiles, takes the portable route.
pub(crate) fn centred_gram_on(
    route: Route,
    cols: &[&[f64]],
    bound: f64,
) -> Option<(DMatrix<f64>, Vec<f64>)> {
    let k = cols.len();
    let m = cols.first().map_or(0, |c| c.len());
    assert!(cols.iter().all(|c| c.len() == m), "samples of one size");
    let route = if route.runs_here() && k >= route.least_samples() {
        route
    } else {
        Route::Portable
    };
    #[cfg(target_arch = "x86_64")]
    {
        let mut upper = vec![0.0; k * k];
        let mean = match route {
            // SAFETY: `runs_here` found AVX2 and FMA on this CPU.
            Route::Avx2 => unsafe { avx2::gram(cols, bound, &mut upper) }?,
            // SAFETY: `runs_here` found AVX-512F on this CPU.
            Route::Avx512 => unsafe { avx512::gram(cols, bound, &mut upper) }?,
            Route::Portable => return portable(cols, bound),
        };
        Some((
            DMatrix::from_fn(k, k, |i, j| upper[i.min(j) * k + i.max(j)]),
            mean,
        ))
    }
    #[cfg(not(target_arch = "x86_64"))]
    portable(cols, bound)
}

fn portable(cols: &[&[f64]], bound: f64) -> Option<(DMatrix<f64>, Vec<f64>)> {
    let m = cols.first().map_or(0, |c| c.len());
    let mut mean = vec![0.0; m];
    // No early exit, so that the loop vectorises (NaN fails `<=`).
    let mut sound = true;
    for col in cols {
        for (mu, &v) in mean.iter_mut().zip(*col) {
            *mu += v;
            sound &= v.abs() <= bound;
        }
    }
    if !sound {
        return None;
    }
    for mu in &mut mean {
        *mu /= cols.len() as f64;
    }
    Some((portable_gram(cols, &mean), mean))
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

/// Pixels per chunk of the projection: the chunk of all k samples
/// (k · 2 KiB) stays in L2 while each group of pixels sums over it.
const PROJECTION_CHUNK: usize = 256;

/// f64 between the starts of two samples' chunks in the projection's
/// packed buffer: one cache line more than the chunk, so that the k
/// values one pixel group reads fall into different L1 sets (at 2 KiB
/// apart they would share two).
const PROJECTION_STRIDE: usize = PROJECTION_CHUNK + 8;

/// Components a block of the projection sums at once, one register of
/// pixels each.
const BLOCK: usize = 8;

/// The k samples a projection multiplies, read a chunk of pixels at a
/// time.
pub(crate) trait Samples {
    /// Number k of samples.
    fn count(&self) -> usize;
    /// Number m of pixels of each.
    fn pixels(&self) -> usize;
    /// Writes pixels `first..first + dst.len()` of sample `j` into `dst`.
    fn fill(&self, j: usize, first: usize, dst: &mut [f64]);
}

/// Grey samples less their mean: `xʲ − μ`.
pub(crate) struct Centred<'a> {
    /// The samples' values, one slice each.
    pub(crate) cols: &'a [&'a [f64]],
    /// Their mean, m values.
    pub(crate) mean: &'a [f64],
}

impl Samples for Centred<'_> {
    fn count(&self) -> usize {
        self.cols.len()
    }

    fn pixels(&self) -> usize {
        self.mean.len()
    }

    #[inline(always)]
    fn fill(&self, j: usize, first: usize, dst: &mut [f64]) {
        let n = dst.len();
        let col = &self.cols[j][first..first + n];
        for ((c, x), mu) in dst.iter_mut().zip(col).zip(&self.mean[first..first + n]) {
            *c = x - mu;
        }
    }
}

/// `A = Σⱼ sʲ vⱼᵀ`, pixel-major (m rows of l), for the samples `s` and the
/// k×l eigenvectors `v`: with [`Centred`] samples, the components
/// `(X − μ)ᵀ V`. Each sum runs over the samples in order, as written,
/// with each product rounded before it is added, so every route gives the
/// same bits.
pub(crate) fn project<S: Samples>(s: &S, v: &DMatrix<f64>) -> Vec<f64> {
    project_on(Route::detect(), s, v)
}

/// [`project`] on a chosen route; one this CPU does not run takes the
/// portable route.
pub(crate) fn project_on<S: Samples>(route: Route, s: &S, v: &DMatrix<f64>) -> Vec<f64> {
    let (m, l) = (s.pixels(), v.ncols());
    assert_eq!(s.count(), v.nrows(), "one weight row per sample");
    let mut a = vec![0.0; m * l];
    let route = if route.runs_here() {
        route
    } else {
        Route::Portable
    };
    match route {
        // SAFETY: `runs_here` found AVX-512F on this CPU.
        #[cfg(target_arch = "x86_64")]
        Route::Avx512 => unsafe { avx512::project(s, v, &mut a) },
        // SAFETY: `runs_here` found AVX2 and FMA on this CPU.
        #[cfg(target_arch = "x86_64")]
        Route::Avx2 => unsafe { avx2::project(s, v, &mut a) },
        Route::Portable => project_tiled::<S, 4, 1>(s, v, &mut a, portable_block),
    }
    a
}

/// The body of [`project_on`]: each chunk of pixels of all k samples is
/// packed once, then each group of `V·L` pixels keeps the sums of `BLOCK`
/// components in registers while it runs over the k samples, so that
/// every multiply-add loads one packed vector and one broadcast weight
/// and stores nothing (summing into memory, a load and a store per
/// multiply-add bounded the projection at a quarter of the Gram kernel's
/// rate). `block(packed, weights, lp, c0, p0, k)` is the route's kernel
/// for the sums of components `c0..c0 + BLOCK` of the `V·L` pixels from
/// `p0` of the packed chunk, the weights row-major, `lp` to a sample.
#[inline(always)]
fn project_tiled<S: Samples, const L: usize, const V: usize>(
    s: &S,
    v: &DMatrix<f64>,
    a: &mut [f64],
    block: impl Fn(&[f64], &[f64], usize, usize, usize, usize) -> [[[f64; L]; V]; BLOCK],
) {
    let (k, l) = v.shape();
    let m = s.pixels();
    let group = L * V;
    // Row-major weights, padded with zeros to whole blocks: a sample's
    // weights lie together.
    let lp = l.div_ceil(BLOCK) * BLOCK;
    let mut weights = vec![0.0; k * lp];
    for (j, row) in weights.chunks_exact_mut(lp).enumerate() {
        for (c, w) in row[..l].iter_mut().enumerate() {
            *w = v[(j, c)];
        }
    }
    let mut packed = vec![0.0; k * PROJECTION_STRIDE];
    let mut first = 0;
    while first < m {
        let n = PROJECTION_CHUNK.min(m - first);
        for (j, dst) in packed.chunks_exact_mut(PROJECTION_STRIDE).enumerate() {
            s.fill(j, first, &mut dst[..n]);
        }
        for c0 in (0..l).step_by(BLOCK) {
            let comps = BLOCK.min(l - c0);
            // The last group may read past `n` (the stride leaves room);
            // those pixels are not stored.
            for p0 in (0..n).step_by(group) {
                let sums = block(&packed, &weights, lp, c0, p0, k);
                let rows = &mut a[(first + p0) * l..];
                for (i, row) in rows.chunks_exact_mut(l).take(group.min(n - p0)).enumerate() {
                    for (slot, sum) in row[c0..c0 + comps].iter_mut().zip(&sums) {
                        *slot = sum[i / L][i % L];
                    }
                }
            }
        }
        first += n;
    }
}

/// The portable kernel of [`project_tiled`], 4 pixels.
fn portable_block(
    packed: &[f64],
    weights: &[f64],
    lp: usize,
    c0: usize,
    p0: usize,
    k: usize,
) -> [[[f64; 4]; 1]; BLOCK] {
    let mut acc = [[[0.0f64; 4]; 1]; BLOCK];
    for (sample, w) in packed
        .chunks_exact(PROJECTION_STRIDE)
        .zip(weights.chunks_exact(lp))
        .take(k)
    {
        let x = &sample[p0..p0 + 4];
        for (sums, &wc) in acc.iter_mut().zip(&w[c0..c0 + BLOCK]) {
            for (s, &xi) in sums[0].iter_mut().zip(x) {
                *s += wc * xi;
            }
        }
    }
    acc
}

/// Accumulates the upper triangle of `G` into `upper` (row-major k×k),
/// chunk by chunk of pixels, in tiles of `R` row samples by `C` column
/// samples (k ≥ R, C), with `tile` the route's kernel for the R·C dot
/// products of a tile. `tile(rows, cols, stride, groups)` reads sample
/// `a` of the rows at `rows[a · stride..][..groups]`, and likewise the
/// columns.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn gram_tiled<const L: usize, const R: usize, const C: usize>(
    cols: &[&[f64]],
    bound: f64,
    upper: &mut [f64],
    tile: impl Fn(&[[f64; L]], &[[f64; L]], usize, usize) -> [[f64; C]; R],
) -> Option<Vec<f64>> {
    let k = cols.len();
    let m = cols.first().map_or(0, |c| c.len());
    let groups = (CHUNK_BYTES / (8 * L * k)).clamp(1, 1 << 12);
    // An odd number of lane groups between samples: a power of two would
    // put every row and column of a tile into the same cache sets.
    let stride = groups | 1;
    let chunk = groups * L;
    let (row_tiles, col_tiles) = (k.div_ceil(R), k.div_ceil(C));
    let row_start = |t: usize| (t * R).min(k - R);
    let col_start = |t: usize| (t * C).min(k - C);
    let row_home = |i: usize| (i / R).min(row_tiles - 1);
    let col_home = |j: usize| (j / C).min(col_tiles - 1);
    let mut packed = vec![[0.0f64; L]; k * stride];
    let mut mean = vec![0.0; m];
    let mut first = 0;
    while first < m {
        let end = (first + chunk).min(m);
        let used = (end - first).div_ceil(L);
        let mu = &mut mean[first..end];
        // The raw chunk first, each pixel summed over the samples in order;
        // no early exit, so that the check vectorises (NaN fails `<=`).
        let mut sound = true;
        for (j, col) in cols.iter().enumerate() {
            let dst = &mut packed[j * stride..j * stride + used];
            let (whole, tail) = col[first..end].as_chunks::<L>();
            // Three plain loops over the sample's chunk (in L1 after the
            // first), each of which vectorises: one loop doing all three
            // took longer than the tiles' multiply-adds.
            let src = whole.as_flattened();
            dst[..whole.len()].as_flattened_mut().copy_from_slice(src);
            for (s, &x) in mu.iter_mut().zip(src) {
                *s += x;
            }
            let mut within = 1u8;
            for &x in src {
                within &= u8::from(x.abs() <= bound);
            }
            sound &= within == 1;
            let (_, mu_tail) = mu.as_chunks_mut::<L>();
            if let Some(last) = dst.get_mut(whole.len()) {
                // Zeros beyond the end add nothing to any sum.
                *last = [0.0; L];
                for ((slot, &x), s) in last.iter_mut().zip(tail).zip(mu_tail) {
                    *slot = x;
                    *s += x;
                    sound &= x.abs() <= bound;
                }
            }
        }
        if !sound {
            return None;
        }
        for s in mu.iter_mut() {
            *s /= k as f64;
        }
        // Then centred where it lies, in L2.
        for j in 0..k {
            let dst = packed[j * stride..j * stride + used].as_flattened_mut();
            // Lanes past the end stay zero.
            for (slot, m) in dst.iter_mut().zip(mu.iter()) {
                *slot -= m;
            }
        }
        for rt in 0..row_tiles {
            let r0 = row_start(rt);
            // Each row's samples stay in L1 while the columns stream by.
            for ct in (r0 / C)..col_tiles {
                let c0 = col_start(ct);
                let sums = tile(&packed[r0 * stride..], &packed[c0 * stride..], stride, used);
                for (a, row) in sums.iter().enumerate() {
                    for (c, sum) in row.iter().enumerate() {
                        let (i, j) = (r0 + a, c0 + c);
                        // The last tiles overlap the ones before them: a
                        // pair is added from the tiles whose share it is.
                        if i <= j && row_home(i) == rt && col_home(j) == ct {
                            upper[i * k + j] += sum;
                        }
                    }
                }
            }
        }
        first = end;
    }
    Some(mean)
}

/// One module per instruction set: the route's Gram and projection entry
/// points under its target features, and its tile kernel, `R × C` pairs of
/// `L`-lane vectors. The kernels differ only in their intrinsics, so one
/// definition makes both.
#[cfg(target_arch = "x86_64")]
macro_rules! kernel {
    (
        $name:ident, $features:literal, lanes: $l:literal, tile: $r:literal x $c:literal,
        projection: $v:literal, $setzero:ident, $set1:ident, $load:ident, $store:ident,
        $fmadd:ident, $mul:ident, $add:ident, $sums:path
    ) => {
        mod $name {
            use super::{BLOCK, PROJECTION_STRIDE, Samples};
            use nalgebra::DMatrix;
            use std::arch::x86_64::{$add, $fmadd, $load, $mul, $set1, $setzero, $store};

            const L: usize = $l;
            const R: usize = $r;
            const C: usize = $c;
            /// Vectors of pixels a projection block sums at once.
            const V: usize = $v;

            /// The fewest samples the tiles need.
            pub(super) const SAMPLES: usize = if R > C { R } else { C };

            #[target_feature(enable = $features)]
            pub(super) fn gram(cols: &[&[f64]], bound: f64, upper: &mut [f64]) -> Option<Vec<f64>> {
                super::gram_tiled::<L, R, C>(cols, bound, upper, |rows, cols, stride, groups| {
                    tile(rows, cols, stride, groups)
                })
            }

            #[target_feature(enable = $features)]
            pub(super) fn project<S: Samples>(s: &S, v: &DMatrix<f64>, a: &mut [f64]) {
                super::project_tiled::<S, L, V>(s, v, a, |packed, weights, lp, c0, p0, k| {
                    block(packed, weights, lp, c0, p0, k)
                });
            }

            /// The projection's kernel: `BLOCK` components of `V` vectors
            /// of pixels, each product rounded before it is added (no
            /// fused multiply-add), as the portable kernel sums.
            #[target_feature(enable = $features)]
            fn block(
                packed: &[f64],
                weights: &[f64],
                lp: usize,
                c0: usize,
                p0: usize,
                k: usize,
            ) -> [[[f64; L]; V]; BLOCK] {
                assert!(
                    k == 0
                        || (packed.len() >= (k - 1) * PROJECTION_STRIDE + p0 + V * L
                            && weights.len() >= (k - 1) * lp + c0 + BLOCK),
                    "a block's pixels and weights lie within the buffers"
                );
                let mut acc = [[$setzero(); V]; BLOCK];
                for j in 0..k {
                    let mut x = [$setzero(); V];
                    for (t, xv) in x.iter_mut().enumerate() {
                        // SAFETY: within `packed` by the assertion.
                        *xv = unsafe {
                            $load(packed.as_ptr().add(j * PROJECTION_STRIDE + p0 + t * L))
                        };
                    }
                    for (c, sums) in acc.iter_mut().enumerate() {
                        // SAFETY: within `weights` by the assertion.
                        let w = $set1(unsafe { *weights.get_unchecked(j * lp + c0 + c) });
                        for (sum, &xv) in sums.iter_mut().zip(&x) {
                            *sum = $add(*sum, $mul(w, xv));
                        }
                    }
                }
                let mut out = [[[0.0; L]; V]; BLOCK];
                for (o, a) in out.iter_mut().zip(&acc) {
                    for (lanes, &sum) in o.iter_mut().zip(a) {
                        // SAFETY: `lanes` holds L writable f64.
                        unsafe { $store(lanes.as_mut_ptr(), sum) };
                    }
                }
                out
            }

            #[target_feature(enable = $features)]
            fn tile(
                rows: &[[f64; L]],
                cols: &[[f64; L]],
                stride: usize,
                groups: usize,
            ) -> [[f64; C]; R] {
                assert!(
                    rows.len() >= (R - 1) * stride + groups
                        && cols.len() >= (C - 1) * stride + groups,
                    "a tile's samples lie within the packed chunk"
                );
                let mut acc = [[$setzero(); C]; R];
                for g in 0..groups {
                    // A closure (`array::from_fn`) would not inherit the
                    // target features and would be called for every load.
                    let mut xv = [$setzero(); R];
                    for (a, v) in xv.iter_mut().enumerate() {
                        // SAFETY: a·stride + g < rows.len() by the assertion,
                        // and each `[f64; L]` is L readable f64.
                        *v = unsafe { $load(rows.as_ptr().add(a * stride + g).cast()) };
                    }
                    for c in 0..C {
                        // SAFETY: as above, for the columns.
                        let yv = unsafe { $load(cols.as_ptr().add(c * stride + g).cast()) };
                        for a in 0..R {
                            acc[a][c] = $fmadd(xv[a], yv, acc[a][c]);
                        }
                    }
                }
                $sums(&acc)
            }
        }
    };
}

// Tiles fill the vector registers: R·C accumulators, R row vectors and one
// column vector (13 of AVX2's 16, 31 of AVX-512's 32). Each column vector
// loaded, the one stream from L2, feeds R multiply-adds. A projection block
// takes BLOCK·V accumulators, V pixel vectors and one weight (10 of 16, 19
// of 32), so that each broadcast weight feeds V products.
#[cfg(target_arch = "x86_64")]
kernel!(
    avx2, "avx2,fma", lanes: 4, tile: 3 x 3, projection: 1,
    _mm256_setzero_pd, _mm256_set1_pd, _mm256_loadu_pd, _mm256_storeu_pd,
    _mm256_fmadd_pd, _mm256_mul_pd, _mm256_add_pd, super::lane_sums::avx2
);
#[cfg(target_arch = "x86_64")]
kernel!(
    avx512, "avx512f,avx2,fma", lanes: 8, tile: 6 x 4, projection: 2,
    _mm512_setzero_pd, _mm512_set1_pd, _mm512_loadu_pd, _mm512_storeu_pd,
    _mm512_fmadd_pd, _mm512_mul_pd, _mm512_add_pd, super::lane_sums::avx512
);

/// The lane sums of a tile's accumulators, once per tile and chunk of
/// pixels. With short chunks (many samples share the cache), storing each
/// vector and summing it lane by lane cost about 5 % of a training at
/// k = 200, so the AVX-512 route sums eight vectors at once in registers.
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
    pub(super) fn avx512(acc: &[[__m512d; 4]; 6]) -> [[f64; 4]; 6] {
        let mut sums = [[0.0; 4]; 6];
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
        // k from 2 (below every tile size) past the tiles' multiples; m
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
                let (fast, fast_mean) = centred_gram_on(route, &cols, 4.0).expect("sound");
                // Summed in the same order as the reference's.
                prop_assert_eq!(&fast_mean, &mean);
                for (a, b) in fast.iter().zip(reference.iter()) {
                    prop_assert!((a - b).abs() <= tol, "{route:?}: {a} vs {b}");
                }
                prop_assert_eq!(&fast, &fast.transpose());
            }
        }

        #[test]
        fn every_projection_route_equals_the_naive_product(
            samples in samples_strategy(),
            l in 1usize..20,
        ) {
            let (k, m) = (samples.len(), samples[0].len());
            let mean = means(&samples);
            let v = DMatrix::from_fn(k, l, |j, c| ((j * 7 + c * 3) % 11) as f64 / 11.0 - 0.5);
            let cols: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
            let centred = Centred { cols: &cols, mean: &mean };
            let portable = project_on(Route::Portable, &centred, &v);
            // The naive sum in the same order, each product rounded: equal.
            for p in 0..m {
                for c in 0..l {
                    let naive = (0..k).fold(0.0, |s, j| s + (samples[j][p] - mean[p]) * v[(j, c)]);
                    prop_assert_eq!(portable[p * l + c], naive);
                }
            }
            for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
                prop_assert_eq!(&project_on(route, &centred, &v), &portable, "{:?}", route);
            }
        }
    }

    #[test]
    fn a_long_chunked_product_matches_to_rounding() {
        // Several chunks of pixels, with overlapping end tiles at k = 9 and
        // several tiles of each kind along the diagonal at k = 23.
        for (m, k) in [(70_001, 9), (30_011, 23)] {
            let samples: Vec<Vec<f64>> = (0..k)
                .map(|j| (0..m).map(|p| ((p * (j + 3)) % 17) as f64 / 17.0).collect())
                .collect();
            let mean = means(&samples);
            let reference = naive(&samples, &mean);
            let cols: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
            for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
                let (fast, fast_mean) = centred_gram_on(route, &cols, 1.0).expect("sound");
                assert_eq!(fast_mean, mean);
                let scale = reference.diagonal().max();
                let err = (&fast - &reference).abs().max();
                assert!(err <= 1e-12 * scale, "{route:?}, k = {k}: {err}");
            }
        }
    }

    #[test]
    fn every_route_refuses_a_value_out_of_bounds_anywhere() {
        let (m, k) = (3001, 13);
        for (j, p) in [(0, 0), (6, 1500), (12, 3000)] {
            for bad in [f64::NAN, f64::INFINITY, -2.0] {
                let mut samples = vec![vec![0.25; m]; k];
                samples[j][p] = bad;
                let cols: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
                for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
                    assert!(
                        centred_gram_on(route, &cols, 1.0).is_none(),
                        "{route:?}: {bad} at sample {j}, pixel {p}"
                    );
                }
            }
        }
    }
}
