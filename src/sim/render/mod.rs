//! The off-screen wgpu renderer of the hand camera.

mod error;

pub use error::RenderError;
