//! The light's view for the shadow map: an orthographic box along the
//! light direction that just holds the bounding sphere of the scene.

use nalgebra::{Matrix4, Point3, Vector3};

/// A sphere that holds every instance of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub centre: Point3<f64>,
    pub radius: f64,
}

impl Bounds {
    /// The smallest sphere about the centre of the spheres' bounding box
    /// that holds them all (not the minimal sphere, but within a factor
    /// √3 of it, which is what a shadow map needs).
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

/// World to light clip space: x, y in [−1, 1] across the sphere as seen
/// along `travel` (the direction the light travels), depth in [0, 1] from
/// the sphere's light-facing end to its far end.
pub(crate) fn light_from_world(bounds: &Bounds, travel: &Vector3<f64>) -> Matrix4<f64> {
    let z = travel.normalize();
    // Any axis not parallel to z gives an orthonormal basis.
    let helper = if z.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    let (r, c) = (bounds.radius.max(1e-9), bounds.centre.coords);
    Matrix4::new(
        x.x / r,
        x.y / r,
        x.z / r,
        -x.dot(&c) / r, //
        y.x / r,
        y.y / r,
        y.z / r,
        -y.dot(&c) / r, //
        z.x / (2.0 * r),
        z.y / (2.0 * r),
        z.z / (2.0 * r),
        0.5 - z.dot(&c) / (2.0 * r), //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_sphere_fits_the_light_box_and_depth_grows_along_the_light(
            cx in -1.0f64..1.0, cy in -1.0f64..1.0, r in 0.01f64..2.0,
            dx in -1.0f64..1.0, dy in -1.0f64..1.0, dz in -1.0f64..-0.1,
            px in -1.0f64..1.0, py in -1.0f64..1.0, pz in -1.0f64..1.0,
        ) {
            let bounds = Bounds { centre: Point3::new(cx, cy, 0.1), radius: r };
            let travel = Vector3::new(dx, dy, dz);
            let m = light_from_world(&bounds, &travel);
            let offset = Vector3::new(px, py, pz);
            let p = bounds.centre + offset.normalize() * r * 0.999;
            let q = m * p.to_homogeneous();
            prop_assert!(q.x.abs() <= 1.0 && q.y.abs() <= 1.0 && (0.0..=1.0).contains(&q.z));
            let further = m * (p + travel.normalize() * 1e-3).to_homogeneous();
            prop_assert!(further.z > q.z);
        }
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
