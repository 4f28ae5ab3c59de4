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
use super::{
    Arm, HandCamera, NoObserver, Observer, Outcome, ServoError, ServoReport, State, ToolMotion,
    camera_err,
};
use crate::angle::wrap;
use crate::vision::{Mask, Moments, Preprocessor};
use nalgebra::{Isometry3, Matrix4, Matrix4x6, Matrix6x4, Point2, RowVector6, Vector3, Vector4};
use std::f64::consts::PI;

/// Pinhole intrinsics of the hand camera, pixels: a point (X, Y, Z) of the
/// camera frame (x right, y down, z along the optical axis) lands at
/// u = f<sub>x</sub>X/Z + c<sub>x</sub>, v = f<sub>y</sub>Y/Z + c<sub>y</sub>, with the centre of pixel column i at u = i
/// (ViSP's convention too).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraIntrinsics {
    /// Focal length along u, pixels (ViSP's p<sub>x</sub>).
    pub fx: f64,
    /// Focal length along v, pixels (ViSP's p<sub>y</sub>).
    pub fy: f64,
    /// Principal point u, pixels (ViSP's u₀).
    pub cx: f64,
    /// Principal point v, pixels (ViSP's v₀).
    pub cy: f64,
}

/// Everything the IBVS baseline needs from a calibration — exactly what
/// the learned servos of this crate do **not** need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// The camera intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// The camera pose in the tool frame (the hand-eye transform).
    pub hand_eye: Isometry3<f64>,
    /// Depth of the object plane at the goal, metres: the Z of the plane's
    /// point on the optical axis (ViSP's Z\*), in [`GOAL_DEPTH_RANGE`].
    /// The plane is taken perpendicular to the tool axis, as it is in
    /// fine-positioning.
    pub goal_depth: f64,
}

/// The goal depths a [`Calibration`] takes, metres: 1 mm to 100 m. Outside
/// them the interaction matrix's entries (which go with 1/Z) leave the
/// range where its pseudo-inverse is computed reliably.
pub const GOAL_DEPTH_RANGE: (f64, f64) = (1e-3, 100.0);

impl Calibration {
    /// The object plane's unit normal in the camera frame (the tool axis)
    /// and its distance from the camera at the goal.
    fn goal_plane(&self) -> Result<(Vector3<f64>, f64), ServoError> {
        let k = &self.intrinsics;
        for (name, v) in [("fx", k.fx), ("fy", k.fy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, v, "finite and > 0"));
            }
        }
        for (name, v) in [("cx", k.cx), ("cy", k.cy)] {
            if !v.is_finite() {
                return Err(invalid(name, v, "finite"));
            }
        }
        let (near, far) = GOAL_DEPTH_RANGE;
        if !(self.goal_depth >= near && self.goal_depth <= far) {
            return Err(invalid(
                "goal_depth",
                self.goal_depth,
                "in GOAL_DEPTH_RANGE",
            ));
        }
        let he = &self.hand_eye;
        if !(he.translation.vector.iter().all(|v| v.is_finite())
            && he.rotation.coords.iter().all(|v| v.is_finite()))
        {
            return Err(invalid("hand_eye", f64::NAN, "a finite transform"));
        }
        let normal = he.rotation.inverse() * Vector3::z();
        // The optical axis must meet the plane in front of the camera at a
        // grazing angle no worse than about 84°.
        if normal.z < 0.1 {
            return Err(invalid(
                "hand_eye",
                normal.z,
                "a camera looking along the tool axis (optical axis · tool z ≥ 0.1)",
            ));
        }
        Ok((normal, normal.z * self.goal_depth))
    }
}

fn invalid(name: &'static str, value: f64, expected: &'static str) -> ServoError {
    ServoError::InvalidConfig {
        name,
        value,
        expected,
    }
}

/// A plane 1/Z = A x + B y + C in normalised image coordinates (ViSP's
/// A, B, C): the depth of the object point seen at (x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A, 1/m.
    pub a: f64,
    /// B, 1/m.
    pub b: f64,
    /// C, 1/m: 1/Z on the optical axis.
    pub c: f64,
}

