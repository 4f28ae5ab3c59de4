//! Six degrees of freedom: the cascade of Fig. 10 (paper §6.2), supervised
//! (§7.2): perspective (r<sub>x</sub>, r<sub>y</sub>) → x/y → θ → height.
//!
//! Everything else in [`crate::servo`] assumes the gripper is already
//! perpendicular to the table. A [`CascadeServo`] first brings it there
//! from the hand-camera image alone, then hands over to a
//! [`SupervisedServo`] for x, y, θ and height, and re-checks the
//! perspective on every image (§6.1: "the procedures are repeated until
//! all learners report that they arrived at the goal state").
//!
//! # The perspective stage
//!
//! *What codes tilt without a camera model.* The hand camera looks
//! obliquely past the fingers at the part. A tilt of the tool about its x
//! or y axis (about the tool point, 70 mm above the part) shifts the part's
//! image about as much as a few millimetres of translation does, so the
//! centroid alone cannot tell tilt from translation. What only a tilt
//! changes is the *perspective*: the keystone distortion of the silhouette
//! (its normalised second- and third-order central moments) and, over the
//! whole image, the perspective gradient of the table's granular texture
//! (the grain looks finer where the table is farther away: the log of the
//! mean grey-level gradient per cell of a 4 × 3 grid, relative to the
//! image's mean, changes with the table's slant in the image and not with
//! translation parallel to the table, rotation about its normal or
//! height). [`PerspectiveFeatures`] are these, with the centroid and √area
//! so that the regression can subtract what translation and height do to
//! the moments.
//!
//! *Teaching.* At the goal (brought there once, as an operator would), the
//! arm visits [`CascadeConfig::teach_samples`] perturbations from a
//! coarse six-dimensional Halton design and
//! [`CascadeConfig::fine_samples`] from a fine one
//! ([`CascadeConfig::fine_scale`] of the ranges): translation, turn about the tool axis
//! and tilt, each within the taught range, composed as
//! `T(x, y, z) · Rz(θ) · R(r_x, r_y)` with the tilt rotation's axis in the
//! tool's x-y plane. The motion back begins with the tilt's inverse, which
//! brings the tool axis parallel to the goal's about the tool point, so the
//! perspective stage's target is exactly (−r<sub>x</sub>, −r<sub>y</sub>),
//! whatever the other four degrees of freedom are. Teaching over all six
//! degrees of freedom at once is what decouples the stage: the regression
//! learns to read tilt while x, y, θ and height vary.
//!
//! *Controller.* A ridge least-squares projection of the standardised
//! feature differences onto the two tilt outputs (a learned dimension
//! reduction, as the eigenspace is for orientation, Fig. 11), followed by a
//! B-spline fuzzy controller ([`FuzzyController`], two inputs, two
//! outputs) fitted on the projections. The controller's output at the goal
//! view is subtracted, so the goal view is the fixed point. Two such
//! models, *coarse-to-fine*: the coarse one fitted on every taught view,
//! the fine one on the fine design's views only; the fine one reads where
//! it was taught (the planar servo's remaining x, y, θ and height within
//! the fine design's ranges, and its projections inside their taught
//! range), the coarse one elsewhere. One linear map cannot serve both: the
//! perspective cues are nonlinear in the other four degrees of freedom.
//!
//! *Why these features* (measured while choosing them: held-out RMS error
//! of a linear read-out of the tilt, 100 teaching and 50 test views of the
//! 3-hole slat, per tool axis x / y):
//!
//! | views | silhouette moments | table texture | both |
//! |---|---|---|---|
//! | all six DOFs at full range (±8° tilt) | 1.69° / 0.98° | 1.51° / 1.28° | 1.33° / 0.75° |
//! | tilt ±8°, other DOFs at 0.2 of the range | 0.44° / 0.52° | 0.92° / 0.69° | 0.43° / 0.35° |
//! | tilt ±1.2°, other DOFs at 0.1 | 0.23° / 0.24° | 0.12° / 0.12° | 0.12° / 0.10° |
//! | tilt ±0.4°, other DOFs at 0.05 | 0.11° / 0.12° | 0.05° / 0.06° | 0.05° / 0.05° |
//!
//! The silhouette carries the tilt far from the goal, the texture near it;
//! together they read 0.05° near the goal, ten times finer than the 0.5°
//! asked. `tests/sim/six_dof.rs` sweeps the tilt about each tool axis from
//! −8° to 8° at the goal's x, y, θ and height and checks that the reading
//! falls strictly (measured, tool x: +6.4°, +5.1°, +4.3°, +2.2°, 0,
//! −1.8°, −3.5°, −6.2°, −8.3° for −8° … 8° in steps of 2°; tool y: +7.0° …
//! −7.2°).
//!
//! # Running, honestly
//!
//! Each cycle grabs one image; the stages are judged on it in the order of
//! Fig. 10. The first stage not at its goal acts:
//! - the **perspective** stage commands only r<sub>x</sub>, r<sub>y</sub>
//!   (bounded by [`CascadeLimits::max_tilt_step`]);
//! - once the perspective is at its goal, the first of **x/y**, **θ**,
//!   **height** not at its goal (by [`SupervisedServo::remaining`]) is the
//!   active stage, and the planar servo's correction is commanded (its
//!   x/y, θ and height together: from a good perspective its controller
//!   was taught for exactly this, and one image for three stages is what
//!   keeps the cascade under a dozen images).
//!
//! Every image re-checks every earlier stage, so a stage that a later one
//! disturbed becomes active again. [`Outcome::Converged`] only when one
//! image shows every stage at its goal within tolerance; a lost part, a
//! silhouette at the border, features beyond the taught range and an
//! exhausted image budget are their own outcomes.
//!
//! # Measured
//!
//! `cargo run --example six_dof -- 20 [--mount SEED]` (dev profile, whose
//! dependencies are optimised; a run of 20 starts takes 1–3 s per part on
//! two CPU cores), default configuration, 20 seeded starts per part off in
//! all six DOFs (±5 mm x/y, ±15 mm height, ±12° θ, ±8° tilt about the
//! tool's x and y axes); *within* is 0.5 mm in x/y and z, 0.5° in θ
//! (modulo symmetry) and 0.5° of tilt, by `Truth`:
//!
//! | mount | part | teaching images | within | converged | grasped | median images |
//! |---|---|---|---|---|---|---|
//! | default | slat3 | 162 | 20/20 | 20/20 | 20/20 | 5 |
//! | default | cube | 198 | 20/20 | 20/20 | 20/20 | 5 |
//! | default | nut | 198 | 20/20 | 20/20 | 20/20 | 7 |
//! | changed (seed 5), re-taught | slat3 | 162 | 20/20 | 20/20 | 20/20 | 8 |
//! | changed (seed 5), re-taught | cube | 198 | 20/20 | 20/20 | 20/20 | 5 |
//! | changed (seed 5), re-taught | nut | 198 | 20/20 | 20/20 | 20/20 | 6 |
//! | changed (seed 6), re-taught | slat3 | 162 | 20/20 | 20/20 | 20/20 | 6 |
//! | changed (seed 6), re-taught | cube | 198 | 20/20 | 20/20 | 20/20 | 5 |
//! | changed (seed 6), re-taught | nut | 198 | 20/20 | 20/20 | 20/20 | 8 |
//!
//! (With the earlier 320 × 240 default camera the nut reached 12/20 and,
//! re-taught after mount 5, 9/20 — all misses in θ, where the eigenspace
//! code of a 27-pixel nut moves in half-degree steps — and one slat run
//! after mount 5 claimed convergence 0.6 mm and 0.43° of tilt off.)
//!
//! Per stage on the slat (default mount): perspective median 2 images,
//! tilt after it 0.13°; x/y median 2 images, 0.16 mm after it; θ and
//! height are mostly already at their goals when their turn comes (the
//! planar servo corrects them with x/y). After a mount change the
//! perspective stage can still stall far from the goal or chatter between
//! its coarse and fine readings; such a run ends honestly as not
//! converged when the image budget runs out.
//!
//! Tried and dropped: handing over to x/y after a few coarse perspective
//! steps in a row (§6.1's alternation, to unstick the stalled run). It
//! turned that stall into a false arrival: a view 6.4° of tilt and 7.6 mm
//! away that every stage read as its goal. Tilt and translation nearly
//! trade off in the image, so the perspective stage must get the tilt
//! right before x/y is allowed to absorb what is left of it.
//!
//! # Example
//!
#![cfg_attr(feature = "sim", doc = "```no_run")]
#![cfg_attr(not(feature = "sim"), doc = "```ignore")]
//! use eyeinhand::nalgebra::Isometry3;
//! use eyeinhand::prelude::*;
//! use eyeinhand::servo::cascade::{CascadeConfig, CascadeServo};
//! use eyeinhand::sim::{parts::catalogue, DEFAULT_APPROACH};
//!
//! let scenario = Scenario::builder().parts(vec![catalogue()[6].clone()]).seed(100).build()?;
//! let mut cell = Cell::new(Testbed::new(scenario)?, Renderer::new(RenderConfig::default())?);
//! // The operator brings the gripper to the goal once.
//! Truth::place_tool(cell.testbed_mut(), &Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH))?;
//! let servo = CascadeServo::teach(&mut cell, Preprocessor::default(), &CascadeConfig::default())?;
//! assert!(servo.teaching_images() <= 200);
//! let report = servo.run(&mut cell)?;
//! println!("{} after {} images", report.servo.outcome, report.servo.images);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::engine::sweep::Sweep;
use super::engine::{self, Decision, Guards, Observation, Policy};
use super::{
    Arm, GoalTolerance, HandCamera, NoObserver, Observer, Outcome, ServoError, ServoReport, State,
    SupervisedConfig, SupervisedServo, ToolMotion, camera_err,
};
use crate::fuzzy::{BSplineBasis, FuzzyController, LeastSquaresConfig, TrainingSet};
use crate::persist::{self, Persist, PersistError};
use crate::vision::{Mask, Moments, Preprocessor};
use image::RgbImage;
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Columns and rows of the texture grid.
const GRID: (usize, usize) = (4, 3);
/// Pixels around the silhouette left out of the texture measure.
const TEXTURE_MARGIN: usize = 4;
/// Number of perspective features: centroid (2), √area, seven normalised
/// central moments, and the texture grid.
const FEATURES: usize = 10 + GRID.0 * GRID.1;

