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
    /// A mask of more pixels than [`MAX_MASK_PIXELS`](super::MAX_MASK_PIXELS).
    #[error("a {width}×{height} mask exceeds the limit of {max_pixels} pixels")]
    TooLarge {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// The limit.
        max_pixels: u64,
    },
    /// A saved mask holding a byte other than 0 or 1.
    #[error("mask byte {position} is {value}, expected 0 or 1")]
    NotBinary {
        /// Index of the first offending byte, row-major.
        position: usize,
        /// Its value.
        value: u8,
    },
    /// Saved values that no real input can produce.
    #[error("saved {what} are inconsistent")]
    Inconsistent {
        /// What was loaded.
        what: &'static str,
    },
    /// A configuration value outside its documented range.
    #[error("{name} = {value} is out of range (expected {expected})")]
    InvalidParameter {
        /// The parameter's name, as in its config field or function argument.
        name: &'static str,
        /// The rejected value, as written by `Display`.
        value: String,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// A part the front end cannot tell from its learned table (a green
    /// part on a green mat): its silhouette is missing, faint, or most of
    /// the view. Teaching refuses rather than servo on noise.
    #[error(
        "the part cannot be told from the table: contrast {contrast}, at least {needed} needed"
    )]
    Indistinguishable {
        /// The median score over the part's silhouette (0 without one).
        contrast: u8,
        /// The least contrast taught on ([`MIN_CONTRAST`](super::MIN_CONTRAST)).
        needed: u8,
    },
}
