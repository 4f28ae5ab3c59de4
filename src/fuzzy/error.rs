use thiserror::Error;

/// Why the fuzzy controller rejected a configuration or sample.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FuzzyError {
    /// An input vector of the wrong length.
    #[error("{given} inputs given, the controller has {expected}")]
    InputSize {
        /// Inputs expected.
        expected: usize,
        /// Inputs given.
        given: usize,
    },
}
