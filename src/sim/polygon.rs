//! Plane polygons: orientation, convexity, ear-clipping triangulation
//! with holes (for the caps of extruded parts), convex pieces and
//! rectangles (for the colliders of extruded outlines).

use super::SimError;

fn err(what: &str) -> SimError {
    SimError::Geometry { what: what.into() }
}

/// Twice the signed area (positive when counter-clockwise).
pub(crate) fn signed_area2(p: &[[f64; 2]]) -> f64 {
    (0..p.len())
        .map(|i| {
            let a = p[i];
            let b = p[(i + 1) % p.len()];
            a[0] * b[1] - b[0] * a[1]
        })
        .sum()
}

fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// The polygon, checked (at least 3 finite corners, non-zero area) and
/// wound counter-clockwise when `ccw`, else clockwise.
pub(crate) fn oriented(p: &[[f64; 2]], ccw: bool) -> Result<Vec<[f64; 2]>, SimError> {
    if p.len() < 3 {
        return Err(err("a polygon needs at least 3 corners"));
    }
    if !p.iter().flatten().all(|v| v.is_finite()) {
        return Err(err("polygon corner not finite"));
    }
    let a = signed_area2(p);
    let scale = p
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    if a.abs() <= 1e-12 * scale * scale {
        return Err(err("polygon has zero area"));
    }
    let mut v = p.to_vec();
    if (a > 0.0) != ccw {
        v.reverse();
    }
    Ok(v)
}

/// Whether a counter-clockwise polygon is convex.
pub(crate) fn is_convex(p: &[[f64; 2]]) -> bool {
    let n = p.len();
    (0..n).all(|i| cross(p[i], p[(i + 1) % n], p[(i + 2) % n]) >= -1e-15)
}

/// The polygon reduced to at most `max` corners by repeatedly dropping the
/// corner whose triangle with its neighbours has the least area
/// (Visvalingam–Whyatt). A convex polygon stays convex and inside itself.
pub(crate) fn decimated(p: &[[f64; 2]], max: usize) -> Vec<[f64; 2]> {
    let mut v = p.to_vec();
    while v.len() > max.max(3) {
        let n = v.len();
        let weakest = (0..n)
            .min_by(|&a, &b| {
                let area = |i: usize| cross(v[(i + n - 1) % n], v[i], v[(i + 1) % n]).abs();
                area(a).total_cmp(&area(b))
            })
            .unwrap_or(0);
        v.remove(weakest);
    }
    v
}

/// Triangles over a list of plane vertices.
#[derive(Debug, Clone)]
pub(crate) struct Triangulation {
    /// The outline's corners, then each hole's.
    pub vertices: Vec<[f64; 2]>,
    /// Three indices into `vertices` per triangle, counter-clockwise.
    pub triangles: Vec<u32>,
}

fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let d1 = cross(a, b, c);
    let d2 = cross(a, b, d);
    let d3 = cross(c, d, a);
    let d4 = cross(c, d, b);
    // Touching counts as crossing: a bridge must pass strictly clear.
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0
}

fn in_triangle(p: [f64; 2], a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
}

