//! Which silhouette is the target (paper §8, Fig. 16): the part to grasp,
//! with the other parts in view clipped.
//!
//! The hand camera of §8 looks at a chosen part among others — touching
//! it, lying under it, or of the same colour somewhere else in view. "The
//! largest component" then fails: two slats side by side merge into one
//! blob, and a 7-hole slat under a 3-hole slat is larger than the target.
//! The paper clips the other part "based on the position information
//! obtained by the FII-recognizer" (Fig. 16, right row). A [`Target`] does
//! the same with what is known of the target without any camera model:
//!
//! 1. **its colour** ([`ColourKey`], learned from the goal view or from the
//!    recogniser's catalogue): silhouette pixels whose
//!    hue — blind to shading, light intensity and highlights — is far
//!    from the target's are clipped, which separates touching and
//!    overlapping parts of different colours;
//! 2. **its expected place** in the image: of the remaining 8-connected
//!    components the one containing or nearest to that point is kept
//!    ([`Mask::nearest_component`]), which drops same-coloured parts that
//!    do not touch it. For a taught servo the expected place is the goal
//!    view's centroid: the coarse move and every servo step bring the
//!    target towards it.
//!
//! Without either, the largest component is kept, as before.
//!
//! ```
//! use eyeinhand::vision::{ColourKey, Mask, Preprocessor, Target};
//! use eyeinhand::image::{Rgb, RgbImage};
//!
//! // A red bar touching a larger green bar, on grey.
//! let image = RgbImage::from_fn(80, 60, |x, y| {
//!     let (x, y) = (x as i32, y as i32);
//!     if (10..40).contains(&x) && (20..30).contains(&y) {
//!         Rgb([200, 30, 20])
//!     } else if (40..75).contains(&x) && (15..40).contains(&y) {
//!         Rgb([30, 160, 40])
//!     } else {
//!         Rgb([120, 120, 120])
//!     }
//! });
//! // The largest component is the merged blob of both bars.
//! let plain = Preprocessor::default();
//! let merged = plain.silhouette(&image)?;
//! assert!(merged.count() > 800);
//!
//! // Selecting by the red bar's colour clips the green one.
//! let red = ColourKey::of_rgb([200, 30, 20]);
//! let pre = Preprocessor::builder().target(Target::colour(red)).build()?;
//! let f = pre.features(&pre.silhouette(&image)?).expect("the red bar");
//! assert!((f.centroid.x - 24.5).abs() < 1.5 && (f.centroid.y - 24.5).abs() < 1.0);
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::{Mask, VisionError};
use image::RgbImage;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

/// Default [`ColourKey::tolerance`]: 0.15 rad (about 9°) of hue.
pub const DEFAULT_COLOUR_TOLERANCE: f64 = 0.15;

/// Least saturation (chromaticity distance from grey) of a pixel with a
/// hue: greyer pixels match no colour.
pub const MIN_SATURATION: f64 = 0.04;

/// A target colour as a hue and a tolerance.
///
/// The hue is the direction of the pixel's chromaticity
/// (r, g) / (r + g + b) from grey (⅓, ⅓): shading scales r, g and b
/// together and a specular highlight mixes in white, and neither turns
/// that direction, so one part keeps its hue from its lit top to its
/// shaded flank, where red and orange stay about 30° apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ColourKey {
    /// Hue, radians in (−π, π].
    pub hue: f64,
    /// Largest hue difference of a pixel that still counts as this colour,
    /// radians in (0, π]. Default [`DEFAULT_COLOUR_TOLERANCE`].
    pub tolerance: f64,
}

#[derive(Deserialize)]
struct ColourKeyData {
    hue: f64,
    tolerance: f64,
}

impl<'de> Deserialize<'de> for ColourKey {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let d = ColourKeyData::deserialize(deserializer)?;
        let key = ColourKey {
            hue: d.hue,
            tolerance: d.tolerance,
        };
        key.validate().map_err(serde::de::Error::custom)?;
        Ok(key)
    }
}

/// Chromaticity of an RGB triple, `None` for black.
fn chroma(rgb: [f64; 3]) -> Option<[f64; 2]> {
    let sum = rgb[0] + rgb[1] + rgb[2];
    (sum > 0.0 && sum.is_finite()).then(|| [rgb[0] / sum, rgb[1] / sum])
}

