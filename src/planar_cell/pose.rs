use nalgebra::Vector2;

/// The pose of the planar cell's tool in the table frame: x and y on the
/// table, z into it, so that the tool frame at `angle` 0 is the table
/// frame moved to the tool, its z axis (the approach) pointing down at
/// the table.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ToolPose {
    /// The tool point's x on the table, metres.
    pub x: f64,
    /// The tool point's y on the table, metres.
    pub y: f64,
    /// The tool point's height above the table, metres.
    pub height: f64,
    /// The turn of the tool's x axis from the table's x axis about the
    /// tool's z axis, radians.
    pub angle: f64,
}

impl ToolPose {
    /// The tool point's position on the table.
    pub fn position(&self) -> Vector2<f64> {
        Vector2::new(self.x, self.y)
    }

    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        [self.x, self.y, self.height, self.angle]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// The pose of the part on the table: where its own frame (in which its
/// outline is drawn) lies in the table frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PartPose {
    /// x of the part frame's origin, metres.
    pub x: f64,
    /// y of the part frame's origin, metres.
    pub y: f64,
    /// Turn of the part frame about the table's z axis, radians.
    pub angle: f64,
}

impl PartPose {
    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        [self.x, self.y, self.angle].iter().all(|v| v.is_finite())
    }
}

/// The test cell's truth: the tool's pose error to the goal, in the
/// goal's tool frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseError {
    /// The tool point's x in the goal's tool frame, metres.
    pub x: f64,
    /// The tool point's y in the goal's tool frame, metres.
    pub y: f64,
    /// The tool's height above the goal's, metres.
    pub height: f64,
    /// The tool's turn from the goal's, reduced by the part's symmetry
    /// into (−π/n, π/n], radians.
    pub angle: f64,
}

impl PoseError {
    /// The planar distance of the tool point from the goal's, metres.
    pub fn distance(&self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Whether the tool lies within `distance` (metres, planar), `height`
    /// (metres) and `angle` (radians) of the goal.
    pub fn within(&self, distance: f64, height: f64, angle: f64) -> bool {
        self.distance() <= distance && self.height.abs() <= height && self.angle.abs() <= angle
    }
}