impl Plane {
    /// The plane parallel to the image at depth `z`: A = B = 0, C = 1/z.
    pub fn parallel(z: f64) -> Self {
        Self {
            a: 0.0,
            b: 0.0,
            c: 1.0 / z,
        }
    }

    /// The plane n·X = d of unit normal `normal` (camera frame, pointing
    /// away from the camera) at distance `distance` from the camera.
    pub fn from_normal(normal: &Vector3<f64>, distance: f64) -> Self {
        Self {
            a: normal.x / distance,
            b: normal.y / distance,
            c: normal.z / distance,
        }
    }
}

/// Moments of a dense silhouette in normalised image coordinates, up to
/// order three: area, centre of gravity and central moments.
///
/// The moments are ViSP's point samples (see the [module docs](self)): a
/// pixel with centre (u, v) contributes x<sup>p</sup>y<sup>q</sup>/(f<sub>x</sub>f<sub>y</sub>) with
/// x = (u − c<sub>x</sub>)/f<sub>x</sub>, y = (v − c<sub>y</sub>)/f<sub>y</sub>.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageMoments {
    /// a = m₀₀.
    pub area: f64,
    /// x<sub>g</sub> = m₁₀/m₀₀.
    pub xg: f64,
    /// y<sub>g</sub> = m₀₁/m₀₀.
    pub yg: f64,
    /// Central moments [μ₂₀, μ₁₁, μ₀₂, μ₃₀, μ₂₁, μ₁₂, μ₀₃].
    pub central: [f64; 7],
}

impl ImageMoments {
    /// The normalised moments of a silhouette's pixel moments; `None` when
    /// it is empty.
    pub fn from_moments(m: &Moments, k: &CameraIntrinsics) -> Option<Self> {
        let n = m.area();
        if n <= 0.0 {
            return None;
        }
        let raw = |p, q| m.raw(p, q).unwrap_or(0.0);
        // Point samples: take the pixel squares' terms back out.
        let (s10, s01) = (raw(1, 0), raw(0, 1));
        let s20 = raw(2, 0) - n / 12.0;
        let s11 = raw(1, 1);
        let s02 = raw(0, 2) - n / 12.0;
        let s30 = raw(3, 0) - s10 * 0.25;
        let s21 = raw(2, 1) - s01 / 12.0;
        let s12 = raw(1, 2) - s10 / 12.0;
        let s03 = raw(0, 3) - s01 * 0.25;
        let (ug, vg) = (s10 / n, s01 / n);
        // Central moments in pixels (per sample), then scaled.
        let m20 = s20 / n - ug * ug;
        let m11 = s11 / n - ug * vg;
        let m02 = s02 / n - vg * vg;
        let m30 = s30 / n - 3.0 * ug * (s20 / n) + 2.0 * ug.powi(3);
        let m21 = s21 / n - 2.0 * ug * (s11 / n) - vg * (s20 / n) + 2.0 * ug * ug * vg;
        let m12 = s12 / n - 2.0 * vg * (s11 / n) - ug * (s02 / n) + 2.0 * ug * vg * vg;
        let m03 = s03 / n - 3.0 * vg * (s02 / n) + 2.0 * vg.powi(3);
        let (fx, fy) = (k.fx, k.fy);
        let area = n / (fx * fy);
        let central = [
            area * m20 / (fx * fx),
            area * m11 / (fx * fy),
            area * m02 / (fy * fy),
            area * m30 / fx.powi(3),
            area * m21 / (fx * fx * fy),
            area * m12 / (fx * fy * fy),
            area * m03 / fy.powi(3),
        ];
        Some(Self {
            area,
            xg: (ug - k.cx) / fx,
            yg: (vg - k.cy) / fy,
            central,
        })
    }