/// The perspective features of one image (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerspectiveFeatures {
    /// Centroid x, y and √area of the silhouette (pixels), its normalised
    /// central moments η₂₀, η₁₁, η₀₂, η₃₀, η₂₁, η₁₂, η₀₃, then the
    /// log mean grey-level gradient of the table in each cell of a 4 × 3
    /// grid (row-major), relative to the mean over the cells.
    pub values: Vec<f64>,
}

impl PerspectiveFeatures {
    /// The features of `image` with the part's silhouette `mask`; `None`
    /// without a part, or when the images differ in size.
    pub fn of(image: &RgbImage, mask: &Mask) -> Option<Self> {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        if image.width() as usize != w || image.height() as usize != h || w < 3 || h < 3 {
            return None;
        }
        let m = Moments::of(mask);
        let c = m.centroid()?;
        let area = m.area();
        let data = mask.as_slice();
        // Central moments up to the third order.
        let mut mu = [[0.0f64; 4]; 4];
        for (i, _) in data.iter().enumerate().filter(|(_, v)| **v != 0) {
            let x = (i % w) as f64 - c.x;
            let y = (i / w) as f64 - c.y;
            let (x2, y2) = (x * x, y * y);
            mu[2][0] += x2;
            mu[1][1] += x * y;
            mu[0][2] += y2;
            mu[3][0] += x2 * x;
            mu[2][1] += x2 * y;
            mu[1][2] += x * y2;
            mu[0][3] += y2 * y;
        }
        let mut values = Vec::with_capacity(FEATURES);
        values.extend([c.x, c.y, area.sqrt()]);
        for (p, q) in [(2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3)] {
            values.push(mu[p][q] / area.powf(1.0 + (p + q) as f64 / 2.0));
        }
        values.extend(texture(image, mask)?);
        values
            .iter()
            .all(|v| v.is_finite())
            .then_some(Self { values })
    }
}

