//! The fused pass of the front end: mean filter, MaxDiff, threshold and
//! 8-neighbour cleanup row by row, without the intermediate images.
//!
//! Two identities make the fusion exact, not approximate:
//! - MaxDiff is max − min of the channels (see [`max_diff`](super::max_diff)),
//!   and rounding a window sum to its mean is monotone, so the MaxDiff of
//!   the three channel means is `round(max sum / n) − round(min sum / n)`:
//!   two divisions per pixel instead of three, and no filtered image.
//! - The cleanup of row y needs only binary rows y − 1, y, y + 1, so a ring
//!   of three rows replaces the binary image.
//!
//! Windows up to 11×11 take the planar form of this pass
//! ([`super::planar`], SIMD kernels chosen at run time); this interleaved
//! form serves the larger ones.
//!
//! The step-by-step functions are the reference; `tests/algorithms/vision_pipeline.rs`
//! and the tests of `super::planar` check that both forms give
//! bit-identical masks on random images.

use super::filter::{BoxSums, NarrowDivider, RoundingDivider};
use super::mask::erode_row;
use super::threshold::histogram_of;
use super::{Threshold, VisionError};

/// Streams the MaxDiff rows of the mean-filtered image.
struct MaxDiffRows<'a> {
    sums: BoxSums<'a>,
    divider: RoundingDivider,
    narrow: Option<NarrowDivider>,
    row_sums: Vec<u32>,
    narrow_sums: Vec<u16>,
    spread: Vec<u16>,
}

impl<'a> MaxDiffRows<'a> {
    fn new(src: &'a [u8], width: u32, height: u32, radius: u32) -> Result<Self, VisionError> {
        let sums = BoxSums::new(src, width, height, radius)?;
        let divider = RoundingDivider::new(sums.window_len());
        let narrow = divider.narrow();
        let len = 3 * width as usize;
        let (wide_len, narrow_len) = if narrow.is_some() { (0, len) } else { (len, 0) };
        Ok(Self {
            sums,
            divider,
            narrow,
            row_sums: vec![0; wide_len],
            narrow_sums: vec![0; narrow_len],
            spread: vec![0; narrow_len.saturating_sub(2)],
        })
    }

    fn next_row(&mut self, out: &mut [u8]) {
        if let Some(d) = self.narrow {
            // In 16-bit lanes, the max − min of every three consecutive
            // interleaved sums is computed, three times the work needed
            // but vectorised; every third value is a pixel's MaxDiff.
            self.sums.next_row_narrow(&mut self.narrow_sums);
            let s = &self.narrow_sums;
            let len = s.len();
            let (a, b, c) = (&s[..len - 2], &s[1..len - 1], &s[2..]);
            for (((q, &x), &y), &z) in self.spread.iter_mut().zip(a).zip(b).zip(c) {
                *q = d.divide(x.max(y).max(z)) - d.divide(x.min(y).min(z));
            }
            for (o, &q) in out.iter_mut().zip(self.spread.iter().step_by(3)) {
                *o = q as u8;
            }
            return;
        }
        self.sums.next_row(&mut self.row_sums);
        let divider = self.divider;
        for (o, p) in out.iter_mut().zip(self.row_sums.chunks_exact(3)) {
            let (hi, lo) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
            *o = divider.divide(hi) - divider.divide(lo);
        }
    }
}

/// The binary silhouette bytes (0/1, row-major) of an interleaved RGB image
/// of exactly 3·width·height bytes, and the threshold used.
pub(super) fn silhouette_bytes(
    src: &[u8],
    width: u32,
    height: u32,
    radius: u32,
    threshold: Threshold,
    cleanup: bool,
    hysteresis: bool,
) -> Result<(Vec<u8>, u8), VisionError> {
    let route = super::planar::Route::detect();
    let cut = Cut {
        threshold,
        cleanup,
        hysteresis,
    };
    if let Some(out) = super::planar::silhouette_bytes_on(route, src, width, height, radius, cut)? {
        return Ok(out);
    }
    interleaved_silhouette_bytes(src, width, height, radius, cut)
}