    /// The moments of weighted point samples (x, y, w) in normalised
    /// coordinates: m<sub>pq</sub> = Σ w x<sup>p</sup>y<sup>q</sup>. `None` when the total weight is not
    /// positive.
    pub fn from_weighted_points(points: &[(f64, f64, f64)]) -> Option<Self> {
        let area: f64 = points.iter().map(|p| p.2).sum();
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        let xg = points.iter().map(|p| p.2 * p.0).sum::<f64>() / area;
        let yg = points.iter().map(|p| p.2 * p.1).sum::<f64>() / area;
        let mut central = [0.0; 7];
        for &(x, y, w) in points {
            let (dx, dy) = (x - xg, y - yg);
            let terms = [
                dx * dx,
                dx * dy,
                dy * dy,
                dx * dx * dx,
                dx * dx * dy,
                dx * dy * dy,
                dy * dy * dy,
            ];
            for (c, t) in central.iter_mut().zip(terms) {
                *c += w * t;
            }
        }
        Some(Self {
            area,
            xg,
            yg,
            central,
        })
    }

    /// The exact moments of a simple polygon (vertices in normalised
    /// coordinates, either orientation; ViSP's `DENSE_POLYGON`), by Green's
    /// theorem: m<sub>pq</sub> = 1/(p+1)·∮ x<sup>p+1</sup>y<sup>q</sup> dy, each edge integrated exactly
    /// by three-point Gauss–Legendre. `None` for fewer than three vertices
    /// or a degenerate (zero-area) polygon.
    pub fn from_polygon(vertices: &[Point2<f64>]) -> Option<Self> {
        if vertices.len() < 3 {
            return None;
        }
        // Gauss–Legendre nodes and weights on [0, 1].
        let r = (0.6f64).sqrt() / 2.0;
        let nodes = [
            (0.5 - r, 5.0 / 18.0),
            (0.5, 8.0 / 18.0),
            (0.5 + r, 5.0 / 18.0),
        ];
        // Raw moments [m00, m10, m01, m20, m11, m02, m30, m21, m12, m03].
        const PQ: [(i32, i32); 10] = [
            (0, 0),
            (1, 0),
            (0, 1),
            (2, 0),
            (1, 1),
            (0, 2),
            (3, 0),
            (2, 1),
            (1, 2),
            (0, 3),
        ];
        let mut m = [0.0; 10];
        for (k, a) in vertices.iter().enumerate() {
            let b = vertices[(k + 1) % vertices.len()];
            let dy = b.y - a.y;
            for &(t, w) in &nodes {
                let (x, y) = (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
                for (v, &(p, q)) in m.iter_mut().zip(&PQ) {
                    *v += w * dy * x.powi(p + 1) * y.powi(q) / f64::from(p + 1);
                }
            }
        }
        if !(m[0].abs() > 0.0 && m[0].is_finite()) {
            return None;
        }
        let sign = m[0].signum();
        let [m00, m10, m01, m20, m11, m02, m30, m21, m12, m03] = m.map(|v| v * sign);
        let (xg, yg) = (m10 / m00, m01 / m00);
        let central = [
            m20 - m10 * xg,
            m11 - m10 * yg,
            m02 - m01 * yg,
            m30 - 3.0 * xg * m20 + 2.0 * m00 * xg.powi(3),
            m21 - 2.0 * xg * m11 - yg * m20 + 2.0 * m00 * xg * xg * yg,
            m12 - 2.0 * yg * m11 - xg * m02 + 2.0 * m00 * xg * yg * yg,
            m03 - 3.0 * yg * m02 + 2.0 * m00 * yg.powi(3),
        ];
        Some(Self {
            area: m00,
            xg,
            yg,
            central,
        })
    }

    /// The central moment μ<sub>pq</sub> for p + q ≤ 3 (μ₀₀ = a, μ₁₀ = μ₀₁ = 0);
    /// 0 beyond.
    pub fn mu(&self, p: u32, q: u32) -> f64 {
        let c = &self.central;
        match (p, q) {
            (0, 0) => self.area,
            (2, 0) => c[0],
            (1, 1) => c[1],
            (0, 2) => c[2],
            (3, 0) => c[3],
            (2, 1) => c[4],
            (1, 2) => c[5],
            (0, 3) => c[6],
            _ => 0.0,
        }
    }
}

/// The normalisation of a<sub>n</sub>: depth and area at the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalisation {
    /// a\*, the area at the goal, normalised units.
    pub goal_area: f64,
    /// Z\*, the depth at the goal, metres.
    pub goal_depth: f64,
}

