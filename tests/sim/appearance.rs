//! The paper's robustness claim (§9): a supervised servo taught under the
//! nominal light and a sharp, noise-free camera keeps its accuracy when,
//! after teaching, the light's intensity, colour or angle changes, sensor
//! noise is added or the camera is defocused — for a long slat (moment
//! axis), a cube and a nut (eigenspace coding, 4- and 6-fold), under every
//! one of them. `Truth` only scores.
//!
//! What meets each change:
//! - the warm light: the encoder's white balance against the goal view's
//!   table colour (`vision::WhiteBalance`; without it: slat 0/4, cube 2/4);
//! - defocus and the light's intensity, for height: the sub-pixel outline's
//!   area (`Outline::Subpixel`, taught here; not yet the default, see
//!   `EncoderConfig::outline`). With the thresholded area, defocus of 1–2 px
//!   read as 1–2 mm of height and gave 0/4 for every part;
//! - the same changes, for the nut's orientation: the eigenspace crop read
//!   from the silhouette's anti-aliased coverage (`vision::subpixel_coverage`)
//!   rather than its thresholded pixels, which moved the nut's code by
//!   0.3–0.9° (20/28 over the list);
//! - a code steeper near the goal than the controller learned (the cube's
//!   coverage code): the servo halves a degree of freedom's step when it
//!   overshoots (without it the cube oscillated about the goal, 21/28).
//!
//! The camera's pixels integrate the light over their area, as a sensor's
//! do (4 samples a pixel, `RenderConfig::samples`). With one sample a
//! pixel the renderer's edges are aliased steps that defocus then blurs,
//! which no camera makes; the nut then still reached 30 of 30 starts under
//! the warm and the low light, intensity ×1.5 and defocus of 1 and 2 px,
//! but at the edge of the tolerance under defocus of 2 px (height
//! 0.40–0.47 mm, turn 0.30–0.45° off).

use crate::coarse_start::approach;
use eyeinhand::nalgebra::Vector3;
use eyeinhand::prelude::*;
use eyeinhand::servo::{EncoderConfig, Outline, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::render::{Defocus, SensorNoise};
use eyeinhand::sim::{DEFAULT_APPROACH, Lighting};
use rand::{Rng, SeedableRng};

/// The camera: pixels that integrate the light over their area, as a
/// sensor's do (4 samples a pixel), and otherwise the default rendering.
fn sensor() -> RenderConfig {
    RenderConfig {
        samples: 4,
        ..RenderConfig::default()
    }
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
        render: sensor(),
    };
    let camera = |name, render| Appearance {
        name,
        lighting: Lighting::default(),
        render,
    };
    let sensor = sensor();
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
                ..sensor.clone()
            },
        ),
        camera(
            "defocus 1 px",
            RenderConfig {
                defocus: Some(Defocus { sigma: 1.0 }),
                ..sensor.clone()
            },
        ),
        camera(
            "defocus 2 px",
            RenderConfig {
                defocus: Some(Defocus { sigma: 2.0 }),
                ..sensor.clone()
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
        Renderer::new(sensor()).unwrap(),
    );
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let config = SupervisedConfig {
        encoder: EncoderConfig {
            outline: Outline::Subpixel,
            ..EncoderConfig::default()
        },
        ..SupervisedConfig::default()
    };
    let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config).unwrap();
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
/// appearance below all but one of its starts; every part is measured
/// before any fails.
fn assert_robust(parts: &[usize], names: &[&str]) {
    let trials = 4;
    let failures: Vec<String> = parts
        .iter()
        .filter_map(|&part| {
            let rows = under_appearances(part, names, trials);
            assert_eq!(rows.len(), names.len());
            let ok: usize = rows.iter().map(|r| r.1).sum();
            let all = rows.len() * trials;
            let robust = ok * 100 >= 95 * all && rows.iter().all(|r| r.1 + 1 >= trials);
            (!robust).then(|| format!("part {part}: {ok}/{all}: {rows:?}"))
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

const EVERY_APPEARANCE: [&str; 7] = [
    "intensity ×0.5",
    "intensity ×1.5",
    "warm light",
    "low light angle",
    "sensor noise",
    "defocus 1 px",
    "defocus 2 px",
];

#[test]
fn a_slat_keeps_its_accuracy_under_every_appearance() {
    assert_robust(&[6], &EVERY_APPEARANCE);
}

#[test]
fn a_cube_keeps_its_accuracy_under_every_appearance() {
    assert_robust(&[0], &EVERY_APPEARANCE);
}

#[test]
fn a_nut_keeps_its_accuracy_under_every_appearance() {
    assert_robust(&[18], &EVERY_APPEARANCE);
}
