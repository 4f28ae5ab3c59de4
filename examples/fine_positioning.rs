//! The paper end to end on the simulated cell (§4, §6.1, §7.2, Fig. 12).
//!
//! 1. Teach: the operator brings the gripper to the goal once (through
//!    `Truth`, as a person would); then the arm makes systematic
//!    perturbation motions around it and records, for each hand-camera
//!    image, the motion back to the goal ([`SupervisedServo::teach`]).
//! 2. Fine-position from unseen coarse starts (±5 mm, ±12°, ±15 mm in
//!    height) with the hand camera alone
//!    ([`SupervisedServo::run`]), then descend and grasp physically. `Truth`
//!    only scores.
//! 3. Change the camera mount (the hand-eye transform) and do it again: no
//!    calibration, only the same automatic teaching.
//!
//! `cargo run --release --example fine_positioning [-- TRIALS] [--threads N] [--record PATH]`
//! (default 20 trials). The trials run on `N` threads (`sim::run_batch`,
//! default: the cores), each on a fresh testbed from its own seeded start,
//! so the results do not depend on `N`. Writes the first and last
//! hand-camera image of trial 0, run once more on the teaching cell, under
//! `out/fine_positioning/`. With `--record PATH`, the teaching and that
//! run of trial 0 (both mounts) go to one MCAP file for
//! Foxglove: images, silhouettes, states, motions, the arm's transforms,
//! the parts' truth, an overview per trial and the URDF of each mount.

#[path = "support/coarse_start.rs"]
mod coarse_start;
#[path = "support/record_arg.rs"]
mod record_arg;
#[path = "support/threads_arg.rs"]
mod threads_arg;

use anyhow::{Context, Result};
use coarse_start::{approach, coarse_start};
use eyeinhand::prelude::*;
use eyeinhand::record::{Recorded, Recorder};
use eyeinhand::servo::Observer;
use eyeinhand::servo::{ServoReport, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{
    Cell, DEFAULT_APPROACH, Scenario, Testbed, Truth, parts::catalogue, random_camera_mount,
    run_batch,
};

/// Height of the fine-positioning pose above the grasp pose, metres (§6.1:
/// gripper perpendicular to the table).
const APPROACH: f64 = DEFAULT_APPROACH;

/// The cell as a servo sees it, recorded when a recorder is given: every
/// image with its silhouette, every motion, and the arm's transforms and
/// the parts' truth at the pose of each image.
fn recorded<'a>(
    cell: &'a mut Cell,
    recorder: &'a mut Recorder,
) -> Recorded<'a, Cell, std::io::BufWriter<std::fs::File>> {
    Recorded::new(cell, recorder, Preprocessor::default())
        .after_grab(|cell: &Cell, r| r.testbed(cell.testbed()))
}

/// One trial's result, as printed.
struct Trial {
    line: String,
    positioned: bool,
    grasped: bool,
    images: usize,
}

