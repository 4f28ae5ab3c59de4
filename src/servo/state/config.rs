//! How a [`StateEncoder`] is taught ([`EncoderConfig`]), with its checks.

use super::*;
use crate::servo::invalid_config::require;

/// How a [`StateEncoder`] is taught.
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderConfig {
    /// Anisotropy (see [`Moments::anisotropy`]) of the goal silhouette from
    /// which on the moment axis codes the orientation; rounder parts get
    /// the eigenspace coding. Default 0.5 (an axis ratio of about 1.7).
    pub axis_anisotropy: f64,
    /// Views of the rotation sweep over one full turn, for the eigenspace
    /// coding, at least 8. Default 36 (10° apart).
    pub rotation_views: usize,
    /// Side of the sampled crop, samples, at least 8. Default 48.
    pub crop_size: u32,
    /// Principal components kept (at most `rotation_views − 1`). Default 8.
    pub components: usize,
    /// The pair search of §5.5. Default [`CodingConfig::default`] with a
    /// symmetry tolerance of 0.3: under a light fixed in the cell, a
    /// symmetric part's shading (and so its silhouette's darker flanks)
    /// turns with the camera, so its views repeat only roughly — a nut's
    /// shifted manifold misses by 0.2–0.3 of its radius at 320 × 240,
    /// where an asymmetric part misses by more than 1.
    pub coding: CodingConfig,
    /// Whether holes in the silhouette are filled before coding: what
    /// shows through a hole changes with the view direction, the outline
    /// does not. Default `true`.
    pub fill_holes: bool,
    /// Whether [`StateEncoder::teach`] remembers the goal view's table
    /// colour and white-balances later images back to it when the light's
    /// colour has changed ([`WhiteBalance`]): a coloured light tints the
    /// grey table until it passes the colourfulness threshold. Default
    /// `true`.
    pub white_balance: bool,
    /// Where [`StateEncoder::teach`] takes the outline to lie. Default
    /// [`Outline::Subpixel`]: it keeps the accuracy of every catalogue
    /// part under defocus, sensor noise, soiling and changed light
    /// (`tests/sim/appearance.rs`); [`Outline::Thresholded`] reads a
    /// defocus of 2 px as 1–2 mm of height.
    pub outline: Outline,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            axis_anisotropy: 0.5,
            rotation_views: 36,
            crop_size: 48,
            components: 8,
            coding: CodingConfig {
                symmetry_tolerance: 0.3,
                ..CodingConfig::default()
            },
            fill_holes: true,
            white_balance: true,
            outline: Outline::default(),
        }
    }
}

impl EncoderConfig {
    pub(super) fn validate(&self) -> Result<(), ServoError> {
        require(
            self.axis_anisotropy.is_finite() && (0.0..=1.0).contains(&self.axis_anisotropy),
            "axis_anisotropy",
            self.axis_anisotropy,
            "in [0, 1]",
        )?;
        require(
            (8..=720).contains(&self.rotation_views),
            "rotation_views",
            self.rotation_views as f64,
            "in [8, 720]",
        )?;
        require(
            (8..=256).contains(&self.crop_size),
            "crop_size",
            f64::from(self.crop_size),
            "in [8, 256]",
        )?;
        require(
            self.components >= 2 && self.components < self.rotation_views,
            "components",
            self.components as f64,
            ">= 2 and < rotation_views",
        )?;
        Ok(())
    }
}
