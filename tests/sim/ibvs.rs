//! The calibrated IBVS baseline on the simulated cell: with the true
//! calibration (intrinsics, hand-eye transform and plane depth read from
//! the simulator, as a perfect calibration would measure them) it brings
//! the tool back to the goal over a 3-hole slat from seeded starts within
//! ±5 mm / ±12°. `Truth` only scores.
//!
//! The hand camera is the default one (70°, aimed for the 70 mm approach):
//! the whole slat is in view, as the moments need (a clipped silhouette is
//! not what the interaction matrices model: the servo reports
//! `GoalAtBorder`).

use crate::coarse_start::approach;
use eyeinhand::prelude::*;
use eyeinhand::servo::Outcome;
use eyeinhand::servo::ibvs::{Calibration, IbvsConfig, IbvsServo};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{Cell, DEFAULT_APPROACH, Scenario, Testbed, Truth, parts::catalogue};
use rand::{Rng, SeedableRng};

const APPROACH: f64 = DEFAULT_APPROACH;
/// The slat's thickness: its top face is the plane the camera sees.
const SLAT_THICKNESS: f64 = 0.004;

/// The cell with the 3-hole slat and the default hand camera.
fn cell() -> Cell {
    let testbed = Testbed::new(
        Scenario::builder()
            .parts(vec![catalogue()[6].clone()])
            .seed(11)
            .build()
            .unwrap(),
    )
    .unwrap();
    Cell::new(testbed, Renderer::new(RenderConfig::default()).unwrap())
}

/// What a perfect calibration would measure, with the tool at the goal.
pub(crate) fn true_calibration(testbed: &Testbed) -> Calibration {
    Truth::ibvs_calibration(testbed, SLAT_THICKNESS).unwrap()
}

#[test]
fn true_calibration_reaches_a_slat_within_half_a_millimetre_and_degree() {
    let mut cell = cell();
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let calibration = true_calibration(cell.testbed());
    assert!(
        (0.03..0.2).contains(&calibration.goal_depth),
        "{calibration:?}"
    );
    let servo = IbvsServo::teach(
        &mut cell,
        Preprocessor::default(),
        calibration,
        IbvsConfig::default(),
    )
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut images = Vec::new();
    for trial in 0..8 {
        let start = approach(
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
            0.0,
            rng.random_range(-12f64..12.0).to_radians(),
        );
        Truth::place_tool(cell.testbed_mut(), &start).unwrap();
        let report = servo.run(&mut cell).unwrap();
        let e = Truth::error(cell.testbed());
        eprintln!(
            "trial {trial}: {} in {} images, error {:.3} mm, {:.3}°, height {:.3} mm",
            report.outcome,
            report.images,
            e.translation.xy().norm() * 1e3,
            e.yaw.to_degrees(),
            (e.translation.z + APPROACH) * 1e3
        );
        assert_eq!(report.outcome, Outcome::Converged, "trial {trial}");
        assert!(e.translation.xy().norm() <= 0.5e-3, "trial {trial}: {e:?}");
        assert!(e.yaw.abs() <= 0.5f64.to_radians(), "trial {trial}: {e:?}");
        assert!(
            (e.translation.z + APPROACH).abs() <= 0.5e-3,
            "trial {trial}: {e:?}"
        );
        assert!(report.largest_translation <= IbvsConfig::default().max_translation + 1e-12);
        images.push(report.images);
    }
    images.sort_unstable();
    eprintln!("images {images:?}");
}

#[test]
fn a_part_out_of_view_is_lost_not_converged() {
    let mut cell = cell();
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let calibration = true_calibration(cell.testbed());
    let servo = IbvsServo::teach(
        &mut cell,
        Preprocessor::default(),
        calibration,
        IbvsConfig::default(),
    )
    .unwrap();
    // 12 cm to the side: the slat is out of the image.
    Truth::place_tool(cell.testbed_mut(), &approach(0.12, 0.0, 0.0, 0.0)).unwrap();
    let report = servo.run(&mut cell).unwrap();
    assert_eq!(report.outcome, Outcome::Lost);
    assert_eq!((report.images, report.motions), (1, 0));
}
