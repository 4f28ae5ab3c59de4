//! What the calibrated servo needs that the learned ones do not: the
//! camera's intrinsics, the hand-eye transform and the goal plane.

use super::*;
use crate::servo::invalid_config::{invalid, require};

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
    pub(super) fn goal_plane(&self) -> Result<(Vector3<f64>, f64), ServoError> {
        let k = &self.intrinsics;
        for (name, v) in [("fx", k.fx), ("fy", k.fy)] {
            require(v.is_finite() && v > 0.0, name, v, "finite and > 0")?;
        }
        for (name, v) in [("cx", k.cx), ("cy", k.cy)] {
            require(v.is_finite(), name, v, "finite")?;
        }
        let (near, far) = GOAL_DEPTH_RANGE;
        require(
            self.goal_depth >= near && self.goal_depth <= far,
            "goal_depth",
            self.goal_depth,
            "in GOAL_DEPTH_RANGE",
        )?;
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