/// How the fused pass cuts the MaxDiff image: the
/// [`PreprocessorConfig`](super::PreprocessorConfig) fields it reads.
#[derive(Debug, Clone, Copy)]
pub(super) struct Cut {
    pub(super) threshold: Threshold,
    pub(super) cleanup: bool,
    pub(super) hysteresis: bool,
}

impl Cut {
    /// The lower threshold of the hysteresis where it applies (below `t`).
    pub(super) fn low(&self, histogram: &[u64; 256], t: u8) -> Option<u8> {
        let on = self.hysteresis && self.threshold.needs_histogram();
        on.then(|| super::hysteresis::low_threshold(histogram, t))
            .filter(|&low| low < t)
    }
}

/// [`silhouette_bytes`] on interleaved rows: the path for windows too large
/// for the planar pass's 16-bit lanes, and its reference in the tests.
pub(super) fn interleaved_silhouette_bytes(
    src: &[u8],
    width: u32,
    height: u32,
    radius: u32,
    cut: Cut,
) -> Result<(Vec<u8>, u8), VisionError> {
    let Cut {
        threshold, cleanup, ..
    } = cut;
    let (w, h) = (width as usize, height as usize);
    let mut rows = MaxDiffRows::new(src, width, height, radius)?;
    if threshold.needs_histogram() {
        // The threshold depends on the whole image: keep its MaxDiff.
        let mut max_diff = vec![0u8; w * h];
        for row in max_diff.chunks_exact_mut(w) {
            rows.next_row(row);
        }
        let counts = histogram_of(&max_diff);
        let t = threshold.resolve(&counts);
        let low = cut.low(&counts, t);
        let mut mask = binarize_and_clean(w, h, t, low, cleanup, |y, row| {
            row.copy_from_slice(&max_diff[y * w..(y + 1) * w]);
        });
        if low.is_some() {
            super::hysteresis::keep_connected(&mut mask, w);
        }
        Ok((mask, t))
    } else {
        let t = threshold.resolve(&[0; 256]);
        let mask = binarize_and_clean(w, h, t, None, cleanup, |_, row| rows.next_row(row));
        Ok((mask, t))
    }
}

/// Thresholds the MaxDiff rows that `next` writes (called for y = 0, 1, …
/// in order) and, with `cleanup`, erodes them through a ring of three rows;
/// with a lower threshold `low`, cut at both
/// ([`binarize_pair_row`](super::hysteresis::binarize_pair_row)).
fn binarize_and_clean(
    w: usize,
    h: usize,
    t: u8,
    low: Option<u8>,
    cleanup: bool,
    mut next: impl FnMut(usize, &mut [u8]),
) -> Vec<u8> {
    let mut out = vec![0u8; w * h];
    let mut max_diff = vec![0u8; w];
    if !cleanup {
        for (y, out_row) in out.chunks_exact_mut(w).enumerate() {
            next(y, &mut max_diff);
            binarize_row(&max_diff, t, low, out_row);
        }
        return out;
    }
    let mut ring = [vec![0u8; w], vec![0u8; w], vec![0u8; w]];
    let mut vertical = vec![0u8; w];
    for y in 0..h {
        next(y, &mut max_diff);
        binarize_row(&max_diff, t, low, &mut ring[y % 3]);
        if y >= 2 {
            let centre = y - 1;
            erode_row(
                &ring[(y - 2) % 3],
                &ring[centre % 3],
                &ring[y % 3],
                &mut vertical,
                &mut out[centre * w..(centre + 1) * w],
            );
        }
    }
    out
}

#[inline]
fn binarize_row(max_diff: &[u8], t: u8, low: Option<u8>, out: &mut [u8]) {
    if let Some(low) = low {
        return super::hysteresis::binarize_pair_row(max_diff, t, low, out);
    }
    for (o, &v) in out.iter_mut().zip(max_diff) {
        *o = u8::from(v > t);
    }
}
