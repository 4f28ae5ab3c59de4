use thiserror::Error;

/// Why an episode could not be recorded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The file could not be created or written.
    #[error("recording {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP writer failed (its I/O included).
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A message could not be encoded.
    #[error("encoding a message on {topic}: {reason}")]
    Encode {
        /// The channel's topic.
        topic: String,
        /// What went wrong.
        reason: String,
    },
    /// A configuration value is out of its range.
    #[error("record config {name} = {value}, expected {expected}")]
    InvalidConfig {
        /// Field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
}
