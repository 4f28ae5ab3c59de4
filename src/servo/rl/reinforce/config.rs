//! How the Q-learning servo learns and runs ([`ReinforceConfig`]), with
//! its checks.

use super::*;
use crate::learn::{RunOptions, Selection};
use crate::servo::invalid_config::{invalid, non_negative, positive, require};

/// How the reinforcement-learning servo codes, steps, learns and stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReinforceConfig {
    /// The translation goal holds when the centroid lies within this many
    /// pixels (Euclidean) of the goal view's, at least
    /// [`MIN_TOLERANCE_PX`]. Default 0.5.
    pub tolerance_px: f64,
    /// The rotation goal holds within this angle of the goal view's,
    /// radians, at least [`MIN_TOLERANCE_ANGLE`]. Default 0.25° (0.00436).
    pub tolerance_angle: f64,
    /// Range of the translation coding, ± pixels per axis; beyond it the
    /// edge bins. Default 48.
    pub translation_range: f64,
    /// Translation bins per axis (asinh-spaced, see the module docs).
    /// Default 16.
    pub translation_bins: usize,
    /// Scale of the translation bins' asinh warp, pixels (about the width
    /// of the bins next to the goal). Default 0.5.
    pub translation_scale: f64,
    /// Range of the rotation coding, ± radians. Default 30° (0.5236).
    pub rotation_range: f64,
    /// Rotation bins (asinh-spaced). Default 16.
    pub rotation_bins: usize,
    /// Scale of the rotation bins' asinh warp, radians. Default 0.5°
    /// (0.00873).
    pub rotation_scale: f64,
    /// Translation step: metres per reference pixel of coding distance,
    /// clamped; the projected step ([`StepSize::Projected`]) keeps the
    /// bounds and takes the gain only until an action's effect is measured
    /// or where the action does not point at the goal. Default gain 0.5 mm (about 0.8 of the distance on
    /// the simulated cell at 70 mm), min 0.05 mm, max 4 mm.
    pub translation_step: VariableStep,
    /// Rotation step: radians per radian of coding distance, clamped (and
    /// projected, as the translation step). Default gain 0.6, min 0.15°, max 15°.
    pub rotation_step: VariableStep,
    /// The translation table. Default [`QTableConfig::default`] with a
    /// distance gain of 0.1 per pixel, an initial Q of 0 and 4 replays per
    /// step.
    pub translation_table: QTableConfig,
    /// The rotation table. Default [`QTableConfig::default`] with a
    /// distance gain of 5 per radian, an initial Q of 0 and 4 replays per
    /// step.
    pub rotation_table: QTableConfig,
    /// Exploration temperature over the learning episodes. Default initial
    /// 0.1, decay 0.9, minimum 0.005.
    pub schedule: TemperatureSchedule,
    /// Rounds of the two learners per run, in [1,
    /// [`MAX_RUN_IMAGES`]]. Default 4.
    pub max_rounds: usize,
    /// Steps one activation of a learner may take, in [1,
    /// [`MAX_RUN_IMAGES`]]. Default 16.
    pub max_steps: usize,
    /// Images one run may grab, in [2, [`MAX_RUN_IMAGES`]] (the first
    /// image included); a run that needs more ends
    /// [`Outcome::NotConverged`]. Default 40.
    pub max_images: usize,
    /// The penalty (a negative reward) of a step after which the part is
    /// lost, touches the border or leaves the coded range, ≥ 0. Default 1.
    pub lost_penalty: f64,
    /// A state beyond this multiple of a coding's range ends the run
    /// [`Outcome::OutOfRange`] before any motion, ≥ 1. Default 1.5.
    pub out_of_range: f64,
    /// Seed of every random choice. Default 0.
    pub seed: u64,
}

impl Default for ReinforceConfig {
    fn default() -> Self {
        let table = |distance_gain| QTableConfig {
            shaping: RewardShaping {
                distance_gain,
                ..RewardShaping::default()
            },
            replays_per_step: 4,
            initial_q: 0.0,
            ..QTableConfig::default()
        };
        Self {
            tolerance_px: 0.5,
            tolerance_angle: 0.25f64.to_radians(),
            translation_range: 48.0,
            translation_bins: 16,
            translation_scale: 0.5,
            rotation_range: 30f64.to_radians(),
            rotation_bins: 16,
            rotation_scale: 0.5f64.to_radians(),
            translation_step: VariableStep {
                min: 0.05e-3,
                max: 4e-3,
                gain: 0.5e-3,
            },
            rotation_step: VariableStep {
                min: 0.15f64.to_radians(),
                max: 15f64.to_radians(),
                gain: 0.6,
            },
            translation_table: table(0.1),
            rotation_table: table(5.0),
            schedule: TemperatureSchedule {
                initial: 0.1,
                decay: 0.9,
                minimum: 0.005,
            },
            max_rounds: 4,
            max_steps: 16,
            max_images: 40,
            lost_penalty: 1.0,
            out_of_range: 1.5,
            seed: 0,
        }
    }
}

