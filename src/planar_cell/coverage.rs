//! Exact pixel coverage of a polygon with holes: the share of each pixel's
//! square that the region covers, for the anti-aliased edges of the
//! [`super::PlanarCell`]'s images.
//!
//! A signed-area accumulation rasteriser (as font rasterisers draw
//! glyphs): each edge adds, row by row, the area of every pixel that lies
//! to its right, signed by its direction, as differences along the row;
//! a running sum over each row then gives the winding number integrated
//! over each pixel. With the outline counter-clockwise and the holes
//! clockwise (on screen, image y down) the winding is 1 on the part and 0
//! elsewhere, so the sum is the covered area itself, exact to rounding.
//! The cost is one pass over the image plus the pixels the edges cross.

use nalgebra::Point2;

/// The coverage of every pixel of a `width` × `height` image by the
/// region inside `contours`, row-major, in [0, 1]. The contours are closed
/// polygons in pixel coordinates (the centre of pixel column i at x = i);
/// the region is where their winding numbers sum to ±1, so the outline
/// and its holes must run in opposite senses and must not cross.
pub(super) fn coverage(contours: &[Vec<Point2<f64>>], width: u32, height: u32) -> Vec<f32> {
    let (w, h) = (width as usize, height as usize);
    // Two columns more: an edge right of the last pixel still writes its
    // differences there.
    let stride = w + 2;
    let mut acc = vec![0.0f64; stride * h];
    for contour in contours {
        for (i, a) in contour.iter().enumerate() {
            let b = contour[(i + 1) % contour.len()];
            // Pixel i covers [i − 0.5, i + 0.5): shift to cells [i, i + 1).
            let (a, b) = (
                Point2::new(a.x + 0.5, a.y + 0.5),
                Point2::new(b.x + 0.5, b.y + 0.5),
            );
            clipped_edge(&mut acc, stride, w, h, a, b);
        }
    }
    let mut out = vec![0.0f32; w * h];
    for (row, line) in acc.chunks_exact(stride).zip(out.chunks_exact_mut(w)) {
        let mut sum = 0.0;
        for (d, o) in row[..w].iter().zip(line) {
            sum += d;
            *o = sum.abs().min(1.0) as f32;
        }
    }
    out
}

/// Adds edge a → b, split at x = 0 and x = `w`: a piece left of the image
/// covers every pixel of its rows as a vertical edge at x = 0 would, and
/// a piece right of it covers none.
fn clipped_edge(
    acc: &mut [f64],
    stride: usize,
    w: usize,
    h: usize,
    a: Point2<f64>,
    b: Point2<f64>,
) {
    let right = w as f64;
    let mut cuts = [0.0, 1.0, 1.0, 1.0];
    let mut n = 1;
    for edge in [0.0, right] {
        let t = (edge - a.x) / (b.x - a.x);
        if t > 0.0 && t < 1.0 {
            cuts[n] = t;
            n += 1;
        }
    }
    cuts[n] = 1.0;
    cuts[..=n].sort_by(f64::total_cmp);
    let at = |t: f64| Point2::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
    for k in 0..n {
        let (p, q) = (at(cuts[k]), at(cuts[k + 1]));
        let mid = 0.5 * (p.x + q.x);
        if mid >= right {
            continue;
        }
        let (p, q) = if mid <= 0.0 {
            (Point2::new(0.0, p.y), Point2::new(0.0, q.y))
        } else {
            (
                Point2::new(p.x.clamp(0.0, right), p.y),
                Point2::new(q.x.clamp(0.0, right), q.y),
            )
        };
        edge(acc, stride, h, p, q);
    }
}

/// ∫ from −∞ to z of clamp(t, 0, 1) dt.
fn ramp(z: f64) -> f64 {
    if z <= 0.0 {
        0.0
    } else if z < 1.0 {
        0.5 * z * z
    } else {
        z - 0.5
    }
}

