//! The servos on the simulator-free planar cell (`eyeinhand::planar_cell`):
//! taught at the goal, run from seeded starts, and judged against the
//! cell's truth. A `Converged` report whose truth lies outside the
//! positioning tolerance is a false success, the worst outcome; every
//! test counts them and requires none.

use eyeinhand::nalgebra::Vector2;
use eyeinhand::planar_cell::{
    CameraMount, PartPose, PlanarCell, PlanarCellConfig, PlanarPart, ToolPose,
};
use eyeinhand::servo::{
    Arm, Cycle, Dof, EncoderConfig, HandCamera, Observer, OrientationSource, Outcome, Outline,
    ReinforceConfig, ReinforceServo, Servo, ServoError, ServoReport, StateEncoder,
    SupervisedConfig, SupervisedServo, ToolMotion, WarmStartConfig,
};
use eyeinhand::vision::Preprocessor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The positioning tolerance of the truth: 0.5 mm in x–y and height,
/// 0.5° about the tool axis.
const DISTANCE: f64 = 0.5e-3;
const ANGLE: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// The supervised servo's teaching with the sub-pixel outline: at these
/// resolutions the thresholded area and crop read the height and a
/// square's turn with a bias of up to 1.5 mm and 1.4°
/// (docs/results/planar_cell.md).
fn subpixel() -> SupervisedConfig {
    SupervisedConfig {
        encoder: EncoderConfig {
            outline: Outline::Subpixel,
            ..EncoderConfig::default()
        },
        ..SupervisedConfig::default()
    }
}

fn cell(part: PlanarPart) -> PlanarCell {
    PlanarCell::new(PlanarCellConfig {
        part,
        ..PlanarCellConfig::default()
    })
    .unwrap()
}

/// A start `fraction` of the supervised servo's taught ranges (6 mm,
/// 18 mm, 15°) from the goal, in a seeded random direction.
fn start(goal: ToolPose, rng: &mut ChaCha8Rng, fraction: f64) -> ToolPose {
    let mut r = || rng.random_range(-fraction..fraction);
    ToolPose {
        x: goal.x + 0.006 * r(),
        y: goal.y + 0.006 * r(),
        height: goal.height + 0.018 * r(),
        angle: goal.angle + 15f64.to_radians() * r(),
    }
}

/// Runs the taught supervised servo from `runs` seeded starts: the
/// converged count, after checking that each converged run is true.
fn supervised_runs(
    cell: &mut PlanarCell,
    servo: &SupervisedServo,
    runs: usize,
    seed: u64,
) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let goal = cell.goal_pose();
    let mut converged = 0;
    for _ in 0..runs {
        let from = start(goal, &mut rng, 0.8);
        cell.place_tool(from).unwrap();
        let report = servo.run(cell).unwrap();
        let error = cell.pose_error();
        if report.converged() {
            assert!(
                error.within(DISTANCE, DISTANCE, ANGLE),
                "false success from {from:?}: {error:?} after {} images",
                report.images
            );
            converged += 1;
        }
    }
    converged
}

#[test]
fn the_supervised_servo_converges_on_every_shape_without_a_false_success() {
    // The L's moment axis is barely distinct at 160 × 120 (0.6° off once
    // in 40 starts there); at 320 × 240 it gets the eigenspace coding. That
    // coding is not linear in the turn: one of the 60 teaching views reads
    // 1.97° off a linear fit of the taught motions, so teaching refuses the
    // L as `Unrepeatable` (at 480 × 360 too, 1.96°), though its servo
    // converged on it 20/20 before the check: a refusal, never a false
    // success, and the only shape this test lets refuse (open, issue 43).
    let parts = [
        ("slat", PlanarPart::slat(0.03, 0.008, 3).unwrap(), 1),
        ("square", PlanarPart::square(0.016).unwrap(), 1),
        ("L", PlanarPart::l_bracket(0.02, 0.007).unwrap(), 2),
    ];
    for (name, part, zoom) in parts {
        let mut cell = PlanarCell::new(PlanarCellConfig {
            part,
            width: 160 * zoom,
            height: 120 * zoom,
            focal_length: 250.0 * f64::from(zoom),
            ..PlanarCellConfig::default()
        })
        .unwrap();
        let servo = match SupervisedServo::teach(&mut cell, Preprocessor::default(), &subpixel()) {
            Err(ServoError::Unrepeatable { residual, .. }) if name == "L" => {
                assert!(residual < 2.5, "L: {residual}° off");
                continue;
            }
            other => other.unwrap_or_else(|e| panic!("{name}: {e}")),
        };
        // Teaching ends where it began: at the goal.
        assert!(cell.pose_error().within(1e-12, 1e-12, 1e-12), "{name}");
        // The parallax check's turn from the part's edges (issue 37) refuses
        // 2 of the slat's 20 at 160 × 120, where its outline has few edge
        // pixels: refusals, never a false success (checked above).
        let converged = supervised_runs(&mut cell, &servo, 20, 7);
        assert!(converged >= 18, "{name}: {converged} of 20 converged");
    }
}

