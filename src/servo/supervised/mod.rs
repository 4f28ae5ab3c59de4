//! Supervised fine-positioning in x, y, θ and height (paper §7.2, Fig. 12;
//! the gripper perpendicular to the table as in §6.1): teach a B-spline
//! fuzzy controller from the arm's own perturbation motions, then servo
//! with it.
//!
//! *Teaching.* With the gripper at the goal pose (brought there once, as an
//! operator would), the [`StateEncoder`] is taught first (the goal view,
//! and for a part without a long axis one turn about the tool axis for the
//! eigenspace coding, §5). Then the arm visits a space-filling design of
//! [`SupervisedConfig::teach_samples`] perturbations in (x, y, z, θ) — a
//! Halton sequence, shifted by [`SupervisedConfig::seed`], scaled to the
//! taught ranges — grabs an image at each, and records the state relative
//! to the goal view with the motion back to the goal. No camera model, no
//! hand-eye transform: the mapping image → correction is learned from these
//! pairs. A full grid, as §7.2 would have it, needs `n⁴` images for `n`
//! levels per axis; 60 scattered samples cover the same box with 100
//! images or fewer per part, the sweep included.
//!
//! *State.* The four inputs of [`State::relative_to`]: centroid offset
//! (planar position), orientation relative to the goal view (moment axis or
//! eigenspace coding), and the scale change √(area / goal area) − 1 (height,
//! §4.2).
//!
//! *Controller.* One [`FuzzyController`] with these four inputs and four
//! outputs (t<sub>x</sub>, t<sub>y</sub>, t<sub>z</sub>, r<sub>z</sub> of the
//! motion back), its input ranges those seen while teaching, fitted by batch
//! ridge least squares ([`Fit::LeastSquares`], the default) or by the
//! paper's gradient descent ([`Fit::GradientDescent`]). The controller's
//! output at the goal view is subtracted from every command, so the goal
//! view is exactly the loop's fixed point.
//!
//! *Servoing, honestly.* Each cycle grabs an image and codes its state.
//! - **Converged** means the state matches the goal view's: the state
//!   difference, mapped to metres and radians by the linear image Jacobian
//!   learned from the same teaching pairs (a least-squares fit of motion on
//!   state difference, exactly zero at the goal view), is within
//!   [`GoalTolerance`] in every degree of freedom. The size of the
//!   commanded correction plays no part.
//! - Every step is clamped to [`StepLimit`] (by default the taught range).
//!   A degree of freedom whose remaining motion changes sign without
//!   halving has been overshot (its coding is steeper near the goal than
//!   the controller learned over the taught box): its step is halved, down
//!   to an eighth, until its error keeps its sign from one image to the
//!   next.
//! - With the thresholded outline, a convergence whose area the
//!   silhouette's sub-pixel area contradicts (beyond how the teaching views
//!   related the two) is reported [`Outcome::Untrusted`]: the guard
//!   [`super::OutlineAgreement`], taught from the same views.
//! - Every convergence is confirmed by a test motion: the parallax of a
//!   sideways probe reads the height independently of the outline
//!   ([`super::ParallaxCheck`], taught from the same views and two more,
//!   [`SupervisedConfig::parallax`]); a height off by more than it allows
//!   is reported [`Outcome::Untrusted`].
//! - A part lost from view, a silhouette at the image border, and a state
//!   beyond the taught range by more than [`ServoLimits::range_margin`] end
//!   the run with their [`Outcome`] before any motion is made from them.
//!
//! The whole loop runs on anything that is an [`Arm`] and a [`HandCamera`]:
//! the simulated cell (`sim::Cell`) or a real robot.

