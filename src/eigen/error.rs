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
    /// A sample (or a configuration) asks for zero pixels or zero components.
    #[error("empty input: {what}")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// A sample's pixel count differs from that of the first sample (or of
    /// the trained eigenspace).
    #[error("sample {index} has {actual} values, expected {expected}")]
    SizeMismatch {
        /// Index of the offending sample (0 for a single projected sample).
        index: usize,
        /// Values expected.
        expected: usize,
        /// Values given.
        actual: usize,
    },
    /// A sample holds a NaN or an infinity.
    #[error("sample {index} holds a non-finite value at position {position}")]
    NonFinite {
        /// Index of the offending sample.
        index: usize,
        /// Position of the first non-finite value in it.
        position: usize,
    },
    /// A sample value beyond
    /// [`MAX_SAMPLE_MAGNITUDE`](super::MAX_SAMPLE_MAGNITUDE), or a
    /// projection value beyond
    /// [`MAX_PROJECTION_MAGNITUDE`](super::MAX_PROJECTION_MAGNITUDE).
    #[error("sample {index} holds a value beyond the magnitude limit at position {position}")]
    OutOfRange {
        /// Index of the offending sample (0 for a single sample).
        index: usize,
        /// Position of the first such value in it.
        position: usize,
    },
    /// More components or training samples than the documented limit
    /// ([`MAX_COMPONENTS`](super::MAX_COMPONENTS),
    /// [`MAX_TRAINING_SAMPLES`](super::MAX_TRAINING_SAMPLES)).
    #[error("{given} {what} given, at most {max} are supported")]
    TooMany {
        /// What was counted.
        what: &'static str,
        /// How many were given.
        given: usize,
        /// The limit.
        max: usize,
    },
    /// Training produced a model that fails its own consistency checks,
    /// because the samples' variance is too small (or their spread too
    /// narrow) for f64 to resolve; scaling the samples up helps.
    #[error("the samples cannot be resolved in f64: {reason}")]
    Unresolvable {
        /// Which check the trained model failed.
        reason: &'static str,
    },
    /// Two training samples are identical, which makes the Gram matrix
    /// singular; a symmetric part's rotation sequence does this (see
    /// `EigenspaceConfig::allow_duplicates`).
    #[error("training samples {first} and {second} are identical")]
    DuplicateSamples {
        /// Index of the first of the two.
        first: usize,
        /// Index of the second of the two.
        second: usize,
    },
    /// All training samples are the same: there is no variance to analyse.
    #[error("the training samples have zero variance")]
    ZeroVariance,
    /// The samples span fewer independent directions than components asked.
    #[error("{requested} components requested but the samples span only {rank}")]
    RankDeficient {
        /// Components requested.
        requested: usize,
        /// Numerical rank of the centred samples.
        rank: usize,
    },
    /// The symmetric eigen-decomposition did not converge in its iteration
    /// budget.
    #[error("eigen-decomposition of the {size}x{size} Gram matrix did not converge")]
    NoConvergence {
        /// Order of the Gram matrix.
        size: usize,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// A saved eigenspace or coding could not be read or is inconsistent.
    #[error("corrupt saved model: {0}")]
    Corrupt(String),
}
