//! How a supervised servo is taught ([`SupervisedConfig`]) and what it
//! does at run time ([`ServoLimits`]), with their checks.

use super::*;
use crate::servo::invalid_config::{image_budget, non_negative, positive, require};

/// How close to the goal view counts as arrived, in the units of the motion
/// it would still take (metres, radians), as estimated by the learned image
/// Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GoalTolerance {
    /// In x and y, metres. Default 0.1 mm.
    pub translation: f64,
    /// In height, metres. Default 0.1 mm.
    pub height: f64,
    /// About the tool axis, radians. Default 0.2°.
    pub rotation: f64,
}

impl Default for GoalTolerance {
    fn default() -> Self {
        Self {
            translation: 0.1e-3,
            height: 0.1e-3,
            rotation: 0.2f64.to_radians(),
        }
    }
}

/// The largest step commanded in one cycle, per degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepLimit {
    /// |t<sub>x</sub>| and |t<sub>y</sub>|, metres.
    pub translation: f64,
    /// |t<sub>z</sub>|, metres.
    pub height: f64,
    /// |r<sub>z</sub>|, radians.
    pub rotation: f64,
}

/// What a taught servo does at run time (saved with it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ServoLimits {
    /// When the state counts as the goal view's. Default
    /// [`GoalTolerance::default`].
    pub tolerance: GoalTolerance,
    /// The step clamp. Default: the taught ranges of
    /// [`SupervisedConfig`] (6 mm, 18 mm, 15°).
    pub max_step: StepLimit,
    /// How far beyond the taught range of each input, as a fraction of that
    /// range's width, a state may lie before the run stops with
    /// [`Outcome::OutOfRange`]; inside the margin inputs are clamped to the
    /// range. Default 0.5.
    pub range_margin: f64,
    /// Most images per run, at most
    /// [`MAX_RUN_IMAGES`](crate::servo::MAX_RUN_IMAGES). Default 15.
    pub max_images: usize,
    /// Gain on the controller's correction, in (0, 1]. Default 1.
    pub gain: f64,
}

impl Default for ServoLimits {
    fn default() -> Self {
        let c = SupervisedConfig::default();
        Self {
            tolerance: GoalTolerance::default(),
            max_step: StepLimit {
                translation: c.teach_translation,
                height: c.teach_height,
                rotation: c.teach_rotation,
            },
            range_margin: 0.5,
            max_images: 15,
            gain: 1.0,
        }
    }
}

impl ServoLimits {
    pub(super) fn validate(&self) -> Result<(), ServoError> {
        positive("tolerance.translation", self.tolerance.translation)?;
        positive("tolerance.height", self.tolerance.height)?;
        positive("tolerance.rotation", self.tolerance.rotation)?;
        positive("max_step.translation", self.max_step.translation)?;
        positive("max_step.height", self.max_step.height)?;
        positive("max_step.rotation", self.max_step.rotation)?;
        non_negative("range_margin", self.range_margin)?;
        require(
            self.gain > 0.0 && self.gain <= 1.0,
            "gain",
            self.gain,
            "in (0, 1]",
        )?;
        image_budget(self.max_images)?;
        Ok(())
    }
}

/// How the controller is fitted to the teaching pairs.
#[derive(Debug, Clone, PartialEq)]
pub enum Fit {
    /// Batch ridge least squares (exact, fast); the ridge is relative to
    /// the mean diagonal of ΦᵀΦ.
    LeastSquares {
        /// Default 1e-6.
        ridge: f64,
    },
    /// The paper's gradient descent on the same model (§7.2).
    GradientDescent(GradientDescentConfig),
}

/// How to teach a [`SupervisedServo`].
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisedConfig {
    /// The state encoder's teaching. Default [`EncoderConfig::default`].
    pub encoder: EncoderConfig,
    /// Largest perturbation taught in x and y, metres. Default 6 mm.
    pub teach_translation: f64,
    /// Largest perturbation taught in height, metres. Default 18 mm.
    pub teach_height: f64,
    /// Largest perturbation taught about the tool axis, radians. Default
    /// 15°.
    pub teach_rotation: f64,
    /// Perturbations of the space-filling design, at least 8. Default 60.
    pub teach_samples: usize,
    /// Seed of the design's shift. Default 0.
    pub seed: u64,
    /// Linguistic terms (B-spline basis functions) per input, at least the
    /// order. Default 2: with order 2 the controller is multilinear in the
    /// four inputs (16 rules), which 60 teaching pairs determine well; 3
    /// terms (81 rules) are underdetermined by them, and the ridge then
    /// shrinks the gains so much that runs need twice the images (measured
    /// on the catalogue: median 12–15 images instead of 3–6 for bolts,
    /// nuts and the L-bracket).
    pub terms: usize,
    /// B-spline order (2: triangular terms). Default 2.
    pub order: usize,
    /// The fit. Default `Fit::LeastSquares { ridge: 1e-6 }`.
    pub fit: Fit,
    /// Run-time limits. Default [`ServoLimits::default`].
    pub limits: ServoLimits,
    /// The honesty guard confirming each convergence by a test motion
    /// ([`ParallaxCheck`](crate::servo::ParallaxCheck)), taught from the
    /// design's views and two more images; `None` teaches none. Default
    /// `Some(ParallaxConfig::default())`.
    pub parallax: Option<crate::servo::ParallaxConfig>,
}

impl Default for SupervisedConfig {
    fn default() -> Self {
        Self {
            encoder: EncoderConfig::default(),
            teach_translation: 0.006,
            teach_height: 0.018,
            teach_rotation: 15f64.to_radians(),
            teach_samples: 60,
            seed: 0,
            terms: 2,
            order: 2,
            fit: Fit::LeastSquares { ridge: 1e-6 },
            limits: ServoLimits {
                tolerance: GoalTolerance::default(),
                max_step: StepLimit {
                    translation: 0.006,
                    height: 0.018,
                    rotation: 15f64.to_radians(),
                },
                range_margin: 0.5,
                max_images: 15,
                gain: 1.0,
            },
            parallax: Some(crate::servo::ParallaxConfig::default()),
        }
    }
}

impl SupervisedConfig {
    pub(super) fn validate(&self) -> Result<(), ServoError> {
        positive("teach_translation", self.teach_translation)?;
        positive("teach_height", self.teach_height)?;
        positive("teach_rotation", self.teach_rotation)?;
        require(
            (8..=10_000).contains(&self.teach_samples),
            "teach_samples",
            self.teach_samples as f64,
            "in [8, 10000]",
        )?;
        if let Some(p) = &self.parallax {
            p.validate()?;
        }
        self.limits.validate()
    }
}
