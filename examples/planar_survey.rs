//! The servos on the simulator-free planar test cell, measured: the
//! supervised servo on three shapes at two resolutions with the
//! thresholded and the sub-pixel outline, the reinforcement-learning
//! servo with the default and a cell-scaled step gain, and the time to
//! draw a frame. Prints the tables of `docs/results/planar_cell.md`.
//!
//! `cargo run --release --example planar_survey`

use anyhow::Result;
use eyeinhand::learn::VariableStep;
use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig, PlanarPart, ToolPose};
use eyeinhand::servo::{
    EncoderConfig, HandCamera, Outline, ReinforceConfig, ReinforceServo, SupervisedConfig,
    SupervisedServo, WarmStartConfig,
};
use eyeinhand::vision::Preprocessor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Success: within 0.5 mm in x–y and height and 0.5° of the goal.
const DISTANCE: f64 = 0.5e-3;
const ANGLE: f64 = 0.5 * std::f64::consts::PI / 180.0;
const STARTS: usize = 40;

/// A cell of `part` at `zoom` times 160 × 120 and the default focal length.
fn cell(part: PlanarPart, zoom: u32, noise: f64) -> Result<PlanarCell> {
    Ok(PlanarCell::new(PlanarCellConfig {
        part,
        width: 160 * zoom,
        height: 120 * zoom,
        focal_length: 250.0 * f64::from(zoom),
        noise,
        ..PlanarCellConfig::default()
    })?)
}

fn parts() -> Result<[(&'static str, PlanarPart); 3]> {
    Ok([
        ("3-hole slat 30 × 8 mm", PlanarPart::slat(0.03, 0.008, 3)?),
        ("square 16 mm", PlanarPart::square(0.016)?),
        ("L 20 × 7 mm", PlanarPart::l_bracket(0.02, 0.007)?),
    ])
}

fn supervised() -> Result<()> {
    println!(
        "| camera | outline | part | converged | within tolerance | false successes | worst converged (mm, mm height, °) | median images | teaching images |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for zoom in [1, 2] {
        for outline in [Outline::Thresholded, Outline::Subpixel] {
            for (name, part) in parts()? {
                let mut cell = cell(part, zoom, 0.0)?;
                let config = SupervisedConfig {
                    encoder: EncoderConfig {
                        outline,
                        ..EncoderConfig::default()
                    },
                    ..SupervisedConfig::default()
                };
                let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config)?;
                let goal = cell.goal_pose();
                let mut rng = ChaCha8Rng::seed_from_u64(7);
                let (mut converged, mut within, mut false_successes) = (0, 0, 0);
                let mut worst = [0.0f64; 3];
                let mut images = Vec::new();
                for _ in 0..STARTS {
                    let mut r = || rng.random_range(-0.8..0.8);
                    cell.place_tool(ToolPose {
                        x: goal.x + 0.006 * r(),
                        y: goal.y + 0.006 * r(),
                        height: goal.height + 0.018 * r(),
                        angle: goal.angle + 15f64.to_radians() * r(),
                    })?;
                    let report = servo.run(&mut cell)?;
                    let e = cell.pose_error();
                    let ok = e.within(DISTANCE, DISTANCE, ANGLE);
                    within += usize::from(ok);
                    if report.converged() {
                        converged += 1;
                        false_successes += usize::from(!ok);
                        images.push(report.images);
                        worst = [
                            worst[0].max(e.distance() * 1e3),
                            worst[1].max(e.height.abs() * 1e3),
                            worst[2].max(e.angle.abs().to_degrees()),
                        ];
                    }
                }
                images.sort_unstable();
                let median = images
                    .get(images.len() / 2)
                    .map_or("-".to_owned(), |m| m.to_string());
                println!(
                    "| {}×{} | {outline:?} | {name} | {converged}/{STARTS} | {within}/{STARTS} | {false_successes} | {:.2}, {:.2}, {:.2} | {median} | {} |",
                    160 * zoom,
                    120 * zoom,
                    worst[0],
                    worst[1],
                    worst[2],
                    servo.teaching_images()
                );
            }
        }
    }
    Ok(())
}

fn reinforce() -> Result<()> {
    println!(
        "| translation step gain | within tolerance | converged | false successes | median images |"
    );
    println!("|---|---|---|---|---|");
    for gain in [ReinforceConfig::default().translation_step.gain, 0.16e-3] {
        let mut cell = cell(PlanarPart::slat(0.03, 0.008, 3)?, 2, 0.0)?;
        let config = ReinforceConfig {
            translation_step: VariableStep {
                gain,
                ..ReinforceConfig::default().translation_step
            },
            ..ReinforceConfig::default()
        };
        let mut servo = ReinforceServo::teach(
            &mut cell,
            Preprocessor::default(),
            &EncoderConfig::default(),
            config,
        )?;
        servo.warm_start(&mut cell, &WarmStartConfig::default())?;
        let goal = cell.goal_pose();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut within, mut converged, mut false_successes) = (0, 0, 0);
        let mut images = Vec::new();
        let episodes = 30;
        for _ in 0..episodes {
            cell.place_tool(ToolPose {
                x: goal.x + rng.random_range(-5e-3..5e-3),
                y: goal.y + rng.random_range(-5e-3..5e-3),
                angle: goal.angle + rng.random_range(-12f64..12.0).to_radians(),
                ..goal
            })?;
            let report = servo.run(&mut cell)?;
            let ok = cell.pose_error().within(DISTANCE, DISTANCE, ANGLE);
            within += usize::from(ok);
            converged += usize::from(report.converged());
            false_successes += usize::from(report.converged() && !ok);
            images.push(report.images);
        }
        images.sort_unstable();
        println!(
            "| {:.2} mm per reference pixel | {within}/{episodes} | {converged}/{episodes} | {false_successes} | {} |",
            gain * 1e3,
            images[episodes / 2]
        );
    }
    Ok(())
}

fn frames() -> Result<()> {
    println!("| frame | noise | time per frame |");
    println!("|---|---|---|");
    for zoom in [1, 2, 4] {
        for noise in [0.0, 2.0] {
            let mut cell = cell(PlanarPart::slat(0.03, 0.008, 3)?, zoom, noise)?;
            let n = 2000 / zoom as usize;
            let t = Instant::now();
            let mut lit = 0u64;
            for _ in 0..n {
                lit += u64::from(cell.grab()?.as_raw()[0]);
            }
            let each = t.elapsed().as_secs_f64() / n as f64;
            std::hint::black_box(lit);
            println!(
                "| {}×{} | {noise} | {:.1} µs |",
                160 * zoom,
                120 * zoom,
                each * 1e6
            );
        }
    }
    Ok(())
}

fn main() -> Result<()> {
    println!("## Supervised servo, {STARTS} seeded starts within 0.8 of the taught ranges\n");
    supervised()?;
    println!(
        "\n## Reinforcement-learning servo, 3-hole slat at 320×240, warm start and 30 learning episodes\n"
    );
    reinforce()?;
    println!("\n## Drawing a frame\n");
    frames()
}
