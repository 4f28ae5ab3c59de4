//! Mean (box) filter, the smoothing step of the paper's §4.1.
//!
//! The paper compares median, mean and binomial filters against the
//! granular table of its cell and keeps the mean filter. Each output channel
//! value is the rounded mean of the (2r+1)×(2r+1) window around the pixel:
//!
//! ```text
//! out(x, y) = round( Σ_{|dx|≤r, |dy|≤r} in(x+dx, y+dy) / (2r+1)² )
//! ```
//!
//! Choices the paper leaves open, made here:
//! - **Borders replicate** the edge pixel (a window that leaves the image
//!   reads the nearest pixel inside it, OpenCV's `BORDER_REPLICATE`). The
//!   divisor stays (2r+1)², so an edge pixel is not brighter or darker than
//!   its neighbours, and any image size, even 1×1, is valid.
//! - **Rounding** is to the nearest integer. The divisor is odd, so a mean
//!   never lies exactly halfway and no tie rule is needed.
//!
//! ```
//! use eyeinhand::image::{Rgb, RgbImage};
//! use eyeinhand::vision::mean_filter;
//!
//! // One bright pixel spreads over its 3×3 neighbourhood: 90 / 9 = 10.
//! let mut image = RgbImage::new(5, 5);
//! image.put_pixel(2, 2, Rgb([90, 0, 0]));
//! let smooth = mean_filter(&image, 1)?;
//! assert_eq!(smooth.get_pixel(1, 1), &Rgb([10, 0, 0]));
//! assert_eq!(smooth.get_pixel(0, 0), &Rgb([0, 0, 0]));
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::VisionError;
use super::input::rgb_bytes;
use image::RgbImage;

/// The largest mean-filter radius: a window of 255×255 pixels, whose column
/// sums of 255 bytes still fit the 16-bit accumulators of the filter.
pub const MAX_MEAN_RADIUS: u32 = 127;

/// The mean filter of `image` over a (2·`radius`+1)² window (see the
/// [module docs](self) for borders and rounding). Radius 0 copies the image.
///
/// Errors: a zero-sized image, a buffer of the wrong length, or a radius
/// above [`MAX_MEAN_RADIUS`].
pub fn mean_filter(image: &RgbImage, radius: u32) -> Result<RgbImage, VisionError> {
    let src = rgb_bytes(image)?;
    let mut sums = BoxSums::new(src, image.width(), image.height(), radius)?;
    let divider = RoundingDivider::new(sums.window_len());
    let row_len = 3 * image.width() as usize;
    let mut out = vec![0u8; src.len()];
    if let Some(narrow) = divider.narrow() {
        let mut row_sums = vec![0u16; row_len];
        for out_row in out.chunks_exact_mut(row_len) {
            sums.next_row_narrow(&mut row_sums);
            for (o, &s) in out_row.iter_mut().zip(&row_sums) {
                *o = narrow.divide(s) as u8;
            }
        }
    } else {
        let mut row_sums = vec![0u32; row_len];
        for out_row in out.chunks_exact_mut(row_len) {
            sums.next_row(&mut row_sums);
            for (o, &s) in out_row.iter_mut().zip(&row_sums) {
                *o = divider.divide(s);
            }
        }
    }
    Ok(RgbImage::from_raw(image.width(), image.height(), out)
        .expect("the output buffer has the input's exact size"))
}

/// Checks a mean-filter radius.
pub(super) fn check_radius(radius: u32) -> Result<(), VisionError> {
    if radius > MAX_MEAN_RADIUS {
        return Err(VisionError::InvalidParameter {
            name: "radius",
            value: radius.to_string(),
            expected: "0..=127",
        });
    }
    Ok(())
}

/// Round-to-nearest division by a fixed odd window size `n`, as a multiply
/// and a shift.
///
/// With `N` the bit length of the largest dividend (255·n + n/2), `l =
/// ⌈log₂ n⌉`, `k = N + l` and `m = ⌈2ᵏ / n⌉`, Granlund and Montgomery
/// (PLDI 1994, theorem 4.2) prove `⌊s·m / 2ᵏ⌋ = ⌊s / n⌋` for every
/// `s < 2ᴺ`; adding `⌊n/2⌋` first turns the floor into rounding. A hardware
/// division per channel value would cost more than the rest of the filter.
#[derive(Debug, Clone, Copy)]
pub(super) struct RoundingDivider {
    half: u32,
    multiplier: u64,
    shift: u32,
}

