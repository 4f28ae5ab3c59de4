//! Physical grasps of every catalogue part, misplaced grasps, parts at rest,
//! determinism, tool motions and snapshots.

use crate::user_parts::l_bracket_outline;
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::servo::{Arm, Dof};
use eyeinhand::sim::parts::{Geometry, PartColour, PartSpec, Shape, catalogue};
use eyeinhand::sim::scene::{GraspFailure, GraspReport};
use eyeinhand::sim::{DEFAULT_APPROACH, Placement, Scenario, SimError, Testbed, Truth};

const SEEDS: [u64; 3] = [1, 2, 3];

/// The part alone on the table, the tool placed at `offset` from its grasp.
fn testbed_at(part: &PartSpec, seed: u64, offset: &Isometry3<f64>) -> Testbed {
    let scenario = Scenario::builder()
        .parts(vec![part.clone()])
        .seed(seed)
        .build()
        .unwrap();
    let mut tb = Testbed::new(scenario).unwrap();
    Truth::place_tool(&mut tb, offset).unwrap();
    tb
}

/// The grasp from `offset` (see [`testbed_at`]).
fn grasp_with_offset(
    part: &PartSpec,
    seed: u64,
    offset: &Isometry3<f64>,
) -> eyeinhand::sim::scene::GraspReport {
    testbed_at(part, seed, offset).grasp()
}

#[test]
fn every_part_is_grasped_at_its_grasp_pose() {
    for part in catalogue() {
        for seed in SEEDS {
            let r = grasp_with_offset(&part, seed, &Isometry3::identity());
            assert!(r.success, "{} seed {seed}: {r:?}", part.name);
            assert!(r.rise > 0.025 && r.slip < 0.002, "{} {r:?}", part.name);
        }
    }
}

#[test]
fn a_grasp_10_mm_beside_the_part_fails() {
    for part in catalogue() {
        for seed in SEEDS {
            for dy in [0.01, -0.01] {
                let r = grasp_with_offset(&part, seed, &Isometry3::translation(0.0, dy, 0.0));
                assert!(!r.success, "{} seed {seed} dy {dy}: {r:?}", part.name);
            }
        }
    }
}

