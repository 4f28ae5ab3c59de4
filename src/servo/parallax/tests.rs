use super::*;
use crate::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
use crate::servo::{Arm, EncoderConfig, HandCamera, SupervisedConfig, SupervisedServo};
use crate::vision::Preprocessor;

/// The planar cell at its goal, its encoder and a guard taught there.
fn taught() -> (PlanarCell, StateEncoder, ParallaxCheck) {
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    let goal = cell.goal_pose();
    let encoder = StateEncoder::teach(
        &mut cell,
        Preprocessor::default(),
        &EncoderConfig::default(),
    )
    .unwrap();
    let mut teacher = ParallaxTeacher::new(&encoder, ParallaxConfig::default()).unwrap();
    for k in 0..8 {
        // The tool's z points down: a higher view is a negative z.
        let dz = 0.002 * f64::from(k) - 0.007;
        let dx = 0.001 * f64::from(k % 3);
        // Turns of up to ±6°, as the teaching sweep's.
        let turn = (f64::from((k * 5) % 8) - 3.5) * 1.7f64.to_radians();
        cell.place_tool(ToolPose {
            height: goal.height - dz,
            x: goal.x + dx,
            angle: goal.angle + turn,
            ..goal
        })
        .unwrap();
        let image = cell.grab().unwrap();
        let (silhouette, state) = encoder.observe(&image).unwrap();
        teacher
            .add_design_view(&image, &silhouette, &state.unwrap(), [dx, 0.0, dz, turn])
            .unwrap();
    }
    cell.place_tool(goal).unwrap();
    for probe in teacher.probes() {
        cell.move_tool(&probe).unwrap();
        teacher.add(&cell.grab().unwrap()).unwrap();
        cell.place_tool(goal).unwrap();
    }
    let guard = teacher.finish().unwrap();
    (cell, encoder, guard)
}

/// The height offset the guard reads at `pose`.
fn offset(cell: &mut PlanarCell, encoder: &StateEncoder, g: &ParallaxCheck, pose: ToolPose) -> f64 {
    let views: Vec<_> = g
        .probes()
        .iter()
        .map(|p| {
            cell.place_tool(pose).unwrap();
            cell.move_tool(p).unwrap();
            let image = cell.grab().unwrap();
            let (silhouette, _) = encoder.observe(&image).unwrap();
            (image, silhouette)
        })
        .collect();
    g.height_offset((&views[0].0, &views[0].1), (&views[1].0, &views[1].1))
        .unwrap()
        .unwrap()
}

#[test]
fn the_parallax_reads_the_height_offset_the_outline_cannot() {
    let (mut cell, encoder, guard) = taught();
    let goal = cell.goal_pose();
    assert!(offset(&mut cell, &encoder, &guard, goal).abs() < 1e-5);
    // The cell's height is up from the table and the tool's z down:
    // a pose 1 mm higher reads about −1 mm of tool z (within a
    // quarter), sideways offsets and turns within the servo's
    // tolerance read none.
    for (dh, dx, angle) in [(0.001, 0.0, 0.0), (-0.0007, 0.0, 0.0), (0.0, 0.0003, 0.003)] {
        let pose = ToolPose {
            x: goal.x + dx,
            height: goal.height + dh,
            angle: goal.angle + angle,
            ..goal
        };
        let read = offset(&mut cell, &encoder, &guard, pose);
        assert!(
            (read + dh).abs() <= 0.25 * dh.abs() + 0.05e-3,
            "{dh}: read {read}"
        );
    }
}

/// The turn the guard's edges read at `pose`.
fn turn(cell: &mut PlanarCell, encoder: &StateEncoder, g: &ParallaxCheck, pose: ToolPose) -> f64 {
    let views: Vec<_> = g
        .probes()
        .iter()
        .map(|p| {
            cell.place_tool(pose).unwrap();
            cell.move_tool(p).unwrap();
            let image = cell.grab().unwrap();
            let (silhouette, _) = encoder.observe(&image).unwrap();
            (image, silhouette)
        })
        .collect();
    g.yaw_offset((&views[0].0, &views[0].1), (&views[1].0, &views[1].1))
        .unwrap()
        .unwrap()
}

#[test]
fn the_edges_read_the_turn_at_the_probes() {
    let (mut cell, encoder, guard) = taught();
    let goal = cell.goal_pose();
    let reading = guard
        .yaw_reading()
        .expect("the planar cell's part has straight edges");
    assert!(reading.spread < 0.1f64.to_radians(), "{reading:?}");
    assert!(turn(&mut cell, &encoder, &guard, goal).abs() < 1e-9);
    // A turn of 0.6° (beyond the grasp's 0.5°) reads within a tenth of
    // a degree, with a height and sideways offset inside tolerance.
    for (angle, dh, dx) in [(0.6f64, 0.0, 0.0), (-0.6, 0.0002, 0.0003), (0.2, 0.0, 0.0)] {
        let pose = ToolPose {
            x: goal.x + dx,
            height: goal.height + dh,
            angle: goal.angle + angle.to_radians(),
            ..goal
        };
        let read = turn(&mut cell, &encoder, &guard, pose).to_degrees();
        assert!(
            (read.abs() - angle.abs()).abs() < 0.1,
            "{angle}°: read {read}°"
        );
    }
}