/// Adds edge p → q, with 0 ≤ x ≤ width for both ends.
fn edge(acc: &mut [f64], stride: usize, h: usize, p: Point2<f64>, q: Point2<f64>) {
    if p.y == q.y {
        return;
    }
    let (dir, p, q) = if p.y < q.y { (1.0, p, q) } else { (-1.0, q, p) };
    let dxdy = (q.x - p.x) / (q.y - p.y);
    let first = p.y.floor().max(0.0);
    let last = q.y.ceil().min(h as f64);
    let mut row = first;
    while row < last {
        let (top, bottom) = (p.y.max(row), q.y.min(row + 1.0));
        let dy = bottom - top;
        if dy > 0.0 {
            let xa = p.x + (top - p.y) * dxdy;
            let xb = p.x + (bottom - p.y) * dxdy;
            let (lo, hi) = if xa < xb { (xa, xb) } else { (xb, xa) };
            let line = &mut acc[row as usize * stride..][..stride];
            // covered(i): the part of cell i's row strip right of the edge.
            let covered = |i: f64| {
                let c = i + 1.0;
                if hi - lo < 1e-12 {
                    dy * (c - 0.5 * (lo + hi)).clamp(0.0, 1.0)
                } else {
                    dy * (ramp(c - lo) - ramp(c - hi)) / (hi - lo)
                }
            };
            let start = lo.floor();
            let mut before = 0.0;
            let mut i = start;
            while i <= hi.floor() + 1.0 && (i as usize) < stride {
                let now = covered(i);
                line[i as usize] += dir * (now - before);
                before = now;
                i += 1.0;
            }
        }
        row += 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Signed area of a closed polygon (shoelace).
    fn area(poly: &[Point2<f64>]) -> f64 {
        let n = poly.len();
        0.5 * (0..n)
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                a.x * b.y - b.x * a.y
            })
            .sum::<f64>()
    }

    /// `poly` clipped to the half plane where `inside` holds (one
    /// Sutherland–Hodgman stage); `cross` gives the crossing of an edge.
    fn clip(
        poly: &[Point2<f64>],
        inside: impl Fn(&Point2<f64>) -> bool,
        cross: impl Fn(&Point2<f64>, &Point2<f64>) -> Point2<f64>,
    ) -> Vec<Point2<f64>> {
        let mut out = Vec::new();
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            match (inside(&a), inside(&b)) {
                (true, true) => out.push(b),
                (true, false) => out.push(cross(&a, &b)),
                (false, true) => {
                    out.push(cross(&a, &b));
                    out.push(b);
                }
                (false, false) => {}
            }
        }
        out
    }

    /// The naive reference: each contour clipped to each pixel's square,
    /// its signed area summed.
    fn reference(contours: &[Vec<Point2<f64>>], w: u32, h: u32) -> Vec<f64> {
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let (x0, x1) = (f64::from(x) - 0.5, f64::from(x) + 0.5);
                let (y0, y1) = (f64::from(y) - 0.5, f64::from(y) + 0.5);
                let at_x = |x: f64| {
                    move |a: &Point2<f64>, b: &Point2<f64>| {
                        let t = (x - a.x) / (b.x - a.x);
                        Point2::new(x, a.y + t * (b.y - a.y))
                    }
                };
                let at_y = |y: f64| {
                    move |a: &Point2<f64>, b: &Point2<f64>| {
                        let t = (y - a.y) / (b.y - a.y);
                        Point2::new(a.x + t * (b.x - a.x), y)
                    }
                };
                let total: f64 = contours
                    .iter()
                    .map(|c| {
                        let c = clip(c, |p| p.x >= x0, at_x(x0));
                        let c = clip(&c, |p| p.x <= x1, at_x(x1));
                        let c = clip(&c, |p| p.y >= y0, at_y(y0));
                        let c = clip(&c, |p| p.y <= y1, at_y(y1));
                        if c.len() < 3 { 0.0 } else { area(&c) }
                    })
                    .sum();
                out.push(total.abs());
            }
        }
        out
    }

    /// A star-shaped polygon about `c`: one vertex per radius, at evenly
    /// turned angles starting at `phase`, counter-clockwise on screen when
    /// `outer`.
    fn star(c: Point2<f64>, radii: &[f64], phase: f64, outer: bool) -> Vec<Point2<f64>> {
        let n = radii.len() as f64;
        let mut p: Vec<_> = radii
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let a = phase + std::f64::consts::TAU * i as f64 / n;
                Point2::new(c.x + r * a.cos(), c.y + r * a.sin())
            })
            .collect();
        if !outer {
            p.reverse();
        }
        p
    }

    #[test]
    fn a_square_on_pixel_corners_covers_whole_pixels() {
        let sq = vec![
            Point2::new(1.5, 1.5),
            Point2::new(4.5, 1.5),
            Point2::new(4.5, 3.5),
            Point2::new(1.5, 3.5),
        ];
        let c = coverage(&[sq], 7, 6);
        for y in 0..6 {
            for x in 0..7 {
                let inside = (2..=4).contains(&x) && (2..=3).contains(&y);
                assert_eq!(c[y * 7 + x], if inside { 1.0 } else { 0.0 }, "({x}, {y})");
            }
        }
    }

    proptest! {
        #[test]
        fn coverage_equals_the_clipped_area_of_every_pixel(
            radii in proptest::collection::vec(4.0f64..11.0, 3..14),
            hole in proptest::collection::vec(0.5f64..3.0, 3..9),
            cx in -6.0f64..30.0,
            cy in -6.0f64..24.0,
            phase in 0.0f64..7.0,
            with_hole: bool,
        ) {
            let c = Point2::new(cx, cy);
            let mut contours = vec![star(c, &radii, phase, true)];
            if with_hole {
                contours.push(star(c, &hole, -phase, false));
            }
            let (w, h) = (24, 18);
            let fast = coverage(&contours, w, h);
            let slow = reference(&contours, w, h);
            for (i, (f, s)) in fast.iter().zip(&slow).enumerate() {
                prop_assert!((f64::from(*f) - s).abs() < 1e-5, "pixel {i}: {f} vs {s}");
            }
        }
    }
}
