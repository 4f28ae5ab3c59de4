//! What the recorder takes from the simulated cell (feature `sim`): the
//! transform tree, the truth, the overview image and the URDF.

use super::{
    OVERVIEW_IMAGE, ROBOT_DESCRIPTION, RecordError, Recorder, TF, TRUTH_PARTS, WORLD_FRAME,
};
use crate::sim::{Testbed, Truth};
use image::RgbImage;
use nalgebra::Isometry3;
use std::io::{Seek, Write};

/// Frame of the overview camera.
pub const OVERVIEW_FRAME: &str = "overview_camera";

/// The frame of part `i` on [`TRUTH_PARTS`]: `truth/part_<i>_<name>`.
pub fn truth_part_frame(testbed: &Testbed, i: usize) -> String {
    let name = testbed
        .scenario()
        .parts
        .get(i)
        .map(|p| p.name.replace(|c: char| !c.is_ascii_alphanumeric(), "_"))
        .unwrap_or_default();
    format!("truth/part_{i}_{name}")
}

impl<W: Write + Seek> Recorder<W> {
    /// Writes the testbed as it stands, at the current time: the arm's
    /// transform tree ([`Testbed::frames`]: world → links → flange → tool,
    /// fingers, and the hand camera at the scenario's mount) on [`TF`], and
    /// the true pose of every part on [`TRUTH_PARTS`] (frames
    /// [`truth_part_frame`]) — the simulator's truth, which no controller
    /// sees.
    ///
    /// Call it after a cycle is recorded and before the motion is made,
    /// so that the transforms are the pose the cycle's image was grabbed
    /// at.
    pub fn testbed(&mut self, testbed: &Testbed) -> Result<(), RecordError> {
        let frames = testbed.frames();
        let tf: Vec<(&str, &str, Isometry3<f64>)> = frames
            .iter()
            .map(|f| (f.parent.as_str(), f.child.as_str(), f.pose))
            .collect();
        self.transforms(TF, &tf)?;
        let parts: Vec<(String, Isometry3<f64>)> = (0..testbed.scenario().parts.len())
            .filter_map(|i| Truth::part_pose(testbed, i).map(|p| (truth_part_frame(testbed, i), p)))
            .collect();
        let truth: Vec<(&str, &str, Isometry3<f64>)> = parts
            .iter()
            .map(|(name, pose)| (WORLD_FRAME, name.as_str(), *pose))
            .collect();
        self.transforms(TRUTH_PARTS, &truth)
    }

    /// Writes an overview image (PNG) on [`OVERVIEW_IMAGE`] and the
    /// overview camera's pose (world → [`OVERVIEW_FRAME`]) on [`TF`], at
    /// the current time. `image` is what the renderer drew of
    /// [`Testbed::overview_snapshot`].
    pub fn overview(&mut self, testbed: &Testbed, image: &RgbImage) -> Result<(), RecordError> {
        let pose = testbed.overview_snapshot().camera.pose;
        self.transforms(TF, &[(WORLD_FRAME, OVERVIEW_FRAME, pose)])?;
        self.png(OVERVIEW_IMAGE, OVERVIEW_FRAME, image)
    }

    /// Writes the testbed's URDF ([`Testbed::urdf`], with the actual camera
    /// mount) on [`ROBOT_DESCRIPTION`] and as the attachment `robot.urdf`.
    pub fn robot_description(&mut self, testbed: &Testbed) -> Result<(), RecordError> {
        let urdf = testbed.urdf();
        self.text(ROBOT_DESCRIPTION, &urdf)?;
        self.attach("robot.urdf", "application/xml", urdf.as_bytes())
    }
}
