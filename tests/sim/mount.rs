//! The camera that moved (issue 38): every servo's mount check (supervised,
//! IBVS, Q-learning) tells a changed mount from the gripper's fingers
//! before any motion, never a false success; and the safety envelope keeps
//! a frozen and a learning Q-learner from walking the arm away; after a
//! small change the recovery finds the goal again without an operator.
//! `Truth` only places and scores.

use crate::coarse_start::approach;
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::servo::ibvs::{IbvsConfig, IbvsServo};
use eyeinhand::servo::mount::{Recovering, Recovery, RecoveryConfig};
use eyeinhand::servo::reinforce::{ReinforceConfig, ReinforceServo};
use eyeinhand::servo::{
    EncoderConfig, GuardKind, Outcome, Servo, SupervisedConfig, SupervisedServo,
};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{Cell, Scenario, Testbed, Truth, default_camera_mount};

fn cell(mount: Isometry3<f64>) -> Cell {
    let scenario = Scenario::builder()
        .seed(3)
        .camera_mount(mount)
        .build()
        .unwrap();
    Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    )
}

/// A tenth of the large bump of `examples/mount.rs`: 1.05 mm and 1.04°.
fn small_change() -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(0.0007, -0.0006, 0.0005),
        Vector3::new(0.6f64, -0.6, 0.6).map(f64::to_radians),
    )
}

/// Under the taught mount `servo`'s check stays quiet; under the changed
/// one each run ends at its first image.
fn detects(servo: &mut impl Servo, taught: &mut Cell, moved: &mut Cell, starts: &[Isometry3<f64>]) {
    for start in starts {
        Truth::place_tool(taught.testbed_mut(), start).unwrap();
        let report = servo.run(taught).unwrap();
        assert_ne!(report.outcome, Outcome::MountChanged, "{report:?}");
        assert_eq!(report.mount, None, "{report:?}");
        Truth::place_tool(moved.testbed_mut(), start).unwrap();
        let report = servo.run(moved).unwrap();
        assert_eq!(report.outcome, Outcome::MountChanged, "{report:?}");
        assert_eq!((report.images, report.motions), (1, 0), "{report:?}");
        // The report carries what the check read: a shift or a turn
        // beyond its bounds.
        assert!(report.mount.is_some_and(|r| r.changed), "{report:?}");
    }
}

