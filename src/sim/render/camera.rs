//! Camera constructors for the two cameras of the cell, the pinhole
//! projection they obey, and its clip-space matrix.
//!
//! The hand camera rides on the tool: its pose is the tool pose from the
//! arm's forward kinematics composed with the camera mount (the hand-eye
//! transform of the scenario, which no controller ever reads). The overview
//! camera hangs above the table and looks straight down, for the top view
//! of the paper's §8 recognition step (Fig. 15a).
//!
//! Both are [`PinholeCamera`]s: a point (X, Y, Z) of the camera frame (x
//! right, y down, z forward) lands at `u = fx·X/Z + cx`, `v = fy·Y/Z + cy`,
//! with the centre of pixel column i at u = i.

use super::error::RenderError;
use crate::sim::snapshot::PinholeCamera;
use nalgebra::{Isometry3, Matrix3, Matrix4, Point2, Point3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The lens and sensor of a camera: everything of a [`PinholeCamera`] but
/// its pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width, pixels. Default 320.
    pub width: u32,
    /// Image height, pixels. Default 240.
    pub height: u32,
    /// Focal length along u, pixels. Default 277.13 (60° horizontal field
    /// of view at 320 pixels).
    pub fx: f64,
    /// Focal length along v, pixels. Default 277.13 (square pixels).
    pub fy: f64,
    /// Principal point, u, pixels. Default 159.5 (the image centre).
    pub cx: f64,
    /// Principal point, v, pixels. Default 119.5 (the image centre).
    pub cy: f64,
    /// Near clipping distance, metres. Default 0.01.
    pub near: f64,
    /// Far clipping distance, metres. Default 3.0.
    pub far: f64,
}

impl Default for Intrinsics {
    fn default() -> Self {
        Self::from_fov(320, 240, 60f64.to_radians())
    }
}

impl Intrinsics {
    /// Square pixels, the principal point at the image centre, and the given
    /// horizontal field of view (radians); near 0.01 m, far 3 m.
    pub fn from_fov(width: u32, height: u32, horizontal_fov: f64) -> Self {
        let f = 0.5 * f64::from(width) / (0.5 * horizontal_fov).tan();
        Self {
            width,
            height,
            fx: f,
            fy: f,
            cx: 0.5 * (f64::from(width) - 1.0),
            cy: 0.5 * (f64::from(height) - 1.0),
            near: 0.01,
            far: 3.0,
        }
    }

    /// The camera with these intrinsics at `pose` (camera to world).
    pub fn at(&self, pose: Isometry3<f64>) -> PinholeCamera {
        PinholeCamera {
            pose,
            width: self.width,
            height: self.height,
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            near: self.near,
            far: self.far,
        }
    }
}

/// The hand camera: `tool_pose` (tool to world, from forward kinematics)
/// composed with `mount` (camera to tool, the hand-eye transform).
pub fn hand_camera(
    tool_pose: &Isometry3<f64>,
    mount: &Isometry3<f64>,
    intrinsics: &Intrinsics,
) -> PinholeCamera {
    intrinsics.at(tool_pose * mount)
}