/// The silhouette grown by [`TEXTURE_MARGIN`] pixels (separable max).
fn grown(mask: &Mask) -> Vec<bool> {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let d = mask.as_slice();
    let r = TEXTURE_MARGIN;
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let (lo, hi) = (x.saturating_sub(r), (x + r).min(w - 1));
            rows[y * w + x] = (lo..=hi).any(|u| d[y * w + u] != 0);
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h {
        let (lo, hi) = (y.saturating_sub(r), (y + r).min(h - 1));
        for x in 0..w {
            out[y * w + x] = (lo..=hi).any(|v| rows[v * w + x]);
        }
    }
    out
}

/// Log mean gradient magnitude over mean grey level per grid cell, away
/// from the silhouette, relative to the mean over the cells; `None` when a
/// cell has no table left in it.
fn texture(image: &RgbImage, mask: &Mask) -> Option<Vec<f64>> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let grey: Vec<f64> = image
        .pixels()
        .map(|p| p.0.iter().map(|&v| f64::from(v)).sum())
        .collect();
    let part = grown(mask);
    let cells = GRID.0 * GRID.1;
    let (mut gradient, mut level) = (vec![0.0; cells], vec![0.0; cells]);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            if part[i] {
                continue;
            }
            let gx = grey[i + 1] - grey[i - 1];
            let gy = grey[i + w] - grey[i - w];
            let k = (y * GRID.1 / h) * GRID.0 + x * GRID.0 / w;
            gradient[k] += (gx * gx + gy * gy).sqrt();
            level[k] += grey[i];
        }
    }
    let logs = gradient
        .iter()
        .zip(&level)
        .map(|(g, l)| (*g > 0.0 && *l > 0.0).then(|| (g / l).ln()))
        .collect::<Option<Vec<f64>>>()?;
    let mean = logs.iter().sum::<f64>() / cells as f64;
    Some(logs.into_iter().map(|v| v - mean).collect())
}

/// The four stages of Fig. 10, in their order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Stage {
    /// r<sub>x</sub>, r<sub>y</sub>: the view from the goal's perspective
    /// (a → b).
    Perspective,
    /// x and y (b → c).
    Translation,
    /// θ about the tool axis (c → d).
    Rotation,
    /// z, the height over the table (d → e).
    Height,
}

impl Stage {
    /// All four, in the order of Fig. 10.
    pub const ALL: [Stage; 4] = [
        Stage::Perspective,
        Stage::Translation,
        Stage::Rotation,
        Stage::Height,
    ];

