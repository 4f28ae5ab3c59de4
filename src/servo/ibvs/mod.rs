//! The classical, **calibrated** baseline: image-based visual servoing
//! with image moments (Chaumette 2004; Tahri & Chaumette 2005), as ViSP
//! implements it — what a robotics engineer would use instead of this
//! crate, and what the learned servos are measured against
//! (`examples/compare.rs`).
//!
//! # What it needs that the learned servos do not
//!
//! Everything comes in one [`Calibration`]: the camera **intrinsics**
//! (focal lengths and principal point, pixels), the **hand-eye transform**
//! (the camera pose in the tool frame) and the **depth of the object
//! plane** at the goal. The learned servos of this crate need none of the
//! three: they learn image → motion from the arm's own motions. A wrong or
//! stale calibration is this servo's failure mode, and measuring it is the
//! point of having it.
//!
//! # The features (Tahri & Chaumette 2005)
//!
//! From the silhouette, in **normalised image coordinates** x = (u − c<sub>x</sub>)/f<sub>x</sub>,
//! y = (v − c<sub>y</sub>)/f<sub>y</sub> (see [`ImageMoments`]):
//!
//! - a = m₀₀, the area; x<sub>g</sub> = m₁₀/a, y<sub>g</sub> = m₀₁/a, the centre of gravity;
//! - a<sub>n</sub> = Z\*·√(a\*/a), the normalised area (Z\*, a\*: depth and
//!   area at the goal) — a depth estimate, equal to Z\* at the goal;
//! - x<sub>n</sub> = a<sub>n</sub>·x<sub>g</sub>, y<sub>n</sub> = a<sub>n</sub>·y<sub>g</sub>, the normalised centre of gravity —
//!   nearly the metric position of the part in the camera frame;
//! - α = ½·atan2(2μ₁₁, μ₂₀ − μ₀₂), the orientation from the central second
//!   moments μ<sub>pq</sub>.
//!
//! s = (x<sub>n</sub>, y<sub>n</sub>, a<sub>n</sub>, α) and the desired s\* is measured from the goal view.
//!
//! # The interaction matrices
//!
//! ṡ = L v for the camera velocity v = (v, ω) in the camera frame. For a
//! planar object, 1/Z = A x + B y + C ([`Plane`]); the rows are
//! ([`interaction`]):
//!
//! - L<sub>a</sub> = [−aA, −aB, a(3/Z<sub>g</sub> − C), 3a y<sub>g</sub>, −3a x<sub>g</sub>, 0] with 1/Z<sub>g</sub> = A x<sub>g</sub> + B y<sub>g</sub> + C,
//!   and L<sub>a<sub>n</sub></sub> = −a<sub>n</sub>/(2a)·L<sub>a</sub>;
//! - L<sub>x<sub>g</sub></sub> = [−1/Z<sub>g</sub>, 0, x<sub>g</sub>/Z<sub>g</sub> + 4(A n₂₀ + B n₁₁), x<sub>g</sub>y<sub>g</sub> + 4n₁₁, −(1 + x<sub>g</sub>² + 4n₂₀), y<sub>g</sub>]
//!   and its mirror L<sub>y<sub>g</sub></sub> (n<sub>pq</sub> = μ<sub>pq</sub>/a), so
//!   L<sub>x<sub>n</sub></sub> = x<sub>g</sub> L<sub>a<sub>n</sub></sub> + a<sub>n</sub> L<sub>x<sub>g</sub></sub>;
//! - L<sub>α</sub> from those of μ₂₀, μ₁₁, μ₀₂ (Chaumette 2004, eq. 17), which
//!   need the third-order central moments.
//!
//! These are the exact derivatives for every plane; the unit tests check
//! them against finite differences of a projected planar object.
//!
//! # The control law
//!
//! The classical law v = −λ L̂⁺ (s − s\*), restricted to the four degrees
//! of freedom of fine-positioning (§6.1: the tool stays perpendicular to
//! the table): tool translations x, y, z and the rotation about the tool
//! axis. The camera twist of a tool twist ξ is v = Ad(hand-eye⁻¹)·ξ, so the
//! servo solves for those four with J = L̂·Ad·S (S selects the four tool
//! DOFs) and steps ξ·Δt with Δt = 1 per cycle, gain λ =
//! [`IbvsConfig::gain`]. L̂ is by default the current matrix, with the
//! plane from the hand-eye (its normal is the tool axis) and the depth
//! estimated from the area ([`InteractionModel`]). Every step is scaled
//! down to at most [`IbvsConfig::max_translation`] and
//! [`IbvsConfig::max_rotation`], direction kept.
//!
//! # Honest outcomes
//!
//! [`Outcome::Converged`] only when every feature error of the last image
//! is within its tolerance ([`IbvsConfig::position_tolerance`],
//! [`IbvsConfig::depth_tolerance`], [`IbvsConfig::angle_tolerance`]); a
//! part that left the view is [`Outcome::Lost`], one touching the border
//! [`Outcome::AtBorder`] (no correction is made from a clipped
//! silhouette), and a run out of images [`Outcome::NotConverged`].
//!
//! # Where the conventions differ from ViSP's
//!
//! - **Pixel model.** [`crate::vision::Moments`] integrates each pixel as a
//!   unit square (+n/12 on the second moments); ViSP's
//!   `vpMomentObject::fromImage` takes point samples at the pixel centres.
//!   This module uses ViSP's point samples ([`ImageMoments::from_moments`]
//!   removes the square terms), each weighted by the pixel's area
//!   1/(f<sub>x</sub>f<sub>y</sub>) in normalised units, as ViSP does. The pixel centre is the
//!   same in both: column u has its centre at u, x = (u − u₀)/p<sub>x</sub>.
//! - **Dense objects only.** ViSP's `DISCRETE` point clouds use a = μ₂₀ + μ₀₂
//!   and other formulas; a silhouette is dense, so only the dense case is
//!   here (ViSP's `DENSE_FULL_OBJECT`).
//! - **x<sub>n</sub> for a tilted plane.** ViSP 3.5's
//!   `vpFeatureMomentGravityCenterNormalized` gives −a<sub>n</sub>C − A x<sub>n</sub> − B y<sub>n</sub>
//!   for ∂x<sub>n</sub>/∂v<sub>x</sub>; the derivative is −a<sub>n</sub>C − ½A x<sub>n</sub> − B y<sub>n</sub> (the mirror
//!   of ViSP's own ∂y<sub>n</sub>/∂v<sub>y</sub>; the finite-difference unit test confirms
//!   it). Every other entry of the four rows agrees with ViSP's to about
//!   1e-14, and all of them for A = 0, the plane parallel to the image;
//!   see `tests/algorithms/ibvs_visp.rs`.
//! - **α's error.** α is defined modulo π; ViSP wraps s − s\* into
//!   [−π, π], this module into [−π/2, π/2), so a half-turn-symmetric part
//!   (a slat) never turns the long way round. ViSP's variant of α relative
//!   to a reference (which uses third-order moments to resolve the half
//!   turn) is not used.
//! - **Four DOFs, in the tool frame.** ViSP's `vpServo` commands the six
//!   camera velocities; this servo commands the four tool DOFs of
//!   fine-positioning through the hand-eye transform.
//!
//! # Example
//!
//! The features of a synthetic silhouette and the correction the law
//! commands, without an arm:
//!
//! ```
//! use eyeinhand::nalgebra::{Isometry3, Vector3};
//! use eyeinhand::servo::ibvs::{Calibration, CameraIntrinsics, IbvsConfig, IbvsServo};
//! use eyeinhand::vision::{Mask, Preprocessor};
//!
//! let bar = |dx: f64| {
//!     Mask::from_fn(160, 120, |x, y| {
//!         (x as f64 - 80.0 - dx).abs() < 30.0 && (y as f64 - 60.0).abs() < 8.0
//!     })
//!     .unwrap()
//! };
//! // A camera looking straight down the tool axis, 0.1 m above the part.
//! let calibration = Calibration {
//!     intrinsics: CameraIntrinsics { fx: 200.0, fy: 200.0, cx: 79.5, cy: 60.0 },
//!     hand_eye: Isometry3::identity(),
//!     goal_depth: 0.1,
//! };
//! let servo = IbvsServo::from_goal_mask(
//!     Preprocessor::default(),
//!     calibration,
//!     IbvsConfig::default(),
//!     &bar(0.0),
//! )?;
//! // The part 4 px (2 mm at 0.1 m) right of the goal view: move right.
//! let step = servo.correction(&bar(4.0))?.expect("away from the goal");
//! assert!(step.translation.x > 0.0);
//! assert!(step.translation.y.abs() < 1e-9 && step.rotation.z.abs() < 1e-9);
//! assert!(servo.correction(&bar(0.0))?.is_none()); // at the goal
//! # Ok::<(), eyeinhand::servo::ServoError>(())
//! ```

