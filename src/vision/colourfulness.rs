//! MaxDiff colourfulness, the paper's eq. 1.
//!
//! The parts of the cell are colourful and the table is grey, so "how
//! colourful" a pixel is separates object from background whatever the
//! object's hue:
//!
//! ```text
//! f_MaxDiff(r, g, b) = max_{x, y ∈ {r, g, b}} |x − y|        (eq. 1)
//! ```
//!
//! The largest pairwise difference of three numbers is always the largest
//! minus the smallest, which is how it is computed here: two comparisons and
//! one subtraction instead of three differences.
//!
//! ```
//! use eyeinhand::image::{Rgb, RgbImage};
//! use eyeinhand::vision::{max_diff, max_diff_image};
//!
//! assert_eq!(max_diff(200, 40, 90), 160); // a red part
//! assert_eq!(max_diff(120, 118, 121), 3); // the grey table
//!
//! let image = RgbImage::from_fn(2, 1, |x, _| if x == 0 { Rgb([200, 40, 90]) } else { Rgb([9, 9, 9]) });
//! assert_eq!(max_diff_image(&image)?.as_raw(), &vec![160, 0]);
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::VisionError;
use super::input::rgb_bytes;
use image::{GrayImage, RgbImage};

/// MaxDiff of one pixel (eq. 1): the largest absolute difference between two
/// of its channels.
#[inline(always)]
pub fn max_diff(r: u8, g: u8, b: u8) -> u8 {
    r.max(g).max(b) - r.min(g).min(b)
}

/// The MaxDiff image of `image` (eq. 1 at every pixel).
///
/// Errors: a zero-sized image or a buffer of the wrong length.
pub fn max_diff_image(image: &RgbImage) -> Result<GrayImage, VisionError> {
    let src = rgb_bytes(image)?;
    let out = src
        .chunks_exact(3)
        .map(|p| max_diff(p[0], p[1], p[2]))
        .collect();
    Ok(GrayImage::from_raw(image.width(), image.height(), out)
        .expect("one output byte per input pixel"))
}
