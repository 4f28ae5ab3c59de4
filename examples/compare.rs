//! The learned, calibration-free servo side by side with the classical,
//! calibrated moment-based IBVS ([`eyeinhand::servo::ibvs`]) on the same
//! seeded starts (±5 mm in x and y, ±12° about the tool axis, 70 mm above
//! the grasp of the 3-hole slat):
//!
//! 1. **true calibration**: IBVS gets the intrinsics, hand-eye transform
//!    and plane depth the simulator knows (a perfect calibration);
//! 2. **stale calibration**: the camera mount changes (up to 10 mm and
//!    0.1 rad per axis); the learned servo re-teaches by itself, IBVS keeps
//!    its calibration (its goal view is retaken: one image at the goal);
//!    and, for reference, both without any re-teaching (the learned servo's
//!    old teaching, IBVS's old goal view);
//! 3. **wrong calibration**: the nominal mount, but a calibration off by a
//!    realistic amount — focal lengths 1 % long, hand-eye 2 mm and 1° off.
//!    The learned servo uses no calibration, so its row is case 1's.
//!
//! Success: within 0.5 mm and 0.5° of the grasp pose (`Truth` scores only).
//! The hand camera is the default one (70°, aimed for the 70 mm approach),
//! so the whole slat is in view: moments of a clipped silhouette are not
//! what IBVS's interaction matrices model.
//!
//! `cargo run --release --example compare [-- STARTS] [--record PATH]`
//! (default 20; with `--record`, start 0 of every row goes to an MCAP file
//! for Foxglove: images, silhouettes, states, motions, outcomes).
//! Writes `out/compare/table.md` and `out/compare/error.png` (error over
//! images for start 0).

#[path = "support/chart.rs"]
mod chart;
#[path = "support/record_arg.rs"]
mod record_arg;

use anyhow::{Context, Result};
use chart::save_chart;
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::record::Recorder;
use eyeinhand::servo::ibvs::{Calibration, IbvsConfig, IbvsServo};
use eyeinhand::servo::{Arm, HandCamera, Observer, Outcome, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{
    Cell, DEFAULT_APPROACH, Scenario, SimError, Testbed, Truth, parts::catalogue,
    random_camera_mount,
};
use plotters::prelude::*;
use rand::{Rng, SeedableRng};
use std::fmt::Write as _;

const APPROACH: f64 = DEFAULT_APPROACH;
/// The slat's thickness: its top face is the plane the camera sees.
const SLAT_THICKNESS: f64 = 0.004;

fn approach(dx: f64, dy: f64, dtheta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, -APPROACH),
        UnitQuaternion::identity(),
    ) * Isometry3::new(Vector3::new(dx, dy, 0.0), Vector3::new(0.0, 0.0, dtheta))
}

/// The cell, scored: every grab first records the true error (for the
/// plot only — the servos see the image).
struct Scored<'a> {
    cell: &'a mut Cell,
    errors: Vec<(f64, f64)>,
}

impl Arm for Scored<'_> {
    type Error = SimError;
    fn move_tool(&mut self, motion: &eyeinhand::servo::ToolMotion) -> Result<(), SimError> {
        self.cell.move_tool(motion)
    }
}

impl HandCamera for Scored<'_> {
    type Error = <Cell as HandCamera>::Error;
    fn grab(&mut self) -> Result<eyeinhand::image::RgbImage, Self::Error> {
        let e = Truth::error(self.cell.testbed());
        self.errors
            .push((e.translation.xy().norm() * 1e3, e.yaw.to_degrees()));
        self.cell.grab()
    }
}

/// What a perfect calibration would measure, with the tool at the goal.
fn true_calibration(testbed: &Testbed) -> Result<Calibration> {
    Truth::ibvs_calibration(testbed, SLAT_THICKNESS).context("target")
}

/// The calibration off by 1 % in focal length and 2 mm / 1° in the
/// hand-eye transform, in seeded directions.
fn wrong(c: &Calibration, seed: u64) -> Calibration {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut unit = || {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        v / v.norm()
    };
    let (t, r) = (unit() * 0.002, unit() * 1f64.to_radians());
    let mut w = *c;
    w.intrinsics.fx *= 1.01;
    w.intrinsics.fy *= 1.01;
    w.hand_eye = c.hand_eye * Isometry3::new(t, r);
    w
}

fn cell(mount: Option<Isometry3<f64>>, renderer: Renderer) -> Result<Cell> {
    let mut b = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(11);
    if let Some(m) = mount {
        b = b.camera_mount(m);
    }
    Ok(Cell::new(Testbed::new(b.build()?)?, renderer))
}