/// The four moment features of Tahri & Chaumette (2005).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentFeatures {
    /// x<sub>n</sub> = a<sub>n</sub> x<sub>g</sub>, metres.
    pub xn: f64,
    /// y<sub>n</sub> = a<sub>n</sub> y<sub>g</sub>, metres.
    pub yn: f64,
    /// a<sub>n</sub> = Z\*√(a\*/a), metres.
    pub an: f64,
    /// α = ½ atan2(2μ₁₁, μ₂₀ − μ₀₂), radians in [−π/2, π/2].
    pub alpha: f64,
}

impl MomentFeatures {
    /// The features of `m`.
    pub fn of(m: &ImageMoments, norm: &Normalisation) -> Self {
        let an = norm.goal_depth * (norm.goal_area / m.area).sqrt();
        let [mu20, mu11, mu02, ..] = m.central;
        Self {
            xn: an * m.xg,
            yn: an * m.yg,
            an,
            alpha: 0.5 * (2.0 * mu11).atan2(mu20 - mu02),
        }
    }

    /// (x<sub>n</sub>, y<sub>n</sub>, a<sub>n</sub>, α).
    pub fn to_vector(&self) -> Vector4<f64> {
        Vector4::new(self.xn, self.yn, self.an, self.alpha)
    }

    /// s − s\*, with α's difference wrapped into [−π/2, π/2).
    pub fn error(&self, goal: &MomentFeatures) -> Vector4<f64> {
        let mut e = self.to_vector() - goal.to_vector();
        e[3] = wrap(e[3], PI);
        e
    }
}

/// The interaction matrix of a central moment μ<sub>ij</sub>, i + j = 2 (Chaumette
/// 2004, eq. 17), for the plane `plane`.
fn central_row(m: &ImageMoments, i: u32, j: u32, plane: &Plane) -> RowVector6<f64> {
    let (a_, b_, c_) = (plane.a, plane.b, plane.c);
    let (fi, fj) = (f64::from(i), f64::from(j));
    let mu = |p: i64, q: i64| {
        if p < 0 || q < 0 {
            0.0
        } else {
            m.mu(p as u32, q as u32)
        }
    };
    let (i_, j_) = (i64::from(i), i64::from(j));
    let a = m.area;
    let (n20, n11, n02) = (m.mu(2, 0) / a, m.mu(1, 1) / a, m.mu(0, 2) / a);
    let (xg, yg) = (m.xg, m.yg);
    let order = fi + fj;
    let vx = -(fi + 1.0) * a_ * mu(i_, j_) - fi * b_ * mu(i_ - 1, j_ + 1);
    let vy = -fj * a_ * mu(i_ + 1, j_ - 1) - (fj + 1.0) * b_ * mu(i_, j_);
    let wx = (order + 3.0) * mu(i_, j_ + 1)
        + fi * xg * mu(i_ - 1, j_ + 1)
        + (fi + 2.0 * fj + 3.0) * yg * mu(i_, j_)
        - 4.0 * fi * n11 * mu(i_ - 1, j_)
        - 4.0 * fj * n02 * mu(i_, j_ - 1);
    let wy = -(order + 3.0) * mu(i_ + 1, j_)
        - (2.0 * fi + fj + 3.0) * xg * mu(i_, j_)
        - fj * yg * mu(i_ + 1, j_ - 1)
        + 4.0 * fi * n20 * mu(i_ - 1, j_)
        + 4.0 * fj * n11 * mu(i_, j_ - 1);
    let vz = -a_ * wy + b_ * wx + (order + 2.0) * c_ * mu(i_, j_);
    let wz = fi * mu(i_ - 1, j_ + 1) - fj * mu(i_ + 1, j_ - 1);
    RowVector6::new(vx, vy, vz, wx, wy, wz)
}