    /// The stage's name in reports (`"perspective"`, `"x/y"`, `"θ"`,
    /// `"height"`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Perspective => "perspective",
            Stage::Translation => "x/y",
            Stage::Rotation => "θ",
            Stage::Height => "height",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a taught cascade does at run time (saved with it). The x/y, θ and
/// height stages keep the planar servo's own [`super::ServoLimits`]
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
    /// to x/y otherwise. Default 1°.
    pub coarse_tilt_tolerance: f64,
    /// The largest r<sub>x</sub> and r<sub>y</sub> commanded in one step,
    /// radians. Default 9° (the taught range).
    pub max_tilt_step: f64,
    /// How far beyond the taught range of each projected tilt input, as a
    /// fraction of its width, a view may lie before the run stops with
    /// [`Outcome::OutOfRange`]. Default 0.5.
    pub range_margin: f64,
    /// Most images per run, all stages together, at most
    /// [`MAX_RUN_IMAGES`](super::MAX_RUN_IMAGES). Default 30.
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
    fn validate(&self) -> Result<(), ServoError> {
        for (name, v) in [
            ("tilt_tolerance", self.tilt_tolerance),
            ("coarse_tilt_tolerance", self.coarse_tilt_tolerance),
            ("max_tilt_step", self.max_tilt_step),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ServoError::InvalidConfig {
                    name,
                    value: v,
                    expected: "finite and > 0",
                });
            }
        }
        if !(self.range_margin.is_finite() && self.range_margin >= 0.0) {
            return Err(ServoError::InvalidConfig {
                name: "range_margin",
                value: self.range_margin,
                expected: "finite and >= 0",
            });
        }
        if !(2..=super::MAX_RUN_IMAGES).contains(&self.max_images) {
            return Err(ServoError::InvalidConfig {
                name: "max_images",
                value: self.max_images as f64,
                expected: "in [2, MAX_RUN_IMAGES]",
            });
        }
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
    /// (0, 1). Default 0.2 (±1.8° of tilt, ±1.2 mm, ±3.6 mm in height,
    /// ±3°).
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
    fn validate(&self) -> Result<(), ServoError> {
        if !(self.teach_tilt.is_finite() && self.teach_tilt > 0.0 && self.teach_tilt < 0.5) {
            return Err(ServoError::InvalidConfig {
                name: "teach_tilt",
                value: self.teach_tilt,
                expected: "in (0, 0.5) rad",
            });
        }
        for (name, n) in [
            ("teach_samples", self.teach_samples),
            ("fine_samples", self.fine_samples),
        ] {
            if !(16..=10_000).contains(&n) {
                return Err(ServoError::InvalidConfig {
                    name,
                    value: n as f64,
                    expected: "in [16, 10000]",
                });
            }
        }
        if !(self.fine_scale > 0.0 && self.fine_scale < 1.0) {
            return Err(ServoError::InvalidConfig {
                name: "fine_scale",
                value: self.fine_scale,
                expected: "in (0, 1)",
            });
        }
        if !(self.ridge.is_finite() && self.ridge >= 0.0) {
            return Err(ServoError::InvalidConfig {
                name: "ridge",
                value: self.ridge,
                expected: "finite and >= 0",
            });
        }
        self.limits.validate()
    }
}

/// `n` points of a 6-D Halton design in [−1, 1]⁶, shifted by `seed`.
fn design(n: usize, seed: u64) -> Vec<[f64; 6]> {
    super::design::halton(n, seed, 0xD1B5_4A32_D192_ED03)
}

/// The pose of a perturbation in the goal's tool frame:
/// `T(x, y, z) · Rz(θ) · R(r_x, r_y)`.
fn perturbation(p: &[f64; 6]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, p[3])),
    ) * Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_scaled_axis(Vector3::new(p[4], p[5], 0.0)),
    )
}

/// A pure tilt about the tool's x and y axes.
fn tilt(r: [f64; 2]) -> ToolMotion {
    ToolMotion {
        translation: Vector3::zeros(),
        rotation: Vector3::new(r[0], r[1], 0.0),
    }
}

/// The taught perspective stage: goal features, standardisation,
/// projection and fuzzy controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Perspective {
    goal: Vec<f64>,
    scale: Vec<f64>,
    /// 2 × FEATURES, row-major: projection of the standardised feature
    /// difference onto the tilt estimate (radians).
    projection: Vec<f64>,
    controller: FuzzyController,
    bias: [f64; 2],
    range: [(f64, f64); 2],
}

/// A tilt reading (the remaining correction about the tool's x and y
/// axes, radians) and the model that gave it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TiltReading {
    /// The fine model's, near the goal.
    Fine([f64; 2]),
    /// The coarse model's, elsewhere.
    Coarse([f64; 2]),
}

/// Why a view gives no tilt reading.
enum Reading {
    Tilt([f64; 2]),
    Refused(Outcome),
}

impl Perspective {
    fn project(&self, f: &PerspectiveFeatures) -> [f64; 2] {
        std::array::from_fn(|k| {
            (0..FEATURES)
                .map(|j| {
                    self.projection[k * FEATURES + j] * (f.values[j] - self.goal[j]) / self.scale[j]
                })
                .sum()
        })
    }

    /// The remaining tilt correction of a view (radians), or the outcome
    /// that forbids reading one.
    fn read(&self, f: &PerspectiveFeatures, margin: f64) -> Result<Reading, ServoError> {
        let p = self.project(f);
        let mut x = [0.0; 2];
        for i in 0..2 {
            let (lo, hi) = self.range[i];
            let m = margin * (hi - lo);
            if !(p[i] >= lo - m && p[i] <= hi + m) {
                return Ok(Reading::Refused(Outcome::OutOfRange));
            }
            x[i] = p[i].clamp(lo, hi);
        }
        let mut u = [0.0; 2];
        self.controller.evaluate_into(&x, &mut u)?;
        Ok(Reading::Tilt([u[0] - self.bias[0], u[1] - self.bias[1]]))
    }