#[derive(Default)]
struct Row {
    ok: usize,
    /// `Converged` while outside 0.5 mm / 0.5°.
    false_successes: usize,
    mount_changed: usize,
    images: Vec<usize>,
    xy: Vec<f64>,
    yaw: Vec<f64>,
    outcomes: Vec<String>,
    trace: Vec<(f64, f64)>,
}

/// Runs every start; start 0 goes to the recorder, when there is one, as
/// the stage `label`.
fn run_all(
    cell: &mut Cell,
    starts: &[Isometry3<f64>],
    recorder: &mut Option<Recorder>,
    label: &str,
    servo: &mut impl Servo,
) -> Result<Row> {
    let mut row = Row::default();
    for (i, start) in starts.iter().enumerate() {
        Truth::place_tool(cell.testbed_mut(), start)?;
        let mut scored = Scored {
            cell,
            errors: Vec::new(),
        };
        let result = match recorder.as_mut() {
            Some(r) if i == 0 => {
                let result = servo.run_observed(&mut scored, r);
                if let Ok(report) = &result {
                    r.stage(label, report);
                }
                result
            }
            _ => servo.run(&mut scored),
        };
        let trace = std::mem::take(&mut scored.errors);
        let e = Truth::error(cell.testbed());
        let (xy, yaw) = (e.translation.xy().norm() * 1e3, e.yaw.to_degrees().abs());
        let within = xy <= 0.5 && yaw <= 0.5;
        match result {
            Ok(report) => {
                row.false_successes += usize::from(report.converged() && !within);
                row.mount_changed += usize::from(report.outcome == Outcome::MountChanged);
                row.images.push(report.images);
                row.outcomes.push(report.outcome.to_string());
            }
            Err(err) => {
                row.images.push(trace.len());
                row.outcomes.push(format!("error: {err}"));
            }
        }
        row.ok += usize::from(within);
        row.xy.push(xy);
        row.yaw.push(yaw);
        if i == 0 {
            row.trace = trace;
            row.trace.push((xy, e.yaw.to_degrees()));
        }
    }
    Ok(row)
}

