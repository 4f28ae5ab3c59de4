//! White balance against the taught light. The front end (§4.1) segments
//! by colourfulness, so a coloured light (a warm lamp, daylight through a
//! window) that tints the grey table after teaching makes the table itself
//! colourful and merges it with the part. The table fills most of a
//! hand-camera view, so the upper quartile of each channel is the lit
//! table's colour under the light (the grey-world assumption, made robust
//! to the part by a quantile; not the median, which on the simulated cell
//! falls in the arm's shadow, lit only by the ambient light). A
//! [`WhiteBalance`] remembers those levels from the goal view; an image
//! whose levels have drifted apart from them in hue is
//! scaled channel by channel back to the taught hue, keeping its
//! brightness — so a change of intensity passes untouched, and every
//! part keeps its own colour.
//!
//! An image whose hue lies within [`TINT_TOLERANCE`] of the taught one is
//! left alone: rebalancing it by a percent would change nothing a person
//! sees, but would move the threshold the front end picks, and with it the
//! outline of every shaded part, from one view to the next.
//!
//! ```
//! use eyeinhand::image::{Rgb, RgbImage};
//! use eyeinhand::vision::{max_diff, WhiteBalance};
//!
//! // Taught under a white light: a grey table.
//! let balance = WhiteBalance::from_image(&RgbImage::from_pixel(40, 30, Rgb([120, 120, 120])))
//!     .expect("not black");
//! // After teaching, a warm lamp, and a blue part in one corner.
//! let mut warm = RgbImage::from_pixel(40, 30, Rgb([180, 140, 100]));
//! warm.put_pixel(2, 2, Rgb([40, 60, 160]));
//! let balanced = balance.apply(&warm).expect("tinted");
//! let Rgb([r, g, b]) = *balanced.get_pixel(20, 15);
//! assert!(max_diff(r, g, b) <= 1);
//! let Rgb([r, g, b]) = *balanced.get_pixel(2, 2);
//! assert!(b > r && max_diff(r, g, b) > 100);
//! // A dimmer white light needs no balance.
//! assert!(balance.apply(&RgbImage::from_pixel(8, 8, Rgb([60, 61, 60]))).is_none());
//! ```

use super::VisionError;
use image::{Rgb, RgbImage};
use serde::{Deserialize, Serialize};

/// How far (relative) an image's channel levels may drift from the
/// taught ones in hue before [`WhiteBalance::apply`] rebalances it: 0.08,
/// above what the part's own pixels and the arm's shadow move them from
/// view to view, well below a warm lamp's tint (0.3 or more).
pub const TINT_TOLERANCE: f64 = 0.08;

/// The table's channel levels under the taught light; see the module
/// docs. Deserialisation checks the same invariants as
/// [`WhiteBalance::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[u8; 3]", into = "[u8; 3]")]
pub struct WhiteBalance {
    reference: [u8; 3],
}

impl TryFrom<[u8; 3]> for WhiteBalance {
    type Error = VisionError;
    fn try_from(reference: [u8; 3]) -> Result<Self, VisionError> {
        WhiteBalance::new(reference)
    }
}

impl From<WhiteBalance> for [u8; 3] {
    fn from(b: WhiteBalance) -> Self {
        b.reference
    }
}

impl WhiteBalance {
    /// A balance to these taught channel levels, each at least 1 (a
    /// channel with nothing in it has no hue to restore).
    pub fn new(reference: [u8; 3]) -> Result<Self, VisionError> {
        if reference.contains(&0) {
            return Err(VisionError::InvalidParameter {
                name: "white balance reference",
                value: format!("{reference:?}"),
                expected: "every channel level >= 1",
            });
        }
        Ok(Self { reference })
    }

    /// The balance of the taught light, from the goal view; `None` for an
    /// empty image or one with a black channel.
    pub fn from_image(image: &RgbImage) -> Option<Self> {
        Self::new(channel_levels(image)?).ok()
    }

    /// The taught channel levels.
    pub fn reference(&self) -> [u8; 3] {
        self.reference
    }

    /// The image scaled channel by channel to the taught hue at its own
    /// brightness; `None` when its hue lies within [`TINT_TOLERANCE`] of
    /// the taught one (or it is empty, or a channel's level is 0), so that
    /// the image is used as it is. Values saturate at 255.
    pub fn apply(&self, image: &RgbImage) -> Option<RgbImage> {
        let m = channel_levels(image)?;
        if m.contains(&0) {
            return None;
        }
        // Drift of each channel relative to the taught light.
        let ratio: [f64; 3] =
            std::array::from_fn(|c| f64::from(m[c]) / f64::from(self.reference[c]));
        let mean = ratio.iter().sum::<f64>() / 3.0;
        let (lo, hi) = ratio
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &r| (lo.min(r), hi.max(r)));
        if (hi - lo) / mean <= TINT_TOLERANCE {
            return None;
        }
        let lut: [[u8; 256]; 3] = std::array::from_fn(|c| {
            let gain = mean / ratio[c];
            std::array::from_fn(|v| (v as f64 * gain).round().min(255.0) as u8)
        });
        let mut out = image.clone();
        for p in out.pixels_mut() {
            let Rgb([r, g, b]) = *p;
            *p = Rgb([
                lut[0][usize::from(r)],
                lut[1][usize::from(g)],
                lut[2][usize::from(b)],
            ]);
        }
        Some(out)
    }
}