/// Hue of an RGB triple, `None` for black and for greys (saturation below
/// [`MIN_SATURATION`]).
pub fn hue(rgb: [f64; 3]) -> Option<f64> {
    let c = chroma(rgb)?;
    let (x, y) = (c[0] - 1.0 / 3.0, c[1] - 1.0 / 3.0);
    (x.hypot(y) >= MIN_SATURATION).then(|| y.atan2(x))
}

/// The difference of two hues (radians) on the circle, in [0, π].
pub fn hue_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

impl ColourKey {
    /// The key of one colour, with the default tolerance (a grey gives a
    /// key that nothing matches).
    pub fn of_rgb(rgb: [u8; 3]) -> Self {
        match hue(rgb.map(f64::from)) {
            Some(h) => Self {
                hue: h,
                tolerance: DEFAULT_COLOUR_TOLERANCE,
            },
            None => Self {
                hue: 0.0,
                tolerance: f64::MIN_POSITIVE,
            },
        }
    }

    /// The key learned from the pixels of `image` under `mask` (for
    /// example the goal view's silhouette): their circular median hue
    /// (the hue of least summed difference among a sample), and a
    /// tolerance of 1.5 times the difference within which 90 % of them
    /// lie, between 0.1 and 0.25 rad.
    ///
    /// Errors: sizes that differ; [`VisionError::Inconsistent`] for a
    /// mask without a coloured pixel under it.
    pub fn learn(image: &RgbImage, mask: &Mask) -> Result<Self, VisionError> {
        if image.width() != mask.width() || image.height() != mask.height() {
            return Err(VisionError::InvalidParameter {
                name: "mask",
                value: format!("{}×{}", mask.width(), mask.height()),
                expected: "the image's size",
            });
        }
        let w = mask.width() as usize;
        let hues: Vec<f64> = mask
            .as_slice()
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0)
            .filter_map(|(i, _)| {
                hue(image
                    .get_pixel((i % w) as u32, (i / w) as u32)
                    .0
                    .map(f64::from))
            })
            .collect();
        if hues.is_empty() {
            return Err(VisionError::Inconsistent {
                what: "colour samples (no coloured pixel under the mask)",
            });
        }
        // Candidates: up to 64 hues spread over the sample.
        let step = hues.len().div_ceil(64);
        let centre = hues
            .iter()
            .step_by(step)
            .map(|&c| (c, hues.iter().map(|&h| hue_difference(h, c)).sum::<f64>()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0.0, |(c, _)| c);
        let mut d: Vec<f64> = hues.iter().map(|&h| hue_difference(h, centre)).collect();
        d.sort_by(f64::total_cmp);
        let p90 = d[(d.len() * 9 / 10).min(d.len() - 1)];
        Ok(Self {
            hue: centre,
            tolerance: (1.5 * p90).clamp(0.1, 0.25),
        })
    }

    /// Whether `rgb` is this colour.
    pub fn matches(&self, rgb: [f64; 3]) -> bool {
        self.distance(rgb) <= self.tolerance
    }

    /// Hue difference of `rgb` to the key's, radians; infinite for a grey
    /// or black.
    pub fn distance(&self, rgb: [f64; 3]) -> f64 {
        hue(rgb).map_or(f64::INFINITY, |h| hue_difference(h, self.hue))
    }

    /// Checks the key against its stated ranges (hue in [−π, π], the
    /// rounding of (−π, π], tolerance in (0, π]), as deserialising and
    /// [`Preprocessor::new`](super::Preprocessor::new) do.
    pub fn validate(&self) -> Result<(), VisionError> {
        let ok = self.hue.is_finite()
            && self.hue.abs() <= std::f64::consts::PI
            && self.tolerance > 0.0
            && self.tolerance <= std::f64::consts::PI;
        if ok {
            Ok(())
        } else {
            Err(VisionError::InvalidParameter {
                name: "target colour",
                value: format!("hue {} ± {}", self.hue, self.tolerance),
                expected: "hue in [−π, π], tolerance in (0, π]",
            })
        }
    }
}

/// Which silhouette a [`Preprocessor`](super::Preprocessor) keeps (see the
/// [module docs](self)). `Target::default()` keeps the largest component
/// (or every component, with
/// [`largest_component`](super::PreprocessorConfig::largest_component)
/// off), as the front end always did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Target {
    /// Keep only silhouette pixels of this colour. Default `None`.
    pub colour: Option<ColourKey>,
    /// Keep the component containing or nearest to this image point,
    /// pixels. Default `None` (the largest).
    pub near: Option<Point2<f64>>,
}

impl Target {
    /// Select by colour only.
    pub fn colour(colour: ColourKey) -> Self {
        Self {
            colour: Some(colour),
            near: None,
        }
    }

