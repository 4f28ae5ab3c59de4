use thiserror::Error;

/// Why the image front end rejected its input.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum VisionError {
    /// An image or mask with zero width or height.
    #[error("empty image: {width}×{height} pixels")]
    EmptyImage {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A pixel buffer whose length does not match its stated size.
    #[error("buffer of {actual} elements for a {width}×{height} image (expected {expected})")]
    BufferSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Elements expected from the size.
        expected: usize,
        /// Elements given.
        actual: usize,
    },
}