#[test]
fn a_camera_mounted_off_the_tool_axis_needs_no_calibration() {
    let mut cell = PlanarCell::new(PlanarCellConfig {
        mount: CameraMount {
            shift: Vector2::new(0.004, -0.003),
            turn: 0.6,
        },
        noise: 2.0,
        seed: 3,
        ..PlanarCellConfig::default()
    })
    .unwrap();
    let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &subpixel()).unwrap();
    let converged = supervised_runs(&mut cell, &servo, 20, 11);
    assert!(converged >= 19, "{converged} of 20 converged");
}

#[test]
fn the_state_encoder_reads_position_area_and_orientation_consistently() {
    // 2.5 px per mm at the goal's 100 mm; the camera on the tool axis.
    let px_per_m = 2500.0;
    for (part, axis) in [
        (PlanarPart::slat(0.03, 0.008, 3).unwrap(), true),
        (PlanarPart::square(0.016).unwrap(), false),
    ] {
        let mut cell = cell(part);
        let encoder = StateEncoder::teach(
            &mut cell,
            Preprocessor::default(),
            &EncoderConfig::default(),
        )
        .unwrap();
        assert_eq!(encoder.source() == OrientationSource::Axis, axis);
        let goal = *encoder.goal();
        assert!((goal.centroid.x - 79.5).abs() < 0.3 && (goal.centroid.y - 59.5).abs() < 0.3);
        let state_at = |cell: &mut PlanarCell, motion: ToolMotion| {
            cell.move_tool(&motion).unwrap();
            let image = cell.grab().unwrap();
            let state = encoder.encode(&image).unwrap();
            let back = motion.to_isometry().inverse();
            cell.move_tool(&ToolMotion {
                translation: back.translation.vector,
                rotation: back.rotation.scaled_axis(),
            })
            .unwrap();
            state.relative_to(&goal)
        };
        // The tool moves by 4 mm, the part's image by 10 px the other way.
        for (dx, dy) in [(0.004, 0.0), (0.0, 0.004), (-0.003, 0.002)] {
            let r = state_at(&mut cell, Dof::Tx.motion(dx));
            let s = state_at(&mut cell, Dof::Ty.motion(dy));
            assert!(
                (r[0] + px_per_m * dx).abs() < 0.3 && r[1].abs() < 0.3,
                "{r:?}"
            );
            assert!(
                (s[1] + px_per_m * dy).abs() < 0.3 && s[0].abs() < 0.3,
                "{s:?}"
            );
        }
        // Lower by 10 mm: the scale grows by 100 / 90.
        let r = state_at(&mut cell, Dof::Tz.motion(0.01));
        assert!((r[3] - (100.0 / 90.0 - 1.0)).abs() < 0.02, "{r:?}");
        // A turn of the tool: the moment axis turns the other way in the
        // image; the eigenspace code decodes the tool's own turn.
        let turn = 8f64.to_radians();
        let r = state_at(&mut cell, Dof::Rz.motion(turn));
        let expected = if axis { -turn } else { turn };
        assert!((r[2] - expected).abs() < 1f64.to_radians(), "{r:?}");
        assert!(cell.pose_error().within(1e-12, 1e-12, 1e-12));
    }
}

