//! The image front end (paper §4.1, §4.2, Fig. 4): hand-camera RGB image →
//! binary silhouette → geometric features.
//!
//! The chain of §4.1, each step a public function:
//!
//! 1. [`mean_filter`]: a box filter against the table's granular texture;
//! 2. [`max_diff_image`]: MaxDiff colourfulness, eq. 1;
//! 3. [`binarize`] with a [`Threshold`], fixed or Otsu's ([`otsu_threshold`]
//!    on the [`histogram`] of the MaxDiff image);
//! 4. [`Mask::eight_neighbour_cleanup`]: drop 1-pixels without eight
//!    1-neighbours; optionally with [`hysteresis`], each silhouette then
//!    takes in the pixels above a lower threshold connected to it, so that
//!    a stain does not break it;
//! 5. the target's silhouette: by default [`Mask::largest_component`], the
//!    object in focus; with a [`Target`] the pixels of the target's colour
//!    and the component at its expected place (§8, Fig. 16: the other
//!    parts clipped, see [`select`]);
//!
//! and then §4.2: [`Moments`] of the [`Mask`] give [`GeometricFeatures`]
//! (area, centroid, orientation, elongation).
//!
//! A [`Preprocessor`] runs the configured chain as one call. Its
//! [`silhouette`](Preprocessor::silhouette) fuses steps 1–4 into a single
//! pass over the image that never builds the intermediate images; its
//! result is bit-identical to the step-by-step chain, which
//! [`stages`](Preprocessor::stages) runs and returns stage by stage (the
//! panels of the paper's Fig. 4).
//!
//! ```
//! use eyeinhand::vision::{Preprocessor, Threshold, SyntheticScene, Moments};
//!
//! // A seeded hand-camera-like view: a red slat and a blue cube on a grey,
//! // granular table, with a specular highlight.
//! let scene = SyntheticScene::hand_camera(320, 240, 7);
//! let image = scene.render();
//!
//! let pre = Preprocessor::builder()
//!     .radius(1)
//!     .threshold(Threshold::Otsu { min: 30 })
//!     .largest_component(true)
//!     .build()?;
//! let mask = pre.silhouette(&image)?;
//! let f = pre.features(&mask).expect("a part is in view");
//!
//! // The slat is the largest part; its centroid and axis come back.
//! let slat = &scene.parts[0];
//! assert!((f.centroid - slat.centre).norm() < 1.0);
//! let axis = f.orientation.expect("the slat is long");
//! assert!((axis - slat.angle).abs().to_degrees() < 1.0);
//!
//! // The fused pass equals the step-by-step chain.
//! assert_eq!(pre.stages(&image)?.silhouette, mask);
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

pub mod background;
pub mod balance;
mod bounds;
pub mod colourfulness;
mod components;
pub mod edge_orientation;
mod error;
pub mod filter;
mod fused;
pub(crate) mod holes;
pub mod hysteresis;
mod input;
pub mod mask;
pub mod moments;
mod planar;
mod runs;
pub mod select;
pub mod subpixel_area;
pub mod synthetic;
pub mod threshold;

pub use background::{
    Background, GREY_TABLE_MAX_DIFF, MAX_TABLE_COLOURS, MIN_CONTRAST, TableColours,
};
pub use balance::{LEVEL_STRIDE, TINT_TOLERANCE, WhiteBalance, channel_levels};
pub use colourfulness::{max_diff, max_diff_image};
pub use edge_orientation::{EdgeMoments, FOLDS};
pub use error::VisionError;
pub use filter::{MAX_MEAN_RADIUS, mean_filter};
pub use mask::{MAX_MASK_PIXELS, Mask};
pub use moments::{DEFAULT_ROUND_TOLERANCE, GeometricFeatures, Moments};
pub use select::{
    ColourKey, DEFAULT_COLOUR_TOLERANCE, MIN_SATURATION, Target, hue, hue_difference,
};
pub use subpixel_area::{Coverage, subpixel_area, subpixel_area_and_coverage, subpixel_coverage};
pub(crate) use subpixel_area::{subpixel_outline, subpixel_outline_and_coverage};
pub use synthetic::{PartShape, SyntheticPart, SyntheticScene};
pub use threshold::{Threshold, binarize, histogram, otsu_threshold};

