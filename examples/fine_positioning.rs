//! The paper end to end on the simulated cell (§4, §7.2, Fig. 12).
//!
//! 1. Teach: the operator brings the gripper to the goal once (through
//!    `Truth`, as a person would); then the arm makes systematic
//!    perturbation motions around it and records, for each hand-camera
//!    image, the motion back to the goal.
//! 2. Learn: a B-spline fuzzy controller maps the image features (centroid,
//!    axis angle) to that correction motion (batch least squares).
//! 3. Fine-position from unseen coarse starts with the hand camera alone,
//!    then descend and grasp physically. `Truth` only scores.
//! 4. Change the camera mount (the hand-eye transform) and do it again: no
//!    calibration, only the same automatic teaching.
//!
//! `cargo run --release --example fine_positioning [-- TRIALS]`
//! Writes the first and last hand-camera image of trial 0 under
//! `out/fine_positioning/`.

use anyhow::{Context, Result};
use eyeinhand::fuzzy::{BSplineBasis, FuzzyController, LeastSquaresConfig, TrainingSet};
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{Cell, Scenario, Testbed, Truth, parts::catalogue, random_camera_mount};
use rand::{Rng, SeedableRng};
use std::f64::consts::{FRAC_PI_2, PI};

/// Height of the fine-positioning plane above the grasp pose, metres (the
/// §6.1 setting: gripper perpendicular to the table, height known).
const APPROACH: f64 = 0.03;
/// Perturbations taught, per axis: ±6 mm in x and y, ±15° about z.
const TEACH_MM: [f64; 5] = [-6.0, -3.0, 0.0, 3.0, 6.0];
const TEACH_DEG: [f64; 5] = [-15.0, -7.5, 0.0, 7.5, 15.0];
/// A correction this small ends the loop (metres, radians).
const DONE_T: f64 = 0.0002;
const DONE_R: f64 = 0.2 * PI / 180.0;
const MAX_IMAGES: usize = 10;

fn main() -> Result<()> {
    let trials: usize = std::env::args().nth(1).map_or(Ok(20), |s| s.parse())?;
    let renderer = Renderer::new(RenderConfig::default())?;
    println!("renderer: {}", renderer.adapter());
    let slat = catalogue()[6].clone();
    println!("part: {}", slat.name);
    let mut renderer = Some(renderer);
    for (label, mount) in [
        ("nominal camera mount", None),
        (
            "changed camera mount (±10 mm, ±0.1 rad)",
            Some(random_camera_mount(5, 0.01, 0.1)),
        ),
    ] {
        let mut builder = Scenario::builder().parts(vec![slat.clone()]).seed(11);
        if let Some(m) = mount {
            builder = builder.camera_mount(m);
        }
        let testbed = Testbed::new(builder.build()?)?;
        let mut cell = Cell::new(testbed, renderer.take().context("renderer")?);
        println!("\n== {label} ==");
        let front_end = Preprocessor::default();
        let (controller, theta0) = teach(&mut cell, &front_end)?;
        let summary = run_trials(&mut cell, &front_end, &controller, theta0, trials)?;
        println!(
            "{}/{} within 0.5 mm and 0.5°, median {} images, {}/{} grasped",
            summary.positioned, trials, summary.median_images, summary.grasped, trials
        );
        renderer = Some(cell.into_parts().1);
    }
    Ok(())
}

/// The approach pose in the grasp frame, perturbed by (dx, dy, dθ) in the
/// tool frame.
fn approach(dx: f64, dy: f64, dtheta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, -APPROACH),
        UnitQuaternion::identity(),
    ) * motion(dx, dy, dtheta).to_isometry()
}

fn motion(dx: f64, dy: f64, dtheta: f64) -> ToolMotion {
    ToolMotion {
        translation: Vector3::new(dx, dy, 0.0),
        rotation: Vector3::new(0.0, 0.0, dtheta),
    }
}

/// The tool motion that undoes `m` (applied in the tool frame after it).
fn inverse(m: &ToolMotion) -> ToolMotion {
    let inv = m.to_isometry().inverse();
    ToolMotion {
        translation: inv.translation.vector,
        rotation: inv.rotation.scaled_axis(),
    }
}

