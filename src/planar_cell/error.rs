use super::ToolPose;
use thiserror::Error;

/// Why the planar test cell refused a configuration, a part or a motion.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlanarCellError {
    /// A configuration or part value out of its range.
    #[error("invalid {name}: {value} (expected {expected})")]
    InvalidConfig {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A motion or placement with a NaN or infinite component.
    #[error("motion or pose not finite")]
    NotFinite,
    /// A motion that tilts the tool by more than
    /// [`PlanarCellConfig::ignored_tilt`](super::PlanarCellConfig::ignored_tilt):
    /// the planar cell's tool stays perpendicular to the table.
    #[error("a tilt of {angle} rad: the planar cell's tool cannot tilt")]
    Tilt {
        /// The tilt asked for (the length of the rotation's x–y part),
        /// radians.
        angle: f64,
    },
    /// A motion or placement that would take the tool out of the
    /// [`Workspace`](super::Workspace); the tool stays where it was.
    #[error("the tool pose {pose:?} lies outside the workspace")]
    OutsideWorkspace {
        /// The pose it would have reached.
        pose: ToolPose,
    },
}
