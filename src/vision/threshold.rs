//! Binarisation of the MaxDiff image (paper §4.1): a fixed threshold, or an
//! automatic one from Otsu's method on the MaxDiff histogram.
//!
//! A pixel is foreground when its MaxDiff value is **strictly above** the
//! threshold (OpenCV's `THRESH_BINARY`), so threshold 255 gives an empty
//! mask and threshold 0 keeps every pixel with any colour at all.
//!
//! Otsu's method (N. Otsu, IEEE Trans. SMC 9, 1979) picks the threshold `t`
//! that maximises the between-class variance of the two classes
//! `{v ≤ t}` and `{v > t}`:
//!
//! ```text
//! σ_B²(t) = ω₀ ω₁ (μ₁ − μ₀)²
//! ```
//!
//! with ω the class pixel counts and μ the class means. The paper asks for
//! stable behaviour under varying brightness; Otsu adapts the threshold to
//! the lighting of each image. Two choices are made here:
//! - **ties** go to the smallest `t` (as in OpenCV), so an empty band of the
//!   histogram between the classes resolves to its lower end;
//! - **a floor**: an image with no part in view has a unimodal, grey
//!   histogram, which Otsu would still split in two. [`Threshold::Otsu`]
//!   therefore never goes below its `min`, and a histogram with a single
//!   occupied value yields that value (an empty mask).
//!
//! ```
//! use eyeinhand::vision::{Threshold, otsu_threshold};
//!
//! let mut histogram = [0u64; 256];
//! histogram[10] = 900; // grey table
//! histogram[150] = 100; // a part
//! assert_eq!(otsu_threshold(&histogram), Some(10));
//! assert_eq!(Threshold::Otsu { min: 30 }.resolve(&histogram), 30);
//! assert_eq!(Threshold::Fixed(60).resolve(&histogram), 60);
//! ```

use super::input::grey_bytes;
use super::{Mask, VisionError};
use image::GrayImage;
use serde::{Deserialize, Serialize};

/// How the MaxDiff image is binarised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Threshold {
    /// Foreground where MaxDiff is above this value.
    Fixed(u8),
    /// Foreground where MaxDiff is above Otsu's threshold of the image's
    /// MaxDiff histogram, or above `min` where Otsu's is lower.
    Otsu {
        /// The smallest threshold Otsu may choose.
        min: u8,
    },
}

impl Default for Threshold {
    /// `Otsu { min: 30 }`: adapts to the lighting, while a grey table
    /// alone (MaxDiff mostly below 30 after the mean filter) stays empty.
    fn default() -> Self {
        Threshold::Otsu { min: 30 }
    }
}

impl Threshold {
    /// The threshold for an image with this MaxDiff histogram.
    pub fn resolve(&self, histogram: &[u64; 256]) -> u8 {
        match *self {
            Threshold::Fixed(t) => t,
            Threshold::Otsu { min } => otsu_threshold(histogram).map_or(min, |t| t.max(min)),
        }
    }

    /// Whether [`resolve`](Self::resolve) needs the histogram at all.
    pub fn needs_histogram(&self) -> bool {
        matches!(self, Threshold::Otsu { .. })
    }
}

/// The histogram of a grey image: `histogram[v]` pixels have value `v`.
///
/// Errors: a zero-sized image or a buffer of the wrong length.
pub fn histogram(image: &GrayImage) -> Result<[u64; 256], VisionError> {
    Ok(histogram_of(grey_bytes(image)?))
}

/// The histogram of a byte slice.
///
/// Four partial histograms let consecutive equal values (the common case in
/// a grey background) increment different counters instead of waiting on
/// one another's stores.
pub(super) fn histogram_of(values: &[u8]) -> [u64; 256] {
    let mut out = [0u64; 256];
    // u32 partial counts are flushed before they could overflow.
    for block in values.chunks(1 << 30) {
        let mut partial = [[0u32; 256]; 4];
        let mut quads = block.chunks_exact(4);
        for q in &mut quads {
            partial[0][q[0] as usize] += 1;
            partial[1][q[1] as usize] += 1;
            partial[2][q[2] as usize] += 1;
            partial[3][q[3] as usize] += 1;
        }
        for &v in quads.remainder() {
            partial[0][v as usize] += 1;
        }
        for p in &partial {
            for (o, &c) in out.iter_mut().zip(p) {
                *o += u64::from(c);
            }
        }
    }
    out
}

/// Otsu's threshold of a histogram (see the [module docs](self)); `None`
/// for an empty histogram. With one occupied value `v` it is `v`.
pub fn otsu_threshold(histogram: &[u64; 256]) -> Option<u8> {
    let total: u64 = histogram.iter().sum();
    if total == 0 {
        return None;
    }
    let total_sum: f64 = histogram
        .iter()
        .enumerate()
        .map(|(v, &c)| v as f64 * c as f64)
        .sum();
    let first = histogram.iter().position(|&c| c > 0)? as u8;
    let (mut n0, mut s0) = (0u64, 0f64);
    let (mut best, mut best_t) = (0f64, first);
    for (t, &count) in histogram.iter().enumerate() {
        n0 += count;
        s0 += t as f64 * count as f64;
        let n1 = total - n0;
        if n0 == 0 || n1 == 0 {
            continue;
        }
        let mean0 = s0 / n0 as f64;
        let mean1 = (total_sum - s0) / n1 as f64;
        let sigma = n0 as f64 * n1 as f64 * (mean1 - mean0).powi(2);
        if sigma > best {
            best = sigma;
            best_t = t as u8;
        }
    }
    Some(best_t)
}

/// The mask of pixels whose value is above `threshold`.
///
/// Errors: a zero-sized image or a buffer of the wrong length.
pub fn binarize(image: &GrayImage, threshold: u8) -> Result<Mask, VisionError> {
    let values = grey_bytes(image)?;
    let data = values.iter().map(|&v| u8::from(v > threshold)).collect();
    Mask::from_vec(image.width(), image.height(), data)
}