use super::engine::observer::TeachOffset;
use super::engine::sweep::Sweep;
use super::engine::{self, Decision, Guards, Observation, Policy};
use super::parallax::{PARALLAX_VIEWS, ParallaxTeacher};
use super::safety::{MountSweep, default_guards};
use super::trust::{AgreementTeacher, TrustConfig};
use super::{
    Arm, EncoderConfig, HandCamera, NoObserver, Observer, Outcome, Outline, ServoError,
    ServoReport, State, StateEncoder, TaughtRange, ToolMotion,
};
use crate::checked_serde::{CheckedLoad, checked_serde};
use crate::fuzzy::{
    BSplineBasis, FuzzyController, GradientDescentConfig, LeastSquaresConfig, MAX_MAGNITUDE,
    TrainingSet,
};
use crate::persist::{self, Persist, PersistError};
use crate::vision::{Preprocessor, Target};
use image::RgbImage;
use nalgebra::{DMatrix, Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

mod config;
mod damping;
mod repeatability;

pub use config::*;
use damping::*;
pub use repeatability::MAX_ORIENTATION_RESIDUAL;

/// `n` points of a 4-D Halton design in [−1, 1]⁴, shifted by `seed` (the
/// same seed gives the same design).
fn design(n: usize, seed: u64) -> Vec<[f64; 4]> {
    super::engine::design::halton(n, seed, 0x9E37_79B9_7F4A_7C15)
}

/// The motion of a perturbation (dx, dy, dz, dθ) in the goal's tool frame.
fn perturbation(dx: f64, dy: f64, dz: f64, dtheta: f64) -> ToolMotion {
    ToolMotion {
        translation: Vector3::new(dx, dy, dz),
        rotation: Vector3::new(0.0, 0.0, dtheta),
    }
}

/// The motion that undoes `m`, in the tool frame after it.
fn inverse(m: &ToolMotion) -> ToolMotion {
    ToolMotion::from_isometry(&m.to_isometry().inverse())
}

/// The four controller outputs (t<sub>x</sub>, t<sub>y</sub>,
/// t<sub>z</sub>, r<sub>z</sub>) as a motion.
fn motion_of(u: &[f64; 4]) -> ToolMotion {
    perturbation(u[0], u[1], u[2], u[3])
}

checked_serde! {
    /// The taught four-DOF (x, y, θ, height) fine-positioning servo.
    #[derive(Debug, Clone, PartialEq)]
    pub struct SupervisedServo saved ServoData {
        encoder: StateEncoder,
        controller: FuzzyController,
        /// The controller's output at the goal view, subtracted from commands.
        bias: [f64; 4],
        /// Motion ≈ jacobian · state difference, fitted from the teaching
        /// pairs; judges arrival.
        jacobian: Matrix4<f64>,
        /// The taught range of each input.
        range: [(f64, f64); 4],
        limits: ServoLimits,
        teaching_images: usize,
        /// The checks of every run.
        #[serde(default, skip_serializing_if = "Guards::is_empty")]
        pub(crate) guards: Guards,
    }
}

impl CheckedLoad for SupervisedServo {
    type Extra = ();
    type Error = ServoError;

    fn check_loaded(&mut self, (): ()) -> Result<(), ServoError> {
        self.limits.validate()?;
        let corrupt = |why: &str| Err(ServoError::Corrupt(why.to_owned()));
        if self.controller.input_count() != 4 || self.controller.output_count() != 4 {
            return corrupt("the controller must have 4 inputs and 4 outputs");
        }
        if !self
            .bias
            .iter()
            .chain(self.jacobian.iter())
            .all(|v| v.abs() <= MAX_MAGNITUDE)
            || !self
                .range
                .iter()
                .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi)
        {
            return corrupt("bias, Jacobian or ranges not finite, bounded and ordered");
        }
        Ok(())
    }
}

