use thiserror::Error;

/// Why the simulated cell failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A tool pose the arm cannot reach.
    #[error("tool pose unreachable: {reason}")]
    Unreachable {
        /// What made it unreachable.
        reason: String,
    },
    /// A tool pose the arm reaches geometrically, but only with some joint
    /// outside its limits.
    #[error("tool pose needs joint {joint} outside its limits")]
    OutsideJointLimits {
        /// Index (0-based) of the first joint that no solution could keep
        /// within limits.
        joint: usize,
    },
    /// The URDF could not be parsed or lacks what the testbed needs.
    #[error("bad URDF: {reason}")]
    Urdf {
        /// What is wrong.
        reason: String,
    },
    /// An input was empty, mis-sized, not finite or out of range.
    #[error("invalid input: {what}")]
    InvalidInput {
        /// Which input and why.
        what: String,
    },
    /// A part's geometry is degenerate (too few outline points, zero or
    /// negative size, self-touching outline).
    #[error("degenerate part geometry: {what}")]
    Geometry {
        /// What is degenerate.
        what: String,
    },
    /// The parts could not all be placed on the table without overlapping.
    #[error("could not place part {part} without overlap after {attempts} attempts")]
    Placement {
        /// Index of the part in the scenario.
        part: usize,
        /// How many random positions were tried.
        attempts: usize,
    },
    /// The motion would put a finger into the table.
    #[error("the motion would put a finger into the table")]
    TableCollision,
}
