//! How the learner cascade learns and runs ([`ReinforceCascadeConfig`]),
//! with its checks.

use super::*;
use crate::servo::invalid_config::{positive, require};

/// How the reinforcement-learning cascade codes, steps, learns and stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReinforceCascadeConfig {
    /// The x/y and θ learners, and what the whole cascade shares: the
    /// exploration schedule, per-activation step budget, rounds of a
    /// learner's modes, image budget (here of the whole run), lost
    /// penalty, out-of-range factor and seed. Default
    /// [`ReinforceConfig::default`] with `tolerance_px` 0.3,
    /// `tolerance_angle` 0.15° (both judged on the decoupled codings, see
    /// the module docs), `max_images`
    /// 40, `max_steps` 6, `max_rounds` 8, `rotation_step.min` 0.05° (see
    /// the module docs, "The nut's θ code"), and in both tables the plain
    /// distance reduction as reward (`distance_discount` `Some(1.0)`) and
    /// a discount `γ` of 0.5 (see the module docs, "Discount").
    pub planar: ReinforceConfig,
    /// The perspective goal holds when the fine tilt reading lies within
    /// this about each tool axis, radians. Default 0.15° (0.00262).
    pub tilt_tolerance: f64,
    /// Where only the coarse reading is available, the perspective stage
    /// hands over once it reads within this, radians, unless every other
    /// stage is at its goal. Default 0.8°.
    pub coarse_tilt_tolerance: f64,
    /// Range of the tilt coding, ± radians per axis. Default 12°.
    pub tilt_range: f64,
    /// Tilt bins per axis (asinh-spaced). Default 16.
    pub tilt_bins: usize,
    /// Scale of the tilt bins' asinh warp, radians. Default 0.2°.
    pub tilt_scale: f64,
    /// Tilt step: radians per radian of reading, clamped (projected).
    /// Default gain 0.8, min 0.05°, max 9°.
    pub tilt_step: VariableStep,
    /// The perspective table. Default: the rotation table of `planar` with a
    /// distance gain of 20 per radian.
    pub tilt_table: QTableConfig,
    /// The height goal holds within this scale change (of the decoupled
    /// height coding). Default 0.003.
    pub height_tolerance: f64,
    /// Range of the height coding, ± scale change. Default 0.3.
    pub height_range: f64,
    /// Height bins (asinh-spaced). Default 16.
    pub height_bins: usize,
    /// Scale of the height bins' asinh warp. Default 0.002.
    pub height_scale: f64,
    /// Height step: metres per unit of scale change, clamped (projected).
    /// Default gain 56 mm (about 0.8 of the distance at 70 mm), min
    /// 0.05 mm, max 8 mm.
    pub height_step: VariableStep,
    /// The height table. Default: the rotation table of `planar` with a
    /// distance gain of 20 per unit.
    pub height_table: QTableConfig,
    /// Passes of the whole cascade per run, ≥ 1. Default 6.
    pub max_passes: usize,
    /// Imagined states per mode planned after every learning episode from
    /// the measured action effects ([`Mode::plan`], Dyna-Q), at most
    /// 100,000. Default 500.
    pub planning_sweeps: usize,
    /// How the modes of each learner share the images: together (every
    /// mode not at its goal acts on the same image, one motion for all) or
    /// alternating (§6.1, one image per action). Default
    /// [`Turns::Together`] (see the module docs).
    #[serde(default = "together")]
    pub turns: Turns,
}

pub(super) fn together() -> Turns {
    Turns::Together
}

impl Default for ReinforceCascadeConfig {
    fn default() -> Self {
        let base = ReinforceConfig::default();
        let table = |t: QTableConfig, distance_gain| QTableConfig {
            shaping: RewardShaping {
                distance_gain,
                distance_discount: Some(1.0),
                ..t.shaping
            },
            discount: DISCOUNT,
            ..t
        };
        let planar = ReinforceConfig {
            tolerance_px: 0.3,
            tolerance_angle: 0.15f64.to_radians(),
            max_images: 40,
            max_steps: 6,
            max_rounds: 8,
            rotation_step: VariableStep {
                min: 0.05f64.to_radians(),
                ..base.rotation_step
            },
            translation_table: table(
                base.translation_table,
                base.translation_table.shaping.distance_gain,
            ),
            rotation_table: table(
                base.rotation_table,
                base.rotation_table.shaping.distance_gain,
            ),
            ..base
        };
        let table = |distance_gain| table(base.rotation_table, distance_gain);
        Self {
            planar,
            tilt_tolerance: 0.15f64.to_radians(),
            coarse_tilt_tolerance: 0.8f64.to_radians(),
            tilt_range: 12f64.to_radians(),
            tilt_bins: 16,
            tilt_scale: 0.2f64.to_radians(),
            tilt_step: VariableStep {
                min: 0.05f64.to_radians(),
                max: 9f64.to_radians(),
                gain: 0.8,
            },
            tilt_table: table(20.0),
            height_tolerance: 0.003,
            height_range: 0.3,
            height_bins: 16,
            height_scale: 0.002,
            height_step: VariableStep {
                min: 0.05e-3,
                max: 8e-3,
                gain: 56e-3,
            },
            height_table: table(20.0),
            max_passes: 6,
            planning_sweeps: 500,
            turns: Turns::Together,
        }
    }
}

