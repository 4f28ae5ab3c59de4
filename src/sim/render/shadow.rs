//! The light's view for the shadow map: an orthographic box along the light
//! direction, fitted each frame to the part of the scene the camera sees.
//!
//! Only receivers in view need shadow-map texels, and under a directional
//! light a caster shadows exactly the receivers that share its light-space
//! (x, y). So the box's x–y window is the light-space bounding rectangle of
//! the visible receivers — bounded by the vertices of (view frustum ∩ each
//! instance's oriented bounding box) — while its depth range holds every
//! caster. Seen from the hand camera 0.2 m above the table, that window is
//! about 0.25 m across instead of the 0.7 m of the whole table's bounding
//! sphere, so a 256² map has texels as fine as a 768² map over the table
//! at a ninth of the fill.

use crate::sim::snapshot::PinholeCamera;
use nalgebra::{Isometry3, Matrix3, Matrix4, Point3, UnitQuaternion, Vector3};

/// A sphere that holds every instance of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub centre: Point3<f64>,
    pub radius: f64,
}

impl Bounds {
    /// The smallest sphere about the centre of the spheres' bounding box
    /// that holds them all (not the minimal sphere, but within a factor
    /// √3 of it, which is what a shadow map's depth range needs).
    pub fn enclosing(spheres: &[(Point3<f64>, f64)]) -> Option<Self> {
        let (first, rest) = spheres.split_first()?;
        let (mut lo, mut hi) = (
            first.0 - Vector3::repeat(first.1),
            first.0 + Vector3::repeat(first.1),
        );
        for (c, r) in rest {
            lo = lo.inf(&(c - Vector3::repeat(*r)));
            hi = hi.sup(&(c + Vector3::repeat(*r)));
        }
        let centre = nalgebra::center(&lo, &hi);
        let radius = spheres
            .iter()
            .map(|(c, r)| (c - centre).norm() + r)
            .fold(0.0, f64::max);
        Some(Self { centre, radius })
    }
}

/// The half-space `normal · p ≤ offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HalfSpace {
    pub normal: Vector3<f64>,
    pub offset: f64,
}

impl HalfSpace {
    fn holds(&self, p: &Point3<f64>, tolerance: f64) -> bool {
        self.normal.dot(&p.coords) <= self.offset + tolerance
    }
}

/// The six half-spaces of the camera's view frustum: the four through the
/// outer edges of the border pixels, then near and far. `rotation` turns
/// camera axes into the frame drawn in, whose origin is the camera centre
/// (the renderer draws relative to it).
pub(crate) fn frustum(camera: &PinholeCamera, rotation: &UnitQuaternion<f64>) -> [HalfSpace; 6] {
    // Pixel i spans u ∈ [i − ½, i + ½], so the image spans −½ .. W − ½.
    let left = (-0.5 - camera.cx) / camera.fx;
    let right = (f64::from(camera.width) - 0.5 - camera.cx) / camera.fx;
    let top = (-0.5 - camera.cy) / camera.fy;
    let bottom = (f64::from(camera.height) - 0.5 - camera.cy) / camera.fy;
    let plane = |normal: Vector3<f64>, offset: f64| HalfSpace {
        normal: rotation * normal,
        offset,
    };
    [
        plane(Vector3::new(-1.0, 0.0, left), 0.0),
        plane(Vector3::new(1.0, 0.0, -right), 0.0),
        plane(Vector3::new(0.0, -1.0, top), 0.0),
        plane(Vector3::new(0.0, 1.0, -bottom), 0.0),
        plane(-Vector3::z(), -camera.near),
        plane(Vector3::z(), camera.far),
    ]
}

/// The six half-spaces of the box `lo..hi` of a body placed at `pose`.
pub(crate) fn oriented_box(
    lo: &Point3<f64>,
    hi: &Point3<f64>,
    pose: &Isometry3<f64>,
) -> [HalfSpace; 6] {
    std::array::from_fn(|k| {
        let axis = Vector3::ith(k % 3, 1.0);
        let (normal, bound) = if k < 3 {
            (axis, hi[k % 3])
        } else {
            (-axis, -lo[k % 3])
        };
        let normal = pose.rotation * normal;
        HalfSpace {
            normal,
            offset: bound + normal.dot(&pose.translation.vector),
        }
    })
}