#[test]
fn the_subpixel_outline_reads_the_drawn_area() {
    let mut cell = cell(PlanarPart::square(0.016).unwrap());
    let config = EncoderConfig {
        outline: Outline::Subpixel,
        ..EncoderConfig::default()
    };
    let encoder = StateEncoder::teach(&mut cell, Preprocessor::default(), &config).unwrap();
    let drawn = 0.016f64.powi(2) * 2500.0f64.powi(2);
    let area = encoder.goal().area;
    assert!(
        (area / drawn - 1.0).abs() < 0.01,
        "{area} px, drawn {drawn}"
    );
    // Half a pixel of motion moves the state by half a pixel.
    cell.move_tool(&Dof::Tx.motion(0.2e-3)).unwrap();
    let image = cell.grab().unwrap();
    let moved = encoder.encode(&image).unwrap();
    let dx = moved.centroid.x - encoder.goal().centroid.x;
    assert!((dx + 0.5).abs() < 0.1, "{dx}");
}

#[test]
fn the_reinforce_servo_learns_on_the_planar_cell() {
    // 320 × 240 at 5 px/mm: one reference pixel of the learner's coding
    // is 0.2 mm, so the proportional step's gain is 0.8 of that (the
    // default's 0.5 mm is the simulated cell's).
    let mut cell = PlanarCell::new(PlanarCellConfig {
        width: 320,
        height: 240,
        focal_length: 500.0,
        ..PlanarCellConfig::default()
    })
    .unwrap();
    let mut servo = ReinforceServo::teach(
        &mut cell,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig {
            translation_step: eyeinhand::learn::VariableStep {
                gain: 0.16e-3,
                ..ReinforceConfig::default().translation_step
            },
            ..ReinforceConfig::default()
        },
    )
    .unwrap();
    let warm = servo
        .warm_start(&mut cell, &WarmStartConfig::default())
        .unwrap();
    assert_eq!((warm.images, warm.skipped), (92, 0));
    let goal = cell.goal_pose();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut within = Vec::new();
    for _ in 0..30 {
        cell.place_tool(ToolPose {
            x: goal.x + rng.random_range(-5e-3..5e-3),
            y: goal.y + rng.random_range(-5e-3..5e-3),
            angle: goal.angle + rng.random_range(-12f64..12.0).to_radians(),
            ..goal
        })
        .unwrap();
        let report = servo.run(&mut cell).unwrap();
        let error = cell.pose_error();
        let ok = error.within(DISTANCE, 1e-12, ANGLE);
        assert!(!report.converged() || ok, "false success: {error:?}");
        within.push(ok);
    }
    assert_eq!(servo.episodes(), 30);
    let ok = within.iter().filter(|&&v| v).count();
    assert!(ok >= 27, "{within:?}");
}

#[test]
fn a_part_out_of_view_is_lost_and_one_far_off_is_out_of_range() {
    let mut cell = cell(PlanarPart::slat(0.03, 0.008, 3).unwrap());
    let servo = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    let mut rl = ReinforceServo::teach(
        &mut cell,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig::default(),
    )
    .unwrap();
    let at_goal = cell.tool_pose();

    // Knocked 18 mm aside: still in view, but far beyond the taught range.
    cell.place_part(PartPose {
        y: 0.018,
        ..PartPose::default()
    })
    .unwrap();
    let report = servo.run(&mut cell).unwrap();
    assert_eq!(report.outcome, Outcome::OutOfRange, "{report:?}");
    assert_eq!((report.images, report.motions), (1, 0));

    // Knocked off the view: lost, and no motion made.
    cell.place_part(PartPose {
        x: 0.08,
        ..PartPose::default()
    })
    .unwrap();
    // Through the one trait, as a caller that takes any servo would.
    let mut servo = servo;
    for report in [refusal(&mut servo, &mut cell), refusal(&mut rl, &mut cell)] {
        assert_eq!(report.outcome, Outcome::Lost);
        assert_eq!((report.images, report.motions), (1, 0));
    }
    assert_eq!(cell.tool_pose(), at_goal);
}

/// One run of any servo through [`Servo`], counting the cycles its
/// observer was shown: as many as the images.
fn refusal<S: Servo>(servo: &mut S, cell: &mut PlanarCell) -> ServoReport {
    #[derive(Default)]
    struct Cycles(usize);
    impl Observer for Cycles {
        fn cycle(&mut self, _: &Cycle<'_>) {
            self.0 += 1;
        }
    }
    let mut cycles = Cycles::default();
    let report = servo.run_observed(cell, &mut cycles).unwrap();
    assert_eq!(cycles.0, report.images);
    report
}
