//! Checks every image the front end accepts before a pixel loop touches it.
//!
//! `image::ImageBuffer::from_raw` accepts a container longer than its
//! width × height × channels, so a size check alone is not enough: a buffer
//! of any other length than the exact one is rejected, which keeps every
//! row slice of the pixel loops inside the image it describes. An image
//! of more than [`MAX_MASK_PIXELS`](super::MAX_MASK_PIXELS) pixels is
//! rejected too, as the mask made from it would be.

use super::VisionError;
use image::{GrayImage, RgbImage};

/// The interleaved RGB bytes of `image`, exactly `3·width·height` of them.
pub(super) fn rgb_bytes(image: &RgbImage) -> Result<&[u8], VisionError> {
    exact_bytes(image.width(), image.height(), 3, image.as_raw())
}

/// The grey bytes of `image`, exactly `width·height` of them.
pub(super) fn grey_bytes(image: &GrayImage) -> Result<&[u8], VisionError> {
    exact_bytes(image.width(), image.height(), 1, image.as_raw())
}

fn exact_bytes(
    width: u32,
    height: u32,
    channels: usize,
    data: &[u8],
) -> Result<&[u8], VisionError> {
    // Every image becomes a mask of the same size, so the mask's limits
    // (no zero side, at most `MAX_MASK_PIXELS`) apply from the start.
    super::mask::check_size(width, height)?;
    let expected = (width as usize)
        .checked_mul(height as usize)
        .and_then(|n| n.checked_mul(channels));
    match expected {
        Some(expected) if expected == data.len() => Ok(data),
        _ => Err(VisionError::BufferSize {
            width,
            height,
            expected: expected.unwrap_or(usize::MAX),
            actual: data.len(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oversized_container_is_rejected() {
        let image = RgbImage::from_raw(2, 2, vec![0; 13]).unwrap();
        assert_eq!(
            rgb_bytes(&image),
            Err(VisionError::BufferSize {
                width: 2,
                height: 2,
                expected: 12,
                actual: 13
            })
        );
    }

    #[test]
    fn zero_sized_image_is_rejected() {
        let image = GrayImage::new(0, 5);
        assert_eq!(
            grey_bytes(&image),
            Err(VisionError::EmptyImage {
                width: 0,
                height: 5
            })
        );
    }
}