    /// This selection, keeping the component nearest to `point`.
    pub fn near(self, point: Point2<f64>) -> Self {
        Self {
            near: Some(point),
            ..self
        }
    }

    /// Whether it is the default (largest component) selection.
    pub fn is_default(&self) -> bool {
        self.colour.is_none() && self.near.is_none()
    }

    pub(super) fn validate(&self) -> Result<(), VisionError> {
        if let Some(c) = &self.colour {
            c.validate()?;
        }
        match self.near {
            Some(p) if !(p.x.is_finite() && p.y.is_finite()) => {
                Err(VisionError::InvalidParameter {
                    name: "target place",
                    value: format!("({}, {})", p.x, p.y),
                    expected: "finite",
                })
            }
            _ => Ok(()),
        }
    }

    /// Applies the selection to `mask`, a silhouette of `image` (same
    /// size), the colour read from the pixel and from the mean over a
    /// (2·radius+1)² window.
    /// `largest` says whether, without an expected place, only the
    /// largest component is kept.
    pub(super) fn apply(&self, image: &RgbImage, mask: Mask, radius: u32, largest: bool) -> Mask {
        let mask = match &self.colour {
            Some(key) => clip_colour(image, mask, key, radius),
            None => mask,
        };
        match self.near {
            Some(p) => mask.nearest_component(p.x, p.y),
            None if largest => mask.largest_component(),
            None => mask,
        }
    }
}

/// The mask with the pixels cleared whose colour is not `key`'s, neither
/// their own nor their window's mean (against sensor noise).
fn clip_colour(image: &RgbImage, mask: Mask, key: &ColourKey, radius: u32) -> Mask {
    let (w, h) = (mask.width() as i64, mask.height() as i64);
    if i64::from(image.width()) != w || i64::from(image.height()) != h {
        return mask;
    }
    let r = i64::from(radius);
    let raw = image.as_raw();
    let data: Vec<u8> = mask
        .as_slice()
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if v == 0 {
                return 0;
            }
            let (x, y) = (i as i64 % w, i as i64 / w);
            // The pixel itself first: at the seam of two touching parts
            // the window mixes both colours, the pixel does not.
            let o = 3 * i;
            if key.matches([raw[o], raw[o + 1], raw[o + 2]].map(f64::from)) {
                return 1;
            }
            let mut sum = [0.0f64; 3];
            for yy in (y - r).max(0)..=(y + r).min(h - 1) {
                for xx in (x - r).max(0)..=(x + r).min(w - 1) {
                    let o = 3 * (yy * w + xx) as usize;
                    for (c, v) in sum.iter_mut().enumerate() {
                        *v += f64::from(raw[o + c]);
                    }
                }
            }
            u8::from(key.matches(sum))
        })
        .collect();
    Mask::from_binary(mask.width(), mask.height(), data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_learned_key_matches_its_part_under_shading_and_not_another_colour() {
        let image = RgbImage::from_fn(10, 10, |x, _| {
            if x < 5 {
                // The same red, lit, shaded and with a highlight mixed in.
                let k = 0.5 + 0.1 * x as f32;
                let white = 10.0 * x as f32;
                let c = |v: f32| (v * k + white) as u8;
                image::Rgb([c(200.0), c(20.0), c(16.0)])
            } else {
                image::Rgb([220, 90, 10])
            }
        });
        let mask = Mask::from_fn(10, 10, |x, _| x < 5).unwrap();
        let key = ColourKey::learn(&image, &mask).unwrap();
        assert!(key.matches([100.0, 10.0, 8.0]));
        assert!(!key.matches([220.0, 90.0, 10.0]), "orange is not red");
        assert!(!key.matches([120.0, 120.0, 121.0]), "grey has no hue");
        assert!(ColourKey::learn(&image, &Mask::new(10, 10).unwrap()).is_err());
        assert!(ColourKey::learn(&image, &Mask::new(9, 10).unwrap()).is_err());
    }

    #[test]
    fn bad_targets_are_refused() {
        let mut key = ColourKey::of_rgb([10, 200, 10]);
        key.tolerance = f64::NAN;
        assert!(!ColourKey::of_rgb([90, 90, 90]).matches([90.0, 90.0, 90.0]));
        assert!(Target::colour(key).validate().is_err());
        let far = Target::default().near(Point2::new(f64::INFINITY, 0.0));
        assert!(far.validate().is_err());
        assert!(Target::default().validate().is_ok());
        assert!(Target::default().is_default());
    }
}
