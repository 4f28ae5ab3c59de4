//! The one run loop's guards on the planar cell: a guard a servo holds is
//! called by every run, the supervised loop's and the Q-learner's alike,
//! is saved with the model, and a model without guards saves as before.

use eyeinhand::persist::Persist;
use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
use eyeinhand::servo::{
    EncoderConfig, Guards, ReinforceConfig, ReinforceServo, Servo, ServoReport, StepCap,
    SupervisedConfig, SupervisedServo,
};
use eyeinhand::vision::Preprocessor;

/// The cap of these tests: 1 mm and 2° per motion, well below the
/// servos' own limits (6 mm and 15° for the supervised servo).
fn cap() -> StepCap {
    StepCap::new(1e-3, 2f64.to_radians()).unwrap()
}

/// A start 4 mm and 10° from the goal.
fn off(goal: ToolPose) -> ToolPose {
    ToolPose {
        x: goal.x + 0.004,
        y: goal.y - 0.002,
        angle: goal.angle + 10f64.to_radians(),
        ..goal
    }
}

/// The run's motions, each within the cap.
fn within_cap(report: &ServoReport) {
    assert!(report.motions > 0, "{report:?}");
    assert!(report.largest_translation <= 1e-3 + 1e-12, "{report:?}");
    assert!(
        report.largest_rotation <= 2f64.to_radians() + 1e-12,
        "{report:?}"
    );
}

#[test]
fn a_step_cap_bounds_every_motion_of_the_supervised_loop_and_is_saved() {
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    let mut servo = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    let goal = cell.goal_pose();
    // Taught, it holds the default guards (the envelope, the mount check
    // where fingers are in view, the honesty guard for a thresholded
    // outline); without any it saves as before.
    let taught = servo.guards().iter().count();
    assert!(taught > 0);
    let mut unguarded = servo.clone();
    *unguarded.guards_mut() = Guards::new();
    let mut bare = Vec::new();
    unguarded.save(&mut bare).unwrap();
    let bare = String::from_utf8(bare).unwrap();
    assert!(!bare.contains("guards"), "no guards, nothing written");

    cell.place_tool(off(goal)).unwrap();
    let free = servo.run(&mut cell).unwrap();
    assert!(free.largest_translation > 1e-3, "{free:?}");

    servo.guards_mut().push(cap());
    cell.place_tool(off(goal)).unwrap();
    let capped = Servo::run(&mut servo, &mut cell).unwrap();
    within_cap(&capped);
    assert!(capped.images > free.images, "{capped:?} vs {free:?}");
    if capped.converged() {
        let e = cell.pose_error();
        assert!(e.within(0.5e-3, 0.5e-3, 0.5f64.to_radians()), "{e:?}");
    }

    let mut saved = Vec::new();
    servo.save(&mut saved).unwrap();
    let loaded = SupervisedServo::load(saved.as_slice()).unwrap();
    assert_eq!(loaded, servo);
    assert_eq!(loaded.guards().iter().count(), taught + 1);
    let legacy = SupervisedServo::load(bare.as_bytes()).unwrap();
    assert!(legacy.guards().is_empty());
}

#[test]
fn a_step_cap_bounds_every_motion_of_the_q_learner() {
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    let mut servo = ReinforceServo::teach(
        &mut cell,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig::default(),
    )
    .unwrap();
    let goal = cell.goal_pose();
    let mut free = servo.clone();
    cell.place_tool(off(goal)).unwrap();
    let report = free.run(&mut cell).unwrap();
    assert!(
        report.largest_translation > 1e-3 || report.largest_rotation > 2f64.to_radians(),
        "{report:?}"
    );
    servo.guards_mut().push(cap());
    for _ in 0..2 {
        cell.place_tool(off(goal)).unwrap();
        within_cap(&servo.run(&mut cell).unwrap());
    }
}
