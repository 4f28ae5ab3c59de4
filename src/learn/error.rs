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
    /// An output buffer of the wrong length.
    #[error("output buffer of {given} elements given, {expected} needed")]
    OutputSize {
        /// Elements needed.
        expected: usize,
        /// Elements given.
        given: usize,
    },
    /// A number that must be finite was NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input held the value.
        what: &'static str,
    },
    /// A value past its documented magnitude limit (such as a Q update
    /// beyond [`MAX_Q_MAGNITUDE`](super::MAX_Q_MAGNITUDE)).
    #[error("{what} exceeds the magnitude limit {max:e}")]
    OutOfRange {
        /// Which value it was.
        what: &'static str,
        /// The limit.
        max: f64,
    },
    /// A configuration value outside its allowed range.
    #[error("{field}: {reason}")]
    Config {
        /// The offending field.
        field: &'static str,
        /// The range it must lie in.
        reason: &'static str,
    },
    /// An action index not in the learner's action set.
    #[error("action {action} given, the learner has {actions} actions")]
    ActionOutOfRange {
        /// The action given.
        action: usize,
        /// Actions the learner has.
        actions: usize,
    },
    /// A table whose cell count times action count does not fit in memory.
    #[error("a table of {cells} cells × {actions} actions is too large")]
    TableTooLarge {
        /// Cells of the discretiser (saturated at `usize::MAX`).
        cells: usize,
        /// Actions per cell.
        actions: usize,
    },
    /// A saved model that cannot be read back: malformed JSON or values that
    /// break the model's invariants.
    #[error("corrupt saved model: {0}")]
    Corrupt(String),
}
