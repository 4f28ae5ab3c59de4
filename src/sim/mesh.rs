//! Triangle meshes: the one geometry that both the renderer draws and the
//! physics turns into colliders.

use super::SimError;
use super::polygon;
use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// An indexed triangle mesh in its own body frame, metres.
///
/// Triangles wind counter-clockwise seen from outside (the renderer culls
/// back faces); `normals[i]` is the unit normal at `positions[i]`. Sharp
/// edges are made by separate vertices with separate normals.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<[f32; 3]>,
    /// Three indices into `positions` per triangle.
    pub indices: Vec<u32>,
}

impl TriMesh {
    /// A box centred on the origin with the given half extents.
    pub fn cuboid(half_extents: [f32; 3]) -> Self {
        let [hx, hy, hz] = half_extents;
        let mut mesh = TriMesh::default();
        // Each face: its outward normal and two in-plane axes u, v with u × v = n.
        let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
            ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
            ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
            ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
            ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ];
        let h = [hx, hy, hz];
        for (n, u, v) in faces {
            let base = mesh.positions.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let p: [f32; 3] = std::array::from_fn(|i| (n[i] + su * u[i] + sv * v[i]) * h[i]);
                mesh.positions.push(p);
                mesh.normals.push(n);
            }
            mesh.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        mesh
    }

    /// A cylinder about the z axis, centred on the origin, with `segments`
    /// facets around (at least 3).
    pub fn cylinder(radius: f32, half_height: f32, segments: u32) -> Self {
        let segments = segments.max(3);
        let mut mesh = TriMesh::default();
        let ring: Vec<(f32, f32)> = (0..segments)
            .map(|i| {
                let a = std::f32::consts::TAU * i as f32 / segments as f32;
                (a.cos(), a.sin())
            })
            .collect();
        // Side: smooth normals.
        for &(c, s) in &ring {
            mesh.positions.push([radius * c, radius * s, -half_height]);
            mesh.normals.push([c, s, 0.0]);
            mesh.positions.push([radius * c, radius * s, half_height]);
            mesh.normals.push([c, s, 0.0]);
        }
        for i in 0..segments {
            let j = (i + 1) % segments;
            let (b0, t0, b1, t1) = (2 * i, 2 * i + 1, 2 * j, 2 * j + 1);
            mesh.indices.extend_from_slice(&[b0, b1, t1, b0, t1, t0]);
        }
        // Caps: flat normals, fans around a centre vertex.
        for (z, nz) in [(half_height, 1.0f32), (-half_height, -1.0)] {
            let centre = mesh.positions.len() as u32;
            mesh.positions.push([0.0, 0.0, z]);
            mesh.normals.push([0.0, 0.0, nz]);
            for &(c, s) in &ring {
                mesh.positions.push([radius * c, radius * s, z]);
                mesh.normals.push([0.0, 0.0, nz]);
            }
            for i in 0..segments {
                let a = centre + 1 + i;
                let b = centre + 1 + (i + 1) % segments;
                if nz > 0.0 {
                    mesh.indices.extend_from_slice(&[centre, a, b]);
                } else {
                    mesh.indices.extend_from_slice(&[centre, b, a]);
                }
            }
        }
        mesh
    }

    /// Enclosed volume by the divergence theorem, m³: positive only when
    /// the mesh is closed and every triangle winds counter-clockwise seen
    /// from outside, which makes it a check of both.
    pub fn signed_volume(&self) -> f64 {
        self.indices
            .chunks_exact(3)
            .map(|t| {
                let p = |i: u32| {
                    let [x, y, z] = self.positions.get(i as usize).copied().unwrap_or_default();
                    nalgebra::Vector3::new(f64::from(x), f64::from(y), f64::from(z))
                };
                p(t[0]).dot(&p(t[1]).cross(&p(t[2]))) / 6.0
            })
            .sum()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// A prism: the 2-D `outline` (x, y) with `holes` cut through it,
    /// extruded along z from −`half_height` to +`half_height`.
    ///
    /// Outline and holes are simple polygons (no repeated closing vertex);
    /// either winding is accepted. Side walls have flat normals per edge;
    /// the caps are triangulated by ear clipping, with each hole joined to
    /// the outline by a bridge edge (Eberly, "Triangulation by Ear
    /// Clipping").
    pub fn extrusion(
        outline: &[[f64; 2]],
        holes: &[Vec<[f64; 2]>],
        half_height: f64,
    ) -> Result<Self, SimError> {
        if !(half_height.is_finite() && half_height > 0.0) {
            return Err(geometry_err("extrusion half height must be positive"));
        }
        let outer = polygon::oriented(outline, true)?;
        let holes: Vec<Vec<[f64; 2]>> = holes
            .iter()
            .map(|h| polygon::oriented(h, false))
            .collect::<Result<_, _>>()?;
        let cap = polygon::triangulate(&outer, &holes)?;
        let mut mesh = TriMesh::default();
        let h = half_height as f32;
        for (z, up) in [(h, true), (-h, false)] {
            let base = mesh.positions.len() as u32;
            for p in &cap.vertices {
                mesh.positions.push([p[0] as f32, p[1] as f32, z]);
                mesh.normals.push([0.0, 0.0, if up { 1.0 } else { -1.0 }]);
            }
            for t in cap.triangles.chunks_exact(3) {
                let (a, b, c) = (base + t[0], base + t[1], base + t[2]);
                if up {
                    mesh.indices.extend_from_slice(&[a, b, c]);
                } else {
                    mesh.indices.extend_from_slice(&[a, c, b]);
                }
            }
        }
        // Outline counter-clockwise and holes clockwise: walking each ring
        // forward, the solid lies to the left, so the outward normal of edge
        // p -> q is (dy, -dx).
        for ring in std::iter::once(&outer).chain(holes.iter()) {
            for i in 0..ring.len() {
                let p = ring[i];
                let q = ring[(i + 1) % ring.len()];
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                let len = (dx * dx + dy * dy).sqrt();
                let n = [(dy / len) as f32, (-dx / len) as f32, 0.0];
                let base = mesh.positions.len() as u32;
                for (pt, z) in [(p, -h), (q, -h), (q, h), (p, h)] {
                    mesh.positions.push([pt[0] as f32, pt[1] as f32, z]);
                    mesh.normals.push(n);
                }
                mesh.indices.extend_from_slice(&[
                    base,
                    base + 1,
                    base + 2,
                    base,
                    base + 2,
                    base + 3,
                ]);
            }
        }
        Ok(mesh)
    }

    /// A regular hexagonal prism about the z axis, centred on the origin,
    /// with two flats facing ±y (`across_flats` is their distance).
    pub fn hex_prism(across_flats: f64, half_height: f64) -> Result<Self, SimError> {
        if !(across_flats.is_finite() && across_flats > 0.0) {
            return Err(geometry_err("hexagon across flats must be positive"));
        }
        Self::extrusion(&hexagon(across_flats), &[], half_height)
    }

    /// The mesh with every vertex and normal moved by `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let pose = pose.cast::<f32>();
        TriMesh {
            positions: self
                .positions
                .iter()
                .map(|p| (pose * Point3::from(*p)).coords.into())
                .collect(),
            normals: self
                .normals
                .iter()
                .map(|n| (pose.rotation * Vector3::from(*n)).into())
                .collect(),
            indices: self.indices.clone(),
        }
    }

    /// Appends `other` to this mesh (one mesh of several solids).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// Lowest and highest vertex, or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(lo, hi), p| {
            (
                std::array::from_fn(|i| lo[i].min(p[i])),
                std::array::from_fn(|i| hi[i].max(p[i])),
            )
        }))
    }
}