#[test]
fn a_small_mount_change_is_detected_before_any_motion() {
    let mut taught = cell(default_camera_mount());
    let mut moved = cell(default_camera_mount() * small_change());
    let goal = approach(0.0, 0.0, 0.0, 0.0);
    let starts = [
        approach(0.003, -0.002, 0.005, 0.1),
        approach(-0.004, 0.001, -0.008, -0.15),
    ];
    Truth::place_tool(taught.testbed_mut(), &goal).unwrap();
    let mut supervised = SupervisedServo::teach(
        &mut taught,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    detects(&mut supervised, &mut taught, &mut moved, &starts);
    // IBVS (taught from one goal view and a short sweep for the fingers)
    // and the Q-learner hold the same check.
    Truth::place_tool(taught.testbed_mut(), &goal).unwrap();
    let calibration = crate::ibvs::true_calibration(taught.testbed());
    let mut ibvs = IbvsServo::teach(
        &mut taught,
        Preprocessor::default(),
        calibration,
        IbvsConfig::default(),
    )
    .unwrap();
    detects(&mut ibvs, &mut taught, &mut moved, &starts[..1]);
    Truth::place_tool(taught.testbed_mut(), &goal).unwrap();
    let mut rl = ReinforceServo::teach(
        &mut taught,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig::default(),
    )
    .unwrap();
    rl.set_frozen(true);
    detects(&mut rl, &mut taught, &mut moved, &starts[..1]);
    // Shown the goal again under the changed mount, the Q-learner drops
    // the old mount's check (until taught again): its runs go on.
    Truth::place_tool(moved.testbed_mut(), &goal).unwrap();
    rl.set_goal_view(&mut moved).unwrap();
    Truth::place_tool(moved.testbed_mut(), &starts[0]).unwrap();
    let report = rl.run(&mut moved).unwrap();
    assert_ne!(report.outcome, Outcome::MountChanged, "{report:?}");
    assert!(
        !rl.guards()
            .iter()
            .any(|g| matches!(g, GuardKind::MountCheck(_))),
        "{:?}",
        rl.guards()
    );
}

/// The untrained Q-learner's greedy policy repeats one action: the
/// walk-away of issue 38, which the envelope must stop within the taught
/// range plus its margin, frozen or learning.
#[test]
fn frozen_and_learning_policies_stay_inside_the_envelope() {
    let mut c = cell(default_camera_mount());
    Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let mut servo = ReinforceServo::teach(
        &mut c,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig::default(),
    )
    .unwrap();
    // The envelope's box: a Q-learner's range (10 mm, the coarse range
    // widened by its exploration) plus the 5 mm margin.
    let bound = 0.015 + 1e-6;
    let mut refused = 0;
    for frozen in [true, false] {
        servo.set_frozen(frozen);
        for (dx, dy) in [(0.0039, 0.0), (-0.003, 0.002), (0.001, -0.0045)] {
            let start = approach(dx, dy, 0.0, 0.0);
            Truth::place_tool(c.testbed_mut(), &start).unwrap();
            let report = servo.run(&mut c).unwrap();
            let e = Truth::error(c.testbed());
            let travelled = (e.translation - Vector3::new(dx, dy, e.translation.z)).xy();
            assert!(
                travelled.x.abs() <= bound && travelled.y.abs() <= bound,
                "frozen {frozen}: travelled {travelled:?} ({report:?})"
            );
            refused += usize::from(report.outcome == Outcome::OutsideEnvelope);
        }
    }
    assert!(refused > 0, "no start walked away: the test shows nothing");
}

/// The slat's cell of `examples/mount.rs`'s recovery table.
fn slat_cell(mount: Isometry3<f64>) -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![eyeinhand::sim::parts::catalogue()[6].clone()])
        .seed(11)
        .camera_mount(mount)
        .build()
        .unwrap();
    Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    )
}

/// Whether the tool is within 0.5 mm and 0.5° of the goal, in height too.
fn within(cell: &Cell) -> bool {
    let e = Truth::error(cell.testbed());
    e.translation.xy().norm() <= 0.5e-3
        && e.yaw.abs() <= 0.5f64.to_radians()
        && (e.translation.z + eyeinhand::sim::DEFAULT_APPROACH).abs() <= 0.5e-3
}

/// After a small mount change the supervised servo's run ends
/// `MountChanged`; the recovery behind it finds the goal again by the
/// arm's own test motions, without an operator, and the next run from
/// another start ends there too.
#[test]
fn a_small_mount_change_is_recovered_without_an_operator() {
    let mut taught = slat_cell(default_camera_mount());
    Truth::place_tool(taught.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let recovery = Recovery::teach(
        &mut taught,
        Preprocessor::default(),
        RecoveryConfig::default(),
    )
    .unwrap();
    let servo = SupervisedServo::teach(
        &mut taught,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    let mut servo = Recovering::new(servo, recovery);
    let mut moved = slat_cell(default_camera_mount() * small_change());
    for (k, start) in [
        approach(0.003, -0.002, 0.0, 0.1),
        approach(-0.002, 0.003, 0.0, -0.12),
    ]
    .iter()
    .enumerate()
    {
        Truth::place_tool(moved.testbed_mut(), start).unwrap();
        let report = servo.run(&mut moved).unwrap();
        if k == 0 {
            assert_eq!(report.servo.outcome, Outcome::MountChanged, "{report:?}");
        }
        let e = Truth::error(moved.testbed());
        assert!(
            report.at_goal && within(&moved),
            "run {k}: {report:?}, {e:?}"
        );
        assert!(report.images <= 100, "{report:?}");
    }
}
