use thiserror::Error;

/// Why a learner rejected a configuration, state or saved table.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LearnError {
    /// A state vector of the wrong length.
    #[error("state of {given} dimensions given, the learner has {expected}")]
    StateSize {
        /// Dimensions expected.
        expected: usize,
        /// Dimensions given.
        given: usize,
    },
}
