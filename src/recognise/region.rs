//! Regions of the overview image and their shape features.

use crate::vision::holes::fill_padded;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

/// Shape features of one region: extents along and across its moment axis,
/// how much of that box it fills, and how much of it is holes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// Extent along the principal (moment) axis, pixels.
    pub length: f64,
    /// Extent across it, pixels.
    pub width: f64,
    /// Area with holes filled over length × width, in (0, 1].
    pub fill: f64,
    /// Share of the filled area that is holes, in [0, 1).
    pub holes: f64,
}

impl Shape {
    /// The features as an array, in the order of the fields.
    pub fn to_array(self) -> [f64; 4] {
        [self.length, self.width, self.fill, self.holes]
    }

    /// The features of `mask`'s foreground taken as one region; `None`
    /// when it is empty.
    pub fn of_mask(mask: &crate::vision::Mask) -> Option<Shape> {
        let pixels: Vec<u32> = mask
            .as_slice()
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0)
            .map(|(i, _)| i as u32)
            .collect();
        Region::new(pixels, mask.width(), mask.height()).map(|r| r.shape)
    }

    /// Area with holes filled, pixels: the extent box times the fill.
    pub fn filled_area(&self) -> f64 {
        self.length * self.width * self.fill
    }
}

/// One region: its pixels (row-major indices) and geometry.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Region {
    pub pixels: Vec<u32>,
    pub width: u32,
    /// Centre of the extent box, pixels.
    pub centre: Point2<f64>,
    /// Moment axis, radians in (−π/2, π/2].
    pub axis: f64,
    /// Anisotropy of the second moments, in [0, 1).
    pub anisotropy: f64,
    pub shape: Shape,
}

impl Region {
    /// The geometry of `pixels` (row-major indices into an image `width`
    /// wide); `None` when empty.
    pub fn new(mut pixels: Vec<u32>, width: u32, height: u32) -> Option<Region> {
        if pixels.is_empty() || width == 0 || height == 0 {
            return None;
        }
        pixels.sort_unstable();
        pixels.dedup();
        let w = width as usize;
        let xy = |i: u32| ((i as usize % w) as f64, (i as usize / w) as f64);
        let n = pixels.len() as f64;
        let (mut sx, mut sy) = (0.0, 0.0);
        for &i in &pixels {
            let (x, y) = xy(i);
            sx += x;
            sy += y;
        }
        let (mx, my) = (sx / n, sy / n);
        let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
        for &i in &pixels {
            let (x, y) = xy(i);
            a += (x - mx).powi(2);
            b += 2.0 * (x - mx) * (y - my);
            c += (y - my).powi(2);
        }
        let (a, b, c) = (a / n + 1.0 / 12.0, b / n, c / n + 1.0 / 12.0);
        let axis = 0.5 * b.atan2(a - c);
        let anisotropy = ((a - c).powi(2) + b * b).sqrt() / (a + c);
        let (u, v) = ((axis.cos(), axis.sin()), (-axis.sin(), axis.cos()));
        let (mut u0, mut u1, mut v0, mut v1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &i in &pixels {
            let (x, y) = xy(i);
            let (p, q) = (x * u.0 + y * u.1, x * v.0 + y * v.1);
            u0 = u0.min(p);
            u1 = u1.max(p);
            v0 = v0.min(q);
            v1 = v1.max(q);
        }
        let (length, breadth) = (u1 - u0 + 1.0, v1 - v0 + 1.0);
        let (pc, qc) = ((u0 + u1) / 2.0, (v0 + v1) / 2.0);
        let centre = Point2::new(pc * u.0 + qc * v.0, pc * u.1 + qc * v.1);
        let filled = filled_count(&pixels, width, height) as f64;
        Some(Region {
            shape: Shape {
                length,
                width: breadth,
                fill: (filled / (length * breadth)).min(1.0),
                holes: ((filled - n) / filled).max(0.0),
            },
            pixels,
            width,
            centre,
            axis,
            anisotropy,
        })
    }

    /// The region's pixels on the side of the line through `centre`
    /// (direction angle `angle`, offset `offset` pixels along its normal)
    /// given by `positive`.
    pub fn half(&self, angle: f64, offset: f64, positive: bool, height: u32) -> Option<Region> {
        let w = self.width as usize;
        let (nx, ny) = (-angle.sin(), angle.cos());
        let part: Vec<u32> = self
            .pixels
            .iter()
            .copied()
            .filter(|&i| {
                let (x, y) = ((i as usize % w) as f64, (i as usize / w) as f64);
                let s = (x - self.centre.x) * nx + (y - self.centre.y) * ny - offset;
                (s >= 0.0) == positive
            })
            .collect();
        Region::new(part, self.width, height)
    }

    /// The span (pixels) of the region's pixels within half a pixel of
    /// the line of [`half`](Self::half), end to end along it; 0 where
    /// none is. A hole the line passes through does not shorten it; the
    /// waist where two rounded ends touch does.
    pub fn span(&self, angle: f64, offset: f64) -> f64 {
        let w = self.width as usize;
        let (nx, ny) = (-angle.sin(), angle.cos());
        let (lo, hi) = self
            .pixels
            .iter()
            .filter_map(|&i| {
                let (x, y) = ((i as usize % w) as f64, (i as usize / w) as f64);
                let s = (x - self.centre.x) * nx + (y - self.centre.y) * ny - offset;
                (s.abs() <= 0.5).then_some(x * ny - y * nx)
            })
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
                (lo.min(t), hi.max(t))
            });
        if lo > hi { 0.0 } else { hi - lo + 1.0 }
    }

    /// The union of two regions of the same image.
    pub fn union(&self, other: &Region, height: u32) -> Option<Region> {
        let mut all = self.pixels.clone();
        all.extend_from_slice(&other.pixels);
        Region::new(all, self.width, height)
    }

    /// Whether a pixel of `self` lies within `limit` pixels of one of
    /// `other` (bounding boxes first, a cheap reject).
    pub fn gap_below(&self, other: &Region, limit: f64) -> bool {
        let w = self.width as usize;
        let bbox = |r: &Region| {
            r.pixels.iter().fold(
                (usize::MAX, 0usize, usize::MAX, 0usize),
                |(x0, x1, y0, y1), &i| {
                    let (x, y) = (i as usize % w, i as usize / w);
                    (x0.min(x), x1.max(x), y0.min(y), y1.max(y))
                },
            )
        };
        let (a, b) = (bbox(self), bbox(other));
        let dx = (b.0 as f64 - a.1 as f64)
            .max(a.0 as f64 - b.1 as f64)
            .max(0.0);
        let dy = (b.2 as f64 - a.3 as f64)
            .max(a.2 as f64 - b.3 as f64)
            .max(0.0);
        if dx.hypot(dy) > limit {
            return false;
        }
        let pts = |r: &Region| -> Vec<(f64, f64)> {
            r.pixels
                .iter()
                .map(|&i| ((i as usize % w) as f64, (i as usize / w) as f64))
                .collect()
        };
        let (pa, pb) = (pts(self), pts(other));
        let l2 = limit * limit;
        pa.iter().any(|p| {
            pb.iter()
                .any(|q| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2) <= l2)
        })
    }
}