/// The pixel grid [`channel_levels`] reads: every `LEVEL_STRIDE`-th pixel
/// of every `LEVEL_STRIDE`-th row. A quartile of the table needs no more
/// than a sixteenth of a hand-camera view, and this runs on every image.
pub const LEVEL_STRIDE: usize = 4;

/// The upper quartile of each channel (the smallest value that at least
/// three quarters of the sampled pixels do not exceed) over the
/// [`LEVEL_STRIDE`] grid; `None` for an empty image.
pub fn channel_levels(image: &RgbImage) -> Option<[u8; 3]> {
    let width = image.width() as usize;
    if width == 0 || image.height() == 0 {
        return None;
    }
    let mut histograms = [[0u64; 256]; 3];
    let mut n = 0u64;
    for row in image.as_raw().chunks_exact(3 * width).step_by(LEVEL_STRIDE) {
        for p in row.chunks_exact(3).step_by(LEVEL_STRIDE) {
            for (h, &v) in histograms.iter_mut().zip(p) {
                h[usize::from(v)] += 1;
            }
            n += 1;
        }
    }
    let quarter3 = (3 * n).div_ceil(4);
    Some(histograms.map(|h| {
        let mut seen = 0;
        h.iter()
            .position(|&count| {
                seen += count;
                seen >= quarter3
            })
            .map_or(255, |v| v as u8)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(w: u32, h: u32, scale: [f64; 3], state: &mut u64) -> RgbImage {
        RgbImage::from_fn(w, h, |_, _| {
            Rgb(std::array::from_fn(|c| {
                *state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (((*state >> 56) as f64) * scale[c]) as u8
            }))
        })
    }

    #[test]
    fn levels_equal_the_sorting_reference() {
        let mut state = 7;
        for (w, h) in [(1, 1), (2, 1), (7, 5), (32, 24), (33, 9)] {
            let img = noise(w, h, [1.0, 0.8, 0.5], &mut state);
            let expect: [u8; 3] = std::array::from_fn(|c| {
                let mut v: Vec<u8> = img
                    .enumerate_pixels()
                    .filter(|(x, y, _)| {
                        (*x as usize).is_multiple_of(LEVEL_STRIDE)
                            && (*y as usize).is_multiple_of(LEVEL_STRIDE)
                    })
                    .map(|(_, _, p)| p.0[c])
                    .collect();
                v.sort_unstable();
                v[(3 * v.len()).div_ceil(4) - 1]
            });
            assert_eq!(channel_levels(&img), Some(expect));
        }
        assert_eq!(channel_levels(&RgbImage::new(0, 0)), None);
    }

    #[test]
    fn a_tint_is_undone_and_a_brightness_change_kept() {
        let mut state = 11;
        let taught = noise(64, 48, [0.6, 0.6, 0.6], &mut state);
        let balance = WhiteBalance::from_image(&taught).unwrap();
        // The same table under a warm light of half the intensity.
        let warm = RgbImage::from_fn(64, 48, |x, y| {
            let p = taught.get_pixel(x, y).0;
            Rgb([
                p[0] / 2,
                (f64::from(p[1]) * 0.4) as u8,
                (f64::from(p[2]) * 0.275) as u8,
            ])
        });
        let m = channel_levels(&balance.apply(&warm).unwrap()).unwrap();
        let spread = m.iter().max().unwrap() - m.iter().min().unwrap();
        assert!(spread <= 2, "{m:?}");
        let t = channel_levels(&taught).unwrap();
        assert!(m[1] < t[1] / 2 && m[1] > t[1] / 4, "{m:?} vs {t:?}");
        // A uniform dimming is not a tint.
        let dim = RgbImage::from_fn(64, 48, |x, y| Rgb(taught.get_pixel(x, y).0.map(|v| v / 2)));
        assert_eq!(balance.apply(&dim), None);
    }

    #[test]
    fn bad_references_are_refused_on_construction_and_load() {
        assert!(WhiteBalance::new([0, 10, 10]).is_err());
        assert!(serde_json::from_str::<WhiteBalance>("[0,1,2]").is_err());
        let b: WhiteBalance = serde_json::from_str("[90,100,110]").unwrap();
        assert_eq!(b.reference(), [90, 100, 110]);
        assert_eq!(WhiteBalance::from_image(&RgbImage::new(3, 3)), None);
    }
}
