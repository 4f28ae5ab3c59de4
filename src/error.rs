//! The crate-level error: one enum that wraps the small error enum of each
//! domain, so that an application can use `?` across modules while each
//! module keeps errors that name only its own failures.

use thiserror::Error;

/// Any error this crate returns.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// The image front end rejected its input.
    #[error(transparent)]
    Vision(#[from] crate::vision::VisionError),
    /// Eigenspace training, projection or orientation coding failed.
    #[error(transparent)]
    Eigen(#[from] crate::eigen::EigenError),
    /// The B-spline fuzzy controller rejected a configuration or sample.
    #[error(transparent)]
    Fuzzy(#[from] crate::fuzzy::FuzzyError),
    /// A Q-learner rejected a configuration, state or saved table.
    #[error(transparent)]
    Learn(#[from] crate::learn::LearnError),
    /// A saved model could not be read or written.
    #[error(transparent)]
    Persist(#[from] crate::persist::PersistError),
    /// A pick failed before or outside its stages.
    #[error(transparent)]
    Pick(#[from] crate::pick::PickError),
    /// The overview recogniser rejected its input or catalogue.
    #[error(transparent)]
    Recognise(#[from] crate::recognise::RecogniseError),
    /// The planar test cell refused a configuration, part or motion.
    #[error(transparent)]
    PlanarCell(#[from] crate::planar_cell::PlanarCellError),
    /// A closed loop (teaching or servoing) failed.
    #[error(transparent)]
    Servo(#[from] crate::servo::ServoError),
    /// The simulated cell (kinematics, scene, grasp) failed.
    #[cfg(feature = "sim")]
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// The off-screen renderer failed.
    #[cfg(feature = "sim")]
    #[error(transparent)]
    Render(#[from] crate::sim::render::RenderError),
    /// Recording an episode failed.
    #[cfg(feature = "record")]
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
}

/// `Result` with this crate's [`Error`](enum@Error).
pub type Result<T, E = Error> = std::result::Result<T, E>;
