//! What the two six-DOF cascade tests share: the approach pose moved in
//! all six degrees of freedom, the seeded starts (±5 mm x/y, ±15 mm
//! height, ±12° θ, ±8° tilt about the tool's x and y axes) and the
//! tolerance (0.5 mm, 0.5°, 0.5° of tilt) they are scored by; and their
//! 3-hole slat's cell with the tool at the goal.

use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::{DEFAULT_APPROACH, PoseError};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The 3-hole slat's cell (scene seed 100), the tool at the goal.
pub fn slat_cell_at_goal() -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(100)
        .build()
        .unwrap();
    let mut cell = Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    Truth::place_tool(cell.testbed_mut(), &approach([0.0; 6])).unwrap();
    cell
}

/// The approach pose in the grasp frame, moved by
/// `T(dx, dy, dz) · Rz(θ) · R(rx, ry)` in the tool frame.
pub fn approach(p: [f64; 6]) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH)
        * Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, p[3])),
        )
        * Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_scaled_axis(Vector3::new(p[4], p[5], 0.0)),
        )
}

/// A seeded start off in all six degrees of freedom.
pub fn start(rng: &mut ChaCha8Rng) -> [f64; 6] {
    [
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-15e-3..15e-3),
        rng.random_range(-12f64..12.0).to_radians(),
        rng.random_range(-8f64..8.0).to_radians(),
        rng.random_range(-8f64..8.0).to_radians(),
    ]
}

/// Whether the tool ended within `slack` times the tolerance.
pub fn within(e: &PoseError, slack: f64) -> bool {
    e.translation.xy().norm() <= 0.5e-3 * slack
        && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3 * slack
        && e.yaw.abs() <= (0.5 * slack).to_radians()
        && e.tilt <= (0.5 * slack).to_radians()
}
