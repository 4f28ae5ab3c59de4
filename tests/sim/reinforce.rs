//! Reinforcement-learning fine-positioning on the simulated cell (paper
//! §6.1, §7.3): learning from scratch raises the success rate, the warm
//! start and the learned servo reach 0.5 mm / 0.5°, runs are deterministic
//! and survive save/load, and after the camera is bumped the learner
//! recovers online. `Truth` only places the starts (and the operator's goal)
//! and scores.

use crate::coarse_start::approach;
use eyeinhand::nalgebra::Isometry3;
use eyeinhand::persist::PersistError;
use eyeinhand::prelude::*;
use eyeinhand::servo::reinforce::{ReinforceConfig, ReinforceServo, WarmStartConfig};
use eyeinhand::servo::{EncoderConfig, Outcome, ServoReport};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{Cell, Scenario, Testbed, Truth, parts::catalogue, random_camera_mount};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scenario(part: usize, mount: Option<Isometry3<f64>>) -> Scenario {
    let mut b = Scenario::builder()
        .parts(vec![catalogue()[part].clone()])
        .seed(11);
    if let Some(m) = mount {
        b = b.camera_mount(m);
    }
    b.build().unwrap()
}

/// A cell with the tool at the goal.
fn cell(part: usize, mount: Option<Isometry3<f64>>, renderer: Option<Renderer>) -> Cell {
    let renderer = renderer.unwrap_or_else(|| Renderer::new(RenderConfig::default()).unwrap());
    let mut cell = Cell::new(Testbed::new(scenario(part, mount)).unwrap(), renderer);
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    cell
}

/// A seeded coarse start: ±5 mm, ±12°.
fn start(rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    approach(
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-5e-3..5e-3),
        0.0,
        rng.random_range(-12f64..12.0).to_radians(),
    )
}

/// One episode from a seeded start; whether it ended within 0.5 mm and
/// 0.5° (by `Truth`), and its report.
fn episode(
    servo: &mut ReinforceServo,
    cell: &mut Cell,
    rng: &mut ChaCha8Rng,
) -> (bool, ServoReport) {
    Truth::place_tool(cell.testbed_mut(), &start(rng)).unwrap();
    let report = servo.run(cell).unwrap();
    let e = Truth::error(cell.testbed());
    let ok = e.translation.xy().norm() <= 0.5e-3 && e.yaw.abs() <= 0.5f64.to_radians();
    // Converged is decided from the image: it must agree with the truth
    // here, where nothing disturbs the view.
    if report.converged() {
        assert!(
            e.translation.xy().norm() <= 0.6e-3 && e.yaw.abs() <= 0.6f64.to_radians(),
            "converged {:.3} mm {:.3}° off",
            e.translation.xy().norm() * 1e3,
            e.yaw.to_degrees()
        );
    }
    assert!(report.images <= servo.config().max_images);
    assert!(report.largest_translation <= servo.config().translation_step.max + 1e-12);
    assert!(report.largest_rotation <= servo.config().rotation_step.max + 1e-12);
    (ok, report)
}

fn teach(cell: &mut Cell, seed: u64) -> ReinforceServo {
    ReinforceServo::teach(
        cell,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig {
            seed,
            ..ReinforceConfig::default()
        },
    )
    .unwrap()
}

#[test]
fn learning_from_scratch_raises_the_success_rate_or_cuts_the_images() {
    let mut cell = cell(6, None, None);
    let mut servo = teach(&mut cell, 3);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let block = 10;
    // Per block: successes and images in all.
    let blocks: Vec<(usize, usize)> = (0..4)
        .map(|_| {
            (0..block).fold((0, 0), |(ok, images), _| {
                let (hit, report) = episode(&mut servo, &mut cell, &mut rng);
                (ok + usize::from(hit), images + report.images)
            })
        })
        .collect();
    // Learning shows as more successes or, where the first block already
    // succeeds (distance shaping teaches within the first episodes), as
    // fewer images for as many successes.
    let (first, last) = (blocks[0], blocks[3]);
    assert!(
        last.0 >= 8 && (last.0 > first.0 || (last.0 == first.0 && last.1 < first.1)),
        "(successes, images) per block of {block}: {blocks:?}"
    );
    assert_eq!(servo.episodes(), 4 * block);
}

