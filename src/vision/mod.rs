//! The image front end (paper §4.1, §4.2).

mod error;
mod mask;

pub use error::VisionError;
pub use mask::Mask;