#[test]
fn a_grasp_30_degrees_off_a_long_part_fails() {
    let turn = |a: f64| {
        Isometry3::from_parts(
            Default::default(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
        )
    };
    let mut checked = 0;
    for part in catalogue().into_iter().filter(|p| p.is_elongated()) {
        for seed in SEEDS {
            for a in [30f64.to_radians(), -30f64.to_radians()] {
                let r = grasp_with_offset(&part, seed, &turn(a));
                assert!(!r.success, "{} seed {seed} {a}: {r:?}", part.name);
                checked += 1;
            }
        }
    }
    assert!(checked >= 6 * 11, "{checked}");
}

#[test]
fn parts_at_rest_do_not_drift_or_jitter() {
    let parts = catalogue();
    for chunk in parts.chunks(7) {
        let scenario = Scenario::builder()
            .parts(chunk.to_vec())
            .region(eyeinhand::sim::TableRegion {
                centre: [0.26, 0.0],
                half_extents: [0.07, 0.14],
            })
            .seed(11)
            .build()
            .unwrap();
        let mut tb = Testbed::new(scenario).unwrap();
        let before: Vec<_> = (0..chunk.len())
            .map(|i| Truth::part_pose(&tb, i).unwrap())
            .collect();
        tb.wait(2.0);
        for (i, b) in before.iter().enumerate() {
            let a = Truth::part_pose(&tb, i).unwrap();
            let d = (a.translation.vector - b.translation.vector).norm();
            assert!(d < 1e-4, "{} moved {d} m", chunk[i].name);
            assert!(a.translation.z > -1e-3, "{} sank", chunk[i].name);
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_scene_and_grasp() {
    let run = |seed: u64| {
        let scenario = Scenario::builder()
            .parts(catalogue()[..6].to_vec())
            .target(2)
            .seed(seed)
            .build()
            .unwrap();
        let mut tb = Testbed::new(scenario).unwrap();
        let poses: Vec<_> = (0..6).map(|i| Truth::part_pose(&tb, i).unwrap()).collect();
        tb.move_tool(&Dof::Tz.motion(0.03)).unwrap();
        tb.move_tool(&Dof::Tx.motion(0.002)).unwrap();
        (poses, tb.grasp(), tb.joints())
    };
    let (a, b) = (run(5), run(5));
    assert_eq!(a, b);
    let c = run(6);
    assert_ne!(a.0, c.0);
}

#[test]
fn a_slat_on_top_of_another_rests_there_and_is_grasped() {
    let scenario = Scenario::builder()
        .parts(vec![
            PartSpec::slat(7, PartColour::Orange),
            PartSpec::slat(3, PartColour::Red),
        ])
        .placements(vec![
            Placement::At {
                x: 0.27,
                y: 0.0,
                yaw: 0.3,
            },
            Placement::OnTop {
                of: 0,
                dx: 0.02,
                dy: 0.0,
                yaw: 1.2,
            },
        ])
        .target(1)
        .build()
        .unwrap();
    let mut tb = Testbed::new(scenario).unwrap();
    let top = Truth::part_pose(&tb, 1).unwrap();
    assert!((top.translation.z - 0.004).abs() < 5e-4, "{top:?}");
    tb.move_tool(&Dof::Tz.motion(0.03)).unwrap();
    let r = tb.grasp();
    assert!(r.success, "{r:?}");
    let below = Truth::part_pose(&tb, 0).unwrap();
    assert!(
        below.translation.z.abs() < 1e-3,
        "the lower slat stays: {below:?}"
    );
}

#[test]
fn beside_places_parts_touching() {
    let scenario = Scenario::builder()
        .parts(vec![
            PartSpec::cube(PartColour::Blue),
            PartSpec::cube(PartColour::Green),
        ])
        .placements(vec![
            Placement::At {
                x: 0.27,
                y: 0.0,
                yaw: 0.0,
            },
            Placement::Beside { of: 0, gap: 0.0 },
        ])
        .build()
        .unwrap();
    let tb = Testbed::new(scenario).unwrap();
    let (a, b) = (
        Truth::part_pose(&tb, 0).unwrap(),
        Truth::part_pose(&tb, 1).unwrap(),
    );
    let d = (a.translation.vector - b.translation.vector).norm();
    assert!((d - 0.025).abs() < 1e-3, "{d}");
}

#[test]
fn tool_motions_follow_the_command_and_the_table_stops_them() {
    let mut tb = Testbed::new(Scenario::default()).unwrap();
    let before = tb.tool_pose();
    let m = eyeinhand::servo::ToolMotion {
        translation: Vector3::new(0.004, -0.003, 0.01),
        rotation: Vector3::new(0.0, 0.0, 0.2),
    };
    tb.move_tool(&m).unwrap();
    let expect = before * m.to_isometry();
    let after = tb.tool_pose();
    assert!((after.translation.vector - expect.translation.vector).norm() < 1e-6);
    assert!(after.rotation.angle_to(&expect.rotation) < 1e-6);
    let e = tb.move_tool(&Dof::Tz.motion(0.05));
    assert!(matches!(e, Err(SimError::TableCollision)), "{e:?}");
    let nan = Dof::Tx.motion(f64::NAN);
    assert!(matches!(
        tb.move_tool(&nan),
        Err(SimError::InvalidInput { .. })
    ));
    assert_eq!(
        tb.tool_pose(),
        after,
        "a refused motion leaves the arm where it was"
    );
}

#[test]
fn pose_error_uses_the_part_symmetry() {
    let scenario = Scenario::builder()
        .parts(vec![PartSpec::cube(PartColour::Red)])
        .seed(3)
        .build()
        .unwrap();
    let mut tb = Testbed::new(scenario).unwrap();
    let quarter = Isometry3::from_parts(
        Default::default(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2 + 0.1),
    );
    Truth::place_tool(&mut tb, &quarter).unwrap();
    let e = Truth::error(&tb);
    assert!(
        (e.yaw - 0.1).abs() < 1e-6 && e.distance < 1e-6 && e.tilt < 1e-6,
        "{e:?}"
    );
}

#[test]
fn snapshots_hold_the_cell_and_the_mounted_camera() {
    let tb = Testbed::new(Scenario::default()).unwrap();
    let hand = tb.hand_snapshot();
    let expect = tb.puma().flange_pose(&tb.joints()) * tb.scenario().camera_mount;
    assert!((hand.camera.pose.translation.vector - expect.translation.vector).norm() < 1e-12);
    assert!(
        hand.instances
            .iter()
            .all(|i| hand.meshes.contains_key(&i.mesh))
    );
    let overview = tb.overview_snapshot();
    assert_eq!(
        overview.instances.len(),
        hand.instances.len() + 1,
        "camera housing only in the overview"
    );
    // Every part is in front of the overview camera.
    for i in 0..3 {
        let p = Truth::part_pose(&tb, i).unwrap();
        let c = overview.camera.pose.inverse()
            * eyeinhand::nalgebra::Point3::from(p.translation.vector);
        let u = overview.camera.fx * c.x / c.z + overview.camera.cx;
        assert!(c.z > 0.0 && u > 0.0 && u < 640.0, "{c:?}");
    }
    // The target is in front of the hand camera and in its view.
    let g = Truth::grasp_pose(&tb);
    let c = hand.camera.pose.inverse() * eyeinhand::nalgebra::Point3::from(g.translation.vector);
    assert!(c.z > 0.0, "{c:?}");
    let u = hand.camera.fx * c.x / c.z + hand.camera.cx;
    let v = hand.camera.fy * c.y / c.z + hand.camera.cy;
    assert!(
        (0.0..2.0 * hand.camera.cx).contains(&u) && (0.0..2.0 * hand.camera.cy).contains(&v),
        "({u}, {v})"
    );
}

#[test]
fn bad_scenarios_are_typed_errors() {
    let e = Scenario::builder().parts(vec![]).build();
    assert!(matches!(e, Err(SimError::InvalidInput { .. })));
    let e = Scenario::builder().target(9).build();
    assert!(matches!(e, Err(SimError::InvalidInput { .. })));
    let e = Scenario::builder()
        .parts(vec![PartSpec::nut(PartColour::Blue)])
        .placements(vec![Placement::OnTop {
            of: 0,
            dx: 0.0,
            dy: 0.0,
            yaw: 0.0,
        }])
        .build();
    assert!(matches!(e, Err(SimError::InvalidInput { .. })));
    // Twenty long slats do not fit in a 2 cm square.
    let e = Scenario::builder()
        .parts(vec![PartSpec::slat(7, PartColour::Red); 20])
        .region(eyeinhand::sim::TableRegion {
            centre: [0.3, 0.0],
            half_extents: [0.01, 0.01],
        })
        .build()
        .and_then(Testbed::new);
    assert!(matches!(e, Err(SimError::Placement { .. })), "{e:?}");
}

#[test]
fn a_missed_grasp_reports_why() {
    let part = PartSpec::nut(PartColour::Orange);
    let r = grasp_with_offset(&part, 1, &Isometry3::translation(0.03, 0.0, 0.0));
    assert_eq!(r.failure, Some(GraspFailure::Missed), "{r:?}");
}

#[test]
fn random_camera_mounts_are_seeded_and_bounded() {
    use eyeinhand::sim::{default_camera_mount, random_camera_mount};
    let (a, b) = (
        random_camera_mount(4, 0.01, 0.05),
        random_camera_mount(4, 0.01, 0.05),
    );
    assert_eq!(a, b);
    assert_ne!(a, random_camera_mount(5, 0.01, 0.05));
    let d = default_camera_mount().inverse() * a;
    assert!(d.translation.vector.iter().all(|v| v.abs() <= 0.01));
    assert!(d.rotation.angle() <= 0.05 * 3f64.sqrt() + 1e-12);
    // A changed mount moves the hand camera, nothing else.
    let s1 = Scenario::builder().seed(2).build().unwrap();
    let s2 = Scenario::builder().seed(2).camera_mount(a).build().unwrap();
    let (t1, t2) = (Testbed::new(s1).unwrap(), Testbed::new(s2).unwrap());
    assert_eq!(t1.tool_pose(), t2.tool_pose());
    assert_ne!(
        t1.hand_snapshot().camera.pose,
        t2.hand_snapshot().camera.pose
    );
}

/// Regression: 0.1 mm beside the 3-hole slat's grasp pose, 4 of 24
/// directions and yaws failed with `NotLifted` (rise 0, slip 0). A parallel
/// jaw pushes a part that far off-centre into the middle and clamps it.
#[test]
fn a_grasp_up_to_half_a_millimetre_or_degree_off_still_lifts() {
    let parts = [
        PartSpec::slat(3, PartColour::Red),
        PartSpec::cube(PartColour::Blue),
        PartSpec::slat(7, PartColour::Orange),
    ];
    let mut offsets = Vec::new();
    for r in [1e-4, 3e-4, 5e-4] {
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            offsets.push(Isometry3::translation(r * a.cos(), r * a.sin(), 0.0));
        }
    }
    for yaw in [0.5f64.to_radians(), -0.5f64.to_radians()] {
        offsets.push(Isometry3::rotation(Vector3::z() * yaw));
    }
    let mut failed = Vec::new();
    let mut tried = 0;
    for part in &parts {
        for seed in SEEDS {
            for offset in &offsets {
                let r = grasp_with_offset(part, seed, offset);
                tried += 1;
                if !r.success {
                    failed.push(format!(
                        "{} seed {seed} at {:?} yaw {:.2}°: {r:?}",
                        part.name,
                        offset.translation.vector.xy().map(|v| v * 1e3),
                        offset.rotation.angle().to_degrees(),
                    ));
                }
            }
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {tried} failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}

/// The tool `offset` (in the tool frame) from the approach pose above the
/// grasp, descended by the approach height and closed, as the catalogue's
/// loop does after fine-positioning.
fn grasp_after_descent(part: &PartSpec, offset: &Isometry3<f64>) -> GraspReport {
    let scenario = Scenario::builder()
        .parts(vec![part.clone()])
        .seed(100)
        .build()
        .unwrap();
    let mut tb = Testbed::new(scenario).unwrap();
    let above = Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH) * offset;
    Truth::place_tool(&mut tb, &above).unwrap();
    tb.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).unwrap();
    tb.grasp()
}

/// Regression: flat user parts grasped away from their middle, after a
/// descent from within 0.2 mm and 0.2° of the approach pose. As convex
/// polyhedra, an L-bracket (grasped 8 mm along its long arm) missed 18 of
/// 200 such grasps and a 44 × 12 mm plate given as a 5-corner outline 32 of
/// 200, `NotLifted` with rise 0: a finger's contact came out through the
/// part's far side (7 of these 96 failed). Their rectangles are now boxes.
#[test]
fn flat_user_parts_are_grasped_away_from_their_middle() {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let plate = |name: &str, outline: Vec<[f64; 2]>, grasp: Isometry3<f64>| {
        let geometry = Geometry::single(
            Isometry3::translation(0.0, 0.0, 0.002),
            Shape::Extrusion {
                outline,
                holes: vec![],
                half_height: 0.002,
            },
        );
        PartSpec::new(name, geometry, [0.1, 0.55, 0.15], grasp, 0.012).unwrap()
    };
    let at = |x: f64, z: f64| Isometry3::from_parts(Translation3::new(x, 0.0, z), down);
    let parts = [
        plate("l-bracket", l_bracket_outline(), at(0.008, 0.002)),
        plate(
            "plate",
            vec![
                [-0.022, -0.006],
                [0.022, -0.006],
                [0.022, 0.006],
                [-0.010, 0.006],
                [-0.022, 0.006],
            ],
            at(0.008, 0.001),
        ),
    ];
    let mut failed = Vec::new();
    let mut tried = 0;
    for part in &parts {
        for r in [0.0, 1e-4, 2e-4] {
            for k in 0..8 {
                let a = k as f64 * std::f64::consts::FRAC_PI_4;
                for (dz, yaw) in [(-1.5e-4, 0.15f64), (1.5e-4, -0.15)] {
                    let offset = Isometry3::new(
                        Vector3::new(r * a.cos(), r * a.sin(), dz),
                        Vector3::z() * yaw.to_radians(),
                    );
                    let g = grasp_after_descent(part, &offset);
                    tried += 1;
                    if !g.success {
                        failed.push(format!("{} at {offset:?}: {g:?}", part.name));
                    }
                }
            }
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {tried} failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}

/// Regression: slats grasped higher than their grasp pose, as a pick's
/// fine-positioning leaves them (up to about 1.2 mm in height). As one
/// hexagonal hull, the 3-hole slat 1.5 mm high and 0.3 mm beside was not
/// lifted (rise 0) at both seeds, and over 4 seeds each, 1.25–2 mm high,
/// 2 to 5 grasps of 8 failed; the band between a slat's long sides is now
/// a box, whose contacts with a finger box are exact.
#[test]
fn a_slat_grasped_up_to_one_and_a_half_millimetres_high_still_lifts() {
    let mut failed = Vec::new();
    for part in [
        PartSpec::slat(3, PartColour::Red),
        PartSpec::slat(5, PartColour::Yellow),
    ] {
        for seed in [1, 2] {
            for (dy, dz, yaw) in [
                (0.0, -1e-3, 0.0),
                (3e-4, -1.5e-3, 0.0),
                (0.0, -1.5e-3, 3.6f64.to_radians()),
                (3e-4, -1e-3, 3.6f64.to_radians()),
            ] {
                let offset = Isometry3::new(Vector3::new(0.0, dy, dz), Vector3::z() * yaw);
                let mut tb = testbed_at(&part, seed, &offset);
                tb.open_gripper(part.grasp_width + 0.01);
                let r = tb.grasp_here();
                if !r.success {
                    failed.push(format!(
                        "{} seed {seed} ({dy}, {dz}, {yaw:.3}): {r:?}",
                        part.name
                    ));
                }
            }
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}
