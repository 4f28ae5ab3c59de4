use crate::eigen::EigenError;
use crate::fuzzy::FuzzyError;
use crate::learn::LearnError;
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
    /// The eigenspace coding could not be trained or applied.
    #[error(transparent)]
    Eigen(#[from] EigenError),
    /// A learner rejected its configuration or input.
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// No part in the image.
    #[error("no part in view")]
    OutOfView,
    /// The part in the goal view (or in a view taught around it) touches
    /// the image border, so its moments would describe only the part of it
    /// in view: teach from a higher approach or with the part nearer the
    /// image centre.
    #[error("the part in the goal view touches the image border")]
    GoalAtBorder,
    /// A state was asked of a silhouette alone from an encoder whose
    /// height cue reads the image ([`crate::servo::Outline::Subpixel`]):
    /// use [`crate::servo::StateEncoder::encode_view`].
    #[error("this encoder's height cue reads the image: encode the view, not the silhouette alone")]
    ImageNeeded,
    /// An image (or silhouette) of another size than the ones the model was
    /// taught from.
    #[error("image of {found:?} pixels, taught from {expected:?}")]
    ImageSize {
        /// Width and height the model was taught from.
        expected: (u32, u32),
        /// Width and height of the image given.
        found: (u32, u32),
    },
    /// A saved model could not be read or written.
    #[error(transparent)]
    Persist(#[from] crate::persist::PersistError),
    /// A model's data are inconsistent (a saved payload's invariants, or a
    /// fit that gave no finite model).
    #[error("inconsistent model: {0}")]
    Corrupt(String),
    /// The part in view is too round for a moment axis; this controller
    /// codes orientation by the axis and needs a long part.
    #[error("the part in view has no distinct axis")]
    NoAxis,
    /// The calibrated IBVS law could not be solved: its interaction matrix
    /// (restricted to the controlled degrees of freedom) is singular or
    /// not finite.
    #[error("the IBVS interaction matrix is singular")]
    SingularInteraction,
    /// A configuration value, or a value given to a call, out of its
    /// range.
    #[error("invalid {name}: {value} (expected {expected})")]
    InvalidConfig {
        /// The field or argument.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// Teaching found the part's orientation reading not following the
    /// tool's taught turns (a table whose texture reaches the part's
    /// outline): a servo on it could converge degrees off.
    #[error(
        "the part's orientation reading does not follow the taught motions: a view {residual:.2}° off (at most {bound:.2}°)"
    )]
    Unrepeatable {
        /// The worst teaching view's departure, in degrees.
        residual: f64,
        /// The most allowed, in degrees.
        bound: f64,
    },
}