/// The eight corners of the box `lo..hi` of a body placed at `pose`;
/// corner `c` takes `hi` along axis `k` where bit `k` of `c` is set.
pub(crate) fn box_corners(
    lo: &Point3<f64>,
    hi: &Point3<f64>,
    pose: &Isometry3<f64>,
) -> [Point3<f64>; 8] {
    std::array::from_fn(|corner| {
        pose * Point3::from(Vector3::from_fn(|k, _| {
            if corner >> k & 1 == 1 { hi[k] } else { lo[k] }
        }))
    })
}

/// Whether the box with `corners` (from [`box_corners`]) and half-spaces
/// `body` (from [`oriented_box`]) lies wholly outside one of
/// `planes`, by a margin a thousand times the tolerance of
/// [`polytope_vertices`]: then `planes` with the box's own half-spaces cut
/// out no vertex, and the box need not be clipped
/// ([`clipped_box_vertices`]). The hand camera sees a few of the cell's
/// bodies, so most are skipped.
pub(crate) fn box_misses(
    planes: &[HalfSpace],
    body: &[HalfSpace; 6],
    corners: &[Point3<f64>; 8],
) -> bool {
    // A vertex polytope_vertices keeps over these planes and the box's lies
    // within its tolerance of the box, so within √3·|normal| tolerances of
    // the corners' side of a plane, and within one more of holding the
    // plane; the margin is far beyond the sum.
    let tolerance = tolerance(planes.iter().chain(body));
    planes.iter().any(|h| {
        let margin = 1e3 * tolerance * (1.0 + h.normal.norm());
        corners
            .iter()
            .all(|c| h.normal.dot(&c.coords) > h.offset + margin)
    })
}

/// How far outside one of `half_spaces` [`polytope_vertices`] still takes
/// a point to hold it: rounding at the scale of their largest offset (at
/// least a millimetre).
fn tolerance<'a>(half_spaces: impl IntoIterator<Item = &'a HalfSpace>) -> f64 {
    let scale = half_spaces
        .into_iter()
        .map(|h| h.offset.abs())
        .fold(1e-3, f64::max);
    1e-9 * scale
}

/// The vertices of the bounded convex polytope that `planes` cut out: each
/// point where three of the planes meet and which lies in all of them.
/// Empty where they hold no volume.
pub(crate) fn polytope_vertices(planes: &[HalfSpace]) -> Vec<Point3<f64>> {
    let tolerance = tolerance(planes);
    let mut vertices = Vec::new();
    for (i, a) in planes.iter().enumerate() {
        for (j, b) in planes.iter().enumerate().skip(i + 1) {
            for c in &planes[j + 1..] {
                let m = Matrix3::from_rows(&[
                    a.normal.transpose(),
                    b.normal.transpose(),
                    c.normal.transpose(),
                ]);
                // Nearly parallel planes meet far away or nowhere.
                if m.determinant().abs() < 1e-12 {
                    continue;
                }
                let Some(p) = m
                    .lu()
                    .solve(&Vector3::new(a.offset, b.offset, c.offset))
                    .map(Point3::from)
                else {
                    continue;
                };
                if planes.iter().all(|h| h.holds(&p, tolerance)) {
                    vertices.push(p);
                }
            }
        }
    }
    vertices
}