/// Angle difference reduced to (−π/2, π/2]: a moment axis has no direction.
fn axis_difference(a: f64) -> f64 {
    let r = (a + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2;
    if r <= -FRAC_PI_2 { r + PI } else { r }
}

/// The controller's input from one hand-camera image: centroid (pixels)
/// and axis angle relative to the goal view's.
fn observe(cell: &mut Cell, front_end: &Preprocessor, theta0: f64) -> Result<[f64; 3]> {
    let image = cell.grab()?;
    let mask = front_end.silhouette(&image)?;
    let f = front_end
        .features(&mask)
        .context("the part is out of view")?;
    let axis = f.orientation.context("the part shows no axis")?;
    Ok([f.centroid.x, f.centroid.y, axis_difference(axis - theta0)])
}

fn teach(cell: &mut Cell, front_end: &Preprocessor) -> Result<(FuzzyController, f64)> {
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0))?;
    let goal_view = observe(cell, front_end, 0.0)?;
    let theta0 = goal_view[2];
    let mut set = TrainingSet::new(3, 3)?;
    for &dx in &TEACH_MM {
        for &dy in &TEACH_MM {
            for &dt in &TEACH_DEG {
                let out = motion(dx * 1e-3, dy * 1e-3, dt.to_radians());
                cell.move_tool(&out)?;
                let x = observe(cell, front_end, theta0)?;
                let back = inverse(&out);
                set.push(
                    &x,
                    &[back.translation.x, back.translation.y, back.rotation.z],
                )?;
                cell.move_tool(&back)?;
            }
        }
    }
    let bases = (0..3)
        .map(|i| {
            let (lo, hi) = set
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (x, _)| {
                    (lo.min(x[i]), hi.max(x[i]))
                });
            BSplineBasis::new(lo, hi, 5)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut controller = FuzzyController::new(bases, 3)?;
    let config = LeastSquaresConfig {
        ridge: 1e-6,
        ..LeastSquaresConfig::default()
    };
    controller.fit_least_squares(&set, &config)?;
    let rms = controller.rms_per_output(&set)?;
    println!(
        "taught from {} images: {} rules, training RMS {:.3} mm, {:.3} mm, {:.3}°",
        set.len(),
        controller.rule_count(),
        rms[0] * 1e3,
        rms[1] * 1e3,
        rms[2].to_degrees()
    );
    Ok((controller, theta0))
}

struct Summary {
    positioned: usize,
    grasped: usize,
    median_images: usize,
}

fn run_trials(
    cell: &mut Cell,
    front_end: &Preprocessor,
    controller: &FuzzyController,
    theta0: f64,
    trials: usize,
) -> Result<Summary> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let (mut positioned, mut grasped, mut images) = (0, 0, Vec::new());
    std::fs::create_dir_all("out/fine_positioning")?;
    for trial in 0..trials {
        cell.testbed_mut().reset()?;
        let start = approach(
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-12f64..12.0).to_radians(),
        );
        // The coarse positioning that precedes fine-positioning (§2).
        Truth::place_tool(cell.testbed_mut(), &start)?;
        if trial == 0 {
            cell.grab()?.save("out/fine_positioning/start.png")?;
        }
        let mut used = MAX_IMAGES;
        for n in 1..=MAX_IMAGES {
            let x = observe(cell, front_end, theta0)?;
            let c = controller.evaluate(&x)?;
            let step = motion(c[0], c[1], c[2]);
            if step.translation.norm() < DONE_T && step.rotation.z.abs() < DONE_R {
                used = n;
                break;
            }
            cell.move_tool(&step)?;
        }
        if trial == 0 {
            cell.grab()?.save("out/fine_positioning/end.png")?;
        }
        let e = Truth::error(cell.testbed());
        let planar = e.translation.xy().norm();
        let ok = planar <= 0.5e-3 && e.yaw.abs() <= 0.5f64.to_radians();
        cell.move_tool(&Dof::Tz.motion(APPROACH))?;
        let report = cell.testbed_mut().grasp();
        println!(
            "trial {trial:2}: {used:2} images, error {:.3} mm, {:.3}°, {}{}",
            planar * 1e3,
            e.yaw.to_degrees(),
            if ok { "positioned" } else { "NOT positioned" },
            if report.success {
                ", grasped"
            } else {
                ", grasp failed"
            },
        );
        positioned += usize::from(ok);
        grasped += usize::from(report.success);
        images.push(used);
    }
    images.sort_unstable();
    Ok(Summary {
        positioned,
        grasped,
        median_images: images.get(images.len() / 2).copied().unwrap_or(0),
    })
}
