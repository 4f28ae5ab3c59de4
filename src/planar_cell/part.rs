use super::PlanarCellError;
use nalgebra::Point2;
use std::f64::consts::TAU;

/// Most vertices of all of a part's contours together.
pub const MAX_VERTICES: usize = 4096;

/// The largest distance of a vertex from the part frame's origin, metres.
pub const MAX_EXTENT: f64 = 1.0;

/// Vertices of the polygon that stands for a round hole.
const HOLE_VERTICES: usize = 24;

/// The default colour of a part: a saturated red.
const RED: [u8; 3] = [200, 40, 30];

/// A flat coloured part of the planar cell: a simple polygon with
/// optional polygonal holes, in its own frame (metres; the goal lies above
/// the frame's origin), of one colour, with the order of its rotational
/// symmetry (which the truth's angle error is reduced by).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarPart {
    outline: Vec<Point2<f64>>,
    holes: Vec<Vec<Point2<f64>>>,
    colour: [u8; 3],
    symmetry: u32,
}

fn invalid(name: &'static str, value: f64, expected: &'static str) -> PlanarCellError {
    PlanarCellError::InvalidConfig {
        name,
        value,
        expected,
    }
}

/// Twice the signed area (shoelace).
fn doubled_area(contour: &[Point2<f64>]) -> f64 {
    (0..contour.len())
        .map(|i| {
            let (a, b) = (contour[i], contour[(i + 1) % contour.len()]);
            a.x * b.y - b.x * a.y
        })
        .sum()
}

/// Whether `p` lies inside `contour` (even-odd rule).
fn inside(p: &Point2<f64>, contour: &[Point2<f64>]) -> bool {
    let mut odd = false;
    for i in 0..contour.len() {
        let (a, b) = (contour[i], contour[(i + 1) % contour.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            odd = !odd;
        }
    }
    odd
}

/// The sign of the turn a → b → c.
fn orient(a: &Point2<f64>, b: &Point2<f64>, c: &Point2<f64>) -> f64 {
    ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)).signum()
}

/// Whether segments ab and cd meet (touching included).
fn meet(a: &Point2<f64>, b: &Point2<f64>, c: &Point2<f64>, d: &Point2<f64>) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    let within = |p: &Point2<f64>, q: &Point2<f64>, r: &Point2<f64>| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    (o1 != o2 && o3 != o4)
        || (o1 == 0.0 && within(a, b, c))
        || (o2 == 0.0 && within(a, b, d))
        || (o3 == 0.0 && within(c, d, a))
        || (o4 == 0.0 && within(c, d, b))
}

