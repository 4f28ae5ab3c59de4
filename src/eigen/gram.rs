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
//!   products carry no rounding error at all.

use nalgebra::DMatrix;

/// Binary samples packed 64 pixels to a `u64`, sample after sample.
#[derive(Debug, Clone)]
pub(crate) struct PackedMasks {
    words: usize,
    count: usize,
    bits: Vec<u64>,
}

impl PackedMasks {
    /// Packs samples given as bytes that are each 0 or 1 (non-zero is 1).
    pub(crate) fn pack<'a>(samples: impl ExactSizeIterator<Item = &'a [u8]>, m: usize) -> Self {
        let words = m.div_ceil(64);
        let count = samples.len();
        let mut bits = vec![0u64; words * count];
        for (j, s) in samples.enumerate() {
            let row = &mut bits[j * words..(j + 1) * words];
            for (w, chunk) in row.iter_mut().zip(s.chunks(64)) {
                let mut word = 0u64;
                for (b, &v) in chunk.iter().enumerate() {
                    word |= u64::from(v != 0) << b;
                }
                *w = word;
            }
        }
        Self { words, count, bits }
    }

    /// The packed words of sample `j`.
    pub(crate) fn sample(&self, j: usize) -> &[u64] {
        &self.bits[j * self.words..(j + 1) * self.words]
    }

    /// Foreground count per pixel over all samples.
    pub(crate) fn pixel_counts(&self, m: usize) -> Vec<u32> {
        let mut counts = vec![0u32; m];
        for j in 0..self.count {
            for_each_set_bit(self.sample(j), |p| counts[p] += 1);
        }
        counts
    }

    /// Raw (uncentred) inner products `xⁱ·xʲ`, exact.
    pub(crate) fn raw_gram(&self) -> Vec<u64> {
        let k = self.count;
        let mut r = vec![0u64; k * k];
        for i in 0..k {
            let a = self.sample(i);
            for j in i..k {
                let b = self.sample(j);
                let dot: u64 = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| u64::from((x & y).count_ones()))
                    .sum();
                r[i * k + j] = dot;
                r[j * k + i] = dot;
            }
        }
        r
    }
}

/// Calls `f(p)` for every set bit p of a packed sample, in increasing order.
pub(crate) fn for_each_set_bit(words: &[u64], mut f: impl FnMut(usize)) {
    for (w, &word) in words.iter().enumerate() {
        let mut bits = word;
        while bits != 0 {
            f(w * 64 + bits.trailing_zeros() as usize);
            bits &= bits - 1;
        }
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
        (1usize..200, 2usize..12).prop_flat_map(|(m, k)| {
            (
                Just(m),
                prop::collection::vec(prop::collection::vec(0u8..2, m), k),
            )
        })
    }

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
        fn set_bits_are_the_foreground(bytes in prop::collection::vec(0u8..2, 1..300)) {
            let packed = PackedMasks::pack(std::iter::once(bytes.as_slice()), bytes.len());
            let mut seen = Vec::new();
            for_each_set_bit(packed.sample(0), |p| seen.push(p));
            let expected: Vec<usize> = (0..bytes.len()).filter(|&p| bytes[p] == 1).collect();
            prop_assert_eq!(seen, expected);
        }
    }
}
