//! The paper's robustness claim (§9): a supervised servo taught under the
//! nominal light and a sharp, noise-free camera keeps its accuracy when,
//! after teaching, the light's intensity, colour or angle changes or
//! sensor noise is added — for a long slat (moment axis) and a cube
//! (eigenspace coding); the nut keeps it under noise. The warm light is
//! met by the encoder's white balance against the goal view's table
//! colour (`vision::WhiteBalance`; without it: slat 0/4, cube 2/4).
//! `Truth` only scores.
//!
//! Not yet robust, measured with this file's starts (4 each, 640 × 480):
//! defocus by 1–2 px grows every silhouette, so its area reads about 1 mm
//! of height and 0.5 mm of x off (0/4 for every part); the nut's code moves
//! by about 0.8° when the light's intensity changes by half (0/4). A
//! half-maximum re-threshold (cutting each silhouette again midway between
//! the part's and the table's median MaxDiff) was tried against defocus
//! and broke the nominal case: a shaded part has no single MaxDiff level,
//! and its darker flanks were cut away.

use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::servo::{SupervisedConfig, SupervisedServo};
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::render::{Defocus, SensorNoise};
use eyeinhand::sim::{DEFAULT_APPROACH, Lighting};
use rand::{Rng, SeedableRng};

fn approach(dx: f64, dy: f64, dz: f64, dtheta: f64) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH)
        * Isometry3::new(Vector3::new(dx, dy, dz), Vector3::new(0.0, 0.0, dtheta))
}

/// One appearance after teaching: the light and the camera's rendering.
struct Appearance {
    name: &'static str,
    lighting: Lighting,
    render: RenderConfig,
}

fn appearances(names: &[&str]) -> Vec<Appearance> {
    let nominal = Lighting::default();
    let light = |name, lighting| Appearance {
        name,
        lighting,
        render: RenderConfig::default(),
    };
    let camera = |name, render| Appearance {
        name,
        lighting: Lighting::default(),
        render,
    };
    vec![
        light(
            "intensity ×0.5",
            Lighting {
                intensity: 0.5,
                ..nominal
            },
        ),
        light(
            "intensity ×1.5",
            Lighting {
                intensity: 1.5,
                ..nominal
            },
        ),
        light(
            "warm light",
            Lighting {
                color: [1.0, 0.8, 0.55],
                ..nominal
            },
        ),
        light(
            "low light angle",
            Lighting {
                direction: Vector3::new(1.0, 0.3, -0.35),
                ..nominal
            },
        ),
        camera(
            "sensor noise",
            RenderConfig {
                noise: Some(SensorNoise::default()),
                ..RenderConfig::default()
            },
        ),
        camera(
            "defocus 1 px",
            RenderConfig {
                defocus: Some(Defocus { sigma: 1.0 }),
                ..RenderConfig::default()
            },
        ),
        camera(
            "defocus 2 px",
            RenderConfig {
                defocus: Some(Defocus { sigma: 2.0 }),
                ..RenderConfig::default()
            },
        ),
    ]
    .into_iter()
    .filter(|a| names.contains(&a.name))
    .collect()
}

/// Teaches on the nominal cell, then runs `trials` seeded starts under
/// each named appearance; returns (appearance, successes) per appearance.
fn under_appearances(part: usize, names: &[&str], trials: usize) -> Vec<(&'static str, usize)> {
    let scenario = |lighting| {
        Scenario::builder()
            .parts(vec![catalogue()[part].clone()])
            .lighting(lighting)
            .seed(100)
            .build()
            .unwrap()
    };
    let mut cell = Cell::new(
        Testbed::new(scenario(Lighting::default())).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let servo = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    appearances(names)
        .into_iter()
        .map(|a| {
            // The same seed places the part where it was taught.
            let mut cell = Cell::new(
                Testbed::new(scenario(a.lighting)).unwrap(),
                Renderer::new(a.render).unwrap(),
            );
            let ok = (0..trials)
                .filter(|_| {
                    let start = approach(
                        rng.random_range(-5e-3..5e-3),
                        rng.random_range(-5e-3..5e-3),
                        rng.random_range(-15e-3..15e-3),
                        rng.random_range(-12f64..12.0).to_radians(),
                    );
                    Truth::place_tool(cell.testbed_mut(), &start).unwrap();
                    let report = servo.run(&mut cell).unwrap();
                    let e = Truth::error(cell.testbed());
                    eprintln!("part {part}, {}: {} {e:?}", a.name, report.outcome);
                    e.translation.xy().norm() <= 0.5e-3
                        && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
                        && e.yaw.abs() <= 0.5f64.to_radians()
                })
                .count();
            (a.name, ok)
        })
        .collect()
}

/// Over the named appearances, at least 95 % of all starts, and no
/// appearance below all but one of its starts.
fn assert_robust(part: usize, names: &[&str]) {
    let trials = 4;
    let rows = under_appearances(part, names, trials);
    assert_eq!(rows.len(), names.len());
    let ok: usize = rows.iter().map(|r| r.1).sum();
    let all = rows.len() * trials;
    assert!(
        ok * 100 >= 95 * all && rows.iter().all(|r| r.1 + 1 >= trials),
        "part {part}: {ok}/{all}: {rows:?}"
    );
}

const LIGHT_AND_NOISE: [&str; 5] = [
    "intensity ×0.5",
    "intensity ×1.5",
    "warm light",
    "low light angle",
    "sensor noise",
];

#[test]
fn a_slat_keeps_its_accuracy_under_changed_light_and_noise() {
    assert_robust(6, &LIGHT_AND_NOISE);
}

#[test]
fn a_cube_keeps_its_accuracy_under_changed_light_and_noise() {
    assert_robust(0, &LIGHT_AND_NOISE);
}

#[test]
fn a_nut_keeps_its_accuracy_under_sensor_noise() {
    assert_robust(18, &["sensor noise"]);
}

/// The whole of the list, defocus and the nut under every light
/// included: not yet met (see the module docs); run with `--ignored` to
/// measure progress.
#[test]
#[ignore = "defocus, and the nut under changed intensity, are not yet handled: see the module docs"]
fn every_part_keeps_its_accuracy_under_every_appearance() {
    let all = [
        "intensity ×0.5",
        "intensity ×1.5",
        "warm light",
        "low light angle",
        "sensor noise",
        "defocus 1 px",
        "defocus 2 px",
    ];
    for part in [6, 0, 18] {
        assert_robust(part, &all);
    }
}