use image::{GrayImage, RgbImage};
use serde::{Deserialize, Serialize};

/// The configuration of a [`Preprocessor`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PreprocessorConfig {
    /// Mean-filter radius r, window (2r+1)², at most [`MAX_MEAN_RADIUS`].
    /// Default 1 (3×3).
    pub radius: u32,
    /// How the MaxDiff image is binarised. Default
    /// `Threshold::Otsu { min: 30 }`.
    pub threshold: Threshold,
    /// Whether to run the 8-neighbour cleanup of §4.1. Default `true`.
    pub cleanup: bool,
    /// Whether to keep only the largest 8-connected component. Default
    /// `true`: other parts reaching into the view would shift the moments.
    pub largest_component: bool,
    /// Anisotropy below which the silhouette is too round for an
    /// orientation, in [0, 1). Default [`DEFAULT_ROUND_TOLERANCE`] (0.1).
    pub round_tolerance: f64,
    /// Which silhouette is the target (§8): by colour and expected place.
    /// Default [`Target::default`]: the largest component (or all, with
    /// `largest_component` off), as before there was a choice.
    #[serde(default)]
    pub target: Target,
    /// The table the part lies on ([`background`]). Default
    /// [`Background::Learn`]: the paper's grey table until teaching learns
    /// the table it sees.
    #[serde(default)]
    pub background: Background,
    /// Whether the silhouette takes in the pixels above a lower threshold
    /// that are 8-connected to it ([`hysteresis`]), with Otsu's threshold
    /// (a fixed threshold cuts once): it keeps stains on a part's thin
    /// webs from breaking its silhouette. Default `false`: on, it pushes
    /// the silhouette's rim out into a blurred edge, and the eigenspace
    /// crop of a nut under defocus, noise and a dimmer warm light then
    /// reads 0.5–0.6° of yaw (`tests/sim/appearance.rs` fails with it).
    #[serde(default)]
    pub hysteresis: bool,
}

impl Default for PreprocessorConfig {
    fn default() -> Self {
        Self {
            radius: 1,
            threshold: Threshold::default(),
            cleanup: true,
            largest_component: true,
            round_tolerance: DEFAULT_ROUND_TOLERANCE,
            target: Target::default(),
            background: Background::default(),
            hysteresis: false,
        }
    }
}

impl PreprocessorConfig {
    /// The margin, in pixels, at which a silhouette of this front end
    /// shows that its part is cut by the image border
    /// ([`Mask::touches_border`]): the rings next to the edge that the
    /// front end empties of every part. The 8-neighbour cleanup counts the
    /// pixels outside the image as background, so it empties the outermost
    /// ring, and a part that continues beyond the edge ends on the next:
    /// 1 with the cleanup, 0 without. The mean filter replicates the edge
    /// pixels ([`filter`]'s borders), so its radius empties no ring: such
    /// a part's colour stays above the threshold up to the edge, whatever
    /// the window.
    pub fn border_margin(&self) -> u32 {
        u32::from(self.cleanup)
    }
}

/// Every intermediate image of the step-by-step chain, as in the paper's
/// Fig. 4.
#[derive(Debug, Clone, PartialEq)]
pub struct Stages {
    /// The mean-filtered image, as the [`Background`] model sees it
    /// ([`Background::neutralise`]; the image itself on the grey table).
    pub filtered: RgbImage,
    /// MaxDiff (eq. 1) of the filtered image.
    pub max_diff: GrayImage,
    /// The threshold applied (fixed, or resolved from the histogram).
    pub threshold: u8,
    /// MaxDiff above the threshold.
    pub binary: Mask,
    /// After the 8-neighbour cleanup (equal to `binary` when disabled).
    pub cleaned: Mask,
    /// The lower threshold of the [`hysteresis`] (equal to `threshold`
    /// without it).
    pub low_threshold: u8,
    /// `cleaned` grown by the [`hysteresis`]: the components of the
    /// cleaned cut at `low_threshold` that hold a pixel of `cleaned`
    /// (equal to `cleaned` without it).
    pub grown: Mask,
    /// The final silhouette: the [`Target`]'s selection from `grown`
    /// (by default its largest component, or `cleaned` itself with
    /// `largest_component` off).
    pub silhouette: Mask,
}