    /// Fits the stage to (features, tilt correction) pairs.
    fn fit(
        goal: PerspectiveFeatures,
        rows: &[(PerspectiveFeatures, [f64; 2])],
        config: &CascadeConfig,
    ) -> Result<Self, ServoError> {
        let n = rows.len();
        if n < 16 {
            return Err(ServoError::OutOfView);
        }
        let goal = goal.values;
        let scale: Vec<f64> = (0..FEATURES)
            .map(|j| {
                let ss: f64 = rows
                    .iter()
                    .map(|(f, _)| (f.values[j] - goal[j]).powi(2))
                    .sum();
                let s = (ss / n as f64).sqrt();
                if s > 1e-12 { s } else { 1.0 }
            })
            .collect();
        // Ridge least squares with an intercept (dropped afterwards, so
        // the goal view projects to zero).
        let d = FEATURES + 1;
        let a = DMatrix::from_fn(n, d, |r, c| {
            if c == FEATURES {
                1.0
            } else {
                (rows[r].0.values[c] - goal[c]) / scale[c]
            }
        });
        let b = DMatrix::from_fn(n, 2, |r, c| rows[r].1[c]);
        let mut ata = a.transpose() * &a;
        let mean_diag = (0..d).map(|i| ata[(i, i)]).sum::<f64>() / d as f64;
        for i in 0..FEATURES {
            ata[(i, i)] += config.ridge * mean_diag;
        }
        let atb = a.transpose() * &b;
        let sol = ata
            .cholesky()
            .ok_or_else(|| ServoError::Corrupt("perspective projection is singular".into()))?
            .solve(&atb);
        let projection: Vec<f64> = (0..2)
            .flat_map(|k| (0..FEATURES).map(move |j| (k, j)))
            .map(|(k, j)| sol[(j, k)])
            .collect();
        if !projection.iter().all(|v| v.is_finite()) {
            return Err(ServoError::Corrupt(
                "perspective projection not finite".into(),
            ));
        }
        let project = |f: &PerspectiveFeatures| -> [f64; 2] {
            std::array::from_fn(|k| {
                (0..FEATURES)
                    .map(|j| projection[k * FEATURES + j] * (f.values[j] - goal[j]) / scale[j])
                    .sum()
            })
        };
        let projected: Vec<[f64; 2]> = rows.iter().map(|(f, _)| project(f)).collect();
        let range: [(f64, f64); 2] = std::array::from_fn(|i| {
            let (lo, hi) = projected
                .iter()
                .fold((0.0f64, 0.0f64), |(lo, hi), p| (lo.min(p[i]), hi.max(p[i])));
            if hi - lo > f64::EPSILON {
                (lo, hi)
            } else {
                (lo - 0.5, hi + 0.5)
            }
        });
        let bases = range
            .iter()
            .map(|&(lo, hi)| BSplineBasis::with_order(config.order, lo, hi, config.terms))
            .collect::<Result<Vec<_>, _>>()?;
        let mut controller = FuzzyController::new(bases, 2)?;
        let mut set = TrainingSet::new(2, 2)?;
        for (p, (_, y)) in projected.iter().zip(rows) {
            set.push(p, y)?;
        }
        controller.fit_least_squares(
            &set,
            &LeastSquaresConfig {
                ridge: 1e-6,
                ..LeastSquaresConfig::default()
            },
        )?;
        let mut bias = [0.0; 2];
        controller.evaluate_into(&[0.0; 2], &mut bias)?;
        Ok(Self {
            goal,
            scale,
            projection,
            controller,
            bias,
            range,
        })
    }

    fn validate(&self) -> Result<(), ServoError> {
        let corrupt = |why: &str| Err(ServoError::Corrupt(why.to_owned()));
        if self.goal.len() != FEATURES
            || self.scale.len() != FEATURES
            || self.projection.len() != 2 * FEATURES
        {
            return corrupt("perspective stage: wrong number of features");
        }
        if self.controller.input_count() != 2 || self.controller.output_count() != 2 {
            return corrupt("perspective controller must have 2 inputs and 2 outputs");
        }
        let finite = self
            .goal
            .iter()
            .chain(&self.projection)
            .chain(&self.bias)
            .all(|v| v.is_finite());
        let scales = self.scale.iter().all(|s| s.is_finite() && *s > 0.0);
        let ranges = self
            .range
            .iter()
            .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi);
        if !(finite && scales && ranges) {
            return corrupt("perspective stage not finite or ranges not ordered");
        }
        Ok(())
    }
}

/// What one cascade run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CascadeReport {
    /// The run as one servo run: outcome, images, motions, last state,
    /// largest steps.
    pub servo: ServoReport,
    /// For each image, the stage that was active on it (the first stage of
    /// Fig. 10 not at its goal); `None` for an image that ended the run.
    pub trace: Vec<Option<Stage>>,
    /// The remaining tilt the last image read (about the tool's x and y
    /// axes, radians), where it could be read.
    pub last_tilt: Option<[f64; 2]>,
}

impl CascadeReport {
    /// Whether every stage ended at its goal ([`Outcome::Converged`]).
    pub fn converged(&self) -> bool {
        self.servo.converged()
    }

    /// Images on which `stage` was the active one.
    pub fn images_in(&self, stage: Stage) -> usize {
        self.trace.iter().filter(|s| **s == Some(stage)).count()
    }

    /// How often a stage became active again after a later one had acted
    /// (the re-checks of §6.1 that found work).
    pub fn reactivations(&self) -> usize {
        self.trace
            .iter()
            .flatten()
            .collect::<Vec<_>>()
            .windows(2)
            .filter(|w| w[1] < w[0])
            .count()
    }
}