impl SupervisedServo {
    /// Teaches from the current pose, which must be the goal: the state
    /// encoder, then the perturbation design (see the [module
    /// docs](self)); ends back at the goal.
    ///
    /// Errors: an invalid configuration, a goal view without a part or at
    /// the image border ([`ServoError::GoalAtBorder`]), a taught view that
    /// loses the part ([`ServoError::OutOfView`]: teach smaller ranges),
    /// a part whose orientation reading does not follow the taught turns
    /// ([`ServoError::Unrepeatable`]: a table texture reaching its
    /// outline), and the errors of the arm, the camera and the fit.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: &SupervisedConfig,
    ) -> Result<Self, ServoError> {
        Self::teach_observed(robot, front_end, config, &mut NoObserver)
    }

    /// [`teach`](Self::teach), telling `observer` of every image grabbed
    /// ([`Observer::teaching`]), for a progress display.
    pub fn teach_observed<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: &SupervisedConfig,
        observer: &mut dyn Observer,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let parallax_views = config.parallax.map_or(0, |_| PARALLAX_VIEWS);
        let encoder = StateEncoder::teach_observed(
            robot,
            front_end,
            &config.encoder,
            &mut TeachOffset {
                inner: &mut *observer,
                images: 0,
                later: config.teach_samples + parallax_views,
            },
        )?;
        let planned = encoder.teaching_images() + config.teach_samples + parallax_views;
        let goal = *encoder.goal();
        let mut set = TrainingSet::new(4, 4)?;
        let mut rows = Vec::with_capacity(config.teach_samples);
        let mut sweep = Sweep::new(robot, observer, encoder.teaching_images(), planned);
        let mut mount = MountSweep::default();
        // The same views teach the honesty guard its readings' agreement.
        let mut trust = AgreementTeacher::new(&encoder);
        let mut parallax = config
            .parallax
            .map(|c| ParallaxTeacher::new(&encoder, c))
            .transpose()?;
        for p in design(config.teach_samples, config.seed) {
            let out = perturbation(
                p[0] * config.teach_translation,
                p[1] * config.teach_translation,
                p[2] * config.teach_height,
                p[3] * config.teach_rotation,
            );
            let image = sweep.visit(out.to_isometry())?;
            mount.add(&image)?;
            let (silhouette, state) = encoder.observe(&image)?;
            let state = state.ok_or(ServoError::OutOfView)?;
            trust.add_view(&image, &silhouette, &state, out.translation.z)?;
            if let Some(p) = &mut parallax {
                let t = out.translation;
                p.add_design_view(&image, &silhouette, &state, [t.x, t.y, t.z, out.rotation.z])?;
            }
            let x = state.relative_to(&goal);
            let back = inverse(&out);
            let y = [
                back.translation.x,
                back.translation.y,
                back.translation.z,
                back.rotation.z,
            ];
            set.push(&x, &y)?;
            rows.push((x, y));
        }
        // The test motion's parallax at the goal, for the honesty guard.
        let parallax = match parallax {
            Some(mut teacher) => {
                for probe in teacher.probes() {
                    teacher.add(&sweep.visit(probe.to_isometry())?)?;
                }
                Some(teacher.finish()?)
            }
            None => None,
        };
        sweep.finish()?;
        repeatability::check_orientation(&rows, encoder.orientation_period())?;
        let trust = trust.finish(TrustConfig::default())?;
        let images = encoder.teaching_images() + config.teach_samples + parallax_views;
        let thresholded = encoder.outline() == Outline::Thresholded;
        let mut servo = Self::fit(encoder, &set, &rows, config, images)?;
        let (t, h) = (config.teach_translation, config.teach_height);
        servo.guards = default_guards(
            mount.finish(),
            TaughtRange::new(Vector3::new(t, t, h), 0.0)?,
        )?;
        // With the sub-pixel outline the state's area is the guard's own
        // reference: nothing to check.
        if thresholded {
            servo.guards.push(trust);
        }
        if let Some(p) = parallax {
            servo.guards.push(p);
        }
        Ok(servo)
    }

    fn fit(
        encoder: StateEncoder,
        set: &TrainingSet,
        rows: &[([f64; 4], [f64; 4])],
        config: &SupervisedConfig,
        teaching_images: usize,
    ) -> Result<Self, ServoError> {
        let mut range = [(0.0, 0.0); 4];
        for (i, r) in range.iter_mut().enumerate() {
            // The goal view (0) is always inside the taught range.
            *r = rows.iter().fold((0.0f64, 0.0f64), |(lo, hi), (x, _)| {
                (lo.min(x[i]), hi.max(x[i]))
            });
            if r.1 - r.0 <= f64::EPSILON {
                // An input that never changed (an uncoded orientation): a
                // unit range keeps the basis valid and the input inert.
                *r = (r.0 - 0.5, r.0 + 0.5);
            }
        }
        let bases = range
            .iter()
            .map(|&(lo, hi)| BSplineBasis::with_order(config.order, lo, hi, config.terms))
            .collect::<Result<Vec<_>, _>>()?;
        let mut controller = FuzzyController::new(bases, 4)?;
        match &config.fit {
            Fit::LeastSquares { ridge } => {
                controller.fit_least_squares(
                    set,
                    &LeastSquaresConfig {
                        ridge: *ridge,
                        ..LeastSquaresConfig::default()
                    },
                )?;
            }
            Fit::GradientDescent(gd) => {
                controller.train_gradient_descent(set, gd)?;
            }
        }
        let mut bias = [0.0; 4];
        controller.evaluate_into(&[0.0; 4], &mut bias)?;
        // Least squares through the origin: motion ≈ J · Δs.
        let n = rows.len();
        let s = DMatrix::from_fn(n, 4, |r, c| rows[r].0[c]);
        let m = DMatrix::from_fn(n, 4, |r, c| rows[r].1[c]);
        let jt = s
            .svd(true, true)
            .solve(&m, 1e-12)
            .map_err(|e| ServoError::Corrupt(format!("image Jacobian: {e}")))?;
        let jacobian = Matrix4::from_fn(|r, c| jt[(c, r)]);
        if !jacobian.iter().all(|v| v.abs() <= MAX_MAGNITUDE) {
            return Err(ServoError::Corrupt(
                "image Jacobian beyond MAX_MAGNITUDE".into(),
            ));
        }
        Ok(Self {
            encoder,
            controller,
            bias,
            jacobian,
            range,
            limits: config.limits,
            teaching_images,
            guards: Guards::default(),
        })
    }

    /// The state encoder (goal view, orientation coding).
    pub fn encoder(&self) -> &StateEncoder {
        &self.encoder
    }

    /// The learned controller (inputs: [`State::relative_to`] the goal;
    /// outputs: t<sub>x</sub>, t<sub>y</sub>, t<sub>z</sub> in metres and
    /// r<sub>z</sub> in radians of the motion back).
    pub fn controller(&self) -> &FuzzyController {
        &self.controller
    }

    /// Images grabbed to teach it (encoder and perturbation design).
    pub fn teaching_images(&self) -> usize {
        self.teaching_images
    }

    /// Selects the target silhouette by `target` from now on, see
    /// [`StateEncoder::set_target`].
    pub fn set_target(&mut self, target: Target) -> Result<(), ServoError> {
        self.encoder.set_target(target)
    }

    /// The run-time limits.
    pub fn limits(&self) -> &ServoLimits {
        &self.limits
    }

    /// Replaces the run-time limits.
    pub fn set_limits(&mut self, limits: ServoLimits) -> Result<(), ServoError> {
        limits.validate()?;
        self.limits = limits;
        Ok(())
    }

    /// The motion still needed to reach the goal view from `state`, by the
    /// learned image Jacobian (t<sub>x</sub>, t<sub>y</sub>,
    /// t<sub>z</sub>, r<sub>z</sub>): exactly zero at the goal view.
    /// Errors: [`ServoError::InvalidConfig`] for a state whose motion is
    /// not finite (a state holding NaN, infinity or a value so large that
    /// the motion overflows).
    pub fn remaining(&self, state: &State) -> Result<[f64; 4], ServoError> {
        let r = self.remaining_relative(state.relative_to(self.encoder.goal()));
        match r.iter().find(|v| !v.is_finite()) {
            Some(&v) => Err(ServoError::InvalidConfig {
                name: "state",
                value: v,
                expected: "a state whose remaining motion is finite",
            }),
            None => Ok(r),
        }
    }

    /// [`remaining`](Self::remaining) of a state already relative to a
    /// goal view ([`State::relative_to`]), unchecked.
    pub(crate) fn remaining_relative(&self, relative: [f64; 4]) -> [f64; 4] {
        (self.jacobian * Vector4::from(relative)).into()
    }

    /// Whether `state` is the goal view's within [`GoalTolerance`] (never
    /// for a state whose [`remaining`](Self::remaining) motion is not
    /// finite).
    pub fn at_goal(&self, state: &State) -> bool {
        let Ok(r) = self.remaining(state) else {
            return false;
        };
        let t = &self.limits.tolerance;
        r[0].abs() <= t.translation
            && r[1].abs() <= t.translation
            && r[2].abs() <= t.height
            && r[3].abs() <= t.rotation
    }

    /// The bounded correction for `state`, or the outcome that forbids one.
    pub fn correction(&self, state: &State) -> Result<Result<ToolMotion, Outcome>, ServoError> {
        self.damped_correction(state, [1.0; 4])
    }

    /// [`correction`](Self::correction) with each degree of freedom's
    /// command scaled by its `damping` factor (before the clamp).
    fn damped_correction(
        &self,
        state: &State,
        damping: [f64; 4],
    ) -> Result<Result<ToolMotion, Outcome>, ServoError> {
        if state.touches_border {
            return Ok(Err(Outcome::AtBorder));
        }
        let d = state.relative_to(self.encoder.goal());
        let mut x = [0.0; 4];
        for i in 0..4 {
            let (lo, hi) = self.range[i];
            let margin = self.limits.range_margin * (hi - lo);
            if !(d[i] >= lo - margin && d[i] <= hi + margin) {
                return Ok(Err(Outcome::OutOfRange));
            }
            x[i] = d[i].clamp(lo, hi);
        }
        let mut u = [0.0; 4];
        self.controller.evaluate_into(&x, &mut u)?;
        let l = &self.limits.max_step;
        let caps = [l.translation, l.translation, l.height, l.rotation];
        for i in 0..4 {
            u[i] = (damping[i] * self.limits.gain * (u[i] - self.bias[i])).clamp(-caps[i], caps[i]);
        }
        Ok(Ok(motion_of(&u)))
    }

    /// Servos to the goal view (see the [module docs](self)).
    pub fn run<R: Arm + HandCamera>(&self, robot: &mut R) -> Result<ServoReport, ServoError> {
        self.run_observed(robot, &mut NoObserver)
    }

    /// [`run`](Self::run), with `observer` watching every cycle.
    pub fn run_observed<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError> {
        let mut policy = SupervisedPolicy {
            servo: self,
            damping: Damping::default(),
        };
        engine::run(
            robot,
            &mut policy,
            &self.guards,
            self.limits.max_images,
            observer,
        )
    }
}

