//! Why a grasp test or a placing could not be carried out.

use crate::vision::VisionError;
use thiserror::Error;

/// Why the grasp test ([`super::GraspTester`]) or the placing
/// ([`super::place()`]) stopped: the hardware failed or the configuration is
/// invalid. How the grasp itself went is never an error but a
/// [`super::GraspVerdict`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum HandError {
    /// A configuration value out of range.
    #[error("invalid value: {what}")]
    InvalidInput {
        /// What is wrong.
        what: String,
    },
    /// The arm refused or failed a motion.
    #[error("arm: {0}")]
    Arm(Box<dyn std::error::Error + Send + Sync>),
    /// The hand camera failed.
    #[error("hand camera: {0}")]
    Camera(Box<dyn std::error::Error + Send + Sync>),
    /// The wrist sensor failed or read a non-finite value.
    #[error("wrist sensor: {0}")]
    Sensor(Box<dyn std::error::Error + Send + Sync>),
    /// The gripper failed.
    #[error("gripper: {0}")]
    Gripper(Box<dyn std::error::Error + Send + Sync>),
    /// The front end failed on a hand image.
    #[error(transparent)]
    Vision(#[from] VisionError),
}

pub(crate) fn boxed<E: std::error::Error + Send + Sync + 'static>(
    e: E,
) -> Box<dyn std::error::Error + Send + Sync> {
    Box::new(e)
}