/// Scores where the servo ended (by `Truth`), then descends and grasps.
fn score(cell: &mut Cell, trial: usize, report: &ServoReport) -> Result<Trial> {
    let e = Truth::error(cell.testbed());
    let planar = e.translation.xy().norm();
    let height = (e.translation.z + APPROACH).abs();
    let positioned = planar <= 0.5e-3 && height <= 0.5e-3 && e.yaw.abs() <= 0.5f64.to_radians();
    cell.move_tool(&Dof::Tz.motion(APPROACH))?;
    let grasp = cell.testbed_mut().grasp();
    let line = format!(
        "trial {trial:2}: {:2} images, {}, error {:.3} mm, height {:.3} mm, {:+.3}°, {}, {}",
        report.images,
        report.outcome,
        planar * 1e3,
        height * 1e3,
        e.yaw.to_degrees(),
        if positioned {
            "positioned"
        } else {
            "NOT positioned"
        },
        if grasp.success {
            String::from("grasped")
        } else {
            format!(
                "grasp failed: {:?}, rise {:.1} mm, slip {:.2} mm",
                grasp.failure,
                grasp.rise * 1e3,
                grasp.slip * 1e3
            )
        },
    );
    Ok(Trial {
        line,
        positioned,
        grasped: grasp.success,
        images: report.images,
    })
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut recorder = record_arg::recorder(&mut args)?;
    let threads = threads_arg::threads(&mut args)?;
    let trials: usize = args.first().map_or(Ok(20), |s| s.parse())?;
    let mut overview_renderer: Option<Renderer> = None;
    let mut renderer = Some(Renderer::new(RenderConfig::default())?);
    let slat = catalogue()[6].clone();
    println!("part: {}", slat.name);
    for (label, mount) in [
        ("nominal camera mount", None),
        (
            "changed camera mount (up to 10 mm, 0.1 rad per axis)",
            Some(random_camera_mount(5, 0.01, 0.1)),
        ),
    ] {
        let mut builder = Scenario::builder().parts(vec![slat.clone()]).seed(100);
        if let Some(m) = mount {
            builder = builder.camera_mount(m);
        }
        let scenario = builder.build()?;
        let testbed = Testbed::new(scenario.clone())?;
        let mut cell = Cell::new(testbed, renderer.take().context("renderer")?);
        println!("\n== {label} ({}) ==", cell.renderer().adapter());

        Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
        let (pre, config) = (Preprocessor::default(), SupervisedConfig::default());
        let servo = match recorder.as_mut() {
            Some(r) => {
                r.robot_description(cell.testbed())?;
                SupervisedServo::teach(&mut recorded(&mut cell, r), pre, &config)?
            }
            None => SupervisedServo::teach(&mut cell, pre, &config)?,
        };
        println!(
            "taught from {} images ({}): {} rules",
            servo.teaching_images(),
            servo.encoder().source(),
            servo.controller().rule_count()
        );

        // Every trial on a fresh testbed, spread over the worker threads:
        // the same lines for any thread count.
        let lines = run_batch(
            trials,
            threads,
            &RenderConfig::default(),
            |_| Testbed::new(scenario.clone()),
            |trial, cell| -> Result<Trial> {
                Truth::place_tool(cell.testbed_mut(), &coarse_start(2024, trial))?;
                let report = servo.run(cell)?;
                score(cell, trial, &report)
            },
        )?;
        for t in &lines {
            println!("{}", t.line);
        }
        let positioned = lines.iter().filter(|t| t.positioned).count();
        let grasped = lines.iter().filter(|t| t.grasped).count();
        let mut images: Vec<usize> = lines.iter().map(|t| t.images).collect();
        images.sort_unstable();
        println!(
            "{positioned}/{trials} within 0.5 mm and 0.5°, median {} images, {grasped}/{trials} grasped",
            images.get(trials / 2).copied().unwrap_or(0),
        );

        // Trial 0 once more on the teaching cell, for its pictures (and
        // recorded, with an overview, when asked).
        std::fs::create_dir_all("out/fine_positioning")?;
        cell.testbed_mut().reset()?;
        Truth::place_tool(cell.testbed_mut(), &coarse_start(2024, 0))?;
        cell.grab()?.save("out/fine_positioning/start.png")?;
        match recorder.as_mut() {
            Some(r) => {
                // Its own renderer: the cell's frame count (which seeds
                // sensor noise) stays as without recording.
                let overview = overview_renderer
                    .get_or_insert(Renderer::new(RenderConfig::default())?)
                    .render(&cell.testbed().overview_snapshot())?;
                r.overview(cell.testbed(), &overview)?;
                let report = servo.run(&mut recorded(&mut cell, r))?;
                r.stage(&format!("{label}: trial 0"), &report);
            }
            None => {
                servo.run(&mut cell)?;
            }
        }
        cell.grab()?.save("out/fine_positioning/end.png")?;
        renderer = Some(cell.into_parts().1);
    }
    record_arg::finish(recorder)?;
    Ok(())
}