fn median<T: Copy + PartialOrd>(v: &[T]) -> T {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    s[s.len() / 2]
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut rec = record_arg::recorder(&mut args)?;
    let n: usize = args.first().map_or(Ok(20), |s| s.parse())?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let starts: Vec<_> = (0..n)
        .map(|_| {
            approach(
                rng.random_range(-5e-3..5e-3),
                rng.random_range(-5e-3..5e-3),
                rng.random_range(-12f64..12.0).to_radians(),
            )
        })
        .collect();
    let goal = approach(0.0, 0.0, 0.0);
    let front = Preprocessor::default;
    let mut rows: Vec<(&str, &str, Row)> = Vec::new();

    // 1. Nominal mount, true calibration.
    let mut c = cell(None, Renderer::new(RenderConfig::default())?)?;
    println!("renderer: {}", c.renderer().adapter());
    Truth::place_tool(c.testbed_mut(), &goal)?;
    let calibration = true_calibration(c.testbed())?;
    let mut learned = SupervisedServo::teach(&mut c, front(), &SupervisedConfig::default())?;
    Truth::place_tool(c.testbed_mut(), &goal)?;
    let mut ibvs = IbvsServo::teach(&mut c, front(), calibration, IbvsConfig::default())?;
    let row = run_all(
        &mut c,
        &starts,
        &mut rec,
        "true calibration: learned",
        &mut learned,
    )?;
    rows.push(("true calibration", "learned (supervised)", row));
    let row = run_all(
        &mut c,
        &starts,
        &mut rec,
        "true calibration: IBVS",
        &mut ibvs,
    )?;
    rows.push(("true calibration", "IBVS", row));

    // 3. Nominal mount, wrong calibration (same cell and goal view).
    Truth::place_tool(c.testbed_mut(), &goal)?;
    let off = wrong(&calibration, 3);
    let mut ibvs_wrong = IbvsServo::teach(&mut c, front(), off, IbvsConfig::default())?;
    let row_wrong = run_all(
        &mut c,
        &starts,
        &mut rec,
        "wrong calibration: IBVS",
        &mut ibvs_wrong,
    )?;

    // 2. Changed mount: the learned servo re-teaches; IBVS keeps its
    // calibration and retakes only its goal view.
    let (_, renderer) = c.into_parts();
    let mut c = cell(Some(random_camera_mount(5, 0.01, 0.1)), renderer)?;
    Truth::place_tool(c.testbed_mut(), &goal)?;
    let mut retaught = SupervisedServo::teach(&mut c, front(), &SupervisedConfig::default())?;
    Truth::place_tool(c.testbed_mut(), &goal)?;
    let ibvs_stale = IbvsServo::teach(&mut c, front(), calibration, IbvsConfig::default());
    let row = run_all(
        &mut c,
        &starts,
        &mut rec,
        "mount changed: learned, re-taught",
        &mut retaught,
    )?;
    rows.push(("stale (mount changed)", "learned, re-taught", row));
    match ibvs_stale {
        Ok(mut servo) => {
            let row = run_all(
                &mut c,
                &starts,
                &mut rec,
                "mount changed: IBVS, old calibration",
                &mut servo,
            )?;
            rows.push(("stale (mount changed)", "IBVS, old calibration", row));
        }
        Err(e) => println!("IBVS with the stale calibration could not start: {e}"),
    }
    // Neither re-taught nor re-shown the goal: what the old teaching and
    // the old goal view do on the changed mount.
    let row = run_all(
        &mut c,
        &starts,
        &mut rec,
        "mount changed: learned, not re-taught",
        &mut learned,
    )?;
    rows.push(("stale (mount changed)", "learned, not re-taught", row));
    let row = run_all(
        &mut c,
        &starts,
        &mut rec,
        "mount changed: IBVS, old calibration and goal view",
        &mut ibvs,
    )?;
    rows.push((
        "stale (mount changed)",
        "IBVS, old calibration and goal view",
        row,
    ));
    rows.push((
        "wrong (1 % f, 2 mm / 1° hand-eye)",
        "learned (needs none: row 1)",
        Row::default(),
    ));
    rows.push(("wrong (1 % f, 2 mm / 1° hand-eye)", "IBVS", row_wrong));

    // The table.
    let mut md = String::new();
    writeln!(
        md,
        "| calibration | servo | success (≤ 0.5 mm, ≤ 0.5°) | false successes | `MountChanged` | median / max images | median / max final error |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    for (cond, servo, r) in &rows {
        if r.images.is_empty() {
            writeln!(
                md,
                "| {cond} | {servo} | as with the true calibration | | | | |"
            )?;
            continue;
        }
        writeln!(
            md,
            "| {cond} | {servo} | {}/{} | {} | {} | {} / {} | {:.3} mm, {:.3}° / {:.3} mm, {:.3}° |",
            r.ok,
            r.images.len(),
            r.false_successes,
            r.mount_changed,
            median(&r.images),
            r.images.iter().max().copied().unwrap_or(0),
            median(&r.xy),
            median(&r.yaw),
            max(&r.xy),
            max(&r.yaw),
        )?;
    }
    println!("\n{md}");
    for (cond, servo, r) in &rows {
        let mut outcomes = r.outcomes.clone();
        outcomes.sort();
        outcomes.dedup_by(|a, b| a == b);
        if !outcomes.is_empty() {
            println!("{cond} / {servo}: outcomes {outcomes:?}");
        }
    }
    std::fs::create_dir_all("out/compare")?;
    std::fs::write("out/compare/table.md", &md)?;

    // The plot: translation error over images for start 0.
    save_chart("out/compare/error.png", (800, 500), |root| {
        root.fill(&WHITE)?;
        let longest = rows.iter().map(|r| r.2.trace.len()).max().unwrap_or(1);
        let top = rows
            .iter()
            .flat_map(|r| r.2.trace.iter().map(|e| e.0))
            .fold(1.0, f64::max);
        let mut chart = ChartBuilder::on(root)
            .caption(
                "start 0: translation error to the grasp over images",
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..(longest as f64), (0.01f64..top * 1.2).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("image")
            .y_desc("error, mm (log)")
            .draw()?;
        let colours = [
            BLUE,
            RED,
            GREEN,
            MAGENTA,
            CYAN,
            BLACK,
            RGBColor(255, 140, 0),
            RGBColor(128, 128, 128),
        ];
        for (i, (cond, servo, r)) in rows.iter().filter(|r| !r.2.trace.is_empty()).enumerate() {
            let colour = colours[i % colours.len()];
            let points: Vec<(f64, f64)> = r
                .trace
                .iter()
                .enumerate()
                .map(|(k, e)| (k as f64, e.0.max(0.011)))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(format!("{servo}, {cond}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()?;
        Ok(())
    })?;
    println!("wrote out/compare/table.md and out/compare/error.png");
    record_arg::finish(rec)?;
    Ok(())
}