/// The taught six-DOF cascade (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CascadeData", into = "CascadeData")]
pub struct CascadeServo {
    coarse: Perspective,
    fine: Perspective,
    /// Bounds on the planar servo's remaining x, y, z, θ within which the
    /// fine model applies (its design's ranges).
    near: [f64; 4],
    planar: SupervisedServo,
    limits: CascadeLimits,
    teaching_images: usize,
    /// The checks of every run.
    pub(super) guards: Guards,
}

#[derive(Serialize, Deserialize)]
struct CascadeData {
    coarse: Perspective,
    fine: Perspective,
    near: [f64; 4],
    planar: SupervisedServo,
    limits: CascadeLimits,
    teaching_images: usize,
    #[serde(default, skip_serializing_if = "Guards::is_empty")]
    guards: Guards,
}

impl From<CascadeServo> for CascadeData {
    fn from(s: CascadeServo) -> Self {
        CascadeData {
            coarse: s.coarse,
            fine: s.fine,
            near: s.near,
            planar: s.planar,
            limits: s.limits,
            teaching_images: s.teaching_images,
            guards: s.guards,
        }
    }
}

impl TryFrom<CascadeData> for CascadeServo {
    type Error = ServoError;

    fn try_from(d: CascadeData) -> Result<Self, ServoError> {
        d.limits.validate()?;
        d.coarse.validate()?;
        d.fine.validate()?;
        if !d.near.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(ServoError::Corrupt("fine range not finite and > 0".into()));
        }
        Ok(CascadeServo {
            coarse: d.coarse,
            fine: d.fine,
            near: d.near,
            planar: d.planar,
            limits: d.limits,
            teaching_images: d.teaching_images,
            guards: d.guards,
        })
    }
}

