use thiserror::Error;

/// Why rendering failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No graphics adapter at all.
    #[error("no graphics adapter found: {remedy}")]
    NoAdapter {
        /// What to install or set.
        remedy: String,
    },
}
