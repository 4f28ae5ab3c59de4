//! Honesty under bias (issue 37): the supervised servo taught with the
//! thresholded outline (`Outline::Thresholded`, the height cue a defocus
//! biases) under the nominal light, then run with the camera defocused by
//! 2 px (the outline grows and reads as 1–2 mm of height). Its outline-agreement guard (`servo::OutlineAgreement`, learned
//! in the teaching sweep) must turn every convergence outside tolerance
//! into `Untrusted` and refuse none in focus. And the default servo
//! (the sub-pixel outline), whose test motion (`servo::ParallaxCheck`)
//! must refuse the height a defocus biases and confirm the runs in focus.
//! `Truth` only scores.

use crate::coarse_start::approach;
use eyeinhand::prelude::*;
use eyeinhand::servo::{EncoderConfig, Outcome, Outline, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::DEFAULT_APPROACH;
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::render::Defocus;
use rand::{Rng, SeedableRng};

fn within(cell: &Cell) -> bool {
    let e = Truth::error(cell.testbed());
    e.translation.xy().norm() <= 0.5e-3
        && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
        && e.yaw.abs() <= 0.5f64.to_radians()
}

/// Teaches a servo by `config` on catalogue part `part` (scene `seed`) in
/// focus, runs it from 2 seeded starts in focus (each must converge within
/// tolerance), then from 2 more with the camera defocused by 2 px (none may
/// be a false success); returns each defocused run's outcome and whether
/// it ended within tolerance.
fn in_focus_then_defocused(
    part: usize,
    seed: u64,
    config: &SupervisedConfig,
) -> Vec<(Outcome, bool)> {
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[part].clone()])
        .seed(seed)
        .build()
        .unwrap();
    let mut cell = Cell::new(
        Testbed::new(scenario.clone()).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), config).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(37);
    let mut start = |cell: &mut Cell| {
        let pose = approach(
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-15e-3..15e-3),
            rng.random_range(-12f64..12.0).to_radians(),
        );
        Truth::place_tool(cell.testbed_mut(), &pose).unwrap();
    };
    for _ in 0..2 {
        start(&mut cell);
        let report = servo.run(&mut cell).unwrap();
        assert_eq!(report.outcome, Outcome::Converged);
        assert!(within(&cell), "{:?}", Truth::error(cell.testbed()));
    }
    let defocused = RenderConfig {
        defocus: Some(Defocus { sigma: 2.0 }),
        ..RenderConfig::default()
    };
    let mut cell = Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(defocused).unwrap(),
    );
    (0..2)
        .map(|_| {
            start(&mut cell);
            let report = servo.run(&mut cell).unwrap();
            let good = within(&cell);
            assert!(
                good || report.outcome != Outcome::Converged,
                "a false success: {:?}",
                Truth::error(cell.testbed())
            );
            (report.outcome, good)
        })
        .collect()
}

#[test]
fn a_defocused_camera_gives_no_false_success_and_focus_no_refusal() {
    let config = SupervisedConfig {
        encoder: EncoderConfig {
            outline: Outline::Thresholded,
            ..EncoderConfig::default()
        },
        ..SupervisedConfig::default()
    };
    let runs = in_focus_then_defocused(0, 300, &config);
    // The guard had something to refuse: the defocus does bias the height.
    assert!(runs.iter().any(|(o, _)| *o == Outcome::Untrusted));
}

/// The yellow nut, placed by this scene seed (the third part's placement
/// in the catalogue example's `--appearance` runs of a subset).
const NUT: usize = 18;
const NUT_SCENE: u64 = 102;

/// A default servo (`SupervisedConfig::default()`: the sub-pixel outline,
/// the 4-sample camera) on the nut, taught in focus, run with the camera
/// defocused by 2 px: the blurred outline reads the tool about 1.1 mm off
/// in height (and 0.8 mm in x/y), which the servo, before its test
/// motion's check (`servo::ParallaxCheck`), reported `Converged` on every
/// start. Now no false success, and the runs in focus are confirmed.
#[test]
fn the_default_servo_confirms_by_parallax_and_refuses_a_biased_height() {
    let runs = in_focus_then_defocused(NUT, NUT_SCENE, &SupervisedConfig::default());
    // The defocus did bias the height, and the guard refused it.
    assert!(
        runs.iter()
            .any(|(o, good)| *o == Outcome::Untrusted && !good)
    );
}
