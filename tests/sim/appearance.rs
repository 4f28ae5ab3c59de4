//! The paper's robustness claim (§9) for the crate's defaults: a supervised
//! servo taught with `SupervisedConfig::default()` under the nominal light
//! and the default camera keeps its accuracy, and never reports a false
//! success, when after teaching the light's intensity, colour or angle
//! changes, sensor noise is added, the camera is defocused, the parts are
//! soiled, or several change at once (the appearances of
//! `examples/support/appearances.rs`, which the catalogue example's
//! `--appearance` table runs on every part). For a slat (moment axis), a
//! cube and a nut (eigenspace coding, 4- and 6-fold), and a 1-fold part,
//! the L-bracket; the nearly round notched disc is refused at teaching.
//! `Truth` only scores.
//!
//! Not here because the defaults do not yet hold for them (issue 37, open;
//! see `docs/results/catalogue.md#the-appearance`): the slat under soiling
//! (a stain breaks its silhouette: here 2.8 mm off in x/y, reported
//! converged, as the green 3-hole and the orange 7-hole slat in the
//! catalogue's placements), and the 1-fold bolts under a low light angle,
//! soiling and, for some, defocus (0.5–0.9 mm off in height).
//!
//! What meets each change, in the defaults:
//! - the warm light: the encoder's white balance against the goal view's
//!   table colour (`vision::WhiteBalance`);
//! - defocus, noise and the light's intensity, for height: the sub-pixel
//!   outline's area (`Outline::Subpixel`). With the thresholded area,
//!   defocus of 2 px read as 1–2 mm of height;
//! - the same changes, for the eigenspace orientation: the crop read from
//!   the silhouette's anti-aliased coverage (`vision::subpixel_coverage`);
//! - the camera's pixels integrate the light over their area
//!   (`RenderConfig::samples` 4), so that defocus blurs the edges a camera
//!   sees, not the renderer's aliased steps.

use crate::appearances::appearances;
use crate::coarse_start::approach;
use eyeinhand::prelude::*;
use eyeinhand::servo::{ServoError, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::parts::{PartSpec, catalogue};
use eyeinhand::sim::{DEFAULT_APPROACH, Lighting};
use rand::{Rng, SeedableRng};

/// Seeded starts per appearance.
const STARTS: usize = 3;

/// What one part's runs gave, over every appearance.
#[derive(Debug, Default)]
struct Tally {
    within: usize,
    runs: usize,
    false_successes: Vec<String>,
}

/// Teaches `part` with the defaults on the nominal cell, then runs
/// [`STARTS`] seeded starts under each appearance but those named in
/// `open`.
fn under_appearances(part: &PartSpec, open: &[&str]) -> Tally {
    let scenario = |lighting| {
        Scenario::builder()
            .parts(vec![part.clone()])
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
    let mut tally = Tally::default();
    for a in appearances()
        .into_iter()
        .filter(|a| !open.contains(&a.name))
    {
        // The same seed places the part where it was taught.
        let mut cell = Cell::new(
            Testbed::new(scenario(a.lighting)).unwrap(),
            Renderer::new(a.render).unwrap(),
        );
        for _ in 0..STARTS {
            let start = approach(
                rng.random_range(-5e-3..5e-3),
                rng.random_range(-5e-3..5e-3),
                rng.random_range(-15e-3..15e-3),
                rng.random_range(-12f64..12.0).to_radians(),
            );
            Truth::place_tool(cell.testbed_mut(), &start).unwrap();
            let report = servo.run(&mut cell).unwrap();
            let e = Truth::error(cell.testbed());
            let within = e.translation.xy().norm() <= 0.5e-3
                && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
                && e.yaw.abs() <= 0.5f64.to_radians();
            let line = format!("{}, {}: {} {e:?}", part.name, a.name, report.outcome);
            eprintln!("{line}");
            tally.runs += 1;
            tally.within += usize::from(within);
            if report.converged() && !within {
                tally.false_successes.push(line);
            }
        }
    }
    tally
}

/// No false success under any appearance but those named in `open`, and
/// at least 95 % of the runs within 0.5 mm / 0.5°.
fn assert_robust(part: usize, open: &[&str]) {
    let t = under_appearances(&catalogue()[part], open);
    assert!(t.false_successes.is_empty(), "{:#?}", t.false_successes);
    assert!(t.within * 100 >= 95 * t.runs, "part {part}: {t:?}");
}

/// A 1-fold part, the catalogue example's L-bracket (moment axis): its turn
/// under defocus is read 0.5–0.6° off by the servo, which the parallax
/// check's edge reading refuses; under every appearance no false success.
#[test]
fn a_one_fold_l_bracket_reports_no_false_success_under_any_appearance() {
    let t = under_appearances(&crate::example_parts::l_bracket().unwrap(), &[]);
    assert!(t.false_successes.is_empty(), "{:#?}", t.false_successes);
}

/// The nearly round, 1-fold disc of issue 37 (one notch in a Ø 30 mm
/// rim): its orientation reading does not follow the taught turns, and
/// teaching with the defaults refuses it with a typed error rather than
/// teach a servo that converges degrees off.
#[test]
fn a_nearly_round_disc_is_refused_at_teaching() {
    let scenario = Scenario::builder()
        .parts(vec![crate::example_parts::notched_disc().unwrap()])
        .seed(100)
        .build()
        .unwrap();
    let mut cell = Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let taught = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    );
    assert!(
        matches!(taught, Err(ServoError::Unrepeatable { .. })),
        "{:?}",
        taught.map(|_| ())
    );
}

#[test]
fn a_slat_keeps_its_accuracy_under_every_appearance_but_soiling() {
    assert_robust(5, &["soiling"]);
}

#[test]
fn a_cube_keeps_its_accuracy_under_every_appearance() {
    assert_robust(0, &[]);
}

#[test]
fn a_nut_keeps_its_accuracy_under_every_appearance() {
    assert_robust(18, &[]);
}