#[test]
fn a_warm_started_servo_positions_the_slat_and_the_cube() {
    for part in [6, 0] {
        let mut cell = cell(part, None, None);
        let mut servo = teach(&mut cell, 5);
        let warm = servo
            .warm_start(&mut cell, &WarmStartConfig::default())
            .unwrap();
        assert_eq!(warm.images, 81 + 11);
        assert!(warm.experiences > 200, "{warm:?}");
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for _ in 0..10 {
            episode(&mut servo, &mut cell, &mut rng);
        }
        // Still learning (§7.3: no separate application phase).
        let mut images = Vec::new();
        let mut ok = 0;
        let mut outcomes = Vec::new();
        for _ in 0..12 {
            let (hit, report) = episode(&mut servo, &mut cell, &mut rng);
            ok += usize::from(hit);
            images.push(report.images);
            outcomes.push(report.outcome);
        }
        images.sort_unstable();
        assert!(
            ok >= 11,
            "part {part}: {ok}/12 within 0.5 mm and 0.5°: {outcomes:?}"
        );
        assert!(images[6] <= 20, "part {part}: images {images:?}");
    }
}

#[test]
fn the_same_seed_gives_the_same_episodes_and_a_saved_servo_continues_alike() {
    let mut cell = cell(6, None, None);
    let mut a = teach(&mut cell, 9);
    a.warm_start(&mut cell, &WarmStartConfig::default())
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..3 {
        episode(&mut a, &mut cell, &mut rng);
    }
    let mut saved = Vec::new();
    a.save(&mut saved).unwrap();
    let mut b = ReinforceServo::load(saved.as_slice()).unwrap();
    assert_eq!(a, b);
    let (mut ra, mut rb) = (rng.clone(), rng);
    for _ in 0..3 {
        let x = episode(&mut a, &mut cell, &mut ra).1;
        let y = episode(&mut b, &mut cell, &mut rb).1;
        assert_eq!(x, y);
    }
    assert_eq!(a, b);
    // Tampered files are typed errors.
    let text = String::from_utf8(saved).unwrap();
    for (from, to) in [
        (
            "\"kind\":\"reinforce-servo\"",
            "\"kind\":\"supervised-servo\"",
        ),
        ("\"version\":1,", "\"version\":2,"),
        ("\"translation_bins\":16", "\"translation_bins\":17"),
        ("\"max_images\":40", "\"max_images\":0"),
    ] {
        let bad = text.replace(from, to);
        assert_ne!(bad, text, "{from}");
        assert!(
            matches!(
                ReinforceServo::load(bad.as_bytes()),
                Err(PersistError::WrongKind { .. }
                    | PersistError::FutureVersion { .. }
                    | PersistError::Invalid { .. })
            ),
            "{to}"
        );
    }
}

#[test]
fn a_start_that_loses_the_part_is_a_typed_outcome() {
    let mut cell = cell(6, None, None);
    let mut servo = teach(&mut cell, 1);
    // 12 cm to the side: the slat is out of view.
    Truth::place_tool(cell.testbed_mut(), &approach(0.12, 0.0, 0.0, 0.0)).unwrap();
    let report = servo.run(&mut cell).unwrap();
    assert_eq!(report.outcome, Outcome::Lost);
    assert_eq!(report.motions, 0);
    assert_eq!(report.images, 1);
}

#[test]
fn after_a_camera_bump_the_learner_recovers_within_bounded_episodes() {
    let mut c = cell(6, None, None);
    let mut learned = teach(&mut c, 2);
    learned
        .warm_start(&mut c, &WarmStartConfig::default())
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for _ in 0..10 {
        episode(&mut learned, &mut c, &mut rng);
    }
    let (_, mut renderer) = c.into_parts();
    for seed in [3, 5, 7] {
        // Bump the camera: same cell, another hand-eye transform, no
        // teaching and no calibration.
        let mut c = cell(
            6,
            Some(random_camera_mount(seed, 0.01, 0.1)),
            Some(renderer),
        );
        let mut servo = learned.clone();
        // The operator shows the goal once: one image, no motion.
        servo.set_goal_view(&mut c).unwrap();
        let mut window = std::collections::VecDeque::new();
        let mut recovered = None;
        for k in 0..40 {
            let (ok, _) = episode(&mut servo, &mut c, &mut rng);
            window.push_back(ok);
            if window.len() > 10 {
                window.pop_front();
            }
            if window.len() == 10 && window.iter().filter(|&&v| v).count() >= 9 {
                recovered = Some(k + 1);
                break;
            }
        }
        assert!(
            recovered.is_some(),
            "mount {seed}: no block of 10 with 9 successes in 40 episodes"
        );
        renderer = c.into_parts().1;
    }
}