/// Pixels of the region with its holes filled: background inside the
/// bounding box that no 4-connected background path reaches from the box's
/// rim counts as foreground.
fn filled_count(pixels: &[u32], width: u32, height: u32) -> usize {
    let w = width as usize;
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
    for &i in pixels {
        let (x, y) = (i as usize % w, i as usize / w);
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y.min(height as usize - 1));
    }
    let (bw, bh) = (x1 - x0 + 3, y1 - y0 + 3);
    // A box one pixel larger on every side, so the rim is background.
    let mut fg = vec![0u8; bw * bh];
    for &i in pixels {
        let (x, y) = (i as usize % w, i as usize / w);
        fg[(y - y0 + 1) * bw + (x - x0 + 1)] = 1;
    }
    fill_padded(&mut fg, bw);
    fg.iter().filter(|&&v| v != 0).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bar_with_a_hole_has_its_extents_fill_and_holes() {
        let (w, h) = (60u32, 40u32);
        let pixels: Vec<u32> = (0..w * h)
            .filter(|i| {
                let (x, y) = (i % w, i / w);
                (10..40).contains(&x)
                    && (15..25).contains(&y)
                    && !((20..24).contains(&x) && (18..22).contains(&y))
            })
            .collect();
        let r = Region::new(pixels, w, h).unwrap();
        assert!((r.shape.length - 30.0).abs() < 1e-9 && (r.shape.width - 10.0).abs() < 1e-9);
        assert!((r.shape.fill - 1.0).abs() < 1e-9);
        assert!((r.shape.holes - 16.0 / 300.0).abs() < 1e-9);
        assert!((r.centre.x - 24.5).abs() < 1e-9 && (r.centre.y - 19.5).abs() < 1e-9);
        // Across the bar through its hole: the whole breadth.
        assert!((r.span(std::f64::consts::FRAC_PI_2, -2.5) - 10.0).abs() < 1e-9);
        assert_eq!(r.span(std::f64::consts::FRAC_PI_2, 40.0), 0.0);
        let left = r.half(std::f64::consts::FRAC_PI_2, 0.0, true, h).unwrap();
        let right = r.half(std::f64::consts::FRAC_PI_2, 0.0, false, h).unwrap();
        assert_eq!(left.pixels.len() + right.pixels.len(), r.pixels.len());
        assert!(Region::new(Vec::new(), w, h).is_none());
    }
}