/// Least [`ReinforceConfig::tolerance_px`]: 0.001 px, a hundredth of the
/// centroid's noise on a still image; a tighter goal is never reached.
pub const MIN_TOLERANCE_PX: f64 = 1e-3;

/// Least [`ReinforceConfig::tolerance_angle`], radians: 10⁻⁵ (about
/// 0.0006°), for the same reason.
pub const MIN_TOLERANCE_ANGLE: f64 = 1e-5;

impl ReinforceConfig {
    /// Checks every field against its stated range.
    pub fn validate(&self) -> Result<(), ServoError> {
        positive("tolerance_px", self.tolerance_px)?;
        positive("tolerance_angle", self.tolerance_angle)?;
        require(
            self.tolerance_px >= MIN_TOLERANCE_PX,
            "tolerance_px",
            self.tolerance_px,
            ">= MIN_TOLERANCE_PX",
        )?;
        require(
            self.tolerance_angle >= MIN_TOLERANCE_ANGLE,
            "tolerance_angle",
            self.tolerance_angle,
            ">= MIN_TOLERANCE_ANGLE",
        )?;
        positive("translation_range", self.translation_range)?;
        positive("translation_scale", self.translation_scale)?;
        positive("rotation_range", self.rotation_range)?;
        positive("rotation_scale", self.rotation_scale)?;
        for (name, bins) in [
            ("translation_bins", self.translation_bins),
            ("rotation_bins", self.rotation_bins),
        ] {
            require((2..=256).contains(&bins), name, bins as f64, "in [2, 256]")?;
        }
        StepSize::Variable(self.translation_step).validate()?;
        StepSize::Variable(self.rotation_step).validate()?;
        if self.rotation_step.min >= 2.0 * self.tolerance_angle {
            return Err(invalid(
                "rotation_step.min",
                self.rotation_step.min,
                "< 2 × tolerance_angle (else no step lands in the goal)",
            ));
        }
        self.translation_table.validate()?;
        self.rotation_table.validate()?;
        self.schedule.validate()?;
        for (name, v, least) in [
            ("max_rounds", self.max_rounds, 1),
            ("max_steps", self.max_steps, 1),
            ("max_images", self.max_images, 2),
        ] {
            require(
                (least..=MAX_RUN_IMAGES).contains(&v),
                name,
                v as f64,
                "in [1, MAX_RUN_IMAGES] (max_images: from 2)",
            )?;
        }
        non_negative("lost_penalty", self.lost_penalty)?;
        require(
            self.out_of_range.is_finite() && self.out_of_range >= 1.0,
            "out_of_range",
            self.out_of_range,
            "finite and >= 1",
        )?;
        Ok(())
    }

    /// The two-mode learner with fresh tables: translation (mode 0) then
    /// rotation (mode 1).
    pub fn learner(&self) -> Result<GraspLearner, ServoError> {
        self.validate()?;
        let r = self.translation_range;
        let t = Axis::asinh(-r, r, self.translation_bins, self.translation_scale)?;
        let translation = QTable::new(Discretiser::new(vec![t, t])?, 4, self.translation_table)?;
        let a = self.rotation_range;
        let rot = Axis::asinh(-a, a, self.rotation_bins, self.rotation_scale)?;
        let rotation = QTable::new(Discretiser::new(vec![rot])?, 2, self.rotation_table)?;
        let modes = MultiModeLearner::new(vec![
            Mode::new(TRANSLATION, translation)
                .with_step(StepSize::Projected(self.translation_step))?
                .with_max_steps(self.max_steps)?,
            Mode::new(ROTATION, rotation)
                .with_step(StepSize::Projected(self.rotation_step))?
                .with_max_steps(self.max_steps)?,
        ])?;
        Ok(GraspLearner::new(SUBTASK, modes))
    }

    /// How an episode of a servo with this configuration runs after `episodes` learning
    /// episodes, its modes sharing the images by `turns`: greedy and without
    /// learning when `frozen`, else at the schedule's temperature; its random
    /// stream is stream `episodes` of the seed, so the same seed and tables
    /// give the same episodes.
    pub(in crate::servo::rl) fn episode(
        &self,
        turns: Turns,
        episodes: usize,
        frozen: bool,
    ) -> Result<(RunOptions, Option<f64>, ChaCha8Rng), ServoError> {
        let learn = !frozen;
        let (selection, temperature) = if learn {
            let t = self.schedule.temperature(episodes)?;
            (Selection::explore(t)?, Some(t))
        } else {
            (Selection::Greedy, None)
        };
        let options = RunOptions {
            selection,
            learn,
            max_rounds: self.max_rounds,
            turns,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(episodes as u64);
        Ok((options, temperature, rng))
    }
}
