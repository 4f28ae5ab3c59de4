//! Triangle meshes: the one geometry that both the renderer draws and the
//! physics turns into colliders.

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

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// Signed volume by the divergence theorem: positive only when every
    /// triangle winds counter-clockwise seen from outside.
    fn signed_volume(mesh: &TriMesh) -> f64 {
        mesh.indices
            .chunks_exact(3)
            .map(|t| {
                let p = |i: u32| Vector3::from(mesh.positions[i as usize]).cast::<f64>();
                p(t[0]).dot(&p(t[1]).cross(&p(t[2]))) / 6.0
            })
            .sum()
    }

    #[test]
    fn cuboid_is_closed_outward_and_has_its_volume() {
        let mesh = TriMesh::cuboid([0.01, 0.02, 0.03]);
        let v = signed_volume(&mesh);
        assert!((v - 8.0 * 0.01 * 0.02 * 0.03).abs() < 1e-9, "{v}");
        assert_eq!(mesh.triangle_count(), 12);
    }

    #[test]
    fn cylinder_is_outward_and_close_to_its_volume() {
        let mesh = TriMesh::cylinder(0.01, 0.02, 64);
        let v = signed_volume(&mesh);
        let exact = std::f64::consts::PI * 1e-4 * 0.04;
        assert!(
            v > 0.0 && (v - exact).abs() / exact < 0.01,
            "{v} vs {exact}"
        );
    }
}
