//! The whole method on the simulated cell: teach by perturbation, servo
//! from seeded coarse starts with the hand camera alone, score by `Truth`
//! — with the nominal camera mount and a changed one (no calibration).

use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::servo::{PlanarConfig, PlanarServo};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{Cell, Scenario, Testbed, Truth, parts::catalogue, random_camera_mount};
use rand::{Rng, SeedableRng};

const APPROACH: f64 = 0.05;

fn approach(dx: f64, dy: f64, dtheta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, -APPROACH),
        UnitQuaternion::identity(),
    ) * Isometry3::new(Vector3::new(dx, dy, 0.0), Vector3::new(0.0, 0.0, dtheta))
}

/// Teaches on part `part` with `mount`, then runs `trials` seeded starts;
/// returns how many ended within 0.5 mm and 0.5° and the images each took.
fn positioned(part: usize, mount: Option<Isometry3<f64>>, trials: usize) -> (usize, Vec<usize>) {
    let mut builder = Scenario::builder()
        .parts(vec![catalogue()[part].clone()])
        .seed(11);
    if let Some(m) = mount {
        builder = builder.camera_mount(m);
    }
    let testbed = Testbed::new(builder.build().unwrap()).unwrap();
    let mut cell = Cell::new(testbed, Renderer::new(RenderConfig::default()).unwrap());
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0)).unwrap();
    let servo =
        PlanarServo::teach(&mut cell, Preprocessor::default(), PlanarConfig::default()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut ok, mut images) = (0, Vec::new());
    for _ in 0..trials {
        let start = approach(
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-12f64..12.0).to_radians(),
        );
        Truth::place_tool(cell.testbed_mut(), &start).unwrap();
        let report = servo.run(&mut cell).unwrap();
        let e = Truth::error(cell.testbed());
        ok +=
            usize::from(e.translation.xy().norm() <= 0.5e-3 && e.yaw.abs() <= 0.5f64.to_radians());
        images.push(report.images);
    }
    (ok, images)
}

#[test]
fn a_taught_slat_is_reached_within_half_a_millimetre_and_degree() {
    let (ok, mut images) = positioned(6, None, 12);
    images.sort_unstable();
    assert!(ok >= 12, "{ok}/12 positioned");
    assert!(images[images.len() / 2] <= 5, "median images {images:?}");
}

#[test]
fn a_changed_camera_mount_needs_only_reteaching() {
    let (ok, _) = positioned(8, Some(random_camera_mount(5, 0.01, 0.1)), 8);
    assert!(ok >= 8, "{ok}/8 positioned with a changed mount");
}

#[test]
fn a_part_out_of_view_is_a_typed_error() {
    let testbed = Testbed::new(
        Scenario::builder()
            .parts(vec![catalogue()[6].clone()])
            .build()
            .unwrap(),
    )
    .unwrap();
    let mut cell = Cell::new(testbed, Renderer::new(RenderConfig::default()).unwrap());
    // 15 cm to the side: the slat leaves the image.
    Truth::place_tool(cell.testbed_mut(), &approach(0.15, 0.0, 0.0)).unwrap();
    let err = PlanarServo::teach(&mut cell, Preprocessor::default(), PlanarConfig::default())
        .unwrap_err();
    assert!(
        matches!(err, eyeinhand::servo::ServoError::OutOfView),
        "{err}"
    );
}