/// The six corners of a regular hexagon with flats facing ±y, counter-clockwise.
pub fn hexagon(across_flats: f64) -> Vec<[f64; 2]> {
    let r = across_flats / 3f64.sqrt();
    (0..6)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_3 * i as f64;
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}

/// A circle of `segments` corners (at least 3), counter-clockwise.
pub fn circle(centre: [f64; 2], radius: f64, segments: usize) -> Vec<[f64; 2]> {
    let n = segments.max(3);
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
        })
        .collect()
}

/// A stadium (a rectangle with semicircular ends) along x, centred on the
/// origin: `length` end to end, `width` across, `segments` corners per end.
pub fn stadium(length: f64, width: f64, segments: usize) -> Vec<[f64; 2]> {
    let r = width / 2.0;
    let c = (length / 2.0 - r).max(0.0);
    let n = segments.max(2);
    let mut v = Vec::with_capacity(2 * (n + 1));
    for (cx, start) in [
        (c, -std::f64::consts::FRAC_PI_2),
        (-c, std::f64::consts::FRAC_PI_2),
    ] {
        for i in 0..=n {
            let a = start + std::f64::consts::PI * i as f64 / n as f64;
            v.push([cx + r * a.cos(), r * a.sin()]);
        }
    }
    v
}

fn geometry_err(what: &str) -> SimError {
    SimError::Geometry { what: what.into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuboid_is_closed_outward_and_has_its_volume() {
        let mesh = TriMesh::cuboid([0.01, 0.02, 0.03]);
        let v = mesh.signed_volume();
        assert!((v - 8.0 * 0.01 * 0.02 * 0.03).abs() < 1e-9, "{v}");
        assert_eq!(mesh.triangle_count(), 12);
    }

    #[test]
    fn cylinder_is_outward_and_close_to_its_volume() {
        let mesh = TriMesh::cylinder(0.01, 0.02, 64);
        let v = mesh.signed_volume();
        let exact = std::f64::consts::PI * 1e-4 * 0.04;
        assert!(
            v > 0.0 && (v - exact).abs() / exact < 0.01,
            "{v} vs {exact}"
        );
    }

    #[test]
    fn hex_prism_and_holed_extrusion_have_their_volumes() {
        let af = 0.014;
        let hex = TriMesh::hex_prism(af, 0.004).unwrap();
        let exact = 3f64.sqrt() / 2.0 * af * af * 0.008;
        assert!((hex.signed_volume() - exact).abs() < 1e-6 * exact);
        let square = [[0.0, 0.0], [0.02, 0.0], [0.02, 0.02], [0.0, 0.02]];
        let hole = vec![
            [0.005, 0.005],
            [0.005, 0.015],
            [0.015, 0.015],
            [0.015, 0.005],
        ];
        let m = TriMesh::extrusion(&square, &[hole], 0.001).unwrap();
        let exact = (4e-4 - 1e-4) * 0.002;
        assert!(
            (m.signed_volume() - exact).abs() < 1e-6 * exact,
            "{}",
            m.signed_volume()
        );
        assert!(m.normals.iter().all(|n| {
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            (l - 1.0).abs() < 1e-5
        }));
        assert!(TriMesh::extrusion(&square, &[], 0.0).is_err());
        assert!(TriMesh::hex_prism(f64::NAN, 0.01).is_err());
    }
}
