//! How a cascade is taught ([`CascadeConfig`]) and what it does at run
//! time ([`CascadeLimits`]), with their checks.

use super::*;
use crate::servo::invalid_config::{non_negative, positive, require};

/// What a taught cascade does at run time (saved with it). The x/y, θ and
/// height stages keep the planar servo's own [`crate::servo::ServoLimits`]
/// (tolerance, step clamp, range margin); its image budget is replaced by
/// [`max_images`](Self::max_images).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CascadeLimits {
    /// The perspective stage is at its goal when the remaining tilt its
    /// fine model reads is within this about each of the tool's x and y
    /// axes, radians. Default 0.2°.
    pub tilt_tolerance: f64,
    /// Away from the fine model's range, the perspective stage acts while
    /// the coarse model reads more tilt than this (radians) and hands over
    /// to x/y otherwise. Default 0.8°.
    pub coarse_tilt_tolerance: f64,
    /// The largest r<sub>x</sub> and r<sub>y</sub> commanded in one step,
    /// radians. Default 9° (the taught range).
    pub max_tilt_step: f64,
    /// How far beyond the taught range of each projected tilt input, as a
    /// fraction of its width, a view may lie before the run stops with
    /// [`Outcome::OutOfRange`]. Default 0.5.
    pub range_margin: f64,
    /// Most images per run, all stages together, at most
    /// [`MAX_RUN_IMAGES`](crate::servo::MAX_RUN_IMAGES). Default 30.
    pub max_images: usize,
}

impl Default for CascadeLimits {
    fn default() -> Self {
        Self {
            tilt_tolerance: 0.2f64.to_radians(),
            coarse_tilt_tolerance: 0.8f64.to_radians(),
            max_tilt_step: 9f64.to_radians(),
            range_margin: 0.5,
            max_images: 30,
        }
    }
}

impl CascadeLimits {
    pub(super) fn validate(&self) -> Result<(), ServoError> {
        positive("tilt_tolerance", self.tilt_tolerance)?;
        positive("coarse_tilt_tolerance", self.coarse_tilt_tolerance)?;
        positive("max_tilt_step", self.max_tilt_step)?;
        non_negative("range_margin", self.range_margin)?;
        require(
            (2..=crate::servo::MAX_RUN_IMAGES).contains(&self.max_images),
            "max_images",
            self.max_images as f64,
            "in [2, MAX_RUN_IMAGES]",
        )?;
        Ok(())
    }
}

/// How to teach a [`CascadeServo`].
#[derive(Debug, Clone, PartialEq)]
pub struct CascadeConfig {
    /// The x/y, θ and height stages (the planar servo, taught with the
    /// gripper perpendicular). Default [`SupervisedConfig::default`] with
    /// the goal tolerance widened to 0.15 mm, 0.15 mm in height and 0.15°:
    /// a residual tilt within its own tolerance moves the view by about as
    /// much as 0.1 mm, so the planar default of 0.1 mm chases it (measured
    /// after a camera-mount change: up to a fifth of the runs then end
    /// unconverged at 30 images, 0.1 mm from the goal).
    pub planar: SupervisedConfig,
    /// Largest tilt taught about the tool's x and y axes, radians.
    /// Default 9°.
    pub teach_tilt: f64,
    /// Perturbations of the perspective stage's coarse six-dimensional
    /// design over the whole taught range, at least 16. Default 50.
    pub teach_samples: usize,
    /// Perturbations of its fine design, at least 16. Default 50 (with the
    /// coarse design and the planar servo's 61 images for a long part, or
    /// 97 with a rotation sweep, at most 200 images per part).
    pub fine_samples: usize,
    /// The fine design's ranges as a fraction of the coarse ones, in
    /// (0, 1). Default 0.12 (±1.08° of tilt, ±0.72 mm, ±2.16 mm in
    /// height, ±1.8°).
    pub fine_scale: f64,
    /// Seed of the design's shift. Default 0.
    pub seed: u64,
    /// Ridge of the projection, relative to the mean diagonal of the
    /// standardised normal matrix. Default 1e-3.
    pub ridge: f64,
    /// Linguistic terms per input of the perspective controller, at least
    /// the order. Default 3.
    pub terms: usize,
    /// B-spline order of the perspective controller. Default 2.
    pub order: usize,
    /// Run-time limits. Default [`CascadeLimits::default`].
    pub limits: CascadeLimits,
}

impl Default for CascadeConfig {
    fn default() -> Self {
        let mut planar = SupervisedConfig::default();
        planar.limits.tolerance = GoalTolerance {
            translation: 0.15e-3,
            height: 0.15e-3,
            rotation: 0.15f64.to_radians(),
        };
        Self {
            planar,
            teach_tilt: 9f64.to_radians(),
            teach_samples: 50,
            fine_samples: 50,
            fine_scale: 0.12,
            seed: 0,
            ridge: 1e-3,
            terms: 3,
            order: 2,
            limits: CascadeLimits::default(),
        }
    }
}

impl CascadeConfig {
    pub(super) fn validate(&self) -> Result<(), ServoError> {
        require(
            self.teach_tilt.is_finite() && self.teach_tilt > 0.0 && self.teach_tilt < 0.5,
            "teach_tilt",
            self.teach_tilt,
            "in (0, 0.5) rad",
        )?;
        for (name, n) in [
            ("teach_samples", self.teach_samples),
            ("fine_samples", self.fine_samples),
        ] {
            require((16..=10_000).contains(&n), name, n as f64, "in [16, 10000]")?;
        }
        require(
            self.fine_scale > 0.0 && self.fine_scale < 1.0,
            "fine_scale",
            self.fine_scale,
            "in (0, 1)",
        )?;
        non_negative("ridge", self.ridge)?;
        self.limits.validate()
    }
}