impl RoundingDivider {
    /// The divider for window size `n` (≥ 1).
    pub(super) fn new(n: u32) -> Self {
        let n = n.max(1);
        let largest = 255 * n + n / 2;
        let bits = u32::BITS - largest.leading_zeros();
        let log = u32::BITS - (n - 1).leading_zeros();
        let shift = bits + log;
        let multiplier = (1u64 << shift).div_ceil(u64::from(n));
        Self {
            half: n / 2,
            multiplier,
            shift,
        }
    }

    /// `round(sum / n)` for a window sum of at most 255·n.
    #[inline(always)]
    pub(super) fn divide(&self, sum: u32) -> u8 {
        ((u64::from(sum + self.half) * self.multiplier) >> self.shift) as u8
    }

    /// The same division in 16-bit lanes, where the window allows it
    /// (windows up to 11×11): the multiplier fits 16 bits, the shift is at
    /// least 16 and every dividend fits 16 bits, so the product's high half
    /// (one SIMD instruction for eight lanes) does the work.
    pub(super) fn narrow(&self) -> Option<NarrowDivider> {
        let n = 2 * self.half + 1;
        let largest = 255 * n + self.half;
        if self.multiplier < 1 << 16 && self.shift >= 16 && largest < 1 << 16 {
            Some(NarrowDivider {
                half: self.half as u16,
                multiplier: self.multiplier as u16,
                extra_shift: self.shift - 16,
            })
        } else {
            None
        }
    }
}

/// [`RoundingDivider`] in 16-bit lanes, see [`RoundingDivider::narrow`].
#[derive(Debug, Clone, Copy)]
pub(super) struct NarrowDivider {
    half: u16,
    multiplier: u16,
    extra_shift: u32,
}

impl NarrowDivider {
    /// `round(sum / n)` for a window sum of at most 255·n.
    #[inline(always)]
    pub(super) fn divide(&self, sum: u16) -> u16 {
        // ⌊⌊x / 2¹⁶⌋ / 2ᵉ⌋ = ⌊x / 2¹⁶⁺ᵉ⌋.
        (((u32::from(sum + self.half) * u32::from(self.multiplier)) >> 16) as u16)
            >> self.extra_shift
    }

    /// The parts of the division, for SIMD kernels: `round(s / n)` is
    /// `mulhi(s + half, multiplier) >> extra_shift` in 16-bit lanes.
    pub(super) fn parts(&self) -> (u16, u16, u32) {
        (self.half, self.multiplier, self.extra_shift)
    }
}

/// Streams the (2r+1)² window sums of an interleaved RGB image, one row at a
/// time, top to bottom.
///
/// Vertical sums of each column are kept from row to row (one row enters,
/// one leaves: two byte reads per value whatever the radius); the
/// horizontal sum then runs over the padded column sums. Both loops run
/// over interleaved channel values, three apart for neighbouring pixels, so
/// they need no deinterleaving and vectorise.
pub(super) struct BoxSums<'a> {
    src: &'a [u8],
    row_len: usize,
    height: usize,
    radius: usize,
    /// Vertical sums with `radius` replicated pixels on each side.
    column: Vec<u16>,
    next: usize,
}

impl<'a> BoxSums<'a> {
    /// A stream over `src` (exactly 3·width·height bytes, checked by the
    /// caller) for a window of the given radius.
    pub(super) fn new(
        src: &'a [u8],
        width: u32,
        height: u32,
        radius: u32,
    ) -> Result<Self, VisionError> {
        check_radius(radius)?;
        let row_len = 3 * width as usize;
        let radius = radius as usize;
        Ok(Self {
            src,
            row_len,
            height: height as usize,
            radius,
            column: vec![0; row_len + 6 * radius],
            next: 0,
        })
    }

    /// Pixels in the window.
    pub(super) fn window_len(&self) -> u32 {
        let side = 2 * self.radius as u32 + 1;
        side * side
    }

