//! The binary silhouette, and the 8-neighbour cleanup of the paper's §4.1.
//!
//! After binarisation "some remaining disturbances can still be found in
//! the background … Based on the assumption that the objects are solid and
//! have thus closed segments, a filtering approach is applied again to
//! eliminate the pixels labeled with 1 which do not have the eight
//! neighborhoods with value 1" (§4.1). That is a 3×3 binary erosion:
//! [`Mask::eight_neighbour_cleanup`]. Pixels outside the image count as
//! background, so the outermost ring of a cleaned mask is always empty; an
//! object cut by the image border loses one pixel row there, as it would
//! with any neighbour it cannot see.
//!
//! [`Mask::largest_component`] keeps the largest 8-connected component, the
//! object in focus when other parts are in view.
//!
//! ```
//! use eyeinhand::vision::Mask;
//!
//! // A 4×4 block and a speck: the cleanup peels the block to its 2×2 core
//! // and removes the speck.
//! let mask = Mask::from_fn(8, 8, |x, y| (1..5).contains(&x) && (1..5).contains(&y) || (x, y) == (6, 6))?;
//! let clean = mask.eight_neighbour_cleanup();
//! assert_eq!(clean.count(), 4);
//! assert!(clean.get(2, 2) && clean.get(3, 3) && !clean.get(6, 6));
//!
//! // The largest component drops the speck but keeps the block whole.
//! assert_eq!(mask.largest_component().count(), 16);
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::VisionError;
use super::components;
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

    /// The mask after the 8-neighbour cleanup of §4.1 (a 3×3 erosion): a
    /// foreground pixel stays only where all eight of its neighbours are
    /// foreground; pixels outside the mask count as background.
    pub fn eight_neighbour_cleanup(&self) -> Mask {
        let w = self.width as usize;
        let mut out = vec![0u8; self.data.len()];
        let mut vertical = vec![0u8; w];
        let rows: Vec<&[u8]> = self.data.chunks_exact(w).collect();
        for (y, out_row) in out.chunks_exact_mut(w).enumerate().skip(1) {
            if y + 1 < rows.len() {
                erode_row(rows[y - 1], rows[y], rows[y + 1], &mut vertical, out_row);
            }
        }
        Mask::from_binary(self.width, self.height, out)
    }

    /// The largest 8-connected component of the foreground; where several
    /// are equally large, the one whose first pixel comes first in row-major
    /// order. An empty mask stays empty.
    pub fn largest_component(&self) -> Mask {
        components::largest(self)
    }

    /// A mask from bytes that are already 0 or 1, of the right length.
    pub(super) fn from_binary(width: u32, height: u32, data: Vec<u8>) -> Mask {
        debug_assert!(width > 0 && height > 0);
        debug_assert_eq!(data.len(), width as usize * height as usize);
        debug_assert!(data.iter().all(|&v| v <= 1));
        Mask {
            width,
            height,
            data,
        }
    }

    /// The mask as an 8-bit grey image (foreground 255), for saving and viewing.
    pub fn to_luma(&self) -> image::GrayImage {
        image::GrayImage::from_fn(self.width, self.height, |x, y| {
            image::Luma([if self.get(x, y) { 255 } else { 0 }])
        })
    }
}

/// One row of the 3×3 erosion: `out[x]` is 1 where the 3×3 block of
/// `above`, `here` and `below` centred on column x is all 1. The first and
/// last columns have a neighbour outside the image and are always 0.
/// `vertical` is scratch space of the row's length.
#[inline]
pub(super) fn erode_row(
    above: &[u8],
    here: &[u8],
    below: &[u8],
    vertical: &mut [u8],
    out: &mut [u8],
) {
    let w = out.len();
    for (((v, &a), &h), &b) in vertical.iter_mut().zip(above).zip(here).zip(below) {
        *v = a & h & b;
    }
    out[0] = 0;
    out[w - 1] = 0;
    if w > 2 {
        let (left, mid, right) = (&vertical[..w - 2], &vertical[1..w - 1], &vertical[2..w]);
        for (((o, &l), &m), &r) in out[1..w - 1].iter_mut().zip(left).zip(mid).zip(right) {
            *o = l & m & r;
        }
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