/// The supervised servo's part of the run loop: its encoder, its judgement
/// of arrival, its damped correction.
struct SupervisedPolicy<'a> {
    servo: &'a SupervisedServo,
    damping: Damping,
}

impl Policy for SupervisedPolicy<'_> {
    type Reading = ();

    fn observe(&mut self, image: &RgbImage) -> Result<Observation<()>, ServoError> {
        Observation::encoded(&self.servo.encoder, image)
    }

    fn decide(
        &mut self,
        _image: &RgbImage,
        seen: &Observation<()>,
        _last: bool,
    ) -> Result<Decision, ServoError> {
        let servo = self.servo;
        Ok(match &seen.state {
            None => Err(Outcome::Lost),
            Some(s) if servo.at_goal(s) && !s.touches_border => Err(Outcome::Converged),
            Some(s) => servo.damped_correction(s, self.damping.after(servo.remaining(s)?))?,
        })
    }
}

/// Saved with its encoder, controller, image Jacobian, taught range and
/// limits; version 0 is the bare payload written before the envelope.
impl Persist for SupervisedServo {
    const KIND: &'static str = "supervised-servo";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_overshoot_halves_the_step_and_a_shrinking_error_restores_it() {
        let mut d = Damping::default();
        assert_eq!(d.after([1.0, 1.0, 1.0, 1.0]), [1.0; 4]);
        // x overshoots, y overshoots but halves, z shrinks, θ grows.
        assert_eq!(d.after([-0.9, -0.4, 0.5, 2.0]), [0.5, 1.0, 1.0, 1.0]);
        assert_eq!(d.after([0.8, 0.1, 0.2, 1.0]), [0.25, 1.0, 1.0, 1.0]);
        for _ in 0..5 {
            let f = d.after([-0.8, 0.1, 0.1, 1.0]);
            d.after([0.8, 0.1, 0.1, 1.0]);
            assert!(f[0] >= 0.125);
        }
        assert_eq!(d.after([0.7, 0.1, 0.1, 1.0])[0], 1.0);
    }

    #[test]
    fn the_design_fills_the_box_and_is_seeded() {
        let d = design(60, 3);
        assert_eq!(d, design(60, 3));
        assert_ne!(d, design(60, 4));
        for k in 0..4 {
            let (lo, hi) = d.iter().fold((1.0f64, -1.0f64), |(lo, hi), p| {
                (lo.min(p[k]), hi.max(p[k]))
            });
            assert!(lo < -0.85 && hi > 0.85, "axis {k}: [{lo}, {hi}]");
            // Each half of every axis holds about half the points.
            let neg = d.iter().filter(|p| p[k] < 0.0).count();
            assert!((24..=36).contains(&neg), "axis {k}: {neg}");
        }
    }

    #[test]
    fn inverse_undoes_a_motion() {
        let m = perturbation(0.004, -0.002, 0.01, 0.2);
        let id = m.to_isometry() * inverse(&m).to_isometry();
        assert!(id.translation.vector.norm() < 1e-15);
        assert!(id.rotation.angle() < 1e-15);
    }

    #[test]
    fn bad_configs_are_refused() {
        let few = SupervisedConfig {
            teach_samples: 4,
            ..SupervisedConfig::default()
        };
        assert!(matches!(
            few.validate(),
            Err(ServoError::InvalidConfig {
                name: "teach_samples",
                ..
            })
        ));
        let mut nan = SupervisedConfig::default();
        nan.limits.tolerance.rotation = f64::NAN;
        assert!(nan.validate().is_err());
        assert!(SupervisedConfig::default().validate().is_ok());
        assert_eq!(SupervisedConfig::default().limits, ServoLimits::default());
    }
}
