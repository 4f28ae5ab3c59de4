//! Appearance-based orientation coding (paper §5).

mod error;

pub use error::EigenError;