/// The interaction matrix of (x<sub>n</sub>, y<sub>n</sub>, a<sub>n</sub>, α), rows in that order, columns
/// (v<sub>x</sub>, v<sub>y</sub>, v<sub>z</sub>, ω<sub>x</sub>, ω<sub>y</sub>, ω<sub>z</sub>) of the camera velocity in the camera frame
/// (ViSP's order), for the object plane `plane` (see the [module
/// docs](self)).
pub fn interaction(m: &ImageMoments, norm: &Normalisation, plane: &Plane) -> Matrix4x6<f64> {
    let f = MomentFeatures::of(m, norm);
    let a = m.area;
    let (xg, yg) = (m.xg, m.yg);
    let (n20, n11, n02) = (m.mu(2, 0) / a, m.mu(1, 1) / a, m.mu(0, 2) / a);
    let (pa, pb, pc) = (plane.a, plane.b, plane.c);
    let inv_zg = pa * xg + pb * yg + pc;
    let l_a = RowVector6::new(
        -a * pa,
        -a * pb,
        a * (3.0 * inv_zg - pc),
        3.0 * a * yg,
        -3.0 * a * xg,
        0.0,
    );
    let l_an = l_a * (-f.an / (2.0 * a));
    let l_xg = RowVector6::new(
        -inv_zg,
        0.0,
        xg * inv_zg + 4.0 * (pa * n20 + pb * n11),
        xg * yg + 4.0 * n11,
        -(1.0 + xg * xg + 4.0 * n20),
        yg,
    );
    let l_yg = RowVector6::new(
        0.0,
        -inv_zg,
        yg * inv_zg + 4.0 * (pa * n11 + pb * n02),
        1.0 + yg * yg + 4.0 * n02,
        -xg * yg - 4.0 * n11,
        -xg,
    );
    let l_xn = l_an * xg + l_xg * f.an;
    let l_yn = l_an * yg + l_yg * f.an;
    let (mu20, mu11, mu02) = (m.mu(2, 0), m.mu(1, 1), m.mu(0, 2));
    let u = mu20 - mu02;
    let d = u * u + 4.0 * mu11 * mu11;
    let l20 = central_row(m, 2, 0, plane);
    let l11 = central_row(m, 1, 1, plane);
    let l02 = central_row(m, 0, 2, plane);
    let l_alpha = (l11 * u - (l20 - l02) * mu11) / d;
    Matrix4x6::from_rows(&[l_xn, l_yn, l_an, l_alpha])
}

/// The camera twist (v, ω) in the camera frame of the tool twist
/// `tool` = (v, ω) in the tool frame, for a camera at pose `hand_eye` in
/// the tool frame: ω<sub>c</sub> = Rᵀω, v<sub>c</sub> = Rᵀ(v + ω × t).
pub fn camera_twist(
    hand_eye: &Isometry3<f64>,
    tool: &nalgebra::Vector6<f64>,
) -> nalgebra::Vector6<f64> {
    let r_inv = hand_eye.rotation.inverse();
    let v = tool.fixed_rows::<3>(0).into_owned();
    let w = tool.fixed_rows::<3>(3).into_owned();
    let vc = r_inv * (v + w.cross(&hand_eye.translation.vector));
    let wc = r_inv * w;
    nalgebra::Vector6::new(vc.x, vc.y, vc.z, wc.x, wc.y, wc.z)
}

