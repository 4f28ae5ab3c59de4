//! The orientation of a silhouette's edges: a second reading of a part's
//! turn, independent of the appearance-based code (§5) and blind to the
//! appearance changes that bias it.
//!
//! Along a straight edge the gradient of the silhouette's anti-aliased
//! [`Coverage`] points along the edge's normal, at an angle φ. A part with
//! straight edges at multiples of 360°/n (a cube's square: n = 4, a nut's
//! hexagon: n = 6, a slat's long sides: n = 2) gives every edge pixel the
//! same n φ modulo 360°, so the n-fold edge moment
//!
//! &nbsp;&nbsp;M<sub>n</sub> = Σ |∇c| e<sup>i n φ</sup>
//!
//! (over every pixel, c the coverage) turns by n δ when the part's image
//! turns by δ. What leaves its phase alone:
//! - **a blur** rounds the corners symmetrically about each corner's
//!   bisector, so their contributions lower |M<sub>n</sub>| but not its
//!   phase, and leaves a straight edge's direction as it was;
//! - **a change of light or contrast** moves an edge in or out parallel to
//!   itself and weights the edges differently, and every edge's term has
//!   the same phase, whatever its weight;
//! - **a stain** inside a face is not in the coverage's outline at all.
//!
//! The servo's appearance code reads the crop's whole pattern, so a blur
//! or a stain that changes the pattern unevenly reads as a turn of a few
//! tenths of a degree ([`ParallaxCheck`](crate::servo::ParallaxCheck)
//! compares the two readings). Only even n are read, so that the sign of
//! the gradient (a part darker or brighter than the table) does not matter.
//!
//! ```
//! use eyeinhand::image::{Rgb, RgbImage};
//! use eyeinhand::vision::{EdgeMoments, Preprocessor, Threshold, subpixel_coverage};
//!
//! // A red square, 40 px a side, turned by `turn` radians, anti-aliased by
//! // 4 × 4 samples a pixel, on a grey table.
//! let square = |turn: f64| {
//!     RgbImage::from_fn(100, 100, |x, y| {
//!         let mut inside = 0u32;
//!         for s in 0..16 {
//!             let (u, v) = (
//!                 f64::from(x) + (f64::from(s % 4) + 0.5) / 4.0 - 50.0,
//!                 f64::from(y) + (f64::from(s / 4) + 0.5) / 4.0 - 50.0,
//!             );
//!             let (c, s) = (turn.cos(), turn.sin());
//!             let (a, b) = (c * u + s * v, -s * u + c * v);
//!             inside += u32::from(a.abs() < 20.0 && b.abs() < 20.0);
//!         }
//!         let mix = |part: u32, table: u32| ((part * inside + table * (16 - inside)) / 16) as u8;
//!         Rgb([mix(200, 120), mix(40, 120), mix(40, 120)])
//!     })
//! };
//! let front = Preprocessor::default();
//! let moments = |image: &RgbImage| -> Result<EdgeMoments, eyeinhand::vision::VisionError> {
//!     let mask = front.silhouette(image)?;
//!     let c = subpixel_coverage(image, &mask, 1, &Threshold::Otsu { min: 30 })?;
//!     Ok(EdgeMoments::of(&c))
//! };
//! // Turned 20°, then 21°. The pixel grid bends the gradients of edges
//! // towards its axes, so the reading's slope depends on where the edges
//! // lie (here 1° reads about 1.3°; from 0° about 0.55°): a check fits
//! // the slope over its own teaching views.
//! let reference = moments(&square(20f64.to_radians()))?;
//! // Fold index 1 is n = 4: the square's edges.
//! assert!(reference.strength(1) > 0.3, "{}", reference.strength(1));
//! let turned = moments(&square(21f64.to_radians()))?;
//! let read = turned.turn_from(&reference, 1).expect("a square has 4-fold edges");
//! assert!((0.5..1.5).contains(&read.to_degrees().abs()), "{}", read.to_degrees());
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::Coverage;
use serde::{Deserialize, Serialize};

/// The folds n whose edge moments are read: 2, 4 and 6.
pub const FOLDS: [u32; 3] = [2, 4, 6];

/// The n-fold edge moments of a [`Coverage`] for each n of [`FOLDS`]; see
/// the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EdgeMoments {
    /// Σ |∇c| over the coverage, pixels.
    pub weight: f64,
    /// M<sub>n</sub> for each n of [`FOLDS`], as (real, imaginary).
    pub moments: [[f64; 2]; 3],
}