impl CascadeServo {
    /// Teaches from the current pose, which must be the goal (gripper
    /// perpendicular to the table): the planar servo
    /// ([`SupervisedServo::teach`]), then the perspective stage's
    /// six-dimensional perturbation design (see the [module docs](self));
    /// ends back at the goal.
    ///
    /// Errors: an invalid configuration, the errors of
    /// [`SupervisedServo::teach`], [`ServoError::GoalAtBorder`] when a
    /// taught view's silhouette touches the border in more than a quarter
    /// of the design (teach smaller ranges), and the errors of the arm,
    /// the camera and the fit.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: &CascadeConfig,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let planar = SupervisedServo::teach(robot, front_end, &config.planar)?;
        let encoder = planar.encoder();
        let goal_image = robot.grab().map_err(camera_err)?;
        let goal_mask = encoder.front_end().silhouette(&goal_image)?;
        let goal = PerspectiveFeatures::of(&goal_image, &goal_mask).ok_or(ServoError::OutOfView)?;
        let ranges = [
            config.planar.teach_translation,
            config.planar.teach_translation,
            config.planar.teach_height,
            config.planar.teach_rotation,
            config.teach_tilt,
            config.teach_tilt,
        ];
        let coarse_design = design(config.teach_samples, config.seed);
        let fine_design = design(config.fine_samples, config.seed.wrapping_add(1));
        let points = coarse_design
            .iter()
            .map(|p| (false, std::array::from_fn(|k| p[k] * ranges[k])))
            .chain(fine_design.iter().map(|p| {
                (
                    true,
                    std::array::from_fn(|k| p[k] * ranges[k] * config.fine_scale),
                )
            }));
        let designed = config.teach_samples + config.fine_samples;
        let before = planar.teaching_images() + 1;
        let (mut all, mut fine) = (Vec::new(), Vec::new());
        let mut quiet = NoObserver;
        let mut sweep = Sweep::new(robot, &mut quiet, before, before + designed);
        for (is_fine, p) in points {
            let p: [f64; 6] = p;
            let image = sweep.visit(perturbation(&p))?;
            let (mask, state) = encoder.observe(&image)?;
            // A clipped silhouette's moments describe only part of it.
            if state.is_some_and(|s| !s.touches_border)
                && let Some(f) = PerspectiveFeatures::of(&image, &mask)
            {
                let row = (f, [-p[4], -p[5]]);
                if is_fine {
                    fine.push(row.clone());
                }
                all.push(row);
            }
        }
        sweep.finish()?;
        if all.len() * 4 < designed * 3 || fine.len() * 4 < config.fine_samples * 3 {
            return Err(ServoError::GoalAtBorder);
        }
        let coarse = Perspective::fit(goal.clone(), &all, config)?;
        let fine = Perspective::fit(goal, &fine, config)?;
        let s = config.fine_scale;
        let near = [ranges[0] * s, ranges[1] * s, ranges[2] * s, ranges[3] * s];
        Ok(Self {
            coarse,
            fine,
            near,
            // The planar stages' honesty guards judge the whole cascade's
            // convergence too.
            guards: planar.guards.clone(),
            planar,
            limits: config.limits,
            teaching_images: before + designed,
        })
    }

    /// The planar servo of the x/y, θ and height stages.
    pub fn planar(&self) -> &SupervisedServo {
        &self.planar
    }

    /// Images grabbed to teach it, all stages.
    pub fn teaching_images(&self) -> usize {
        self.teaching_images
    }

    /// The run-time limits.
    pub fn limits(&self) -> &CascadeLimits {
        &self.limits
    }

    /// Replaces the run-time limits.
    pub fn set_limits(&mut self, limits: CascadeLimits) -> Result<(), ServoError> {
        limits.validate()?;
        self.limits = limits;
        Ok(())
    }

    /// The remaining tilt correction (about the tool's x and y axes,
    /// radians) the perspective stage reads from `image` with the part's
    /// silhouette `mask` (the fine model where it applies, the coarse one
    /// elsewhere); `None` without a part, at the border or beyond the
    /// taught range.
    pub fn tilt(&self, image: &RgbImage, mask: &Mask) -> Result<Option<[f64; 2]>, ServoError> {
        let state = match self.planar.encoder().encode_view(image, mask) {
            Ok(s) => s,
            Err(ServoError::OutOfView) => return Ok(None),
            Err(e) => return Err(e),
        };
        Ok(self.assess(image, mask, Some(&state))?.0)
    }

    /// The tilt reading of a view with features `f` whose state relative
    /// to the goal view is `relative` ([`State::relative_to`]): the fine
    /// model's where the planar servo reads the view within the fine
    /// design's ranges and the fine projection lies in its taught range,
    /// the coarse model's elsewhere; or the outcome that forbids reading
    /// (beyond the coarse model's range).
    pub(crate) fn read_tilt(
        &self,
        f: &PerspectiveFeatures,
        relative: [f64; 4],
    ) -> Result<Result<TiltReading, Outcome>, ServoError> {
        let coarse = match self.coarse.read(f, self.limits.range_margin)? {
            Reading::Tilt(t) => t,
            Reading::Refused(o) => return Ok(Err(o)),
        };
        let r = self.planar.remaining_relative(relative);
        if (0..4).all(|i| r[i].abs() <= self.near[i])
            && let Reading::Tilt(t) = self.fine.read(f, 0.0)?
        {
            return Ok(Ok(TiltReading::Fine(t)));
        }
        Ok(Ok(TiltReading::Coarse(coarse)))
    }

    /// Takes `goal` as the goal view's perspective features (after the
    /// camera moved: the projections and controllers are kept).
    pub(crate) fn set_goal_features(&mut self, goal: &PerspectiveFeatures) {
        self.coarse.goal.clone_from(&goal.values);
        self.fine.goal.clone_from(&goal.values);
    }

    /// The tilt reading of a view and the cascade's decision on it: the
    /// active stage and its bounded motion, or the outcome that ends the
    /// run.
    #[allow(clippy::type_complexity)]
    fn assess(
        &self,
        image: &RgbImage,
        mask: &Mask,
        state: Option<&State>,
    ) -> Result<(Option<[f64; 2]>, Result<(Stage, ToolMotion), Outcome>), ServoError> {
        let Some(s) = state else {
            return Ok((None, Err(Outcome::Lost)));
        };
        if s.touches_border {
            return Ok((None, Err(Outcome::AtBorder)));
        }
        let Some(f) = PerspectiveFeatures::of(image, mask) else {
            return Ok((None, Err(Outcome::Lost)));
        };
        let reading = match self.read_tilt(&f, s.relative_to(self.planar.encoder().goal()))? {
            Ok(r) => r,
            Err(o) => return Ok((None, Err(o))),
        };
        let beyond = |t: [f64; 2], tol: f64| t[0].abs() > tol || t[1].abs() > tol;
        let (reading, due) = match reading {
            TiltReading::Fine(t) => (t, beyond(t, self.limits.tilt_tolerance)),
            TiltReading::Coarse(t) => (
                t,
                beyond(t, self.limits.coarse_tilt_tolerance) || self.planar.at_goal(s),
            ),
        };
        let r = self.planar.remaining(s)?;
        if due {
            let c = self.limits.max_tilt_step;
            let step = tilt([reading[0].clamp(-c, c), reading[1].clamp(-c, c)]);
            return Ok((Some(reading), Ok((Stage::Perspective, step))));
        }
        let tol = &self.planar.limits().tolerance;
        let stage = if r[0].abs() > tol.translation || r[1].abs() > tol.translation {
            Stage::Translation
        } else if r[3].abs() > tol.rotation {
            Stage::Rotation
        } else if r[2].abs() > tol.height {
            Stage::Height
        } else {
            return Ok((Some(reading), Err(Outcome::Converged)));
        };
        let decision = self.planar.correction(s)?.map(|m| (stage, m));
        Ok((Some(reading), decision))
    }

    /// Servos through the cascade to the goal view (see the [module
    /// docs](self)).
    pub fn run<R: Arm + HandCamera>(&self, robot: &mut R) -> Result<CascadeReport, ServoError> {
        self.run_observed(robot, &mut NoObserver)
    }

    /// [`run`](Self::run), with `observer` watching every cycle; each
    /// visit of a stage is reported to [`Observer::stage`] when it ends.
    pub fn run_observed<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<CascadeReport, ServoError> {
        let mut policy = CascadePolicy {
            servo: self,
            proposed: None,
            trace: Vec::new(),
            last_tilt: None,
            visit: None,
        };
        let servo = engine::run(
            robot,
            &mut policy,
            &self.guards,
            self.limits.max_images,
            observer,
        )?;
        Ok(CascadeReport {
            servo,
            trace: policy.trace,
            last_tilt: policy.last_tilt,
        })
    }
}