/// The configured front end: RGB image → [`Mask`] → [`GeometricFeatures`].
///
/// `Preprocessor::default()` uses [`PreprocessorConfig::default`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Preprocessor {
    config: PreprocessorConfig,
}

impl Preprocessor {
    /// A front end with this configuration. Errors: a radius above
    /// [`MAX_MEAN_RADIUS`], a round tolerance outside [0, 1), or a target
    /// with a non-finite place or a colour key out of range.
    pub fn new(config: PreprocessorConfig) -> Result<Self, VisionError> {
        filter::check_radius(config.radius)?;
        moments::check_round_tolerance(config.round_tolerance)?;
        config.target.validate()?;
        Ok(Self { config })
    }

    /// The same front end selecting `target` (errors as [`new`](Self::new)).
    pub fn with_target(&self, target: Target) -> Result<Self, VisionError> {
        Self::new(PreprocessorConfig {
            target,
            ..self.config
        })
    }

    /// A builder starting from the default configuration.
    pub fn builder() -> PreprocessorBuilder {
        PreprocessorBuilder::default()
    }

    /// The configuration.
    pub fn config(&self) -> &PreprocessorConfig {
        &self.config
    }

    /// The silhouette of `image`, in one fused pass for filter, MaxDiff,
    /// threshold and cleanup (two passes with Otsu's threshold, which needs
    /// the whole histogram first).
    ///
    /// Errors: a zero-sized image or a buffer of the wrong length.
    pub fn silhouette(&self, image: &RgbImage) -> Result<Mask, VisionError> {
        Ok(self.silhouette_and_threshold(image)?.0)
    }

    /// Like [`silhouette`](Self::silhouette), with the threshold it used.
    pub fn silhouette_and_threshold(&self, image: &RgbImage) -> Result<(Mask, u8), VisionError> {
        let c = &self.config;
        let (bytes, t) = background::with_neutral(&c.background, image, |neutral| {
            fused::silhouette_bytes(
                input::rgb_bytes(neutral)?,
                image.width(),
                image.height(),
                c.radius,
                c.threshold,
                c.cleanup,
                c.hysteresis,
            )
        })?;
        let mask = Mask::from_binary(image.width(), image.height(), bytes);
        Ok((self.select(image, mask), t))
    }

    /// The step-by-step chain, keeping every stage. Its `silhouette` equals
    /// [`silhouette`](Self::silhouette) bit for bit.
    ///
    /// Errors: a zero-sized image or a buffer of the wrong length.
    pub fn stages(&self, image: &RgbImage) -> Result<Stages, VisionError> {
        let c = &self.config;
        let filtered = mean_filter(&c.background.neutralise(image), c.radius)?;
        let max_diff = max_diff_image(&filtered)?;
        let counts = histogram(&max_diff)?;
        let threshold = c.threshold.resolve(&counts);
        let clean = |mask: Mask| {
            if c.cleanup {
                mask.eight_neighbour_cleanup()
            } else {
                mask
            }
        };
        let binary = binarize(&max_diff, threshold)?;
        let cleaned = clean(binary.clone());
        let low_threshold = if c.hysteresis && c.threshold.needs_histogram() {
            hysteresis::low_threshold(&counts, threshold)
        } else {
            threshold
        };
        let grown = if low_threshold < threshold {
            hysteresis::grow(&clean(binarize(&max_diff, low_threshold)?), &cleaned)
        } else {
            cleaned.clone()
        };
        let silhouette = self.select(image, grown.clone());
        Ok(Stages {
            filtered,
            max_diff,
            threshold,
            binary,
            cleaned,
            low_threshold,
            grown,
            silhouette,
        })
    }