impl EdgeMoments {
    /// The moments of `coverage`'s outer outline: its gradient by central
    /// differences at every pixel of its window (0 outside it) that is, or
    /// has a 4-neighbour, not fully covered and joined to the window's
    /// rim by such pixels. The rims of holes (a slat's, a nut's, or a stain
    /// darker than the threshold inside a face) are left out: a stain's
    /// rim is no edge of the part. An empty coverage has weight 0 and no
    /// moment.
    pub fn of(coverage: &Coverage) -> EdgeMoments {
        let (x0, y0, w, h) = coverage.window();
        let mut out = EdgeMoments {
            weight: 0.0,
            moments: [[0.0; 2]; 3],
        };
        let outside = outside(coverage);
        let near_outside = |u: usize, v: usize| {
            let at = |u: usize, v: usize| u < w && v < h && outside[v * w + u];
            at(u, v)
                || at(u + 1, v)
                || at(u, v + 1)
                || u.checked_sub(1).is_some_and(|u| at(u, v))
                || v.checked_sub(1).is_some_and(|v| at(u, v))
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        for (v, y) in (y0..y0 + h as i64).enumerate() {
            for (u, x) in (x0..x0 + w as i64).enumerate() {
                if !near_outside(u, v) {
                    continue;
                }
                let gx = 0.5 * f64::from(coverage.at(x + 1, y) - coverage.at(x - 1, y));
                let gy = 0.5 * f64::from(coverage.at(x, y + 1) - coverage.at(x, y - 1));
                let r = gx.hypot(gy);
                if r <= 1e-9 {
                    continue;
                }
                out.weight += r;
                // (u, v) = e^{iφ}; its powers by complex products.
                let (u, v) = (gx / r, gy / r);
                let (mut pr, mut pi) = (1.0f64, 0.0f64);
                let mut n = 0;
                for (m, &fold) in out.moments.iter_mut().zip(&FOLDS) {
                    while n < fold {
                        (pr, pi) = (pr * u - pi * v, pr * v + pi * u);
                        n += 1;
                    }
                    m[0] += r * pr;
                    m[1] += r * pi;
                }
            }
        }
        out
    }

    /// |M<sub>n</sub>| / Σ |∇c| for the fold of index `fold` in [`FOLDS`]:
    /// 1 for edges all at multiples of 360°/n, near 0 for a disc; 0 for
    /// an empty coverage or a fold index beyond [`FOLDS`].
    pub fn strength(&self, fold: usize) -> f64 {
        match self.moments.get(fold) {
            Some(m) if self.weight > 0.0 => m[0].hypot(m[1]) / self.weight,
            _ => 0.0,
        }
    }

    /// The turn, radians, of these edges from `reference`'s for the fold
    /// of index `fold`: arg(M<sub>n</sub> · conj(M<sub>n, ref</sub>)) / n,
    /// in (−180°/n, 180°/n]. `None` where either moment is 0 or the index
    /// is beyond [`FOLDS`].
    pub fn turn_from(&self, reference: &EdgeMoments, fold: usize) -> Option<f64> {
        let (a, b, n) = (
            self.moments.get(fold)?,
            reference.moments.get(fold)?,
            FOLDS[fold],
        );
        let (re, im) = (a[0] * b[0] + a[1] * b[1], a[1] * b[0] - a[0] * b[1]);
        (re.hypot(im) > 0.0 && re.is_finite() && im.is_finite())
            .then(|| im.atan2(re) / f64::from(n))
    }
}

/// For each pixel of `coverage`'s window, row by row: whether it is not
/// fully covered and joined, 4-connected through such pixels, to the
/// window's rim (where the table is).
fn outside(coverage: &Coverage) -> Vec<bool> {
    let (x0, y0, w, h) = coverage.window();
    let open = |u: usize, v: usize| coverage.at((x0 + u) as i64, (y0 + v) as i64) < 1.0;
    let mut seen = vec![false; w * h];
    let mut stack = Vec::new();
    for v in 0..h {
        for u in 0..w {
            if (u == 0 || v == 0 || u + 1 == w || v + 1 == h) && open(u, v) {
                seen[v * w + u] = true;
                stack.push((u, v));
            }
        }
    }
    while let Some((u, v)) = stack.pop() {
        let next = [
            u.checked_sub(1).map(|u| (u, v)),
            (u + 1 < w).then_some((u + 1, v)),
            v.checked_sub(1).map(|v| (u, v)),
            (v + 1 < h).then_some((u, v + 1)),
        ];
        for (a, b) in next.into_iter().flatten() {
            if !seen[b * w + a] && open(a, b) {
                seen[b * w + a] = true;
                stack.push((a, b));
            }
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::{Mask, Threshold, subpixel_coverage};
    use image::{Rgb, RgbImage};

    #[test]
    fn an_empty_or_degenerate_coverage_reads_no_turn() {
        let image = RgbImage::from_pixel(1, 1, Rgb([100, 100, 100]));
        let mask = Mask::new(1, 1).unwrap();
        let c = subpixel_coverage(&image, &mask, 1, &Threshold::Otsu { min: 30 }).unwrap();
        let m = EdgeMoments::of(&c);
        assert_eq!(m.weight, 0.0);
        assert_eq!(m.strength(0), 0.0);
        assert_eq!(m.strength(7), 0.0);
        assert_eq!(m.turn_from(&m, 1), None);
        assert_eq!(m.turn_from(&m, 9), None);
    }
}
