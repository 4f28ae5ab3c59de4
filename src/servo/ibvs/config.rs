//! How the calibrated servo runs ([`IbvsConfig`]).

use super::*;
use crate::servo::invalid_config::{image_budget, positive, require};

/// How the IBVS servo runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IbvsConfig {
    /// The gain λ of v = −λ L̂⁺(s − s\*), per cycle (Δt = 1), in (0, 1].
    /// Default 0.8.
    pub gain: f64,
    /// Largest translation commanded in one step, metres. Default 0.004
    /// (the learned servos' teaching range is 6 mm).
    pub max_translation: f64,
    /// Largest rotation commanded in one step, radians. Default 8°
    /// (0.1396).
    pub max_rotation: f64,
    /// Tolerance on |x<sub>n</sub> − x<sub>n</sub>\*| and |y<sub>n</sub> − y<sub>n</sub>\*| for convergence, metres.
    /// Default 0.00005 (0.05 mm).
    pub position_tolerance: f64,
    /// Tolerance on |a<sub>n</sub> − a<sub>n</sub>\*| for convergence, metres. Default 0.0002.
    pub depth_tolerance: f64,
    /// Tolerance on |α − α\*| for convergence, radians. Default 0.15°
    /// (0.00262).
    pub angle_tolerance: f64,
    /// Most images per run, the last one included, at most
    /// [`MAX_RUN_IMAGES`](crate::servo::MAX_RUN_IMAGES). Default 20.
    pub max_images: usize,
    /// A silhouette whose area is below this fraction of the goal view's
    /// is not taken for the part ([`Outcome::Lost`]): a speck of table
    /// texture must not be servoed on. Default 0.25.
    pub min_area_ratio: f64,
    /// Width of the image edge, pixels, in which a silhouette pixel counts
    /// as touching the border ([`Outcome::AtBorder`],
    /// [`ServoError::GoalAtBorder`]). Default 3: the front end's mean
    /// filter and cleanup leave the outermost row empty, so a part cut by
    /// the border ends a pixel or two inside it.
    pub border_margin: u32,
    /// Which interaction matrix the law inverts. Default
    /// [`InteractionModel::Current`].
    pub interaction: InteractionModel,
}

impl Default for IbvsConfig {
    fn default() -> Self {
        Self {
            gain: 0.8,
            max_translation: 0.004,
            max_rotation: 8f64.to_radians(),
            position_tolerance: 5e-5,
            depth_tolerance: 2e-4,
            angle_tolerance: 0.15f64.to_radians(),
            max_images: 20,
            min_area_ratio: 0.25,
            border_margin: 3,
            interaction: InteractionModel::Current,
        }
    }
}

impl IbvsConfig {
    pub(super) fn validate(&self) -> Result<(), ServoError> {
        require(
            self.gain > 0.0 && self.gain <= 1.0,
            "gain",
            self.gain,
            "in (0, 1]",
        )?;
        positive("max_translation", self.max_translation)?;
        positive("max_rotation", self.max_rotation)?;
        positive("position_tolerance", self.position_tolerance)?;
        positive("depth_tolerance", self.depth_tolerance)?;
        positive("angle_tolerance", self.angle_tolerance)?;
        require(
            self.min_area_ratio.is_finite() && (0.0..1.0).contains(&self.min_area_ratio),
            "min_area_ratio",
            self.min_area_ratio,
            "in [0, 1)",
        )?;
        image_budget(self.max_images)?;
        Ok(())
    }
}
