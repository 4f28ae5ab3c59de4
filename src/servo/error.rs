use crate::fuzzy::FuzzyError;
use crate::vision::VisionError;
use thiserror::Error;

/// Why a closed loop failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ServoError {
    /// The arm refused or failed a motion.
    #[error("arm: {0}")]
    Arm(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The camera gave no image.
    #[error("camera: {0}")]
    Camera(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The front end rejected the image.
    #[error(transparent)]
    Vision(#[from] VisionError),
    /// The controller rejected its configuration or input.
    #[error(transparent)]
    Fuzzy(#[from] FuzzyError),
    /// No part in the image.
    #[error("no part in view")]
    OutOfView,
    /// The part in view is too round for a moment axis; this controller
    /// codes orientation by the axis and needs a long part.
    #[error("the part in view has no distinct axis")]
    NoAxis,
    /// A configuration value out of its range.
    #[error("invalid {name}: {value} (expected {expected})")]
    InvalidConfig {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
}