use super::engine::{self, Decision, Guards, Observation, Policy};
use super::safety::{coarse_range, default_guards, teach_mount};
use super::{
    Arm, HandCamera, NoObserver, Observer, Outcome, ServoError, ServoReport, State, ToolMotion,
    camera_err,
};
use crate::angle::wrap;
use crate::vision::{Mask, Moments, Preprocessor};
use nalgebra::{Isometry3, Matrix4, Matrix4x6, Matrix6x4, Point2, RowVector6, Vector3, Vector4};
use std::f64::consts::PI;

mod calibration;
mod config;
mod features;
mod moments;

pub use calibration::*;
pub use config::*;
pub use features::*;
pub use moments::*;

/// What the law makes of one silhouette.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IbvsView {
    /// The features s.
    pub features: MomentFeatures,
    /// s − s\* (α wrapped into [−π/2, π/2)).
    pub error: Vector4<f64>,
    /// Whether every error is within its tolerance.
    pub at_goal: bool,
}

/// Moment-based IBVS on any [`Arm`] + [`HandCamera`], with a
/// [`Calibration`] (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct IbvsServo {
    preprocessor: Preprocessor,
    calibration: Calibration,
    config: IbvsConfig,
    norm: Normalisation,
    goal: MomentFeatures,
    goal_moments: ImageMoments,
    goal_centroid: Point2<f64>,
    normal: Vector3<f64>,
    goal_distance: f64,
    /// The checks of every run.
    pub(crate) guards: Guards,
}