    /// The geometric features of a silhouette (§4.2) with the configured
    /// round tolerance; `None` for an empty mask (no part in view).
    pub fn features(&self, mask: &Mask) -> Option<GeometricFeatures> {
        Moments::of(mask).features_with(self.config.round_tolerance)
    }

    fn select(&self, image: &RgbImage, mask: Mask) -> Mask {
        let c = &self.config;
        c.target.apply(image, mask, c.radius, c.largest_component)
    }
}

/// Builds a [`Preprocessor`]; every setter defaults as in
/// [`PreprocessorConfig`].
#[derive(Debug, Clone, Default)]
pub struct PreprocessorBuilder {
    config: PreprocessorConfig,
}

impl PreprocessorBuilder {
    /// Mean-filter radius (default 1).
    pub fn radius(mut self, radius: u32) -> Self {
        self.config.radius = radius;
        self
    }

    /// Binarisation (default `Threshold::Otsu { min: 30 }`).
    pub fn threshold(mut self, threshold: Threshold) -> Self {
        self.config.threshold = threshold;
        self
    }

    /// 8-neighbour cleanup on or off (default on).
    pub fn cleanup(mut self, cleanup: bool) -> Self {
        self.config.cleanup = cleanup;
        self
    }

    /// Keep only the largest 8-connected component (default on).
    pub fn largest_component(mut self, largest_component: bool) -> Self {
        self.config.largest_component = largest_component;
        self
    }

    /// "Too round" anisotropy tolerance (default 0.1).
    pub fn round_tolerance(mut self, round_tolerance: f64) -> Self {
        self.config.round_tolerance = round_tolerance;
        self
    }

    /// Target selection (default [`Target::default`]: the largest
    /// component).
    pub fn target(mut self, target: Target) -> Self {
        self.config.target = target;
        self
    }

    /// [`hysteresis`] on or off (default off).
    pub fn hysteresis(mut self, hysteresis: bool) -> Self {
        self.config.hysteresis = hysteresis;
        self
    }

    /// The preprocessor; errors as [`Preprocessor::new`].
    pub fn build(self) -> Result<Preprocessor, VisionError> {
        Preprocessor::new(self.config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    /// A red disc of radius 30 px centred at (`cx`, 60) on a grey 160 × 120
    /// image, its edge anti-aliased.
    fn disc(cx: f64) -> RgbImage {
        RgbImage::from_fn(160, 120, |x, y| {
            let r = (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - 60.0);
            let a = (30.5 - r).clamp(0.0, 1.0);
            let mix = |p: f64| (a * p + (1.0 - a) * 120.0).round() as u8;
            Rgb([mix(200.0), mix(40.0), mix(40.0)])
        })
    }

    #[test]
    fn a_part_cut_by_the_border_reaches_the_border_margin_whatever_the_filter() {
        // Cut by the left edge by 10 px; whole, with 4 px of table between
        // its edge and the left edge: the hysteresis follows the colour a
        // 7 × 7 filter spreads 3 px out, to the ring at the border margin
        // where that is 2 px.
        let (cut, whole) = (disc(20.0), disc(34.0));
        for radius in [0, 1, 2, 3] {
            for cleanup in [true, false] {
                let config = PreprocessorConfig {
                    radius,
                    cleanup,
                    ..PreprocessorConfig::default()
                };
                let front_end = Preprocessor::new(config).unwrap();
                let margin = config.border_margin();
                let at = |image: &RgbImage| front_end.silhouette(image).unwrap();
                let why = format!("radius {radius}, cleanup {cleanup}");
                assert!(at(&cut).touches_border(margin), "{why}");
                assert!(!at(&whole).touches_border(margin), "{why}");
                if cleanup {
                    // The outermost ring alone never shows a cut part.
                    assert!(!at(&cut).touches_border(margin - 1), "{why}");
                }
            }
        }
    }
}