/// The cascade's part of the run loop: the active stage of each image, its
/// motion, and the report of every visit of a stage.
struct CascadePolicy<'a> {
    servo: &'a CascadeServo,
    /// The stage of the motion this cycle's decision proposed.
    proposed: Option<Stage>,
    trace: Vec<Option<Stage>>,
    last_tilt: Option<[f64; 2]>,
    /// The visit of the current stage, as a servo report of its own.
    visit: Option<(Stage, ServoReport)>,
}

impl Policy for CascadePolicy<'_> {
    type Reading = ();

    fn observe(&mut self, image: &RgbImage) -> Result<Observation<()>, ServoError> {
        Observation::encoded(self.servo.planar.encoder(), image)
    }

    fn decide(
        &mut self,
        image: &RgbImage,
        seen: &Observation<()>,
        _last: bool,
    ) -> Result<Decision, ServoError> {
        let (reading, decision) =
            self.servo
                .assess(image, &seen.silhouette, seen.state.as_ref())?;
        self.last_tilt = reading;
        self.proposed = decision.as_ref().ok().map(|(s, _)| *s);
        Ok(decision.map(|(_, m)| m))
    }

    fn judged(&mut self, decision: &Decision, state: Option<&State>, observer: &mut dyn Observer) {
        let stage = self.proposed.filter(|_| decision.is_ok());
        self.trace.push(stage);
        if let Some((current, mut r)) = self.visit.take() {
            if stage == Some(current) {
                self.visit = Some((current, r));
            } else {
                r.outcome = match decision {
                    Err(o) => *o,
                    Ok(_) => Outcome::Converged,
                };
                r.last_state = state.copied();
                observer.stage(current.name(), &r);
            }
        }
        if let (Ok(step), Some(stage)) = (decision, stage) {
            let (_, r) = self
                .visit
                .get_or_insert_with(|| (stage, ServoReport::start()));
            r.images += 1;
            r.record_motion(step);
        }
    }
}

/// Saved with every stage and its limits; version 0 is the bare payload
/// written before the envelope.
impl Persist for CascadeServo {
    const KIND: &'static str = "cascade-servo";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_design_fills_the_six_dimensional_box_and_is_seeded() {
        let d = design(100, 3);
        assert_eq!(d, design(100, 3));
        assert_ne!(d, design(100, 4));
        for k in 0..6 {
            let neg = d.iter().filter(|p| p[k] < 0.0).count();
            assert!((38..=62).contains(&neg), "axis {k}: {neg}");
            assert!(d.iter().all(|p| p[k].abs() <= 1.0));
        }
    }

    #[test]
    fn the_tilt_is_undone_first_by_the_motion_back() {
        let p = [0.004, -0.003, 0.01, 0.2, 0.1, -0.12];
        let back = perturbation(&p).inverse();
        // Undoing the tilt first leaves the tool axis parallel to the goal's.
        let after = perturbation(&p) * tilt([-p[4], -p[5]]).to_isometry();
        let axis = after.rotation * Vector3::z();
        assert!((axis - Vector3::z()).norm() < 1e-12, "{axis:?}");
        assert!((perturbation(&p) * back).translation.vector.norm() < 1e-15);
    }

    #[test]
    fn features_of_an_empty_or_mismatched_view_are_none() {
        let image = RgbImage::from_pixel(40, 30, image::Rgb([120, 120, 120]));
        let empty = Mask::new(40, 30).unwrap();
        assert!(PerspectiveFeatures::of(&image, &empty).is_none());
        let small = Mask::from_fn(20, 30, |x, y| x > 5 && y > 5 && x < 10 && y < 10).unwrap();
        assert!(PerspectiveFeatures::of(&image, &small).is_none());
    }

    #[test]
    fn the_texture_gradient_reads_a_finer_grain_as_more_gradient() {
        // Stripes of period 8 on the left half, 4 on the right.
        let image = RgbImage::from_fn(80, 60, |x, _| {
            let period = if x < 40 { 8 } else { 4 };
            let v = if (x / (period / 2)) % 2 == 0 {
                100
            } else {
                160
            };
            image::Rgb([v, v, v])
        });
        let blob = Mask::from_fn(80, 60, |x, y| {
            (38..42).contains(&x) && (28..32).contains(&y)
        })
        .unwrap();
        let f = PerspectiveFeatures::of(&image, &blob).unwrap();
        let grid = &f.values[10..];
        assert!(grid[3] > grid[0], "{grid:?}");
        assert!(grid.iter().sum::<f64>().abs() < 1e-9);
    }

    #[test]
    fn bad_configs_are_refused() {
        assert!(CascadeConfig::default().validate().is_ok());
        let nan = CascadeConfig {
            teach_tilt: f64::NAN,
            ..CascadeConfig::default()
        };
        assert!(nan.validate().is_err());
        let few = CascadeConfig {
            teach_samples: 3,
            ..CascadeConfig::default()
        };
        assert!(few.validate().is_err());
        let limits = CascadeLimits {
            max_images: 1,
            ..CascadeLimits::default()
        };
        assert!(limits.validate().is_err());
    }
}