/// A regular polygon of `n` vertices standing for a circle.
fn circle(cx: f64, cy: f64, r: f64, n: usize) -> Vec<Point2<f64>> {
    (0..n)
        .map(|k| {
            let a = TAU * k as f64 / n as f64;
            Point2::new(cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

impl PlanarPart {
    /// A part of outline `outline` with holes `holes` (each a closed
    /// polygon, at least three vertices, in either sense), colour `colour`
    /// and an n-fold rotational symmetry `symmetry` (1: none).
    ///
    /// Errors ([`PlanarCellError::InvalidConfig`]): a contour of fewer
    /// than three vertices or of no area, more than [`MAX_VERTICES`] in
    /// all, a vertex not finite or farther than [`MAX_EXTENT`] from the
    /// origin, contours that cross or touch (themselves or each other), a
    /// hole outside the outline or inside another hole, a symmetry order
    /// outside [1, 64].
    pub fn new(
        outline: Vec<Point2<f64>>,
        holes: Vec<Vec<Point2<f64>>>,
        colour: [u8; 3],
        symmetry: u32,
    ) -> Result<Self, PlanarCellError> {
        if !(1..=64).contains(&symmetry) {
            return Err(invalid("symmetry", f64::from(symmetry), "in [1, 64]"));
        }
        let contours: Vec<&Vec<Point2<f64>>> = std::iter::once(&outline).chain(&holes).collect();
        let total: usize = contours.iter().map(|c| c.len()).sum();
        if total > MAX_VERTICES {
            return Err(invalid("vertices", total as f64, "at most MAX_VERTICES"));
        }
        for c in &contours {
            if c.len() < 3 {
                return Err(invalid("contour vertices", c.len() as f64, "at least 3"));
            }
            for p in c.iter() {
                let r = p.coords.norm();
                if !(r.is_finite() && r <= MAX_EXTENT) {
                    return Err(invalid(
                        "vertex distance",
                        r,
                        "finite and at most MAX_EXTENT",
                    ));
                }
            }
            let area = doubled_area(c).abs() / 2.0;
            if !(area.is_finite() && area > 1e-12) {
                return Err(invalid("contour area", area, "> 1e-12 m²"));
            }
        }
        // Every edge against every later edge but its neighbours.
        let edges: Vec<(usize, usize, Point2<f64>, Point2<f64>)> = contours
            .iter()
            .enumerate()
            .flat_map(|(k, c)| (0..c.len()).map(move |i| (k, i, c[i], c[(i + 1) % c.len()])))
            .collect();
        for (n, &(k, i, a, b)) in edges.iter().enumerate() {
            for &(l, j, c, d) in &edges[n + 1..] {
                let len = contours[k].len();
                let adjacent = k == l && (j == (i + 1) % len || i == (j + 1) % len);
                if !adjacent && meet(&a, &b, &c, &d) {
                    return Err(invalid(
                        "contours",
                        k as f64,
                        "edges that never cross or touch",
                    ));
                }
            }
        }
        for (k, hole) in holes.iter().enumerate() {
            if !inside(&hole[0], &outline) {
                return Err(invalid("hole", k as f64, "inside the outline"));
            }
            if holes
                .iter()
                .enumerate()
                .any(|(l, other)| l != k && inside(&hole[0], other))
            {
                return Err(invalid("hole", k as f64, "not inside another hole"));
            }
        }
        // The coverage sums winding numbers: the outline one way round,
        // the holes the other.
        let mut outline = outline;
        if doubled_area(&outline) < 0.0 {
            outline.reverse();
        }
        let holes = holes
            .into_iter()
            .map(|mut h| {
                if doubled_area(&h) > 0.0 {
                    h.reverse();
                }
                h
            })
            .collect();
        Ok(Self {
            outline,
            holes,
            colour,
            symmetry,
        })
    }

    /// A slat: a `length` × `width` rectangle (metres) with `holes` round
    /// holes of half the width's diameter evenly spaced along its axis
    /// (x), red; 2-fold symmetric.
    pub fn slat(length: f64, width: f64, holes: u32) -> Result<Self, PlanarCellError> {
        if !(width > 0.0 && length >= width) {
            return Err(invalid("slat length", length, ">= width > 0"));
        }
        if holes > 64 {
            return Err(invalid("slat holes", f64::from(holes), "at most 64"));
        }
        let (l, w) = (0.5 * length, 0.5 * width);
        let outline = vec![
            Point2::new(-l, -w),
            Point2::new(l, -w),
            Point2::new(l, w),
            Point2::new(-l, w),
        ];
        let pitch = length / f64::from(holes.max(1));
        let holes = (0..holes)
            .map(|k| {
                let x = -l + pitch * (f64::from(k) + 0.5);
                circle(x, 0.0, 0.5 * w, HOLE_VERTICES)
            })
            .collect();
        Self::new(outline, holes, RED, 2)
    }

    /// A square of side `side` (metres), like a cube seen from above,
    /// red; 4-fold symmetric.
    pub fn square(side: f64) -> Result<Self, PlanarCellError> {
        let s = 0.5 * side;
        if !(s.is_finite() && s > 0.0) {
            return Err(invalid("square side", side, "> 0"));
        }
        let outline = vec![
            Point2::new(-s, -s),
            Point2::new(s, -s),
            Point2::new(s, s),
            Point2::new(-s, s),
        ];
        Self::new(outline, Vec::new(), RED, 4)
    }

    /// An L of two legs `leg` long and `width` wide (metres), its frame's
    /// origin at its centre of area, red; not symmetric.
    pub fn l_bracket(leg: f64, width: f64) -> Result<Self, PlanarCellError> {
        if !(width > 0.0 && leg > width) {
            return Err(invalid("l_bracket leg", leg, "> width > 0"));
        }
        let corner = [
            (0.0, 0.0),
            (leg, 0.0),
            (leg, width),
            (width, width),
            (width, leg),
            (0.0, leg),
        ];
        // Two rectangles: leg × width along x, width × (leg − width) above.
        let area = leg * width + width * (leg - width);
        let cx = (leg * width * 0.5 * leg + width * (leg - width) * 0.5 * width) / area;
        let cy = (leg * width * 0.5 * width + width * (leg - width) * 0.5 * (leg + width)) / area;
        let outline = corner
            .iter()
            .map(|&(x, y)| Point2::new(x - cx, y - cy))
            .collect();
        Self::new(outline, Vec::new(), RED, 1)
    }

    /// The part in colour `colour`.
    pub fn with_colour(self, colour: [u8; 3]) -> Self {
        Self { colour, ..self }
    }

    /// The outline, metres, in the sense of positive signed area.
    pub fn outline(&self) -> &[Point2<f64>] {
        &self.outline
    }

    /// The holes, metres, each in the sense of negative signed area.
    pub fn holes(&self) -> &[Vec<Point2<f64>>] {
        &self.holes
    }

    /// The colour.
    pub fn colour(&self) -> [u8; 3] {
        self.colour
    }

    /// The order of the rotational symmetry.
    pub fn symmetry(&self) -> u32 {
        self.symmetry
    }

    /// The area, holes taken away, square metres.
    pub fn area(&self) -> f64 {
        0.5 * (doubled_area(&self.outline)
            + self.holes.iter().map(|h| doubled_area(h)).sum::<f64>())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(e: PlanarCellError) -> &'static str {
        match e {
            PlanarCellError::InvalidConfig { name, .. } => name,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_shapes_have_their_areas() {
        let slat = PlanarPart::slat(0.03, 0.008, 3).unwrap();
        let hole =
            0.5 * (HOLE_VERTICES as f64) * 0.002f64.powi(2) * (TAU / HOLE_VERTICES as f64).sin();
        assert!((slat.area() - (0.03 * 0.008 - 3.0 * hole)).abs() < 1e-12);
        assert!((PlanarPart::square(0.016).unwrap().area() - 0.016f64.powi(2)).abs() < 1e-15);
        let l = PlanarPart::l_bracket(0.02, 0.007).unwrap();
        assert!((l.area() - (0.02 * 0.007 + 0.007 * 0.013)).abs() < 1e-15);
        // The L's frame sits at its centre of area.
        let n = l.outline().len();
        let (mut sx, mut sy) = (0.0, 0.0);
        for i in 0..n {
            let (a, b) = (l.outline()[i], l.outline()[(i + 1) % n]);
            let cross = a.x * b.y - b.x * a.y;
            sx += (a.x + b.x) * cross;
            sy += (a.y + b.y) * cross;
        }
        assert!(sx.abs() < 1e-15 && sy.abs() < 1e-15, "{sx} {sy}");
    }

    #[test]
    fn contours_run_the_ways_the_coverage_needs() {
        let mut outline = PlanarPart::square(0.01).unwrap().outline().to_vec();
        outline.reverse();
        let hole = circle(0.0, 0.0, 0.002, 8);
        let part = PlanarPart::new(outline, vec![hole], RED, 1).unwrap();
        assert!(doubled_area(part.outline()) > 0.0);
        assert!(doubled_area(&part.holes()[0]) < 0.0);
    }

    #[test]
    fn bad_geometry_is_refused() {
        let sq = PlanarPart::square(0.01).unwrap().outline().to_vec();
        let p = |x, y| Point2::new(x, y);
        let cases = [
            (
                vec![p(0.0, 0.0), p(0.01, 0.0)],
                vec![],
                1,
                "contour vertices",
            ),
            (
                vec![p(0.0, 0.0), p(0.01, 0.0), p(0.02, 0.0)],
                vec![],
                1,
                "contour area",
            ),
            (
                vec![p(0.0, 0.0), p(f64::NAN, 0.0), p(0.0, 0.01)],
                vec![],
                1,
                "vertex distance",
            ),
            (
                vec![p(0.0, 0.0), p(2.0, 0.0), p(0.0, 0.01)],
                vec![],
                1,
                "vertex distance",
            ),
            // A bow tie crosses itself.
            (
                vec![p(0.0, 0.0), p(0.02, 0.01), p(0.02, 0.0), p(0.0, 0.02)],
                vec![],
                1,
                "contours",
            ),
            (sq.clone(), vec![circle(0.02, 0.0, 0.001, 8)], 1, "hole"),
            (
                sq.clone(),
                vec![circle(0.004, 0.0, 0.002, 8)],
                1,
                "contours",
            ),
            (
                sq.clone(),
                vec![circle(0.0, 0.0, 0.003, 8), circle(0.0, 0.0, 0.001, 8)],
                1,
                "hole",
            ),
            (sq.clone(), vec![], 0, "symmetry"),
            (sq, vec![], 65, "symmetry"),
        ];
        for (outline, holes, symmetry, expected) in cases {
            let e = PlanarPart::new(outline, holes, RED, symmetry).unwrap_err();
            assert_eq!(name(e), expected);
        }
        assert_eq!(
            name(PlanarPart::slat(0.01, 0.02, 1).unwrap_err()),
            "slat length"
        );
        assert_eq!(
            name(PlanarPart::square(f64::NAN).unwrap_err()),
            "square side"
        );
        assert_eq!(
            name(PlanarPart::l_bracket(0.01, 0.01).unwrap_err()),
            "l_bracket leg"
        );
        let many = circle(0.0, 0.0, 0.01, MAX_VERTICES + 1);
        assert_eq!(
            name(PlanarPart::new(many, vec![], RED, 1).unwrap_err()),
            "vertices"
        );
    }
}