impl IbvsServo {
    /// Takes the goal view from the camera (the tool at the goal pose) and
    /// makes the servo. The goal features come from one image; the mount
    /// check from it and sixteen more, out and back to the corners of the
    /// coarse range (none where the camera does not see the fingers). The
    /// tool is at the goal again afterwards.
    ///
    /// # Errors
    /// A calibration or configuration out of range
    /// ([`ServoError::InvalidConfig`]), no part in view
    /// ([`ServoError::OutOfView`]), a part touching the border
    /// ([`ServoError::GoalAtBorder`]), a camera or front-end failure.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        preprocessor: Preprocessor,
        calibration: Calibration,
        config: IbvsConfig,
    ) -> Result<Self, ServoError> {
        let image = robot.grab().map_err(camera_err)?;
        let mask = preprocessor.silhouette(&image)?;
        let mut servo = Self::from_goal_mask(preprocessor, calibration, config, &mask)?;
        servo.guards = default_guards(teach_mount(robot)?, coarse_range()?)?;
        Ok(servo)
    }

    /// The servo for the goal view's silhouette `goal`.
    ///
    /// # Errors
    /// As [`teach`](Self::teach), without the camera.
    pub fn from_goal_mask(
        preprocessor: Preprocessor,
        calibration: Calibration,
        config: IbvsConfig,
        goal: &Mask,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        calibration.goal_plane()?;
        let moments = Moments::of(goal);
        let goal_centroid = moments.centroid().ok_or(ServoError::OutOfView)?;
        if goal.touches_border(config.border_margin) {
            return Err(ServoError::GoalAtBorder);
        }
        let goal_moments = ImageMoments::from_moments(&moments, &calibration.intrinsics)
            .ok_or(ServoError::OutOfView)?;
        let mut servo = Self::from_goal_moments(preprocessor, calibration, config, &goal_moments)?;
        servo.goal_centroid = goal_centroid;
        Ok(servo)
    }

    /// The servo for goal moments measured by other means (a front end of
    /// one's own, or exact polygon moments in a simulation without
    /// images); `preprocessor` is what [`run`](Self::run) uses on images.
    ///
    /// # Errors
    /// A calibration or configuration out of range
    /// ([`ServoError::InvalidConfig`]), an empty goal
    /// ([`ServoError::OutOfView`]).
    pub fn from_goal_moments(
        preprocessor: Preprocessor,
        calibration: Calibration,
        config: IbvsConfig,
        goal_moments: &ImageMoments,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let (normal, goal_distance) = calibration.goal_plane()?;
        if !(goal_moments.area > 0.0 && goal_moments.area.is_finite()) {
            return Err(ServoError::OutOfView);
        }
        let goal_moments = *goal_moments;
        let k = &calibration.intrinsics;
        let goal_centroid =
            Point2::new(goal_moments.xg * k.fx + k.cx, goal_moments.yg * k.fy + k.cy);
        let norm = Normalisation {
            goal_area: goal_moments.area,
            goal_depth: calibration.goal_depth,
        };
        Ok(Self {
            preprocessor,
            calibration,
            config,
            norm,
            goal: MomentFeatures::of(&goal_moments, &norm),
            goal_moments,
            goal_centroid,
            normal,
            goal_distance,
            guards: default_guards(None, coarse_range()?)?,
        })
    }

    /// The calibration it was given.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Its configuration.
    pub fn config(&self) -> &IbvsConfig {
        &self.config
    }

    /// The desired features s\*, from the goal view.
    pub fn goal(&self) -> &MomentFeatures {
        &self.goal
    }

    /// The features of a silhouette, its error and whether it is at the
    /// goal; `None` for an empty silhouette.
    pub fn view(&self, mask: &Mask) -> Option<IbvsView> {
        let m = ImageMoments::from_moments(&Moments::of(mask), &self.calibration.intrinsics)?;
        Some(self.view_of(&m))
    }

    fn view_of(&self, m: &ImageMoments) -> IbvsView {
        let features = MomentFeatures::of(m, &self.norm);
        let error = features.error(&self.goal);
        let c = &self.config;
        let at_goal = error[0].abs() <= c.position_tolerance
            && error[1].abs() <= c.position_tolerance
            && error[2].abs() <= c.depth_tolerance
            && error[3].abs() <= c.angle_tolerance;
        IbvsView {
            features,
            error,
            at_goal,
        }
    }

    /// The interaction matrix the law inverts for the current moments `m`.
    fn l_hat(&self, m: &ImageMoments, an: f64) -> Matrix4x6<f64> {
        let goal_plane = Plane::from_normal(&self.normal, self.goal_distance);
        let desired = || interaction(&self.goal_moments, &self.norm, &goal_plane);
        let current = || {
            let d = self.goal_distance * an / self.norm.goal_depth;
            interaction(m, &self.norm, &Plane::from_normal(&self.normal, d))
        };
        match self.config.interaction {
            InteractionModel::Current => current(),
            InteractionModel::Desired => desired(),
            InteractionModel::Mean => (current() + desired()) * 0.5,
        }
    }

    /// The bounded correction for the silhouette `mask`: `None` at the goal
    /// (every error within tolerance).
    ///
    /// # Errors
    /// [`ServoError::OutOfView`] for an empty silhouette or one smaller
    /// than [`IbvsConfig::min_area_ratio`] of the goal view's,
    /// [`ServoError::SingularInteraction`] where the law cannot be solved.
    pub fn correction(&self, mask: &Mask) -> Result<Option<ToolMotion>, ServoError> {
        let m = ImageMoments::from_moments(&Moments::of(mask), &self.calibration.intrinsics)
            .ok_or(ServoError::OutOfView)?;
        self.correction_for(&m)
    }

    /// [`correction`](Self::correction) for moments measured by other
    /// means (see [`from_goal_moments`](Self::from_goal_moments)).
    ///
    /// # Errors
    /// As [`correction`](Self::correction).
    pub fn correction_for(&self, m: &ImageMoments) -> Result<Option<ToolMotion>, ServoError> {
        if m.area.is_nan() || m.area < self.config.min_area_ratio * self.norm.goal_area {
            return Err(ServoError::OutOfView);
        }
        let m = *m;
        let view = self.view_of(&m);
        if view.at_goal {
            return Ok(None);
        }
        self.step(&m, &view).map(Some)
    }

    fn step(&self, m: &ImageMoments, view: &IbvsView) -> Result<ToolMotion, ServoError> {
        let l = self.l_hat(m, view.features.an);
        // J = L·Ad·S: the feature rates of the four tool DOFs.
        let mut s = Matrix6x4::zeros();
        for (col, dof) in [0usize, 1, 2, 5].into_iter().enumerate() {
            let mut tool = nalgebra::Vector6::zeros();
            tool[dof] = 1.0;
            s.set_column(col, &camera_twist(&self.calibration.hand_eye, &tool));
        }
        let j: Matrix4<f64> = l * s;
        // An SVD of a matrix holding NaN or infinity need not return.
        if !j.iter().chain(view.error.iter()).all(|v| v.is_finite()) {
            return Err(ServoError::SingularInteraction);
        }
        let pinv = j
            .pseudo_inverse(1e-12)
            .map_err(|_| ServoError::SingularInteraction)?;
        let q = pinv * view.error * (-self.config.gain);
        if !q.iter().all(|v| v.is_finite()) {
            return Err(ServoError::SingularInteraction);
        }
        let mut motion = ToolMotion {
            translation: Vector3::new(q[0], q[1], q[2]),
            rotation: Vector3::new(0.0, 0.0, q[3]),
        };
        let (t, r) = (motion.translation.norm(), motion.rotation.norm());
        let scale = 1f64
            .min(self.config.max_translation / t.max(f64::MIN_POSITIVE))
            .min(self.config.max_rotation / r.max(f64::MIN_POSITIVE));
        motion.translation *= scale;
        motion.rotation *= scale;
        Ok(motion)
    }

    /// Servos from the current pose until the goal view is reached, the
    /// part is lost or touches the border, or
    /// [`IbvsConfig::max_images`] are used.
    ///
    /// # Errors
    /// Arm, camera or front-end failures, and
    /// [`ServoError::SingularInteraction`].
    pub fn run<R: Arm + HandCamera>(&self, robot: &mut R) -> Result<ServoReport, ServoError> {
        self.run_observed(robot, &mut NoObserver)
    }

    /// [`run`](Self::run), calling `observer` once per cycle.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    pub fn run_observed<R: Arm + HandCamera>(
        &self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError> {
        engine::run(
            robot,
            &mut IbvsPolicy(self),
            &self.guards,
            self.config.max_images,
            observer,
        )
    }
}

