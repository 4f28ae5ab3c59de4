//! Hysteresis thresholding of the silhouette (as in Canny's edge
//! detector): the pixels above the front end's threshold mark the parts,
//! and each part takes in every pixel above a lower threshold that is
//! 8-connected to it.
//!
//! Why: a stain (the paper's §9: "robust even when ... objects are
//! soiled") darkens or greys a patch of a part's face, and its MaxDiff
//! (eq. 1) falls by about the stain's contrast. On a thin web between a
//! hole and the rim, or on a shaded flank, that is enough to drop below
//! Otsu's threshold: the hole opens to the outside, so
//! [`Mask::fill_holes`](super::Mask::fill_holes) no longer fills it, and
//! the area, centroid and axis the servo codes move (the green 3-hole slat
//! converged 3 mm off under `Soiling::default()`). The stained pixels stay
//! well above the table's MaxDiff, so the lower threshold takes them back;
//! a pixel above it that touches no part (dust on the table, a faint
//! shadow) stays out.
//!
//! It is off by default ([`PreprocessorConfig::hysteresis`]): it also
//! pushes a silhouette's rim out into a blurred edge, and the eigenspace
//! crop read from it then lost a nut's yaw under the combined appearance.
//!
//! [`PreprocessorConfig::hysteresis`]: super::PreprocessorConfig::hysteresis
//!
//! The lower threshold is halfway from the mean MaxDiff of the pixels at
//! or below the threshold (the table) to the threshold, and at least
//! [`LOW_THRESHOLD`]: it follows a table whose MaxDiff a tinted light has
//! raised, so the growth never floods it.
//!
//! ```
//! use eyeinhand::image::{Rgb, RgbImage};
//! use eyeinhand::vision::Preprocessor;
//!
//! // A red 40 × 20 px bar on a grey table with a dark stain across its
//! // middle: MaxDiff 60 there, 160 on the clean face.
//! let image = RgbImage::from_fn(80, 40, |x, y| {
//!     let bar = (20..60).contains(&x) && (10..30).contains(&y);
//!     match (bar, (38..42).contains(&x)) {
//!         (true, false) => Rgb([200, 40, 40]),
//!         (true, true) => Rgb([80, 20, 20]),
//!         _ => Rgb([120, 120, 120]),
//!     }
//! });
//! let front_end = |hysteresis| {
//!     Preprocessor::builder()
//!         .largest_component(false)
//!         .hysteresis(hysteresis)
//!         .build()
//! };
//! // Otsu's threshold puts the stain with the table; the lower threshold
//! // takes it back.
//! assert_eq!(front_end(true)?.silhouette(&image)?.components().len(), 1);
//! assert_eq!(front_end(false)?.silhouette(&image)?.components().len(), 2);
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::Mask;

/// The smallest lower threshold: 30, the front end's default Otsu floor,
/// above the grey table's texture and sensor noise after the mean filter
/// (the sub-pixel outline grows into the same pixels,
/// [`subpixel_area::LOW_THRESHOLD`](super::subpixel_area::LOW_THRESHOLD)).
pub const LOW_THRESHOLD: u8 = super::subpixel_area::LOW_THRESHOLD;

/// The lower threshold for the threshold `t` of an image whose MaxDiff
/// histogram is `histogram` (see the module docs), at most `t`.
pub(super) fn low_threshold(histogram: &[u64; 256], t: u8) -> u8 {
    let (mut count, mut sum) = (0u64, 0u64);
    for (v, &n) in histogram.iter().enumerate().take(usize::from(t) + 1) {
        count += n;
        sum += v as u64 * n;
    }
    if count == 0 {
        return t;
    }
    let table = sum / count;
    let low = (table + u64::from(t)) / 2;
    (low as u8).max(LOW_THRESHOLD).min(t)
}

/// One MaxDiff row cut at both thresholds (`low` < `t`): bit 0 set above
/// `t`, bit 1 above `low`. The 8-neighbour cleanup's erosion (a bitwise
/// and) then cleans both cuts at once.
#[inline(always)]
pub(super) fn binarize_pair_row(max_diff: &[u8], t: u8, low: u8, out: &mut [u8]) {
    for (o, &v) in out.iter_mut().zip(max_diff) {
        *o = u8::from(v > t) | (u8::from(v > low) << 1);
    }
}

