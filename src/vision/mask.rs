//! The binary silhouette.

use super::VisionError;
use serde::{Deserialize, Serialize};

/// A binary image (silhouette): row-major, one byte a pixel, each 0 or 1.
///
/// One byte a pixel rather than packed bits: the front end writes and the
/// eigenspace reads whole rows, and bytes keep both loops branch-free.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Mask {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl Mask {
    /// An all-background mask. Zero width or height is an error.
    pub fn new(width: u32, height: u32) -> Result<Self, VisionError> {
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        Ok(Self {
            width,
            height,
            data: vec![0; width as usize * height as usize],
        })
    }

    /// A mask from row-major bytes, where any non-zero byte is foreground.
    pub fn from_vec(width: u32, height: u32, mut data: Vec<u8>) -> Result<Self, VisionError> {
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        let expected = width as usize * height as usize;
        if data.len() != expected {
            return Err(VisionError::BufferSize {
                width,
                height,
                expected,
                actual: data.len(),
            });
        }
        for v in &mut data {
            *v = u8::from(*v != 0);
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// A mask whose pixel (x, y) is `f(x, y)`.
    pub fn from_fn(
        width: u32,
        height: u32,
        mut f: impl FnMut(u32, u32) -> bool,
    ) -> Result<Self, VisionError> {
        let mut mask = Self::new(width, height)?;
        for y in 0..height {
            for x in 0..width {
                mask.data[(y * width + x) as usize] = u8::from(f(x, y));
            }
        }
        Ok(mask)
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Whether pixel (x, y) is foreground; `false` outside the mask.
    pub fn get(&self, x: u32, y: u32) -> bool {
        x < self.width && y < self.height && self.data[(y * self.width + x) as usize] != 0
    }

    /// Sets pixel (x, y); writes outside the mask are ignored.
    pub fn set(&mut self, x: u32, y: u32, value: bool) {
        if x < self.width && y < self.height {
            self.data[(y * self.width + x) as usize] = u8::from(value);
        }
    }

    /// The pixels, row-major, each 0 or 1.
    pub fn as_slice(&self) -> &[u8] {
        &self.data
    }

    /// Number of foreground pixels.
    pub fn count(&self) -> usize {
        self.data.iter().map(|&v| v as usize).sum()
    }

    /// A `width`×`height` window whose centre pixel lies at the pixel nearest
    /// to (`cx`, `cy`) in this mask; pixels outside this mask are background.
    ///
    /// This is the crop of the paper's Fig. 9: the eigenspace codes a
    /// silhouette centred on its centroid, so that it sees rotation only.
    pub fn crop_centered(
        &self,
        cx: f64,
        cy: f64,
        width: u32,
        height: u32,
    ) -> Result<Mask, VisionError> {
        let mut out = Mask::new(width, height)?;
        // Non-finite centres give an all-background crop rather than a panic.
        let (cx, cy) = if cx.is_finite() && cy.is_finite() {
            (cx.round() as i64, cy.round() as i64)
        } else {
            (i64::MIN / 4, i64::MIN / 4)
        };
        let x0 = cx - i64::from(width / 2);
        let y0 = cy - i64::from(height / 2);
        for oy in 0..height {
            let sy = y0 + i64::from(oy);
            if sy < 0 || sy >= i64::from(self.height) {
                continue;
            }
            for ox in 0..width {
                let sx = x0 + i64::from(ox);
                if sx >= 0 && sx < i64::from(self.width) {
                    out.data[(oy * width + ox) as usize] =
                        self.data[(sy as u64 * u64::from(self.width) + sx as u64) as usize];
                }
            }
        }
        Ok(out)
    }

    /// The mask as an 8-bit grey image (foreground 255), for saving and viewing.
    pub fn to_luma(&self) -> image::GrayImage {
        image::GrayImage::from_fn(self.width, self.height, |x, y| {
            image::Luma([if self.get(x, y) { 255 } else { 0 }])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crop_centres_the_given_pixel() {
        let mask = Mask::from_fn(9, 9, |x, y| x == 2 && y == 6).unwrap();
        let crop = mask.crop_centered(2.2, 5.8, 5, 5).unwrap();
        assert!(crop.get(2, 2));
        assert_eq!(crop.count(), 1);
    }

    #[test]
    fn bad_sizes_are_typed_errors() {
        assert!(matches!(
            Mask::new(0, 4),
            Err(VisionError::EmptyImage { .. })
        ));
        assert!(matches!(
            Mask::from_vec(2, 2, vec![1; 3]),
            Err(VisionError::BufferSize {
                expected: 4,
                actual: 3,
                ..
            })
        ));
    }
}
