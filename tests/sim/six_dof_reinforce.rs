//! The reinforcement-learning variant of the six-DOF cascade (paper §6.2,
//! §7.4) on the simulated cell: the 3-hole slat, its state codings taught
//! with at most 200 images, its policies learned on the arm from seeded
//! starts off in all six degrees of freedom (±5 mm x/y, ±15 mm height,
//! ±12° θ, ±8° tilt about the tool's x and y axes), then frozen and scored
//! within 0.5 mm, 0.5° and 0.5° of tilt, and grasped. `Truth` only places
//! the goal for teaching, places the starts and scores.

use crate::six_dof_starts::{approach, slat_cell_at_goal, start, within};
use eyeinhand::persist::PersistError;
use eyeinhand::prelude::*;
use eyeinhand::servo::Dof;
use eyeinhand::servo::reinforce_cascade::{ReinforceCascadeConfig, ReinforceCascadeServo};
use eyeinhand::sim::DEFAULT_APPROACH;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn the_learned_cascade_positions_the_slat_in_six_dofs_and_grasps_it() {
    let mut cell = slat_cell_at_goal();
    let mut servo = ReinforceCascadeServo::teach(
        &mut cell,
        Preprocessor::default(),
        &ReinforceCascadeConfig::teaching(),
        ReinforceCascadeConfig::default(),
    )
    .unwrap();
    assert!(servo.teaching_images() <= 200);
    // Learning on the arm: the first block of episodes against the last.
    let mut rng = ChaCha8Rng::seed_from_u64(1000);
    let mut learned = Vec::new();
    for _ in 0..40 {
        Truth::place_tool(cell.testbed_mut(), &approach(start(&mut rng))).unwrap();
        let report = servo.run(&mut cell).unwrap();
        let e = Truth::error(cell.testbed());
        if report.converged() {
            assert!(within(&e, 1.2), "converged with error {e:?}");
        }
        learned.push(within(&e, 1.0));
        cell.testbed_mut().reset().unwrap();
    }
    assert_eq!(servo.episodes(), 40);
    let last = learned[20..].iter().filter(|&&v| v).count();
    eprintln!("learning: {learned:?}");
    assert!(last >= 19, "{last}/20 within in episodes 20–39");

    // A saved servo loads back as it was; a corrupt one is refused.
    let mut json = Vec::new();
    servo.save(&mut json).unwrap();
    assert_eq!(ReinforceCascadeServo::load(json.as_slice()).unwrap(), servo);
    assert!(matches!(
        ReinforceCascadeServo::load(&json[..json.len() / 2]),
        Err(PersistError::Malformed(_))
    ));
    let text = String::from_utf8(json).unwrap();
    let bad = text.replacen("\"bins\":16", "\"bins\":15", 1);
    assert_ne!(bad, text);
    assert!(matches!(
        ReinforceCascadeServo::load(bad.as_bytes()),
        Err(PersistError::Invalid { .. })
    ));

    // Frozen, from fresh seeded starts: positioned and grasped.
    servo.set_frozen(true);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let trials = 10;
    let (mut ok, mut grasped, mut images) = (0, 0, Vec::new());
    for _ in 0..trials {
        Truth::place_tool(cell.testbed_mut(), &approach(start(&mut rng))).unwrap();
        let report = servo.run(&mut cell).unwrap();
        let e = Truth::error(cell.testbed());
        eprintln!(
            "{} in {} images: {:.2} mm, z {:.2} mm, θ {:.2}°, tilt {:.2}°",
            report.outcome,
            report.images,
            e.translation.xy().norm() * 1e3,
            (e.translation.z + DEFAULT_APPROACH) * 1e3,
            e.yaw.to_degrees(),
            e.tilt.to_degrees()
        );
        assert!(report.images <= servo.config().planar.max_images);
        if report.converged() {
            assert!(within(&e, 1.2), "converged with error {e:?}");
        }
        ok += usize::from(within(&e, 1.0));
        images.push(report.images);
        if cell.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).is_ok() {
            grasped += usize::from(cell.testbed_mut().grasp().success);
        }
        cell.testbed_mut().reset().unwrap();
    }
    assert_eq!(servo.episodes(), 40, "a frozen servo learns nothing");
    images.sort_unstable();
    eprintln!("{ok}/{trials} positioned, {grasped}/{trials} grasped, images {images:?}");
    assert!(ok >= trials - 1, "{ok}/{trials} positioned");
    assert!(grasped >= trials - 1, "{grasped}/{trials} grasped");
    // The modes act together on each image, on decoupled codings
    // (measured here: median 9 after 40 learning episodes).
    assert!(
        images[trials / 2] <= 12,
        "median {} images",
        images[trials / 2]
    );
}