/// Turns the cut of [`binarize_pair_row`] (rows of `w` bytes: 3 above both
/// thresholds, 2 above the lower only, 0 below) into the silhouette
/// bytes: 1 for every pixel above the lower threshold that is 8-connected
/// to one above the higher, 0 elsewhere. A flood fill from each pixel of
/// value 3; the stack holds each pixel at most once.
pub(super) fn keep_connected(bytes: &mut [u8], w: usize) {
    if w == 0 {
        return;
    }
    let h = bytes.len() / w;
    let mut stack = Vec::new();
    let mut from = 0;
    while let Some(k) = bytes[from..].iter().position(|&v| v == 3) {
        let seed = from + k;
        from = seed + 1;
        bytes[seed] = 1;
        stack.push(seed);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    let j = ny * w + nx;
                    if bytes[j] >= 2 {
                        bytes[j] = 1;
                        stack.push(j);
                    }
                }
            }
        }
    }
    for v in bytes.iter_mut() {
        if *v == 2 {
            *v = 0;
        }
    }
}

/// The step-by-step form: the 8-connected components of `weak` (the cut
/// at the lower threshold) that hold a pixel of `strong` (the cut at the
/// threshold, a subset of `weak`).
pub(super) fn grow(weak: &Mask, strong: &Mask) -> Mask {
    super::components::touching(weak, strong)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The pair cut's bytes of two masks, `strong` ⊂ `weak`.
    fn pair(weak: &Mask, strong: &Mask) -> Vec<u8> {
        weak.as_slice()
            .iter()
            .zip(strong.as_slice())
            .map(|(&a, &b)| (a << 1) | (a & b))
            .collect()
    }

    fn masks(w: u32, h: u32, seed: u64, density: f64) -> (Mask, Mask) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let weak = Mask::from_fn(w, h, |_, _| rng.random_bool(density)).unwrap();
        let strong = Mask::from_fn(w, h, |x, y| weak.get(x, y) && rng.random_bool(0.1)).unwrap();
        (weak, strong)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

        /// The flood fill against the components' labels, on any sizes
        /// from one pixel wide or high up, sparse to full.
        #[test]
        fn the_flood_fill_equals_the_components(
            w in 1u32..40,
            h in 1u32..40,
            seed in any::<u64>(),
            density in prop_oneof![Just(0.0), Just(1.0), 0.0f64..1.0],
        ) {
            let (weak, strong) = masks(w, h, seed, density);
            let mut bytes = pair(&weak, &strong);
            keep_connected(&mut bytes, w as usize);
            let grown = grow(&weak, &strong);
            prop_assert_eq!(&bytes[..], grown.as_slice());
        }
    }

    #[test]
    fn degenerate_cuts() {
        for (w, h) in [(1, 1), (1, 7), (7, 1), (2, 2)] {
            for density in [0.0, 1.0] {
                let (weak, _) = masks(w, h, 3, density);
                // No seed: nothing kept; every pixel a seed: all kept.
                let mut none = pair(&weak, &Mask::new(w, h).unwrap());
                keep_connected(&mut none, w as usize);
                assert!(none.iter().all(|&v| v == 0), "{w}×{h}");
                let mut all = pair(&weak, &weak);
                keep_connected(&mut all, w as usize);
                assert_eq!(&all[..], weak.as_slice(), "{w}×{h}");
            }
        }
        keep_connected(&mut [], 0);
    }

    #[test]
    fn the_lower_threshold_follows_the_table() {
        let mut histogram = [0u64; 256];
        // A grey table around MaxDiff 4, a part at 120, threshold 50:
        // halfway is 27, below the floor.
        histogram[4] = 1000;
        histogram[120] = 100;
        assert_eq!(low_threshold(&histogram, 50), LOW_THRESHOLD);
        assert_eq!(low_threshold(&histogram, 60), 32);
        // A tinted table around 50, threshold 90: halfway, 70.
        let mut tinted = [0u64; 256];
        tinted[50] = 1000;
        tinted[150] = 100;
        assert_eq!(low_threshold(&tinted, 90), 70);
        // Never above the threshold, nor for an empty histogram.
        assert_eq!(low_threshold(&histogram, 20), 20);
        assert_eq!(low_threshold(&[0; 256], 45), 45);
    }
}