/// The vertices of (the convex polytope `planes` ∩ the box with `corners`
/// and half-spaces `body`), pushed onto `out`: the same polytope as
/// [`polytope_vertices`] of all the planes cuts out, found by clipping.
/// Each of its vertices lies on a face of the box, so on that face clipped
/// by `planes` (Sutherland–Hodgman), or is a vertex of `planes` alone,
/// `planes_vertices`, inside the box. For the view frustum that is 36
/// clips of a quadrilateral by a plane instead of 220 solves of three
/// planes (each checked against all twelve), which were most of the time
/// a frame spent before drawing.
pub(crate) fn clipped_box_vertices(
    planes: &[HalfSpace],
    planes_vertices: &[Point3<f64>],
    body: &[HalfSpace; 6],
    corners: &[Point3<f64>; 8],
    out: &mut Vec<Point3<f64>>,
) {
    let mut face = Vec::with_capacity(4 + planes.len());
    let mut clipped = Vec::with_capacity(4 + planes.len());
    for axis in 0..3 {
        let (a, b) = (1 << ((axis + 1) % 3), 1 << ((axis + 2) % 3));
        for side in [0, 1 << axis] {
            face.clear();
            face.extend([side, side | a, side | a | b, side | b].map(|c| corners[c]));
            for h in planes {
                clipped.clear();
                for (i, p) in face.iter().enumerate() {
                    let q = &face[(i + 1) % face.len()];
                    let (dp, dq) = (
                        h.normal.dot(&p.coords) - h.offset,
                        h.normal.dot(&q.coords) - h.offset,
                    );
                    if dp <= 0.0 {
                        clipped.push(*p);
                    }
                    if (dp <= 0.0) != (dq <= 0.0) {
                        clipped.push(p + (q - p) * (dp / (dp - dq)));
                    }
                }
                std::mem::swap(&mut face, &mut clipped);
                if face.is_empty() {
                    break;
                }
            }
            out.extend_from_slice(&face);
        }
    }
    let tolerance = tolerance(planes.iter().chain(body));
    out.extend(
        planes_vertices
            .iter()
            .filter(|v| body.iter().all(|h| h.holds(v, tolerance))),
    );
}

/// How many texels of the shadow map a side of the window `extent` metres
/// long uses: as many as keep each texel at least a third of the penumbra
/// long, so that the filter's four bilinear taps, at most half a texel
/// from the lookup, fall on 3 × 3 texels (see `lit_fraction` in
/// scene.wgsl), but at most `map_size`; all of them for a hard shadow (no
/// penumbra). The window's margin makes it at least a penumbra long, hence
/// at least three texels.
pub(crate) fn resolution(extent: f64, penumbra: f64, map_size: u32) -> u32 {
    if penumbra <= 0.0 {
        return map_size;
    }
    let wanted = (3.0 * extent / penumbra).floor();
    wanted.clamp(1.0, f64::from(map_size)) as u32
}

/// An orthographic light view: world to light clip space, and the world
/// size of the window it maps onto the shadow map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LightView {
    /// x, y in [−1, 1] across the window; depth in [0, 1] along the light.
    pub light_from_world: Matrix4<f64>,
    /// Width and height of the window, metres.
    pub extent: [f64; 2],
}

/// An orthonormal basis whose z is the direction the light travels.
fn light_basis(travel: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let z = travel.normalize();
    // Any axis not parallel to z gives an orthonormal basis.
    let helper = if z.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    [x, y, z]
}