impl ReinforceCascadeConfig {
    /// Checks every field against its stated range.
    pub fn validate(&self) -> Result<(), ServoError> {
        self.planar.validate()?;
        positive("tilt_tolerance", self.tilt_tolerance)?;
        positive("coarse_tilt_tolerance", self.coarse_tilt_tolerance)?;
        positive("tilt_range", self.tilt_range)?;
        positive("tilt_scale", self.tilt_scale)?;
        positive("height_tolerance", self.height_tolerance)?;
        positive("height_range", self.height_range)?;
        positive("height_scale", self.height_scale)?;
        for (name, bins) in [
            ("tilt_bins", self.tilt_bins),
            ("height_bins", self.height_bins),
        ] {
            require((2..=256).contains(&bins), name, bins as f64, "in [2, 256]")?;
        }
        StepSize::Variable(self.tilt_step).validate()?;
        StepSize::Variable(self.height_step).validate()?;
        self.tilt_table.validate()?;
        self.height_table.validate()?;
        require(
            (1..=100).contains(&self.max_passes),
            "max_passes",
            self.max_passes as f64,
            "in [1, 100]",
        )?;
        require(
            self.planning_sweeps <= 100_000,
            "planning_sweeps",
            self.planning_sweeps as f64,
            "at most 100000",
        )?;
        Ok(())
    }

    /// The teaching of the state codings the figures of the module docs
    /// were measured with: [`CascadeConfig::default`] with the eigenspace
    /// crop sampled 96 a side (not 48), about one sample per pixel of a
    /// nut-sized silhouette, so that the orientation code of a part
    /// without a long axis reads every pixel its outline crosses rather
    /// than every other one, and the perspective projection's ridge 0.01
    /// (not 0.001), so that the fine tilt reading, fitted on 50 views,
    /// does not read the tilt–translation trade-off's noise as tilt (see
    /// the module docs, "Choices").
    pub fn teaching() -> CascadeConfig {
        let mut teaching = CascadeConfig::default();
        teaching.planar.encoder.crop_size = 96;
        teaching.ridge = 0.01;
        teaching
    }

    /// Whether the coding `c` of `mode` lies within its goal tolerance
    /// (the fine tilt tolerance for the tilt modes).
    pub(super) fn within(&self, mode: usize, c: &[f64]) -> bool {
        match mode {
            TRANSLATION => c[0].hypot(c[1]) <= self.planar.tolerance_px,
            ROTATION => c[0].abs() <= self.planar.tolerance_angle,
            TILT_X | TILT_Y => c[0].abs() <= self.tilt_tolerance,
            _ => c[0].abs() <= self.height_tolerance,
        }
    }

    /// The cascade of two learners with fresh tables: perspective (tilt x,
    /// tilt y) and x/y/θ/height (the two modes of
    /// [`ReinforceConfig::learner`] and height).
    pub fn learners(&self) -> Result<GraspLearnerCascade, ServoError> {
        self.validate()?;
        let t = Axis::asinh(
            -self.tilt_range,
            self.tilt_range,
            self.tilt_bins,
            self.tilt_scale,
        )?;
        let h = Axis::asinh(
            -self.height_range,
            self.height_range,
            self.height_bins,
            self.height_scale,
        )?;
        let tilt_mode = |mode| -> Result<Mode, ServoError> {
            let table = QTable::new(Discretiser::new(vec![t])?, 2, self.tilt_table)?;
            Ok(Mode::new(mode, table)
                .with_step(StepSize::Projected(self.tilt_step))?
                .with_max_steps(self.planar.max_steps)?)
        };
        let perspective = GraspLearner::new(
            SUBTASKS[0],
            MultiModeLearner::new(vec![tilt_mode(TILT_X)?, tilt_mode(TILT_Y)?])?,
        );
        let height = QTable::new(Discretiser::new(vec![h])?, 2, self.height_table)?;
        let mut modes = self.planar.learner()?.learner().modes().to_vec();
        modes.push(
            Mode::new(HEIGHT, height)
                .with_step(StepSize::Projected(self.height_step))?
                .with_max_steps(self.planar.max_steps)?,
        );
        let planar = GraspLearner::new(SUBTASKS[1], MultiModeLearner::new(modes)?);
        Ok(GraspLearnerCascade::new(vec![perspective, planar])?)
    }
}