/// Ear-clipping triangulation of a counter-clockwise `outer` polygon with
/// clockwise `holes`, each hole first joined to the outline by a bridge.
pub(crate) fn triangulate(
    outer: &[[f64; 2]],
    holes: &[Vec<[f64; 2]>],
) -> Result<Triangulation, SimError> {
    let mut vertices: Vec<[f64; 2]> = outer.to_vec();
    let mut ring: Vec<usize> = (0..outer.len()).collect();
    let mut hole_rings: Vec<Vec<usize>> = Vec::with_capacity(holes.len());
    for h in holes {
        let base = vertices.len();
        vertices.extend_from_slice(h);
        hole_rings.push((base..base + h.len()).collect());
    }
    let rightmost = |r: &Vec<usize>| {
        r.iter()
            .map(|&i| vertices[i][0])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    hole_rings.sort_by(|a, b| rightmost(b).total_cmp(&rightmost(a)));

    for k in 0..hole_rings.len() {
        let hole = &hole_rings[k];
        let (mpos, &m) = hole
            .iter()
            .enumerate()
            .max_by(|a, b| vertices[*a.1][0].total_cmp(&vertices[*b.1][0]))
            .ok_or_else(|| err("empty hole"))?;
        let pm = vertices[m];
        let mut order: Vec<usize> = (0..ring.len()).collect();
        let dist = |i: usize| {
            let p = vertices[ring[i]];
            (p[0] - pm[0]).powi(2) + (p[1] - pm[1]).powi(2)
        };
        order.sort_by(|&a, &b| dist(a).total_cmp(&dist(b)));
        let edges_of = |r: &Vec<usize>| {
            (0..r.len())
                .map(|i| (r[i], r[(i + 1) % r.len()]))
                .collect::<Vec<_>>()
        };
        let mut edges = edges_of(&ring);
        for other in &hole_rings[k..] {
            edges.extend(edges_of(other));
        }
        let pick = order.into_iter().find(|&i| {
            let p = vertices[ring[i]];
            edges.iter().all(|&(e0, e1)| {
                let (q0, q1) = (vertices[e0], vertices[e1]);
                let touches = |q: [f64; 2]| q == p || q == pm;
                touches(q0) || touches(q1) || !segments_cross(pm, p, q0, q1)
            })
        });
        let at = pick.ok_or_else(|| err("a hole touches or crosses the outline"))?;
        let mut merged = Vec::with_capacity(ring.len() + hole.len() + 2);
        merged.extend_from_slice(&ring[..=at]);
        merged.extend_from_slice(&hole[mpos..]);
        merged.extend_from_slice(&hole[..=mpos]);
        merged.extend_from_slice(&ring[at..]);
        ring = merged;
    }

    let mut triangles = Vec::with_capacity(3 * ring.len());
    let mut v = ring;
    while v.len() > 3 {
        let n = v.len();
        let mut clipped = false;
        for i in 0..n {
            let (ip, inx) = ((i + n - 1) % n, (i + 1) % n);
            let (a, b, c) = (vertices[v[ip]], vertices[v[i]], vertices[v[inx]]);
            if cross(a, b, c) <= 0.0 {
                continue;
            }
            let blocked = v.iter().enumerate().any(|(j, &vj)| {
                if j == ip || j == i || j == inx {
                    return false;
                }
                let p = vertices[vj];
                p != a && p != b && p != c && in_triangle(p, a, b, c)
            });
            if !blocked {
                triangles.extend_from_slice(&[v[ip] as u32, v[i] as u32, v[inx] as u32]);
                v.remove(i);
                clipped = true;
                break;
            }
        }
        if !clipped {
            // Only collinear corners can be left without an ear: drop one
            // (it spans no area).
            let flat = (0..n).find(|&i| {
                let (a, b, c) = (
                    vertices[v[(i + n - 1) % n]],
                    vertices[v[i]],
                    vertices[v[(i + 1) % n]],
                );
                cross(a, b, c).abs() <= 1e-18
            });
            match flat {
                Some(i) => {
                    v.remove(i);
                }
                None => return Err(err("outline self-intersects: no ear to clip")),
            }
        }
    }
    let (a, b, c) = (vertices[v[0]], vertices[v[1]], vertices[v[2]]);
    if cross(a, b, c) > 0.0 {
        triangles.extend_from_slice(&[v[0] as u32, v[1] as u32, v[2] as u32]);
    }
    Ok(Triangulation {
        vertices,
        triangles,
    })
}

/// The polygon without corners that lie on the line through their
/// neighbours (or on a neighbour).
fn without_flat_corners(p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut v = p.to_vec();
    let scale = p
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    let tiny = 1e-12 * scale * scale;
    let mut i = 0;
    while v.len() > 3 && i < v.len() {
        let n = v.len();
        let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
        let back = (a[0] - b[0]) * (c[0] - b[0]) + (a[1] - b[1]) * (c[1] - b[1]);
        if cross(a, b, c).abs() <= tiny && back <= tiny {
            v.remove(i);
            i = i.saturating_sub(1);
        } else {
            i += 1;
        }
    }
    v
}

/// A counter-clockwise simple `outer` polygon split into convex pieces,
/// each counter-clockwise: while a piece has a reflex corner, it is cut
/// along the extension of the edge that ends there, up to the nearest
/// edge it meets. A rectilinear outline (an L, a T, a cross) so splits
/// into rectangles, and no cut runs along the outline.
///
/// Why not the triangles of [`triangulate`]: no triangle is a rectangle,
/// and a rectangular piece becomes a box for the physics, whose contacts
/// with a finger box are exact where a convex polyhedron's are not (see
/// `parts`); ear clipping also leaves slivers along the outline.
pub(crate) fn convex_pieces(outer: &[[f64; 2]]) -> Result<Vec<Vec<[f64; 2]>>, SimError> {
    let mut todo = vec![without_flat_corners(outer)];
    let mut done = Vec::new();
    while let Some(p) = todo.pop() {
        // Each cut removes a reflex corner and adds at most one corner to
        // each side: more pieces than corners means the outline is not simple.
        if done.len() + todo.len() > outer.len() {
            return Err(err("outline self-intersects: no convex split"));
        }
        let n = p.len();
        let Some(i) = (0..n).find(|&i| cross(p[(i + n - 1) % n], p[i], p[(i + 1) % n]) < -1e-15)
        else {
            done.push(p);
            continue;
        };
        let v = p[i];
        let prev = p[(i + n - 1) % n];
        let d = [v[0] - prev[0], v[1] - prev[1]];
        // The nearest edge crossing of the ray v + t·d, t > 0.
        let mut hit: Option<(f64, usize, [f64; 2])> = None;
        for j in (0..n).filter(|&j| j != i && (j + 1) % n != i) {
            let (a, b) = (p[j], p[(j + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let den = d[0] * e[1] - d[1] * e[0];
            if den == 0.0 {
                continue;
            }
            let w = [a[0] - v[0], a[1] - v[1]];
            let t = (w[0] * e[1] - w[1] * e[0]) / den;
            let s = (w[0] * d[1] - w[1] * d[0]) / den;
            let on_edge = (-1e-12..=1.0 + 1e-12).contains(&s);
            if t > 1e-12 && on_edge && hit.is_none_or(|(best, ..)| t < best) {
                hit = Some((t, j, [v[0] + t * d[0], v[1] + t * d[1]]));
            }
        }
        let (_, j, q) = hit.ok_or_else(|| err("outline self-intersects: no convex split"))?;
        // v forward to the hit edge's start, then the hit; the hit, the hit
        // edge's end forward to v.
        let mut first = Vec::with_capacity(n);
        let mut k = i;
        loop {
            first.push(p[k]);
            if k == j {
                break;
            }
            k = (k + 1) % n;
        }
        first.push(q);
        let mut second = vec![q];
        let mut k = (j + 1) % n;
        loop {
            second.push(p[k]);
            if k == i {
                break;
            }
            k = (k + 1) % n;
        }
        todo.push(without_flat_corners(&first));
        todo.push(without_flat_corners(&second));
    }
    Ok(done)
}

/// A convex counter-clockwise polygon cut across its longest pair of
/// parallel opposite sides at the ends of their overlap: the band between
/// them, a rectangle, and the pieces beyond it (a slat's rounded ends);
/// the polygon alone where no two sides are parallel. The band becomes a
/// box for the physics, so that fingers closing on those sides get exact
/// contacts (see `parts`).
pub(crate) fn parallel_band(p: &[[f64; 2]]) -> Vec<Vec<[f64; 2]>> {
    // A corner on a straight side would split that side in two, and the
    // band would cover only the half of it that overlaps most.
    let p = &without_flat_corners(p);
    let n = p.len();
    let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let len = |a: [f64; 2]| a[0].hypot(a[1]);
    /// Side `i`'s first corner and unit direction, the distance to the
    /// side opposite, and their overlap along side `i` (from, to).
    #[derive(Clone, Copy)]
    struct Band {
        a: [f64; 2],
        u: [f64; 2],
        width: f64,
        from: f64,
        to: f64,
    }
    // The pair of anti-parallel sides with the longest overlap.
    let mut best: Option<Band> = None;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        let l = len(sub(b, a));
        if l <= 0.0 {
            continue;
        }
        let u = [(b[0] - a[0]) / l, (b[1] - a[1]) / l];
        for j in 0..n {
            let (c, d) = (p[j], p[(j + 1) % n]);
            let e = sub(d, c);
            let le = len(e);
            if j == i || le <= 0.0 || dot(u, e) >= 0.0 {
                continue;
            }
            if (u[0] * e[1] - u[1] * e[0]).abs() > 1e-9 * le {
                continue;
            }
            let (from, to) = (dot(sub(d, a), u).max(0.0), dot(sub(c, a), u).min(l));
            let width = u[0] * (c[1] - a[1]) - u[1] * (c[0] - a[0]);
            if to - from > best.map_or(0.0, |b| b.to - b.from) && width > 0.0 {
                best = Some(Band {
                    a,
                    u,
                    width,
                    from,
                    to,
                });
            }
        }
    }
    let Some(Band {
        a,
        u,
        width,
        from,
        to,
    }) = best
    else {
        return vec![p.to_vec()];
    };
    let normal = [-u[1], u[0]];
    let at = |s: f64, t: f64| {
        [
            a[0] + s * u[0] + t * normal[0],
            a[1] + s * u[1] + t * normal[1],
        ]
    };
    let band = vec![at(from, 0.0), at(to, 0.0), at(to, width), at(from, width)];
    // The polygon beyond each end of the band (a half-plane clip).
    let beyond = |limit: f64, sign: f64| {
        let side = |q: [f64; 2]| sign * (dot(sub(q, a), u) - limit);
        let mut out = Vec::new();
        for k in 0..n {
            let (q, r) = (p[k], p[(k + 1) % n]);
            let (sq, sr) = (side(q), side(r));
            if sq >= 0.0 {
                out.push(q);
            }
            if (sq > 0.0) != (sr > 0.0) && sq != sr && (sq < 0.0 || sr < 0.0) {
                let t = sq / (sq - sr);
                out.push([q[0] + t * (r[0] - q[0]), q[1] + t * (r[1] - q[1])]);
            }
        }
        out
    };
    let scale = width * (to - from);
    let mut pieces = vec![band];
    for piece in [beyond(from, -1.0), beyond(to, 1.0)] {
        let piece = without_flat_corners(&piece);
        if piece.len() >= 3 && signed_area2(&piece) > 1e-9 * scale {
            pieces.push(piece);
        }
    }
    pieces
}

/// A convex polygon that is a rectangle: its centre, half side lengths and
/// the angle of its first side, or `None`.
pub(crate) fn rectangle(p: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2], f64)> {
    let v = without_flat_corners(p);
    if v.len() != 4 {
        return None;
    }
    let side = |i: usize| [v[(i + 1) % 4][0] - v[i][0], v[(i + 1) % 4][1] - v[i][1]];
    let len = |e: [f64; 2]| e[0].hypot(e[1]);
    let square = (0..4).all(|i| {
        let (a, b) = (side(i), side((i + 1) % 4));
        (a[0] * b[0] + a[1] * b[1]).abs() <= 1e-9 * len(a) * len(b)
    });
    square.then(|| {
        let centre = [(v[0][0] + v[2][0]) / 2.0, (v[0][1] + v[2][1]) / 2.0];
        let (a, b) = (side(0), side(1));
        (
            [centre[0], centre[1]],
            [len(a) / 2.0, len(b) / 2.0],
            a[1].atan2(a[0]),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn area_of(t: &Triangulation) -> f64 {
        t.triangles
            .chunks_exact(3)
            .map(|k| {
                let p = |i: u32| t.vertices[i as usize];
                cross(p(k[0]), p(k[1]), p(k[2])) / 2.0
            })
            .sum()
    }

    fn regular(n: usize, r: f64, c: [f64; 2], phase: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = phase + std::f64::consts::TAU * i as f64 / n as f64;
                [c[0] + r * a.cos(), c[1] + r * a.sin()]
            })
            .collect()
    }

    #[test]
    fn a_square_with_two_holes_keeps_its_area() {
        let outer = oriented(&[[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]], true).unwrap();
        let h1 = oriented(&regular(12, 0.5, [1.0, 1.0], 0.1), false).unwrap();
        let h2 = oriented(&regular(12, 0.5, [3.0, 1.0], 0.2), false).unwrap();
        let t = triangulate(&outer, &[h1.clone(), h2.clone()]).unwrap();
        let expect = (signed_area2(&outer) + signed_area2(&h1) + signed_area2(&h2)) / 2.0;
        assert!(
            (area_of(&t) - expect).abs() < 1e-12 * 8.0,
            "{} vs {expect}",
            area_of(&t)
        );
        assert!(t.triangles.chunks_exact(3).all(|k| {
            let p = |i: u32| t.vertices[i as usize];
            cross(p(k[0]), p(k[1]), p(k[2])) > 0.0
        }));
    }

    #[test]
    fn decimation_keeps_a_convex_polygon_inside_and_convex() {
        let circle = oriented(&regular(40, 1.0, [0.0, 0.0], 0.0), true).unwrap();
        let d = decimated(&circle, 8);
        assert_eq!(d.len(), 8);
        assert!(is_convex(&d));
        let (a0, a1) = (signed_area2(&circle), signed_area2(&d));
        assert!(a1 < a0 && a1 > 0.85 * a0, "{a1} vs {a0}");
    }

    #[test]
    fn an_l_splits_into_two_rectangles() {
        let l = oriented(
            &[
                [-22.0, -6.0],
                [22.0, -6.0],
                [22.0, 6.0],
                [-10.0, 6.0],
                [-10.0, 26.0],
                [-22.0, 26.0],
            ],
            true,
        )
        .unwrap();
        let pieces = convex_pieces(&l).unwrap();
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert!(pieces.iter().all(|p| rectangle(p).is_some()), "{pieces:?}");
        let area: f64 = pieces.iter().map(|p| signed_area2(p)).sum();
        assert!((area - signed_area2(&l)).abs() < 1e-9);
        // The long arm, where the fingers close, is one piece.
        assert!(
            pieces
                .iter()
                .any(|p| rectangle(p).is_some_and(|r| r.1 == [22.0, 6.0] || r.1 == [6.0, 22.0])),
            "{pieces:?}"
        );
    }

    #[test]
    fn a_stadium_splits_into_a_band_and_its_two_ends() {
        // A slat's outline: a 60 × 20 stadium, decimated as its collider is.
        let mut stadium = Vec::new();
        for k in 0..=16 {
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 16.0;
            stadium.push([20.0 + 10.0 * a.cos(), 10.0 * a.sin()]);
        }
        for k in 0..=16 {
            let a = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 16.0;
            stadium.push([-20.0 + 10.0 * a.cos(), 10.0 * a.sin()]);
        }
        let hull = oriented(&stadium, true).unwrap();
        let pieces = parallel_band(&hull);
        assert_eq!(pieces.len(), 3, "{pieces:?}");
        let band = rectangle(&pieces[0]).expect("the band is a rectangle");
        assert!(
            (band.1[0] - 20.0).abs() < 1e-9 && (band.1[1] - 10.0).abs() < 1e-9,
            "{band:?}"
        );
        let area: f64 = pieces.iter().map(|p| signed_area2(p)).sum();
        assert!((area - signed_area2(&hull)).abs() < 1e-9 * area);
        assert!(pieces.iter().all(|p| is_convex(p) && signed_area2(p) > 0.0));
        // No parallel sides: the polygon itself.
        let triangle = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(parallel_band(&triangle), vec![triangle.to_vec()]);
    }

    #[test]
    fn a_convex_polygon_is_one_piece() {
        let hex = oriented(&regular(6, 1.0, [0.0, 0.0], 0.0), true).unwrap();
        assert_eq!(convex_pieces(&hex).unwrap().len(), 1);
    }

    #[test]
    fn a_cross_splits_into_rectangles() {
        let (a, b) = (18.0, 5.0);
        let cross = oriented(
            &[
                [b, -b],
                [a, -b],
                [a, b],
                [b, b],
                [b, a],
                [-b, a],
                [-b, b],
                [-a, b],
                [-a, -b],
                [-b, -b],
                [-b, -a],
                [b, -a],
            ],
            true,
        )
        .unwrap();
        let pieces = convex_pieces(&cross).unwrap();
        assert!(pieces.len() <= 5, "{pieces:?}");
        assert!(pieces.iter().all(|p| rectangle(p).is_some()), "{pieces:?}");
        let area: f64 = pieces.iter().map(|p| signed_area2(p)).sum();
        assert!((area - signed_area2(&cross)).abs() < 1e-9);
    }

    #[test]
    fn only_rectangles_are_rectangles() {
        let (c, h, angle) =
            rectangle(&[[1.0, 1.0], [5.0, 1.0], [5.0, 3.0], [3.0, 3.0], [1.0, 3.0]]).unwrap();
        assert_eq!((c, h, angle), ([3.0, 2.0], [2.0, 1.0], 0.0));
        assert!(rectangle(&[[0.0, 0.0], [4.0, 0.0], [3.0, 2.0], [0.0, 2.0]]).is_none());
        assert!(rectangle(&regular(6, 1.0, [0.0, 0.0], 0.0)).is_none());
    }

    #[test]
    fn degenerate_polygons_are_typed_errors() {
        assert!(oriented(&[[0.0, 0.0], [1.0, 0.0]], true).is_err());
        assert!(oriented(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], true).is_err());
        assert!(oriented(&[[0.0, 0.0], [f64::NAN, 0.0], [2.0, 1.0]], true).is_err());
    }

    /// A star-shaped outline: corner i at radius `radii[i]`, evenly turned.
    fn star(radii: &[f64]) -> Vec<[f64; 2]> {
        let n = radii.len();
        radii
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    }

    proptest! {
        /// Ear clipping against the shoelace formula (the naive reference):
        /// a star-shaped (generally non-convex) outline with a hole near its
        /// centre triangulates into triangles of exactly its area.
        #[test]
        fn triangulated_area_equals_shoelace_area(
            radii in proptest::collection::vec(1.0f64..2.0, 5..24),
            hole_r in 0.1f64..0.6,
            with_hole in any::<bool>(),
        ) {
            let n = radii.len();
            let outline = star(&radii);
            let outer = oriented(&outline, true).unwrap();
            let holes = if with_hole {
                vec![oriented(&regular(10, hole_r, [0.05, 0.0], 0.3), false).unwrap()]
            } else {
                vec![]
            };
            let t = triangulate(&outer, &holes).unwrap();
            let expect = (signed_area2(&outer) + holes.iter().map(|h| signed_area2(h)).sum::<f64>()) / 2.0;
            prop_assert!((area_of(&t) - expect).abs() < 64.0 * f64::EPSILON * 16.0 * n as f64,
                "{} vs {}", area_of(&t), expect);
        }

        /// Convex pieces of a star-shaped outline: each convex, together of
        /// exactly its area (each cut splits a piece in two, so they cannot
        /// overlap), never more than its triangles.
        #[test]
        fn convex_pieces_are_convex_and_tile_the_outline(
            radii in proptest::collection::vec(1.0f64..2.0, 5..24),
        ) {
            let n = radii.len();
            let outline = star(&radii);
            let outer = oriented(&outline, true).unwrap();
            let pieces = convex_pieces(&outer).unwrap();
            prop_assert!(!pieces.is_empty() && pieces.len() <= n - 2);
            prop_assert!(pieces.iter().all(|p| is_convex(p)));
            let area: f64 = pieces.iter().map(|p| signed_area2(p)).sum();
            prop_assert!((area - signed_area2(&outer)).abs() < 1e-12 * n as f64);
        }
    }
}
