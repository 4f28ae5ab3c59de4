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
//! A mask holds at most [`MAX_MASK_PIXELS`] pixels; the constructors and
//! deserialisation check that (and every other invariant: non-zero sizes,
//! a buffer of `width × height` bytes, each 0 or 1) before allocating.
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

/// The most pixels a [`Mask`] may have: 2²⁶ (a 8192 × 8192 image, 64 MiB
/// at one byte a pixel).
///
/// It bounds what a mask's constructors, [`Mask::crop_centred`] and a
/// deserialised mask may allocate, and keeps every pixel index
/// `y · width + x` well inside `u32`. A hand camera's images are far
/// smaller (the paper's are 192 × 144).
pub const MAX_MASK_PIXELS: u64 = 1 << 26;

/// A binary image (silhouette): row-major, one byte a pixel, each 0 or 1.
///
/// One byte a pixel rather than packed bits: the front end writes and the
/// eigenspace reads whole rows, and bytes keep both loops branch-free.
///
/// Deserialisation checks the same invariants as [`Mask::from_vec`] and
/// also that every byte is 0 or 1, so a loaded mask is as sound as a built
/// one.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "MaskData")]
pub struct Mask {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

/// The serialised form, validated into a [`Mask`] on load.
#[derive(Deserialize)]
struct MaskData {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl TryFrom<MaskData> for Mask {
    type Error = VisionError;

    fn try_from(d: MaskData) -> Result<Self, VisionError> {
        let expected = check_size(d.width, d.height)?;
        if d.data.len() != expected {
            return Err(VisionError::BufferSize {
                width: d.width,
                height: d.height,
                expected,
                actual: d.data.len(),
            });
        }
        if let Some(position) = d.data.iter().position(|&v| v > 1) {
            return Err(VisionError::NotBinary {
                position,
                value: d.data[position],
            });
        }
        Ok(Self {
            width: d.width,
            height: d.height,
            data: d.data,
        })
    }
}

/// The pixel count of a `width`×`height` mask, checked against zero sizes
/// and [`MAX_MASK_PIXELS`] before anything is allocated.
pub(super) fn check_size(width: u32, height: u32) -> Result<usize, VisionError> {
    if width == 0 || height == 0 {
        return Err(VisionError::EmptyImage { width, height });
    }
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_MASK_PIXELS {
        return Err(VisionError::TooLarge {
            width,
            height,
            max_pixels: MAX_MASK_PIXELS,
        });
    }
    // Below 2²⁶, so it fits any usize of 32 bits or more.
    Ok(pixels as usize)
}

impl Mask {
    /// An all-background mask. Zero width or height is an error, and so
    /// is a mask of more than [`MAX_MASK_PIXELS`] pixels.
    pub fn new(width: u32, height: u32) -> Result<Self, VisionError> {
        let pixels = check_size(width, height)?;
        Ok(Self {
            width,
            height,
            data: vec![0; pixels],
        })
    }

    /// A mask from row-major bytes, where any non-zero byte is foreground.
    /// The sizes are checked as in [`Mask::new`].
    pub fn from_vec(width: u32, height: u32, mut data: Vec<u8>) -> Result<Self, VisionError> {
        let expected = check_size(width, height)?;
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

    /// The pixels to write, for this module's siblings: every byte they
    /// write must be 0 or 1.
    pub(super) fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Number of foreground pixels.
    pub fn count(&self) -> usize {
        self.data.iter().map(|&v| v as usize).sum()
    }

    /// Whether a foreground pixel lies within `margin` pixels of the
    /// image's edge: on its `margin + 1` outermost rows or columns (margin
    /// 0: on the edge itself). A front end's silhouette says its part is
    /// cut by the border at [`PreprocessorConfig::border_margin`](super::PreprocessorConfig::border_margin).
    pub fn touches_border(&self, margin: u32) -> bool {
        let (w, h) = (self.width as usize, self.height as usize);
        let m = margin as usize + 1;
        if w <= 2 * m || h <= 2 * m {
            return self.count() > 0;
        }
        self.data.chunks_exact(w).enumerate().any(|(y, row)| {
            if y < m || y >= h - m {
                row.iter().any(|&v| v != 0)
            } else {
                row[..m].iter().chain(&row[w - m..]).any(|&v| v != 0)
            }
        })
    }

    /// A `width`×`height` window whose centre pixel lies at the pixel nearest
    /// to (`cx`, `cy`) in this mask; pixels outside this mask are background.
    ///
    /// This is the crop of the paper's Fig. 9: the eigenspace codes a
    /// silhouette centred on its centroid, so that it sees rotation only.
    pub fn crop_centred(
        &self,
        cx: f64,
        cy: f64,
        width: u32,
        height: u32,
    ) -> Result<Mask, VisionError> {
        let mut out = Mask::new(width, height)?;
        // A centre more than 2³³ pixels away from the mask crops nothing
        // whatever its distance (both sizes are below 2³²), so clamping it
        // there keeps the index arithmetic below far from overflow.
        // Non-finite centres likewise give an all-background crop.
        const FAR: f64 = (1u64 << 33) as f64;
        let (cx, cy) = if cx.is_finite() && cy.is_finite() {
            (
                cx.clamp(-FAR, FAR).round() as i64,
                cy.clamp(-FAR, FAR).round() as i64,
            )
        } else {
            (-(1i64 << 33), -(1i64 << 33))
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

    /// The 8-connected component nearest to the image point (`x`, `y`)
    /// (pixel units, pixel centres at integers): the one containing it, or
    /// else the one with the nearest pixel; of equally near components the
    /// larger. An empty mask stays empty; a non-finite point gives the
    /// [`largest_component`](Self::largest_component).
    pub fn nearest_component(&self, x: f64, y: f64) -> Mask {
        if !(x.is_finite() && y.is_finite()) {
            return self.largest_component();
        }
        components::nearest(self, x, y)
    }

    /// Every 8-connected component as a mask of its own, in the row-major
    /// order of their first pixels.
    pub fn components(&self) -> Vec<Mask> {
        components::all(self)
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
        let crop = mask.crop_centred(2.2, 5.8, 5, 5).unwrap();
        assert!(crop.get(2, 2));
        assert_eq!(crop.count(), 1);
    }

    #[test]
    fn the_border_margin_counts_rings_from_the_edge() {
        // One pixel on the third ring (two pixels in from the left edge).
        let mask = Mask::from_fn(12, 10, |x, y| (x, y) == (2, 5)).unwrap();
        assert!(!mask.touches_border(0));
        assert!(!mask.touches_border(1));
        assert!(mask.touches_border(2));
        let right = Mask::from_fn(12, 10, |x, y| (x, y) == (10, 5)).unwrap();
        assert!(!right.touches_border(0) && right.touches_border(1));
        let bottom = Mask::from_fn(12, 10, |x, y| (x, y) == (6, 9)).unwrap();
        assert!(bottom.touches_border(0));
        // A margin wider than half the mask: any foreground pixel.
        assert!(
            Mask::from_fn(4, 4, |x, y| (x, y) == (2, 2))
                .unwrap()
                .touches_border(5)
        );
        assert!(!Mask::new(4, 4).unwrap().touches_border(5));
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