/// The light view whose window is the light-space bounding rectangle of
/// `receivers`, grown by `margin` metres on every side, and whose depth
/// range holds `casters`. `None` when there are no receivers.
pub(crate) fn fit(
    receivers: &[Point3<f64>],
    casters: &Bounds,
    travel: &Vector3<f64>,
    margin: f64,
) -> Option<LightView> {
    let [x, y, z] = light_basis(travel);
    let first = receivers.first()?;
    let start = [x.dot(&first.coords), y.dot(&first.coords)];
    let (lo, hi) = receivers.iter().fold((start, start), |(lo, hi), p| {
        let q = [x.dot(&p.coords), y.dot(&p.coords)];
        (
            [lo[0].min(q[0]), lo[1].min(q[1])],
            [hi[0].max(q[0]), hi[1].max(q[1])],
        )
    });
    // A window of zero width (a receiver seen edge-on) still gets texels.
    let half = [0, 1].map(|k| (0.5 * (hi[k] - lo[k]) + margin).max(1e-6));
    let mid = [0, 1].map(|k| 0.5 * (lo[k] + hi[k]));
    let c = casters.centre.coords;
    let r = casters.radius.max(1e-9);
    let near = z.dot(&c) - r;
    let m = Matrix4::new(
        x.x / half[0],
        x.y / half[0],
        x.z / half[0],
        -mid[0] / half[0], //
        y.x / half[1],
        y.y / half[1],
        y.z / half[1],
        -mid[1] / half[1], //
        z.x / (2.0 * r),
        z.y / (2.0 * r),
        z.z / (2.0 * r),
        -near / (2.0 * r), //
        0.0,
        0.0,
        0.0,
        1.0,
    );
    Some(LightView {
        light_from_world: m,
        extent: half.map(|h| 2.0 * h),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::render::camera::{Intrinsics, look_at};
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn unit_cube() -> [HalfSpace; 6] {
        oriented_box(
            &Point3::new(-1.0, -1.0, -1.0),
            &Point3::new(1.0, 1.0, 1.0),
            &Isometry3::identity(),
        )
    }

    #[test]
    fn a_box_has_its_eight_corners() {
        let pose = Isometry3::new(Vector3::new(0.3, -0.2, 0.1), Vector3::new(0.4, 0.2, -0.7));
        let (lo, hi) = (Point3::new(-0.1, -0.2, -0.3), Point3::new(0.2, 0.1, 0.05));
        let found = polytope_vertices(&oriented_box(&lo, &hi, &pose));
        assert_eq!(found.len(), 8);
        for corner in 0..8 {
            let body = Point3::from(Vector3::from_fn(|k, _| {
                if corner >> k & 1 == 1 { hi[k] } else { lo[k] }
            }));
            let world = pose * body;
            let nearest = found
                .iter()
                .map(|p| (p - world).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-12, "corner {corner} off by {nearest}");
        }
    }

    /// A camera and a box `lo..hi` placed at `pose`.
    struct Sighting {
        camera: PinholeCamera,
        lo: Point3<f64>,
        hi: Point3<f64>,
        pose: Isometry3<f64>,
    }

    /// A camera over the table looking at it, and a box placed at random
    /// near it: inside the view, across its edges or beside it.
    fn camera_and_box(rng: &mut ChaCha8Rng) -> Option<Sighting> {
        let eye = Point3::new(
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(0.05..0.6),
        );
        let target = Point3::new(
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
            0.0,
        );
        let camera = look_at(&eye, &target, &Vector3::y(), &Intrinsics::default())?;
        let pose = Isometry3::new(
            Vector3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(0.0..0.1),
            ) - eye.coords,
            Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0)),
        );
        let half = Vector3::from_fn(|_, _| rng.random_range(0.002..0.05));
        Some(Sighting {
            camera,
            lo: Point3::from(-half),
            hi: Point3::from(half),
            pose,
        })
    }

    /// A box that `box_misses` skips has no vertex in the frustum, and it
    /// skips most boxes that have none: seeded cameras and boxes over a
    /// table, about two thirds of them out of view.
    #[test]
    fn a_box_that_misses_the_frustum_has_no_vertices_in_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        let (mut missed, mut empty, mut seen) = (0, 0, 0);
        for _ in 0..2000 {
            let Some(Sighting {
                camera,
                lo,
                hi,
                pose,
            }) = camera_and_box(&mut rng)
            else {
                continue;
            };
            let frustum = frustum(&camera, &camera.pose.rotation);
            let body = oriented_box(&lo, &hi, &pose);
            let mut planes = frustum.to_vec();
            planes.extend(body);
            let vertices = polytope_vertices(&planes);
            if box_misses(&frustum, &body, &box_corners(&lo, &hi, &pose)) {
                assert!(vertices.is_empty(), "a skipped box has {vertices:?}");
                missed += 1;
            } else if vertices.is_empty() {
                empty += 1;
            } else {
                seen += 1;
            }
        }
        assert!(seen > 200 && missed > 200, "{seen} seen, {missed} skipped");
        // Boxes beside a corner of the frustum miss it without lying beyond
        // one plane; the test does not catch those, which costs time only.
        assert!(
            empty < missed / 4,
            "{empty} missed but not skipped, {missed} skipped"
        );
    }

    /// The renderer's fast path against the reference it replaced: the
    /// vertices found by clipping span the polytope that the plane triples
    /// cut out, along every direction, to rounding.
    #[test]
    fn clipping_the_box_cuts_out_the_polytope_the_plane_triples_do() {
        let mut rng = ChaCha8Rng::seed_from_u64(19);
        let directions: Vec<Vector3<f64>> = (0..32)
            .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)).normalize())
            .chain([Vector3::x(), Vector3::y(), Vector3::z()])
            .collect();
        let support = |points: &[Point3<f64>], d: &Vector3<f64>| {
            points
                .iter()
                .map(|p| d.dot(&p.coords))
                .fold(f64::MIN, f64::max)
        };
        let (mut compared, mut around_the_near_plane) = (0, 0);
        for trial in 0..2000 {
            let Some(Sighting {
                camera,
                lo,
                hi,
                mut pose,
            }) = camera_and_box(&mut rng)
            else {
                continue;
            };
            // Every fourth box sits over the camera centre, so that corners
            // of the frustum (its near face) lie inside it.
            if trial % 4 == 0 {
                pose.translation.vector = Vector3::from_fn(|_, _| rng.random_range(-1e-3..1e-3));
            }
            let frustum = frustum(&camera, &camera.pose.rotation);
            let body = oriented_box(&lo, &hi, &pose);
            let mut planes = frustum.to_vec();
            planes.extend(body);
            let solved = polytope_vertices(&planes);
            let mut clipped = Vec::new();
            let corners_of_frustum = polytope_vertices(&frustum);
            let corners_inside = corners_of_frustum
                .iter()
                .any(|v| body.iter().all(|h| h.holds(v, 0.0)));
            clipped_box_vertices(
                &frustum,
                &corners_of_frustum,
                &body,
                &box_corners(&lo, &hi, &pose),
                &mut clipped,
            );
            // Where one finds nothing, the other may find only a sliver
            // within tolerance of touching.
            let extent = |points: &[Point3<f64>]| {
                directions
                    .iter()
                    .map(|d| support(points, d) + support(points, &-d))
                    .fold(0.0, f64::max)
            };
            if solved.is_empty() || clipped.is_empty() {
                let other = if solved.is_empty() { &clipped } else { &solved };
                assert!(other.is_empty() || extent(other) < 1e-8, "{other:?}");
                continue;
            }
            for d in &directions {
                let (a, b) = (support(&solved, d), support(&clipped, d));
                assert!((a - b).abs() < 1e-9, "along {d}: {a} solved, {b} clipped");
            }
            compared += 1;
            around_the_near_plane += usize::from(corners_inside);
        }
        assert!(
            compared > 200 && around_the_near_plane > 100,
            "{compared} compared, {around_the_near_plane} around the near plane"
        );
    }

    #[test]
    fn disjoint_half_spaces_have_no_vertices() {
        let mut planes = unit_cube().to_vec();
        planes.push(HalfSpace {
            normal: Vector3::x(),
            offset: -2.0,
        });
        assert!(polytope_vertices(&planes).is_empty());
    }

    proptest! {
        /// The hull of the vertices is the polytope: random points in
        /// frustum ∩ box (by rejection) are all inside the vertices' light
        /// window, and every vertex lies in every half-space.
        #[test]
        fn the_fitted_window_holds_every_visible_point(
            ex in -0.3f64..0.3, ey in -0.3f64..0.3, ez in 0.1f64..0.6,
            tx in -0.2f64..0.2, ty in -0.2f64..0.2,
            lx in -1.0f64..1.0, ly in -1.0f64..1.0,
            yaw in -1.0f64..1.0, seed in 0u64..1000,
        ) {
            let eye = Point3::new(ex, ey, ez);
            let Some(camera) = look_at(
                &eye, &Point3::new(tx, ty, 0.0), &Vector3::y(), &Intrinsics::default(),
            ) else { return Ok(()) };
            let pose = Isometry3::new(Vector3::new(0.0, 0.0, -0.01), Vector3::z() * yaw);
            let (lo, hi) = (Point3::new(-0.3, -0.2, -0.01), Point3::new(0.3, 0.2, 0.01));
            // Drawn relative to the camera centre, as the renderer does.
            let shift = Isometry3::translation(-ex, -ey, -ez);
            let body = oriented_box(&lo, &hi, &(shift * pose));
            let mut planes = frustum(&camera, &camera.pose.rotation).to_vec();
            planes.extend(body);
            let vertices = polytope_vertices(&planes);
            for v in &vertices {
                prop_assert!(planes.iter().all(|h| h.holds(v, 1e-9)));
            }
            let travel = Vector3::new(lx, ly, -1.0);
            let casters = Bounds { centre: Point3::new(-ex, -ey, -ez), radius: 0.4 };
            let Some(view) = fit(&vertices, &casters, &travel, 0.0) else {
                return Ok(());
            };
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..200 {
                let b = Point3::new(
                    rng.random_range(lo.x..hi.x),
                    rng.random_range(lo.y..hi.y),
                    rng.random_range(lo.z..hi.z),
                );
                let p = shift * pose * b;
                if !planes.iter().all(|h| h.holds(&p, 0.0)) {
                    continue;
                }
                let q = view.light_from_world * p.to_homogeneous();
                prop_assert!(q.x.abs() <= 1.0 + 1e-9 && q.y.abs() <= 1.0 + 1e-9);
                prop_assert!((0.0..=1.0).contains(&q.z));
            }
        }
    }

    #[test]
    fn from_above_the_window_is_the_footprint_of_the_view() {
        // 0.2 m above a table, looking straight down, light straight down:
        // the window is the image's footprint on the table top.
        let intrinsics = Intrinsics::default();
        let camera = look_at(
            &Point3::new(0.0, 0.0, 0.2),
            &Point3::origin(),
            &Vector3::y(),
            &intrinsics,
        )
        .unwrap();
        let shift = Isometry3::translation(0.0, 0.0, -0.2);
        let table = oriented_box(
            &Point3::new(-0.3, -0.2, -0.02),
            &Point3::new(0.3, 0.2, 0.0),
            &shift,
        );
        let mut planes = frustum(&camera, &camera.pose.rotation).to_vec();
        planes.extend(table);
        let vertices = polytope_vertices(&planes);
        let casters = Bounds {
            centre: Point3::new(0.0, 0.0, -0.21),
            radius: 0.37,
        };
        let view = fit(&vertices, &casters, &-Vector3::z(), 0.0).unwrap();
        // The far side of the table top is 0.22 m away.
        let width = 320.0 * 0.22 / intrinsics.fx;
        let height = 240.0 * 0.22 / intrinsics.fy;
        let [a, b] = view.extent;
        let (a, b) = (a.max(b), a.min(b));
        assert!(
            (a - width).abs() < 1e-9 && (b - height).abs() < 1e-9,
            "{a} {b}"
        );
    }

    #[test]
    fn depth_grows_along_the_light_across_the_casters() {
        let casters = Bounds {
            centre: Point3::new(0.1, 0.0, 0.0),
            radius: 0.5,
        };
        let travel = Vector3::new(0.3, -0.2, -1.0);
        let view = fit(&[Point3::origin()], &casters, &travel, 0.01).unwrap();
        let t = travel.normalize();
        let first = view.light_from_world * (casters.centre - t * 0.5).to_homogeneous();
        let last = view.light_from_world * (casters.centre + t * 0.5).to_homogeneous();
        assert!(first.z.abs() < 1e-12 && (last.z - 1.0).abs() < 1e-12);
        let seen = view.light_from_world * Point3::origin().to_homogeneous();
        assert!(seen.x.abs() < 1e-12 && seen.y.abs() < 1e-12);
        assert!(view.extent.iter().all(|e| (e - 0.02).abs() < 1e-12));
    }

    #[test]
    fn the_resolution_keeps_texels_a_third_of_the_penumbra_up_to_the_map() {
        assert_eq!(resolution(0.25, 0.003, 512), 250);
        assert_eq!(resolution(0.2509, 0.003, 512), 250);
        assert_eq!(resolution(0.25, 0.003, 128), 128);
        assert_eq!(resolution(0.25, 0.0, 512), 512);
        assert_eq!(resolution(1e-6, 0.003, 512), 1);
        // Each texel is at least a third of the penumbra long, and one more
        // texel would make them shorter.
        for k in 0..2000 {
            let extent = 1e-3 * (1.0 + f64::from(k) * 0.137);
            let texels = resolution(extent, 0.003, 4096);
            assert!(extent / f64::from(texels) >= 0.001 * (1.0 - 1e-12));
            assert!(extent / f64::from(texels + 1) < 0.001, "{extent}: {texels}");
        }
    }

    /// Texel (i, j) of `map`, the indices clamped to the map as the
    /// sampler's clamp-to-edge does.
    fn texel(map: &[[f32; 8]; 8], i: f32, j: f32) -> f32 {
        map[j.clamp(0.0, 7.0) as usize][i.clamp(0.0, 7.0) as usize]
    }

    /// The bilinear lookup of `map` at `x` texels (texel centres at k + ½).
    fn bilinear(map: &[[f32; 8]; 8], x: [f32; 2]) -> f32 {
        let at = |i, j| texel(map, i, j);
        let (u, v) = (x[0] - 0.5, x[1] - 0.5);
        let (i, j) = (u.floor(), v.floor());
        let (f, g) = (u - i, v - j);
        (1.0 - g) * ((1.0 - f) * at(i, j) + f * at(i + 1.0, j))
            + g * ((1.0 - f) * at(i, j + 1.0) + f * at(i + 1.0, j + 1.0))
    }

    /// `lit_fraction` of scene.wgsl, step by step: the nine texels' weights.
    fn nine_texels(map: &[[f32; 8]; 8], t: [f32; 2], a: [f32; 2]) -> f32 {
        let weights = |k: usize| {
            let below = t[k] - 0.5 - a[k];
            let above = t[k] - 0.5 + a[k];
            let base = below.floor();
            let f = below - base;
            let g = above - above.floor();
            let same = above.floor() == base;
            let w0 = 1.0 - f + if same { 1.0 - g } else { 0.0 };
            let w1 = f + if same { g } else { 1.0 - g };
            let w2 = if same { 0.0 } else { g };
            (base, [w0, w1, w2])
        };
        let ((i, wx), (j, wy)) = (weights(0), weights(1));
        let mut sum = 0.0;
        for (dj, wy) in wy.iter().enumerate() {
            for (di, wx) in wx.iter().enumerate() {
                sum += wy * wx * texel(map, i + di as f32, j + dj as f32);
            }
        }
        0.25 * sum
    }

    #[test]
    fn nine_texels_weigh_what_four_bilinear_taps_half_a_texel_apart_do() {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        let mut worst = 0.0f32;
        for _ in 0..20_000 {
            let mut map = [[0.0f32; 8]; 8];
            for cell in map.iter_mut().flatten() {
                *cell = f32::from(u8::from(rng.random_bool(0.5)));
            }
            // Near the edges too, where the sampler clamps.
            let t = [
                rng.random_range(-0.5..8.5f32),
                rng.random_range(-0.5..8.5f32),
            ];
            let a = [
                rng.random_range(0.0..=0.5f32),
                rng.random_range(0.0..=0.5f32),
            ];
            let taps = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
                .map(|(sx, sy)| bilinear(&map, [t[0] + sx * a[0], t[1] + sy * a[1]]));
            let reference = 0.25 * taps.iter().sum::<f32>();
            worst = worst.max((nine_texels(&map, t, a) - reference).abs());
        }
        assert!(worst < 1e-5, "{worst}");
    }

    #[test]
    fn enclosing_holds_every_sphere() {
        let spheres = [
            (Point3::new(0.0, 0.0, 0.0), 0.5),
            (Point3::new(1.0, 0.2, 0.1), 0.05),
            (Point3::new(-0.3, 0.4, 0.0), 0.2),
        ];
        let b = Bounds::enclosing(&spheres).unwrap();
        for (c, r) in spheres {
            assert!((c - b.centre).norm() + r <= b.radius + 1e-12);
        }
        assert!(Bounds::enclosing(&[]).is_none());
    }
}