/// The overview camera: `height` metres above `centre`, looking straight
/// down (world −z), image right along world +x and image up along world +y,
/// so that the top view reads like a map of the table.
pub fn overview_camera(
    centre: &Point3<f64>,
    height: f64,
    intrinsics: &Intrinsics,
) -> PinholeCamera {
    // Columns are the camera axes in world: x = +x, y (down) = −y, z = −z.
    let r = Rotation3::from_matrix_unchecked(Matrix3::new(
        1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0, //
        0.0, 0.0, -1.0,
    ));
    let eye = centre + Vector3::new(0.0, 0.0, height);
    intrinsics.at(Isometry3::from_parts(
        eye.coords.into(),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// A camera at `eye` looking at `target`, with image up as close to `up`
/// as the view direction allows; `None` where `eye == target` or `up` is
/// parallel to the view direction.
pub fn look_at(
    eye: &Point3<f64>,
    target: &Point3<f64>,
    up: &Vector3<f64>,
    intrinsics: &Intrinsics,
) -> Option<PinholeCamera> {
    look_at_pose(eye, target, up).map(|pose| intrinsics.at(pose))
}

/// The camera pose (camera to world; x right, y down, z forward) of
/// [`look_at`], without intrinsics: for camera mounts.
pub fn look_at_pose(
    eye: &Point3<f64>,
    target: &Point3<f64>,
    up: &Vector3<f64>,
) -> Option<Isometry3<f64>> {
    let z = (target - eye).try_normalize(1e-12)?;
    // Image y points down, so x = y × z = z × up.
    let x = z.cross(up).try_normalize(1e-12)?;
    let y = z.cross(&x);
    let r = Rotation3::from_basis_unchecked(&[x, y, z]);
    Some(Isometry3::from_parts(
        eye.coords.into(),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// Where the pinhole model puts the world point `p` in the image (pixel
/// coordinates, centre of pixel column i at u = i); `None` behind the
/// camera.
pub fn project(camera: &PinholeCamera, p: &Point3<f64>) -> Option<Point2<f64>> {
    let c = camera.pose.inverse_transform_point(p);
    (c.z > 0.0).then(|| {
        Point2::new(
            camera.fx * c.x / c.z + camera.cx,
            camera.fy * c.y / c.z + camera.cy,
        )
    })
}

/// Camera frame to wgpu clip space: x_ndc = (u + ½)·2/W − 1 (pixel i
/// spans x_ndc over its own cell with its centre at u = i),
/// y_ndc = 1 − (v + ½)·2/H (rows run down), depth in [0, 1] from near to far.
pub(crate) fn clip_from_camera(camera: &PinholeCamera) -> Matrix4<f64> {
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    let (n, f) = (camera.near, camera.far);
    Matrix4::new(
        2.0 * camera.fx / w,
        0.0,
        2.0 * (camera.cx + 0.5) / w - 1.0,
        0.0, //
        0.0,
        -2.0 * camera.fy / h,
        1.0 - 2.0 * (camera.cy + 0.5) / h,
        0.0, //
        0.0,
        0.0,
        f / (f - n),
        -f * n / (f - n), //
        0.0,
        0.0,
        1.0,
        0.0,
    )
}

/// Checks that the camera can be drawn from: finite pose, positive focal
/// lengths, 0 < near < far, and a size the adapter supports.
pub(crate) fn validate(camera: &PinholeCamera, max_size: u32) -> Result<(), RenderError> {
    let bad = |reason: String| Err(RenderError::InvalidCamera { reason });
    if camera.width == 0 || camera.height == 0 {
        return bad(format!("size {}×{} is empty", camera.width, camera.height));
    }
    if camera.width > max_size || camera.height > max_size {
        return bad(format!(
            "size {}×{} exceeds the adapter's limit of {max_size}",
            camera.width, camera.height
        ));
    }
    if !(camera.fx.is_finite() && camera.fy.is_finite() && camera.fx > 0.0 && camera.fy > 0.0) {
        return bad(format!(
            "focal lengths {}, {} must be positive",
            camera.fx, camera.fy
        ));
    }
    if !(camera.cx.is_finite() && camera.cy.is_finite()) {
        return bad(format!(
            "principal point {}, {} is not finite",
            camera.cx, camera.cy
        ));
    }
    if !(camera.near > 0.0 && camera.far > camera.near && camera.far.is_finite()) {
        return bad(format!(
            "clipping range {}..{} must satisfy 0 < near < far < ∞",
            camera.near, camera.far
        ));
    }
    let pose_finite = camera.pose.translation.vector.iter().all(|v| v.is_finite())
        && camera.pose.rotation.coords.iter().all(|v| v.is_finite());
    if !pose_finite {
        return bad("pose is not finite".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn camera(yaw: f64, pitch: f64, cx: f64, cy: f64) -> PinholeCamera {
        let mut i = Intrinsics::from_fov(320, 240, 1.0);
        i.fy *= 1.1;
        i.cx = cx;
        i.cy = cy;
        let pose = Isometry3::new(Vector3::new(0.1, -0.2, 0.5), Vector3::new(pitch, yaw, 0.3));
        i.at(pose)
    }

    proptest! {
        /// The clip-space matrix the GPU uses agrees with the pinhole
        /// formula to rounding, for any camera and visible point.
        #[test]
        fn clip_matrix_matches_the_pinhole_formula(
            yaw in -1.0f64..1.0, pitch in -1.0f64..1.0,
            cx in 100.0f64..220.0, cy in 80.0f64..160.0,
            x in -0.2f64..0.2, y in -0.2f64..0.2, z in 0.05f64..2.5,
        ) {
            let cam = camera(yaw, pitch, cx, cy);
            let p_cam = Point3::new(x, y, z);
            let p_world = cam.pose * p_cam;
            let uv = project(&cam, &p_world).unwrap();
            let clip = clip_from_camera(&cam) * p_cam.to_homogeneous();
            let (xn, yn) = (clip.x / clip.w, clip.y / clip.w);
            let u = (xn + 1.0) * f64::from(cam.width) / 2.0 - 0.5;
            let v = (1.0 - yn) * f64::from(cam.height) / 2.0 - 0.5;
            let tol = 1e3 * f64::EPSILON * (1.0 + uv.x.abs() + uv.y.abs());
            prop_assert!((u - uv.x).abs() < tol && (v - uv.y).abs() < tol);
            let depth = clip.z / clip.w;
            prop_assert!((0.0..=1.0).contains(&depth));
        }
    }

    #[test]
    fn depth_maps_near_to_zero_and_far_to_one() {
        let cam = camera(0.0, 0.0, 160.0, 120.0);
        let m = clip_from_camera(&cam);
        for (z, d) in [(cam.near, 0.0), (cam.far, 1.0)] {
            let c = m * Point3::new(0.0, 0.0, z).to_homogeneous();
            assert!((c.z / c.w - d).abs() < 1e-12);
        }
    }

    #[test]
    fn overview_camera_sees_the_table_as_a_map() {
        let cam = overview_camera(&Point3::new(0.2, 0.1, 0.0), 1.0, &Intrinsics::default());
        let centre = project(&cam, &Point3::new(0.2, 0.1, 0.0)).unwrap();
        assert!((centre.x - cam.cx).abs() < 1e-9 && (centre.y - cam.cy).abs() < 1e-9);
        let east = project(&cam, &Point3::new(0.3, 0.1, 0.0)).unwrap();
        let north = project(&cam, &Point3::new(0.2, 0.2, 0.0)).unwrap();
        assert!(east.x > centre.x && (east.y - centre.y).abs() < 1e-9);
        assert!(north.y < centre.y && (north.x - centre.x).abs() < 1e-9);
    }

    #[test]
    fn look_at_puts_the_target_on_the_principal_point() {
        let i = Intrinsics::default();
        let target = Point3::new(0.1, 0.2, 0.0);
        let cam = look_at(&Point3::new(0.5, -0.3, 0.4), &target, &Vector3::z(), &i).unwrap();
        let uv = project(&cam, &target).unwrap();
        assert!((uv.x - i.cx).abs() < 1e-9 && (uv.y - i.cy).abs() < 1e-9);
        // World up appears above the target.
        let above = project(&cam, &(target + Vector3::new(0.0, 0.0, 0.05))).unwrap();
        assert!(above.y < uv.y);
        assert!(look_at(&target, &target, &Vector3::z(), &i).is_none());
    }

    #[test]
    fn hand_camera_composes_tool_pose_and_mount() {
        let tool = Isometry3::new(Vector3::new(0.3, 0.0, 0.4), Vector3::new(3.0, 0.0, 0.0));
        let mount = Isometry3::translation(0.0, 0.05, 0.02);
        let cam = hand_camera(&tool, &mount, &Intrinsics::default());
        let p = tool * mount * Point3::new(0.0, 0.0, 0.3);
        let uv = project(&cam, &p).unwrap();
        assert!((uv.x - cam.cx).abs() < 1e-9 && (uv.y - cam.cy).abs() < 1e-9);
    }

    #[test]
    fn bad_cameras_are_rejected() {
        let good = Intrinsics::default().at(Isometry3::identity());
        assert_eq!(validate(&good, 8192), Ok(()));
        let mut bads = vec![good; 5];
        bads[0].width = 0;
        bads[1].fx = f64::NAN;
        bads[2].near = 0.0;
        bads[3].far = bads[3].near;
        bads[4].pose.translation.vector.x = f64::INFINITY;
        for cam in bads {
            assert!(matches!(
                validate(&cam, 8192),
                Err(RenderError::InvalidCamera { .. })
            ));
        }
        assert!(validate(&good, 100).is_err());
    }
}