    fn src_row(&self, y: isize) -> &'a [u8] {
        let y = y.clamp(0, self.height as isize - 1) as usize;
        &self.src[y * self.row_len..(y + 1) * self.row_len]
    }

    /// Writes the window sums of the next row into `out` (3·width values,
    /// interleaved like the image). Past the last row it repeats the last.
    pub(super) fn next_row(&mut self, out: &mut [u32]) {
        self.advance();
        let (r, len) = (self.radius, self.row_len);
        let out = &mut out[..len];
        for (o, &c) in out.iter_mut().zip(&self.column[..len]) {
            *o = u32::from(c);
        }
        for k in 1..=2 * r {
            for (o, &c) in out.iter_mut().zip(&self.column[3 * k..3 * k + len]) {
                *o += u32::from(c);
            }
        }
    }

    /// Like [`next_row`](Self::next_row) in 16-bit sums, for windows whose
    /// sums fit (255·(2r+1)² < 2¹⁶, radius ≤ 7; checked by the caller).
    pub(super) fn next_row_narrow(&mut self, out: &mut [u16]) {
        debug_assert!(255 * self.window_len() < 1 << 16);
        self.advance();
        let (r, len) = (self.radius, self.row_len);
        let out = &mut out[..len];
        out.copy_from_slice(&self.column[..len]);
        for k in 1..=2 * r {
            for (o, &c) in out.iter_mut().zip(&self.column[3 * k..3 * k + len]) {
                *o += c;
            }
        }
    }

    /// Moves the vertical sums to the next row and refreshes the padding.
    fn advance(&mut self) {
        let (r, len) = (self.radius, self.row_len);
        let y = self.next.min(self.height - 1) as isize;
        let interior = 3 * r..3 * r + len;
        if self.next == 0 {
            self.column[interior.clone()].fill(0);
            for dy in -(r as isize)..=r as isize {
                let row = self.src_row(dy);
                for (c, &v) in self.column[interior.clone()].iter_mut().zip(row) {
                    *c += u16::from(v);
                }
            }
        } else if self.next < self.height {
            let entering = self.src_row(y + r as isize);
            let leaving = self.src_row(y - 1 - r as isize);
            for ((c, &a), &s) in self.column[interior.clone()]
                .iter_mut()
                .zip(entering)
                .zip(leaving)
            {
                // The leaving value is part of the sum, so this never wraps.
                *c = *c + u16::from(a) - u16::from(s);
            }
        }
        self.next += 1;
        for k in 0..r {
            self.column.copy_within(3 * r..3 * r + 3, 3 * k);
            let last = 3 * r + len - 3;
            self.column.copy_within(last..last + 3, 3 * r + len + 3 * k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn divider_rounds_every_window_sum_exactly() {
        for radius in 0..=12u32 {
            let n = (2 * radius + 1).pow(2);
            let divider = RoundingDivider::new(n);
            for sum in 0..=255 * n {
                let expected = ((f64::from(sum) / f64::from(n)).round()) as u8;
                assert_eq!(divider.divide(sum), expected, "n = {n}, sum = {sum}");
            }
        }
    }

    #[test]
    fn narrow_divider_equals_the_wide_one_wherever_it_exists() {
        for radius in 0..=MAX_MEAN_RADIUS {
            let n = (2 * radius + 1).pow(2);
            let wide = RoundingDivider::new(n);
            let Some(narrow) = wide.narrow() else {
                assert_ne!(radius, 1, "the default 3×3 window must have the fast path");
                continue;
            };
            for sum in 0..=255 * n {
                assert_eq!(
                    narrow.divide(sum as u16),
                    u16::from(wide.divide(sum)),
                    "n = {n}"
                );
            }
        }
    }

    #[test]
    fn divider_is_exact_at_the_largest_radius() {
        let n = (2 * MAX_MEAN_RADIUS + 1).pow(2);
        let divider = RoundingDivider::new(n);
        for sum in (0..=255 * n).step_by(7).chain([255 * n]) {
            assert_eq!(u32::from(divider.divide(sum)), (sum + n / 2) / n);
        }
    }

    #[test]
    fn radius_above_the_limit_is_a_typed_error() {
        let image = RgbImage::new(3, 3);
        assert!(matches!(
            mean_filter(&image, MAX_MEAN_RADIUS + 1),
            Err(VisionError::InvalidParameter { name: "radius", .. })
        ));
    }

    #[test]
    fn constant_image_stays_constant_at_the_borders() {
        let image = RgbImage::from_pixel(4, 3, image::Rgb([7, 100, 255]));
        for radius in 0..5 {
            assert_eq!(mean_filter(&image, radius).unwrap(), image);
        }
    }
}
