use super::{PartPose, PlanarCellError, PlanarPart, ToolPose};
use nalgebra::Vector2;

/// Where the camera sits on the tool: the hand-eye transform of the
/// planar cell, which no servo reads.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CameraMount {
    /// The optical centre's offset from the tool point in the tool's x–y
    /// plane, metres (the camera looks along the tool's z axis from the
    /// tool point's height). Default zero.
    pub shift: Vector2<f64>,
    /// The turn of the image's x axis from the tool's x axis about the
    /// optical axis, radians. Default zero.
    pub turn: f64,
}

/// Where the planar cell's tool may go: a motion or placement outside is
/// refused with [`PlanarCellError::OutsideWorkspace`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// The largest distance of the tool point from the table frame's
    /// origin in x–y, metres. Default 0.1.
    pub reach: f64,
    /// The lowest tool height above the table, metres. Default 0.03.
    pub min_height: f64,
    /// The highest tool height above the table, metres. Default 0.3.
    pub max_height: f64,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            reach: 0.1,
            min_height: 0.03,
            max_height: 0.3,
        }
    }
}

impl Workspace {
    /// Whether `pose` lies inside.
    pub fn contains(&self, pose: &ToolPose) -> bool {
        pose.is_finite()
            && pose.position().norm() <= self.reach
            && pose.height >= self.min_height
            && pose.height <= self.max_height
    }
}

/// How the planar cell is built: the image, the camera, the part, the
/// goal and the workspace.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarCellConfig {
    /// Image width, pixels, in [8, 4096]. Default 160.
    pub width: u32,
    /// Image height, pixels, in [8, 4096]. Default 120.
    pub height: u32,
    /// Focal length, pixels: a table length ℓ at height h spans
    /// `focal_length · ℓ / h` pixels. Default 250 (2.5 px/mm at the
    /// default goal height).
    pub focal_length: f64,
    /// The camera on the tool. Default [`CameraMount::default`].
    pub mount: CameraMount,
    /// The part. Default a 30 × 8 mm slat with three holes
    /// ([`PlanarPart::slat`]).
    pub part: PlanarPart,
    /// The part's pose on the table. Default the table frame's origin.
    pub part_pose: PartPose,
    /// The goal: the tool pose in the part's frame that fine-positioning
    /// should reach, where the cell starts. Default 100 mm above the part
    /// frame's origin, turned 0.
    pub goal: ToolPose,
    /// The table's colour. Default grey 110.
    pub table: [u8; 3],
    /// Standard deviation of the Gaussian noise added to every channel of
    /// every pixel, grey levels, in [0, 64]; 0: none. Default 0.
    pub noise: f64,
    /// Seed of the noise. Default 0.
    pub seed: u64,
    /// Where the tool may go. Default [`Workspace::default`].
    pub workspace: Workspace,
    /// The largest tilt (the length of a motion's rotation about the
    /// tool's x and y axes) that a motion may ask for and the cell ignores,
    /// radians, in [0, 0.1]; a larger tilt is refused with
    /// [`PlanarCellError::Tilt`]. Default 0: every tilt is refused.
    pub ignored_tilt: f64,
}

impl Default for PlanarCellConfig {
    fn default() -> Self {
        Self {
            width: 160,
            height: 120,
            focal_length: 250.0,
            mount: CameraMount::default(),
            part: PlanarPart::slat(0.03, 0.008, 3).expect("the default slat is valid"),
            part_pose: PartPose::default(),
            goal: ToolPose {
                x: 0.0,
                y: 0.0,
                height: 0.1,
                angle: 0.0,
            },
            table: [110, 110, 110],
            noise: 0.0,
            seed: 0,
            workspace: Workspace::default(),
            ignored_tilt: 0.0,
        }
    }
}

fn invalid(name: &'static str, value: f64, expected: &'static str) -> PlanarCellError {
    PlanarCellError::InvalidConfig {
        name,
        value,
        expected,
    }
}

impl PlanarCellConfig {
    /// Checks every field against its stated range, and that the goal lies
    /// inside the workspace.
    pub fn validate(&self) -> Result<(), PlanarCellError> {
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if !(8..=4096).contains(&v) {
                return Err(invalid(name, f64::from(v), "in [8, 4096]"));
            }
        }
        if !(self.focal_length.is_finite() && self.focal_length > 0.0) {
            return Err(invalid("focal_length", self.focal_length, "finite and > 0"));
        }
        let m = &self.mount;
        for (name, v) in [
            ("mount.shift.x", m.shift.x),
            ("mount.shift.y", m.shift.y),
            ("mount.turn", m.turn),
        ] {
            if !v.is_finite() {
                return Err(invalid(name, v, "finite"));
            }
        }
        if !self.part_pose.is_finite() {
            return Err(PlanarCellError::NotFinite);
        }
        if !(self.noise >= 0.0 && self.noise <= 64.0) {
            return Err(invalid("noise", self.noise, "in [0, 64]"));
        }
        let w = &self.workspace;
        if !(w.reach.is_finite() && w.reach > 0.0) {
            return Err(invalid("workspace.reach", w.reach, "finite and > 0"));
        }
        if !(w.min_height.is_finite() && w.min_height > 0.0) {
            return Err(invalid(
                "workspace.min_height",
                w.min_height,
                "finite and > 0",
            ));
        }
        if !(w.max_height.is_finite() && w.max_height > w.min_height) {
            return Err(invalid(
                "workspace.max_height",
                w.max_height,
                "finite and > min_height",
            ));
        }
        if !(self.ignored_tilt >= 0.0 && self.ignored_tilt <= 0.1) {
            return Err(invalid("ignored_tilt", self.ignored_tilt, "in [0, 0.1]"));
        }
        let goal = self.goal_on_table();
        if !w.contains(&goal) {
            return Err(PlanarCellError::OutsideWorkspace { pose: goal });
        }
        Ok(())
    }

    /// The goal in the table frame: [`goal`](Self::goal) carried by the
    /// part's pose.
    pub(super) fn goal_on_table(&self) -> ToolPose {
        on_table(&self.part_pose, &self.goal)
    }
}

/// `pose` (in the frame of a part at `part`) in the table frame.
pub(super) fn on_table(part: &PartPose, pose: &ToolPose) -> ToolPose {
    let (s, c) = part.angle.sin_cos();
    ToolPose {
        x: part.x + c * pose.x - s * pose.y,
        y: part.y + s * pose.x + c * pose.y,
        height: pose.height,
        angle: part.angle + pose.angle,
    }
}
