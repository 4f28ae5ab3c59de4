//! The testbed's frames as a viewer wants them: the transform tree of the
//! arm and the URDF with the scenario's actual camera mount.

use super::Testbed;
use nalgebra::Isometry3;

/// One edge of the transform tree: the pose of frame `child` in frame
/// `parent`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The parent frame (a URDF link name, or `"world"`).
    pub parent: String,
    /// The child frame (a URDF link name).
    pub child: String,
    /// The child's pose in the parent frame.
    pub pose: Isometry3<f64>,
}

/// The joint of the URDF that carries the hand camera.
const CAMERA_JOINT: &str = "hand_camera_mount";

impl Testbed {
    /// The arm's transform tree as it stands now, parents before children:
    /// `world` → the URDF's root link (the arm's base is the world origin),
    /// then each URDF joint's parent link → child link at the current
    /// joints, the fingers at their current travel, and `flange` →
    /// `hand_camera` at [`Scenario::camera_mount`](super::Scenario::camera_mount)
    /// (not the URDF's placeholder). Composing the poses from `world` gives
    /// [`Testbed::tool_pose`] for `tool`.
    pub fn frames(&self) -> Vec<Frame> {
        let puma = &self.puma;
        let names = puma.link_names();
        let travel = self.scene.finger_travel();
        let poses = puma.link_poses(&self.q, travel[0]);
        let other = puma.link_poses(&self.q, travel[1]);
        let tree = puma.joint_links();
        let mut out = Vec::with_capacity(tree.len() + 1);
        let is_child = |l: usize| tree.iter().any(|&(_, c)| c == l);
        for (l, name) in names.iter().enumerate().filter(|&(l, _)| !is_child(l)) {
            out.push(Frame {
                parent: "world".into(),
                child: name.clone(),
                pose: poses[l],
            });
        }
        for (parent, child) in tree {
            let child_pose = match puma.finger_links().iter().position(|&f| f == child) {
                Some(1) => other[child],
                _ => poses[child],
            };
            let pose = if Some(child) == self.camera_link {
                self.scenario.camera_mount
            } else {
                poses[parent].inverse() * child_pose
            };
            out.push(Frame {
                parent: names[parent].clone(),
                child: names[child].clone(),
                pose,
            });
        }
        out
    }

    /// The URDF of the arm as this testbed runs it: the shipped
    /// [`puma::PUMA260_URDF`](super::puma::PUMA260_URDF) with the
    /// `hand_camera_mount` joint's origin set to
    /// [`Scenario::camera_mount`](super::Scenario::camera_mount), so that a
    /// viewer draws the camera where the renderer puts it.
    pub fn urdf(&self) -> String {
        urdf_with_mount(super::puma::PUMA260_URDF, &self.scenario.camera_mount)
    }
}

/// `urdf` with the origin of the joint `hand_camera_mount` replaced by
/// `mount`; unchanged where that joint or its origin is missing.
pub(crate) fn urdf_with_mount(urdf: &str, mount: &Isometry3<f64>) -> String {
    let Some(joint) = urdf.find(&format!("<joint name=\"{CAMERA_JOINT}\"")) else {
        return urdf.to_owned();
    };
    let Some(end) = urdf[joint..].find("</joint>").map(|e| joint + e) else {
        return urdf.to_owned();
    };
    let Some(start) = urdf[joint..end].find("<origin").map(|s| joint + s) else {
        return urdf.to_owned();
    };
    let Some(stop) = urdf[start..end].find("/>").map(|s| start + s + 2) else {
        return urdf.to_owned();
    };
    let t = mount.translation.vector;
    let (r, p, y) = mount.rotation.euler_angles();
    format!(
        "{}<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>{}",
        &urdf[..start],
        t.x,
        t.y,
        t.z,
        r,
        p,
        y,
        &urdf[stop..]
    )
    .replacen(
        "<robot name=",
        "<!-- Exported by eyeinhand::sim::Testbed::urdf: the hand_camera_mount \
         origin is this scenario's camera mount. -->\n<robot name=",
        1,
    )
}