#[test]
fn a_converged_run_is_confirmed_by_its_probes_and_ends_where_it_converged() {
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    let goal = cell.goal_pose();
    let config = SupervisedConfig::default();
    let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config).unwrap();
    let is_parallax =
        |g: &crate::servo::GuardKind| matches!(g, crate::servo::GuardKind::Parallax(_));
    assert!(servo.guards.iter().any(is_parallax));
    let mut without = servo.clone();
    without.guards = crate::servo::Guards::new();
    for g in servo.guards.iter().filter(|g| !is_parallax(g)) {
        without.guards.push(g.clone());
    }
    let start = ToolPose {
        x: goal.x + 0.003,
        y: goal.y - 0.002,
        height: goal.height + 0.006,
        angle: goal.angle + 0.1,
    };
    cell.place_tool(start).unwrap();
    let plain = without.run(&mut cell).unwrap();
    let end = cell.tool_pose();
    cell.place_tool(start).unwrap();
    let probed = servo.run(&mut cell).unwrap();
    assert_eq!(plain.outcome, Outcome::Converged);
    assert_eq!(probed.outcome, Outcome::Converged);
    // The same cycles, two probe images besides, and the tool back
    // where it converged.
    assert_eq!(probed.images, plain.images);
    assert_eq!((plain.probe_images, probed.probe_images), (0, 2));
    let back = cell.tool_pose();
    assert!((back.x - end.x).abs() < 1e-9 && (back.y - end.y).abs() < 1e-9);
    assert!((back.height - end.height).abs() < 1e-9);
}

#[test]
fn bad_configurations_and_corrupt_saved_checks_are_refused() {
    for bad in [0.0, 0.02, f64::NAN] {
        let c = ParallaxConfig {
            probe: bad,
            ..ParallaxConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(ServoError::InvalidConfig { .. })
        ));
    }
    for c in [
        ParallaxConfig {
            max_height_error: -1.0,
            ..ParallaxConfig::default()
        },
        ParallaxConfig {
            max_yaw_error: 4.0,
            ..ParallaxConfig::default()
        },
    ] {
        assert!(matches!(
            c.validate(),
            Err(ServoError::InvalidConfig { .. })
        ));
    }
    let (_, encoder, guard) = taught();
    let json = serde_json::to_string(&guard).unwrap();
    let back: ParallaxCheck = serde_json::from_str(&json).unwrap();
    assert_eq!(back, guard);
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(
        value["yaw"].is_object(),
        "the planar cell's part reads a turn"
    );
    let mut flat = value.clone();
    flat["yaw"]["per_yaw"] = serde_json::json!(0.0);
    assert!(serde_json::from_value::<ParallaxCheck>(flat).is_err());
    let mut fold = value.clone();
    fold["yaw"]["fold"] = serde_json::json!(3);
    assert!(serde_json::from_value::<ParallaxCheck>(fold).is_err());
    for (field, v) in [
        ("shift", serde_json::json!(0.0)),
        ("per_height", serde_json::json!(1e300)),
        ("direction", serde_json::json!([0.0, 0.0])),
        ("radius", serde_json::json!(1000)),
    ] {
        let mut corrupt = value.clone();
        corrupt[field] = v;
        let read = serde_json::from_value::<ParallaxCheck>(corrupt);
        assert!(read.is_err(), "{field}");
    }
    // A teacher takes two probe views, no more, and finishes on two
    // with enough teaching views only.
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    let image = cell.grab().unwrap();
    let state = encoder.observe(&image).unwrap().1.unwrap();
    let teacher = || ParallaxTeacher::new(&encoder, ParallaxConfig::default()).unwrap();
    let mut one = teacher();
    one.add(&image).unwrap();
    assert!(matches!(one.finish(), Err(ServoError::Corrupt(_))));
    let mut undesigned = teacher();
    undesigned.add(&image).unwrap();
    undesigned.add(&image).unwrap();
    assert!(matches!(
        undesigned.add(&image),
        Err(ServoError::Corrupt(_))
    ));
    assert!(matches!(undesigned.finish(), Err(ServoError::Corrupt(_))));
    // Two views of one pose: no shift, no height reading.
    let mut still = teacher();
    let silhouette = encoder.observe(&image).unwrap().0;
    for k in 0..MIN_DESIGN_VIEWS {
        still
            .add_design_view(
                &image,
                &silhouette,
                &state,
                [0.0, 0.0, 0.001 * k as f64, 0.0],
            )
            .unwrap();
    }
    still.add(&image).unwrap();
    still.add(&image).unwrap();
    assert!(matches!(still.finish(), Err(ServoError::Corrupt(_))));
}