/// Which interaction matrix the control law inverts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InteractionModel {
    /// The current image's, with the plane's distance estimated from the
    /// area (d = d\*·a<sub>n</sub>/Z\*). The default.
    #[default]
    Current,
    /// The goal view's, L(s\*), computed once.
    Desired,
    /// The mean ½(L(s) + L(s\*)).
    Mean,
}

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
    /// [`MAX_RUN_IMAGES`](super::MAX_RUN_IMAGES). Default 20.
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
    fn validate(&self) -> Result<(), ServoError> {
        if !(self.gain > 0.0 && self.gain <= 1.0) {
            return Err(invalid("gain", self.gain, "in (0, 1]"));
        }
        for (name, v) in [
            ("max_translation", self.max_translation),
            ("max_rotation", self.max_rotation),
            ("position_tolerance", self.position_tolerance),
            ("depth_tolerance", self.depth_tolerance),
            ("angle_tolerance", self.angle_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, v, "finite and > 0"));
            }
        }
        if !(self.min_area_ratio.is_finite() && (0.0..1.0).contains(&self.min_area_ratio)) {
            return Err(invalid("min_area_ratio", self.min_area_ratio, "in [0, 1)"));
        }
        if !(1..=super::MAX_RUN_IMAGES).contains(&self.max_images) {
            return Err(invalid(
                "max_images",
                self.max_images as f64,
                "in [1, MAX_RUN_IMAGES]",
            ));
        }
        Ok(())
    }
}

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
    pub(super) guards: Guards,
}

impl IbvsServo {
    /// Takes the goal view from the camera (the tool at the goal pose) and
    /// makes the servo. One image, no motion.
    ///
    /// # Errors
    /// A calibration or configuration out of range
    /// ([`ServoError::InvalidConfig`]), no part in view
    /// ([`ServoError::OutOfView`]), a part touching the border
    /// ([`ServoError::GoalAtBorder`]), a camera or front-end failure.
    pub fn teach<C: HandCamera>(
        camera: &mut C,
        preprocessor: Preprocessor,
        calibration: Calibration,
        config: IbvsConfig,
    ) -> Result<Self, ServoError> {
        let image = camera.grab().map_err(camera_err)?;
        let mask = preprocessor.silhouette(&image)?;
        Self::from_goal_mask(preprocessor, calibration, config, &mask)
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
            guards: Guards::default(),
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
mod tests {
    use super::*;
    use nalgebra::{Point3, Translation3, UnitQuaternion, Vector6};
    use std::f64::consts::FRAC_PI_2;

    /// A 3-D planar object (an L of two rectangles, no symmetry) sampled
    /// on a fine grid and projected by a camera at `camera` (pose in the
    /// object's frame, the object in its z = 0 plane): dense moments by
    /// the midpoint rule, each sample weighted by its image area.
    fn projected(camera: &Isometry3<f64>) -> ImageMoments {
        let inv = camera.inverse();
        let (n, h) = (240, 0.06 / 240.0);
        let mut pts = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (-0.03 + (i as f64 + 0.5) * h, -0.03 + (j as f64 + 0.5) * h);
                let inside = (x < -0.01 && y.abs() < 0.03) || (y < -0.015 && x.abs() < 0.03);
                if !inside {
                    continue;
                }
                let p = inv * Point3::new(x, y, 0.0);
                // Image area of a plane element: dA·(n·P)/Z³.
                let normal = inv.rotation * Vector3::z();
                let w = h * h * normal.dot(&p.coords).abs() / p.z.powi(3);
                pts.push((p.x / p.z, p.y / p.z, w));
            }
        }
        ImageMoments::from_weighted_points(&pts).unwrap()
    }

    /// Camera looking down at the object plane from `z`, tilted.
    fn camera_pose(z: f64, tilt: Vector3<f64>) -> Isometry3<f64> {
        // Camera z along −object z: looking down at the plane.
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
        Isometry3::from_parts(Translation3::new(0.005, -0.003, z), down) * Isometry3::rotation(tilt)
    }

    fn plane_of(camera: &Isometry3<f64>) -> Plane {
        let inv = camera.inverse();
        let normal = inv.rotation * Vector3::z();
        let d = normal.dot(&inv.translation.vector);
        // n·X = d with n pointing away from the camera.
        let (normal, d) = if d < 0.0 { (-normal, -d) } else { (normal, d) };
        Plane::from_normal(&normal, d)
    }

