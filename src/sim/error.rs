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
}
