//! The k×k Gram matrix of the mean-centred samples, `G = X Xᵀ` with the
//! rows of `X` being `xⁱ − μ` (paper §5.2, after its reference [8]).
//!
//! Two routes compute it:
//! - grey samples take the dense, vectorised kernel of
//!   [`dense`](super::dense), which centres as it multiplies;
//! - binary samples (masks) are packed 64 pixels to a word, the raw inner
//!   products `xⁱ·xʲ` are exact integer popcounts of `xⁱ AND xʲ`, and the
//!   centring is applied afterwards as `G = J R J` with `J = I − 11ᵀ/k`.
//!   The packed route reads 1/64 of the memory of the f64 route and its raw
//!   products carry no rounding error at all. The popcount is AVX-512
//!   VPOPCNTDQ or POPCNT where the CPU has them (checked at run time), and
//!   no step looks at a bit's value, so the cost does not depend on the
//!   pattern of the masks; nor does the components' projection, which
//!   reads the bits as 0 and 1 ([`Samples`] for [`PackedMasks`]).

use super::dense::Samples;
use nalgebra::DMatrix;

/// Binary samples packed 64 pixels to a `u64`, sample after sample, with
/// the foreground count of each pixel.
#[derive(Debug, Clone)]
pub(crate) struct PackedMasks {
    pixels: usize,
    words: usize,
    count: usize,
    bits: Vec<u64>,
    counts: Vec<u32>,
}

impl PackedMasks {
    /// Packs samples of `m` bytes, each 0 or 1 (non-zero is 1), and counts
    /// each pixel's foreground over them: one pass over the bytes, whose
    /// cost does not depend on their values.
    pub(crate) fn pack<'a>(samples: impl ExactSizeIterator<Item = &'a [u8]>, m: usize) -> Self {
        let words = m.div_ceil(64);
        let count = samples.len();
        let mut bits = vec![0u64; words * count];
        let mut counts = vec![0u32; m];
        for (row, s) in bits.chunks_exact_mut(words.max(1)).zip(samples) {
            let s = &s[..m];
            for (w, chunk) in row.iter_mut().zip(s.chunks(64)) {
                *w = word_of(chunk);
            }
            for (c, &v) in counts.iter_mut().zip(s) {
                *c += u32::from(v != 0);
            }
        }
        Self {
            pixels: m,
            words,
            count,
            bits,
            counts,
        }
    }

    /// The packed words of sample `j`.
    pub(crate) fn sample(&self, j: usize) -> &[u64] {
        &self.bits[j * self.words..(j + 1) * self.words]
    }

    /// Foreground count per pixel over all samples.
    pub(crate) fn pixel_counts(&self) -> &[u32] {
        &self.counts
    }

    /// Raw (uncentred) inner products `xⁱ·xʲ`, exact, by the fastest
    /// popcount this CPU has.
    pub(crate) fn raw_gram(&self) -> Vec<u64> {
        self.raw_gram_on(Popcount::detect())
    }

    /// [`raw_gram`](Self::raw_gram) by a chosen popcount; one this CPU
    /// does not have takes the portable one. Every route counts exactly,
    /// so all give the same matrix.
    pub(crate) fn raw_gram_on(&self, route: Popcount) -> Vec<u64> {
        let route = if route.runs_here() {
            route
        } else {
            Popcount::Portable
        };
        match route {
            // SAFETY: `runs_here` found POPCNT on this CPU.
            #[cfg(target_arch = "x86_64")]
            Popcount::Scalar => unsafe { popcount::scalar(self) },
            // SAFETY: `runs_here` found AVX-512F and VPOPCNTDQ on this CPU.
            #[cfg(target_arch = "x86_64")]
            Popcount::Avx512 => unsafe { popcount::avx512(self) },
            Popcount::Portable => self.raw_gram_by(|a, b| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| u64::from((x & y).count_ones()))
                    .sum()
            }),
        }
    }

    /// The raw Gram matrix with `dot` the popcount of the AND of two
    /// packed samples.
    #[inline(always)]
    fn raw_gram_by(&self, dot: impl Fn(&[u64], &[u64]) -> u64) -> Vec<u64> {
        let k = self.count;
        let mut r = vec![0u64; k * k];
        for i in 0..k {
            let a = self.sample(i);
            for j in i..k {
                let d = dot(a, self.sample(j));
                r[i * k + j] = d;
                r[j * k + i] = d;
            }
        }
        r
    }
}

/// The word of up to 64 bytes, bit b set where byte b is not zero.
fn word_of(chunk: &[u8]) -> u64 {
    #[cfg(target_arch = "x86_64")]
    if let Ok(whole) = <&[u8; 64]>::try_from(chunk) {
        use std::arch::x86_64::{
            __m128i, _mm_cmpeq_epi8, _mm_loadu_si128, _mm_movemask_epi8, _mm_setzero_si128,
        };
        // 16 bytes to a compare and a mask.
        let mut zeros = 0u64;
        for (q, sixteen) in whole.chunks_exact(16).enumerate() {
            // SAFETY: SSE2 is part of x86-64; `sixteen` is 16 readable
            // bytes, and the load is unaligned.
            let mask = unsafe {
                let v = _mm_loadu_si128(sixteen.as_ptr().cast::<__m128i>());
                _mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128()))
            };
            zeros |= u64::from(mask as u16) << (16 * q);
        }
        return !zeros;
    }
    chunk
        .iter()
        .enumerate()
        .fold(0, |word, (b, &v)| word | (u64::from(v != 0) << b))
}