    #[test]
    fn interaction_matches_finite_differences_on_a_tilted_plane() {
        for tilt in [
            Vector3::zeros(),
            Vector3::new(0.3, -0.2, 0.4),
            Vector3::new(-0.5, 0.1, -1.0),
        ] {
            let cam = camera_pose(0.12, tilt);
            let m = projected(&cam);
            let norm = Normalisation {
                goal_area: m.area * 0.9,
                goal_depth: 0.11,
            };
            let l = interaction(&m, &norm, &plane_of(&cam));
            let h = 1e-6;
            for k in 0..6 {
                let mut v = Vector6::zeros();
                v[k] = h;
                let step = |s: f64| {
                    let motion = Isometry3::new(
                        Vector3::new(v[0], v[1], v[2]) * s,
                        Vector3::new(v[3], v[4], v[5]) * s,
                    );
                    MomentFeatures::of(&projected(&(cam * motion)), &norm).to_vector()
                };
                let numeric = (step(1.0) - step(-1.0)) / (2.0 * h);
                for r in 0..4 {
                    let scale = l.row(r).amax().max(1e-3);
                    assert!(
                        (numeric[r] - l[(r, k)]).abs() < 1e-5 * scale,
                        "tilt {tilt:?} row {r} col {k}: {} vs {}",
                        numeric[r],
                        l[(r, k)]
                    );
                }
            }
        }
    }

    #[test]
    fn polygon_moments_are_exact_for_a_rectangle() {
        // A 0.2 × 0.1 rectangle centred at (0.3, −0.1), clockwise.
        let v = [(0.2, -0.15), (0.2, -0.05), (0.4, -0.05), (0.4, -0.15)]
            .map(|(x, y)| Point2::new(x, y));
        let m = ImageMoments::from_polygon(&v).unwrap();
        let (w, h) = (0.2f64, 0.1f64);
        assert!((m.area - w * h).abs() < 1e-15);
        assert!((m.xg - 0.3).abs() < 1e-14 && (m.yg + 0.1).abs() < 1e-14);
        assert!((m.mu(2, 0) - w * h * w * w / 12.0).abs() < 1e-15);
        assert!((m.mu(0, 2) - w * h * h * h / 12.0).abs() < 1e-15);
        for (p, q) in [(1, 1), (3, 0), (2, 1), (1, 2), (0, 3)] {
            assert!(m.mu(p, q).abs() < 1e-15, "mu{p}{q} = {}", m.mu(p, q));
        }
        assert!(ImageMoments::from_polygon(&v[..2]).is_none());
    }

