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

use super::TaughtRange;
use super::engine::sweep::Sweep;
use super::engine::{self, Decision, GuardKind, Guards, Observation, Policy};
use super::safety::{default_guards, mount_of};
use super::{
    Arm, GoalTolerance, HandCamera, NoObserver, Observer, Outcome, ServoError, ServoReport, State,
    SupervisedConfig, SupervisedServo, ToolMotion, camera_err,
};
use crate::checked_serde::{CheckedLoad, checked_serde};
use crate::fuzzy::{BSplineBasis, FuzzyController, LeastSquaresConfig, TrainingSet};
use crate::persist::{self, Persist, PersistError};
use crate::vision::{Mask, Moments, Preprocessor, Target};
use image::RgbImage;
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

mod config;
mod features;
mod perspective;
mod report;
mod stage;

pub use config::*;
pub use features::*;
pub(crate) use perspective::*;
pub use report::*;
pub use stage::*;

/// `n` points of a 6-D Halton design in [−1, 1]⁶, shifted by `seed`.
fn design(n: usize, seed: u64) -> Vec<[f64; 6]> {
    super::engine::design::halton(n, seed, 0xD1B5_4A32_D192_ED03)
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

checked_serde! {
    /// The taught six-DOF cascade (see the [module docs](self)).
    #[derive(Debug, Clone, PartialEq)]
    pub struct CascadeServo saved CascadeData {
        coarse: Perspective,
        fine: Perspective,
        /// Bounds on the planar servo's remaining x, y, z, θ within which the
        /// fine model applies (its design's ranges).
        near: [f64; 4],
        planar: SupervisedServo,
        limits: CascadeLimits,
        teaching_images: usize,
        /// The checks of every run.
        #[serde(default, skip_serializing_if = "Guards::is_empty")]
        pub(crate) guards: Guards,
    }
}

impl CheckedLoad for CascadeServo {
    type Extra = ();
    type Error = ServoError;

    fn check_loaded(&mut self, (): ()) -> Result<(), ServoError> {
        self.limits.validate()?;
        self.coarse.validate()?;
        self.fine.validate()?;
        if !self.near.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(ServoError::Corrupt("fine range not finite and > 0".into()));
        }
        Ok(())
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
        let mut guards = default_guards(
            mount_of(&planar.guards),
            TaughtRange::new(
                Vector3::new(ranges[0], ranges[1], ranges[2]),
                std::f64::consts::SQRT_2 * config.teach_tilt,
            )?,
        )?;
        // The planar stages' honesty guards judge the whole cascade's
        // convergence too.
        for g in planar.guards.iter() {
            match g {
                GuardKind::OutlineAgreement(a) => guards.push(a.clone()),
                GuardKind::Parallax(p) => guards.push(p.clone()),
                _ => {}
            }
        }
        Ok(Self {
            coarse,
            fine,
            near,
            guards,
            planar,
            limits: config.limits,
            teaching_images: before + designed,
        })
    }

    /// The planar servo of the x/y, θ and height stages.
    pub fn planar(&self) -> &SupervisedServo {
        &self.planar
    }

    /// Selects the target silhouette by `target` from now on, for every
    /// stage (see [`StateEncoder::set_target`](super::StateEncoder::set_target)).
    pub fn set_target(&mut self, target: Target) -> Result<(), ServoError> {
        self.planar.set_target(target)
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
mod tests;