impl Samples for PackedMasks {
    fn count(&self) -> usize {
        self.count
    }

    fn pixels(&self) -> usize {
        self.pixels
    }

    /// The pixels as 0.0 and 1.0; `first` is a multiple of 64, as every
    /// projection chunk starts.
    #[inline(always)]
    fn fill(&self, j: usize, first: usize, dst: &mut [f64]) {
        assert!(first.is_multiple_of(64), "chunks start at a word");
        let words = &self.sample(j)[first / 64..];
        for (&word, pixels) in words.iter().zip(dst.chunks_mut(64)) {
            for (b, d) in pixels.iter_mut().enumerate() {
                *d = f64::from(((word >> b) & 1) as u32);
            }
        }
    }
}

/// A popcount for the raw Gram matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Popcount {
    /// `u64::count_ones` as the target's baseline compiles it.
    Portable,
    /// x86-64 POPCNT, one word at a time.
    #[cfg(target_arch = "x86_64")]
    Scalar,
    /// x86-64 AVX-512 VPOPCNTDQ, eight words at a time.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Popcount {
    /// The fastest popcount this CPU has.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if Self::Avx512.runs_here() {
                return Self::Avx512;
            }
            if Self::Scalar.runs_here() {
                return Self::Scalar;
            }
        }
        Self::Portable
    }

    /// Whether this CPU has the route's instructions.
    pub(crate) fn runs_here(self) -> bool {
        match self {
            Self::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Self::Scalar => std::arch::is_x86_feature_detected!("popcnt"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vpopcntdq")
                    && std::arch::is_x86_feature_detected!("popcnt")
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod popcount {
    use super::PackedMasks;
    use std::arch::x86_64::{
        __m512i, _mm512_add_epi64, _mm512_and_si512, _mm512_loadu_si512, _mm512_popcnt_epi64,
        _mm512_reduce_add_epi64, _mm512_setzero_si512,
    };

    /// Four words at a time into four counts, so that the POPCNTs do not
    /// wait on one sum.
    #[target_feature(enable = "popcnt")]
    pub(super) fn scalar(p: &PackedMasks) -> Vec<u64> {
        p.raw_gram_by(|a, b| {
            let mut sums = [0u64; 4];
            let ((xs, x_tail), (ys, y_tail)) = (a.as_chunks::<4>(), b.as_chunks::<4>());
            for (x, y) in xs.iter().zip(ys) {
                for ((s, u), v) in sums.iter_mut().zip(x).zip(y) {
                    *s += u64::from((u & v).count_ones());
                }
            }
            let rest: u64 = x_tail
                .iter()
                .zip(y_tail)
                .map(|(u, v)| u64::from((u & v).count_ones()))
                .sum();
            sums.iter().sum::<u64>() + rest
        })
    }

    #[target_feature(enable = "avx512f,avx512vpopcntdq,popcnt")]
    pub(super) fn avx512(p: &PackedMasks) -> Vec<u64> {
        p.raw_gram_by(|a, b| dot(a, b))
    }

    #[target_feature(enable = "avx512f,avx512vpopcntdq,popcnt")]
    fn dot(a: &[u64], b: &[u64]) -> u64 {
        let (xs, x_tail) = a.as_chunks::<8>();
        let (ys, y_tail) = b.as_chunks::<8>();
        let mut acc = _mm512_setzero_si512();
        for (x, y) in xs.iter().zip(ys) {
            // SAFETY: each chunk is 8 readable u64; the loads are unaligned.
            let (x, y) = unsafe {
                (
                    _mm512_loadu_si512(x.as_ptr().cast::<__m512i>()),
                    _mm512_loadu_si512(y.as_ptr().cast::<__m512i>()),
                )
            };
            acc = _mm512_add_epi64(acc, _mm512_popcnt_epi64(_mm512_and_si512(x, y)));
        }
        let rest: u64 = x_tail
            .iter()
            .zip(y_tail)
            .map(|(u, v)| u64::from((u & v).count_ones()))
            .sum();
        _mm512_reduce_add_epi64(acc) as u64 + rest
    }
}

/// Centres a raw Gram matrix: `G_ij = R_ij − r_i − r_j + g` with `r_i` the
/// row means of `R` and `g` its grand mean, which is `(xⁱ−μ)·(xʲ−μ)`.
pub(crate) fn double_centre(raw: &[u64], k: usize) -> DMatrix<f64> {
    let kf = k as f64;
    // Row sums are at most k·m, exact in u64 and in f64 below 2^53.
    let row_sums: Vec<u64> = (0..k)
        .map(|i| raw[i * k..(i + 1) * k].iter().sum())
        .collect();
    let total: u64 = row_sums.iter().sum();
    let grand = total as f64 / (kf * kf);
    DMatrix::from_fn(k, k, |i, j| {
        raw[i * k + j] as f64 - row_sums[i] as f64 / kf - row_sums[j] as f64 / kf + grand
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Naive reference: centre in f64, then every inner product by a loop.
    fn naive_gram(samples: &[Vec<u8>], m: usize) -> DMatrix<f64> {
        let k = samples.len();
        let mut mean = vec![0.0; m];
        for s in samples {
            for (mu, &v) in mean.iter_mut().zip(s) {
                *mu += f64::from(v) / k as f64;
            }
        }
        DMatrix::from_fn(k, k, |i, j| {
            (0..m)
                .map(|p| {
                    (f64::from(samples[i][p]) - mean[p]) * (f64::from(samples[j][p]) - mean[p])
                })
                .sum()
        })
    }

    fn samples_strategy() -> impl Strategy<Value = (usize, Vec<Vec<u8>>)> {
        // m past 8 words, so that the vector popcount and its tail both run.
        (1usize..1200, 2usize..12).prop_flat_map(|(m, k)| {
            (
                Just(m),
                prop::collection::vec(prop::collection::vec(0u8..2, m), k),
            )
        })
    }

    #[cfg(target_arch = "x86_64")]
    const ROUTES: [Popcount; 3] = [Popcount::Portable, Popcount::Scalar, Popcount::Avx512];
    #[cfg(not(target_arch = "x86_64"))]
    const ROUTES: [Popcount; 1] = [Popcount::Portable];

    proptest! {
        #[test]
        fn packed_gram_equals_naive((m, samples) in samples_strategy()) {
            let k = samples.len();
            let packed = PackedMasks::pack(samples.iter().map(|s| s.as_slice()), m);
            let fast = double_centre(&packed.raw_gram(), k);
            let naive = naive_gram(&samples, m);
            let tol = 16.0 * f64::EPSILON * (m as f64) * (k as f64);
            for (a, b) in fast.iter().zip(naive.iter()) {
                prop_assert!((a - b).abs() <= tol, "{a} vs {b}");
            }
        }

        #[test]
        fn every_popcount_gives_the_naive_counts((m, samples) in samples_strategy()) {
            let k = samples.len();
            let packed = PackedMasks::pack(samples.iter().map(|s| s.as_slice()), m);
            let naive: Vec<u64> = (0..k * k)
                .map(|ij| {
                    let (i, j) = (ij / k, ij % k);
                    (0..m).map(|p| u64::from(samples[i][p] & samples[j][p])).sum()
                })
                .collect();
            for route in ROUTES.into_iter().filter(|r| r.runs_here()) {
                prop_assert_eq!(&packed.raw_gram_on(route), &naive, "{:?}", route);
            }
        }

        #[test]
        fn mask_projection_on_every_route_equals_the_foreground_sums(
            (m, samples) in samples_strategy(),
            l in 1usize..12,
        ) {
            use crate::eigen::dense::{Route, project_on};
            let k = samples.len();
            let packed = PackedMasks::pack(samples.iter().map(|s| s.as_slice()), m);
            let v = DMatrix::from_fn(k, l, |j, c| ((j * 5 + c * 7) % 13) as f64 / 13.0 - 0.4);
            // The weights of the foreground samples alone, added in order.
            let mut naive = vec![0.0; m * l];
            for (j, s) in samples.iter().enumerate() {
                for (p, _) in s.iter().enumerate().filter(|(_, b)| **b != 0) {
                    for c in 0..l {
                        naive[p * l + c] += v[(j, c)];
                    }
                }
            }
            #[cfg(target_arch = "x86_64")]
            let routes = [Route::Portable, Route::Avx2, Route::Avx512];
            #[cfg(not(target_arch = "x86_64"))]
            let routes = [Route::Portable];
            for route in routes.into_iter().filter(|r| r.runs_here()) {
                prop_assert_eq!(&project_on(route, &packed, &v), &naive, "{:?}", route);
            }
        }

        #[test]
        fn packing_keeps_every_pixel(bytes in prop::collection::vec(0u8..4, 1..300)) {
            // Any non-zero byte is foreground.
            let m = bytes.len();
            let packed = PackedMasks::pack([bytes.as_slice(), bytes.as_slice()].into_iter(), m);
            let counts: Vec<u32> = bytes.iter().map(|&b| 2 * u32::from(b != 0)).collect();
            prop_assert_eq!(packed.pixel_counts(), counts.as_slice());
            let mut values = vec![0.0; m];
            packed.fill(1, 0, &mut values);
            let expected: Vec<f64> = bytes.iter().map(|&b| f64::from(u8::from(b != 0))).collect();
            prop_assert_eq!(values, expected);
        }
    }
}