    #[test]
    fn point_samples_match_the_mask_moments() {
        let mask = Mask::from_fn(60, 40, |x, y| (x + 2 * y) % 7 < 4 && x > 5 && y > 3).unwrap();
        let k = CameraIntrinsics {
            fx: 100.0,
            fy: 110.0,
            cx: 29.0,
            cy: 21.0,
        };
        let m = ImageMoments::from_moments(&Moments::of(&mask), &k).unwrap();
        let mut pts = Vec::new();
        for y in 0..40 {
            for x in 0..60 {
                if mask.get(x, y) {
                    let (u, v) = (f64::from(x), f64::from(y));
                    pts.push(((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0 / (k.fx * k.fy)));
                }
            }
        }
        let r = ImageMoments::from_weighted_points(&pts).unwrap();
        assert!((m.area - r.area).abs() < 1e-12 * r.area);
        assert!((m.xg - r.xg).abs() < 1e-12 && (m.yg - r.yg).abs() < 1e-12);
        for (a, b) in m.central.iter().zip(&r.central) {
            assert!((a - b).abs() < 1e-9 * r.central[0], "{a} vs {b}");
        }
    }

    #[test]
    fn the_law_moves_straight_back_to_the_goal_for_a_camera_on_the_axis() {
        let bar = |dx: f64, a: f64| {
            Mask::from_fn(200, 160, |x, y| {
                let (u, v) = (x as f64 - 100.0 - dx, y as f64 - 80.0);
                let along = a.cos() * u + a.sin() * v;
                let across = -a.sin() * u + a.cos() * v;
                along.abs() < 40.0 && across.abs() < 10.0
            })
            .unwrap()
        };
        let calibration = Calibration {
            intrinsics: CameraIntrinsics {
                fx: 400.0,
                fy: 400.0,
                cx: 99.5,
                cy: 79.5,
            },
            hand_eye: Isometry3::identity(),
            goal_depth: 0.1,
        };
        let config = IbvsConfig {
            gain: 1.0,
            ..IbvsConfig::default()
        };
        let servo =
            IbvsServo::from_goal_mask(Preprocessor::default(), calibration, config, &bar(0.0, 0.0))
                .unwrap();
        // 8 px at f = 400 and Z = 0.1 m is 2 mm: one step of gain 1 goes
        // (nearly) all the way.
        let step = servo.correction(&bar(8.0, 0.0)).unwrap().unwrap();
        assert!((step.translation.x - 0.002).abs() < 1e-4, "{step:?}");
        assert!(step.translation.y.abs() < 1e-9 && step.translation.z.abs() < 1e-9);
        // The part turned by +0.1 rad in the image: the camera (and the tool)
        // turns by +0.1 rad to follow (α̇ = −ω_z).
        let step = servo.correction(&bar(0.0, 0.1)).unwrap().unwrap();
        assert!((step.rotation.z - 0.1).abs() < 0.01, "{step:?}");
        // Large errors are bounded.
        let step = servo.correction(&bar(60.0, 0.0)).unwrap().unwrap();
        assert!(step.translation.norm() <= config.max_translation * (1.0 + 1e-12));
        // Empty view: a typed error.
        let empty = Mask::new(200, 160).unwrap();
        assert!(matches!(
            servo.correction(&empty),
            Err(ServoError::OutOfView)
        ));
    }

    #[test]
    fn alpha_error_is_wrapped_to_a_half_turn() {
        let f = |alpha| MomentFeatures {
            xn: 0.0,
            yn: 0.0,
            an: 0.1,
            alpha,
        };
        let e = f(1.5).error(&f(-1.5));
        assert!((e[3] - (3.0 - PI)).abs() < 1e-12);
        assert!(f(0.2).error(&f(0.1))[3] > 0.0);
    }

    #[test]
    fn bad_calibrations_and_configs_are_refused() {
        let mask = Mask::from_fn(40, 30, |x, y| {
            (10..30).contains(&x) && (10..15).contains(&y)
        })
        .unwrap();
        let good = Calibration {
            intrinsics: CameraIntrinsics {
                fx: 100.0,
                fy: 100.0,
                cx: 20.0,
                cy: 15.0,
            },
            hand_eye: Isometry3::identity(),
            goal_depth: 0.1,
        };
        let make = |c: Calibration, k: IbvsConfig| {
            IbvsServo::from_goal_mask(Preprocessor::default(), c, k, &mask)
        };
        assert!(make(good, IbvsConfig::default()).is_ok());
        let mut bad = good;
        bad.goal_depth = -1.0;
        assert!(matches!(
            make(bad, IbvsConfig::default()),
            Err(ServoError::InvalidConfig {
                name: "goal_depth",
                ..
            })
        ));
        let mut sideways = good;
        sideways.hand_eye = Isometry3::rotation(Vector3::new(0.0, FRAC_PI_2, 0.0));
        assert!(make(sideways, IbvsConfig::default()).is_err());
        let gain = IbvsConfig {
            gain: 0.0,
            ..IbvsConfig::default()
        };
        assert!(make(good, gain).is_err());
        // Two pixels in from the left edge: within the default margin.
        let at_border =
            Mask::from_fn(40, 30, |x, y| (2..8).contains(&x) && (10..15).contains(&y)).unwrap();
        assert!(matches!(
            IbvsServo::from_goal_mask(
                Preprocessor::default(),
                good,
                IbvsConfig::default(),
                &at_border
            ),
            Err(ServoError::GoalAtBorder)
        ));
    }
}
