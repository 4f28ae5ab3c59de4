//! The test scene of the renderer's tests, bench and example: the paper's
//! cell in small — a grey granular table and ten Baufix-like parts (cubes,
//! slats, bolts, nuts) in the colours of Fig. 14 — until the testbed's
//! catalogue lands.
#![allow(dead_code)]

use eyeinhand::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::sim::{
    Instance, Lighting, Material, MeshId, PinholeCamera, SceneSnapshot, Surface, TriMesh,
};
use std::collections::BTreeMap;
use std::sync::Arc;

pub const TABLE: MeshId = MeshId(0);
pub const CUBE: MeshId = MeshId(1);
pub const SLAT: MeshId = MeshId(2);
pub const BOLT: MeshId = MeshId(3);
pub const NUT: MeshId = MeshId(4);

/// Half thickness of the table; its top is the plane z = 0.
pub const TABLE_HALF_THICKNESS: f64 = 0.01;

pub fn meshes() -> BTreeMap<MeshId, Arc<TriMesh>> {
    [
        (
            TABLE,
            TriMesh::cuboid([0.3, 0.2, TABLE_HALF_THICKNESS as f32]),
        ),
        (CUBE, TriMesh::cuboid([0.0125; 3])),
        (SLAT, TriMesh::cuboid([0.035, 0.006, 0.002])),
        (BOLT, TriMesh::cylinder(0.004, 0.018, 24)),
        (NUT, TriMesh::cylinder(0.008, 0.004, 6)),
    ]
    .into_iter()
    .map(|(id, mesh)| (id, Arc::new(mesh)))
    .collect()
}

pub fn table_material(seed: u64) -> Material {
    Material {
        colour: [0.32, 0.32, 0.31],
        specular: 0.04,
        shininess: 6.0,
        surface: Surface::Granular {
            seed,
            grain: 0.0015,
            contrast: 0.3,
        },
        soiled: true,
    }
}

pub fn plastic(colour: [f32; 3]) -> Material {
    Material {
        colour,
        specular: 0.4,
        shininess: 80.0,
        surface: Surface::Smooth,
        soiled: true,
    }
}

pub const RED: [f32; 3] = [0.75, 0.04, 0.03];
pub const YELLOW: [f32; 3] = [0.85, 0.62, 0.02];
pub const BLUE: [f32; 3] = [0.03, 0.12, 0.6];
pub const GREEN: [f32; 3] = [0.05, 0.45, 0.08];
pub const ORANGE: [f32; 3] = [0.85, 0.25, 0.02];

/// The pose of a part resting on the table at (x, y), turned by `yaw`.
fn resting(x: f64, y: f64, half_height: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, half_height),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

/// Table plus ten parts; the yellow cube of Fig. 3 sits at the origin.
pub fn cell(seed: u64, camera: PinholeCamera) -> SceneSnapshot {
    let lying = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    let mut instances = vec![Instance {
        mesh: TABLE,
        pose: Isometry3::translation(0.0, 0.0, -TABLE_HALF_THICKNESS),
        material: table_material(seed),
    }];
    let parts = [
        (CUBE, resting(0.0, 0.0, 0.0125, 0.3), YELLOW),
        (CUBE, resting(0.07, 0.05, 0.0125, -0.5), RED),
        (CUBE, resting(-0.08, -0.04, 0.0125, 1.1), BLUE),
        (SLAT, resting(0.05, -0.06, 0.002, 0.8), YELLOW),
        (SLAT, resting(-0.06, 0.06, 0.002, -0.2), RED),
        (SLAT, resting(-0.1, 0.01, 0.002, 1.6), GREEN),
        (NUT, resting(0.1, -0.02, 0.004, 0.2), ORANGE),
        (NUT, resting(-0.03, -0.08, 0.004, 0.9), GREEN),
        (BOLT, resting(0.03, 0.08, 0.004, 0.4) * lying, RED),
        (BOLT, resting(0.11, 0.07, 0.004, -1.0) * lying, BLUE),
    ];
    instances.extend(parts.into_iter().map(|(mesh, pose, colour)| Instance {
        mesh,
        pose,
        material: plastic(colour),
    }));
    SceneSnapshot {
        meshes: meshes(),
        textures: Default::default(),
        instances,
        camera,
        lighting: Lighting::default(),
    }
}

/// The hand camera over the cube at the origin: `height` metres above the
/// table, looking down, turned by `yaw` about the vertical.
pub fn tool_pose_over(x: f64, y: f64, height: f64, yaw: f64) -> Isometry3<f64> {
    // Tool z points down (the approach direction), as on the PUMA's flange.
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Isometry3::from_parts(
        Translation3::new(x, y, height),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * down,
    )
}

/// A point on the table top.
pub fn on_table(x: f64, y: f64) -> Point3<f64> {
    Point3::new(x, y, 0.0)
}
