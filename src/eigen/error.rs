use thiserror::Error;

/// Why eigenspace training, projection or coding failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EigenError {
    /// Fewer training samples than the computation needs.
    #[error("{given} training samples given, at least {needed} needed")]
    TooFewSamples {
        /// Samples given.
        given: usize,
        /// Samples needed.
        needed: usize,
    },
}