/// The calibrated law's part of the run loop: moments, features, the
/// law's step.
struct IbvsPolicy<'a>(&'a IbvsServo);

impl Policy for IbvsPolicy<'_> {
    /// The image moments and what the law makes of them; `None` without a
    /// part large enough.
    type Reading = Option<(ImageMoments, IbvsView)>;

    fn observe(
        &mut self,
        image: &image::RgbImage,
    ) -> Result<Observation<Self::Reading>, ServoError> {
        let servo = self.0;
        let silhouette = servo.preprocessor.silhouette(image)?;
        let moments = Moments::of(&silhouette);
        let seen = ImageMoments::from_moments(&moments, &servo.calibration.intrinsics)
            .filter(|m| m.area >= servo.config.min_area_ratio * servo.norm.goal_area);
        let Some(m) = seen else {
            return Ok(Observation {
                silhouette,
                state: None,
                reading: None,
            });
        };
        let view = servo.view_of(&m);
        let state = State {
            centroid: moments.centroid().unwrap_or(servo.goal_centroid),
            area: moments.area(),
            orientation: view.error[3],
            touches_border: silhouette.touches_border(servo.config.border_margin),
        };
        Ok(Observation {
            silhouette,
            state: Some(state),
            reading: Some((m, view)),
        })
    }

    fn decide(
        &mut self,
        _image: &image::RgbImage,
        seen: &Observation<Self::Reading>,
        last: bool,
    ) -> Result<Decision, ServoError> {
        let (Some((m, view)), Some(state)) = (&seen.reading, &seen.state) else {
            return Ok(Err(Outcome::Lost));
        };
        Ok(if state.touches_border {
            Err(Outcome::AtBorder)
        } else if view.at_goal {
            Err(Outcome::Converged)
        } else if last {
            Err(Outcome::NotConverged)
        } else {
            Ok(self.0.step(m, view)?)
        })
    }
}

#[cfg(test)]
mod tests;
