//! Every part in the loop (paper §4.2, §5, §7.2): for each catalogue part
//! and three user-defined parts, teach the supervised x/y/θ/height servo at
//! the approach pose, fine-position from seeded coarse starts (±5 mm in x
//! and y, ±12° in θ, ±15 mm in height) with the hand camera alone, descend
//! and grasp. `Truth` only places the goal once and scores.
//!
//! `cargo run --release --example catalogue [-- TRIALS [PART ...]] [--appearance] [--tables[=NAME,...]] [--thresholded] [--threads N] [--record PATH]`
//! (default 20 trials, every part; a part is a catalogue index or `l` / `cross` /
//! `disc` for the user parts; `--thresholded` teaches with `Outline::Thresholded`
//! instead of the default outline). The
//! trials of a part run on `N` threads (`sim::run_batch`, default: the
//! cores), each on a fresh testbed, so the table is the same for any `N`.
//! Writes `out/catalogue/table.md` and
//! `out/catalogue/goal_views.png` (each goal view beside its silhouette).
//! With `--appearance`, each part is taught on the nominal cell and its
//! trials run under each appearance of `support/appearances.rs` instead
//! (the light's intensity, colour and angle, noise, defocus, soiling and a
//! combination), into `out/catalogue/appearance.md`: per part and
//! appearance, the runs within tolerance, the false successes (reported
//! converged, outside tolerance) and the grasps.
//! With `--record PATH`, the first trial of every part is run once more,
//! on the teaching cell, into an MCAP file for Foxglove (images,
//! silhouettes, states, motions, transforms, truth).
//! With `--tables`, every part on ten tables instead (three colours,
//! three procedural and three photographed textures, and the green of a
//! catalogue part; the front end learns each at teaching; `--tables=NAME,...`
//! runs those named), into
//! `out/catalogue/tables.md`: a part the front end cannot tell from a
//! table, or whose reading the table misleads, is refused at teaching, with
//! its typed error.

#[path = "support/appearances.rs"]
mod appearances;
#[path = "support/coarse_start.rs"]
mod coarse_start;
#[path = "support/record_arg.rs"]
mod record_arg;
#[path = "support/table_looks.rs"]
mod table_looks;
#[path = "support/tables.rs"]
mod tables;
#[path = "support/threads_arg.rs"]
mod threads_arg;
#[path = "support/user_parts.rs"]
mod user_parts;

use anyhow::Result;
use appearances::{Appearance, appearances};
use coarse_start::{approach, coarse_start};
use eyeinhand::image::{Rgb, RgbImage};
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::record::Recorded;
use eyeinhand::servo::Observer;
use eyeinhand::servo::{
    Guard, GuardKind, Outline, ServoError, SupervisedConfig, SupervisedServo, TeachEvent,
    ToolMotion,
};
use eyeinhand::sim::parts::{Geometry, PartSpec, Shape, catalogue};
use eyeinhand::sim::{DEFAULT_APPROACH, Lighting, mesh, run_batch};
use indicatif::{ProgressBar, ProgressStyle};
use std::f64::consts::PI;
use std::fmt::Write as _;
use user_parts::{l_bracket, notched_disc};

/// The grasp rotation of a flat part: tool z down.
fn down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
}

/// A cross: four 10 mm wide arms, 36 mm across, a Ø 6 mm hole; 4-fold
/// symmetric and non-convex, grasped at its centre across the ends of one
/// arm pair.
fn cross() -> Result<PartSpec> {
    let (a, b) = (0.018, 0.005);
    let outline = vec![
        [b, -b],
        [a, -b],
        [a, b],
        [b, b],
        [b, a],
        [-b, a],
        [-b, b],
        [-a, b],
        [-a, -b],
        [-b, -b],
        [-b, -a],
        [b, -a],
    ];
    let geometry = Geometry::single(
        Isometry3::translation(0.0, 0.0, 0.003),
        Shape::Extrusion {
            outline,
            holes: vec![mesh::circle([0.0, 0.0], 0.003, 16)],
            half_height: 0.003,
        },
    );
    let grasp = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.003), down());
    Ok(PartSpec::new("cross-blue", geometry, [0.1, 0.2, 0.7], grasp, 2.0 * a)?.with_symmetry(4)?)
}

/// What one trial did, and what it has to say.
struct Trial {
    images: usize,
    /// The servo reported it converged (a false success where not `positioned`).
    converged: bool,
    /// The servo refused to trust its convergence (a good run refused where
    /// `positioned`).
    untrusted: bool,
    mm: f64,
    deg: f64,
    positioned: bool,
    grasped: bool,
    log: Vec<String>,
}

/// What the servo's parallax check reads at the tool's pose (where a run
/// it refused ended): its probes made again, the tool back after.
fn check_readings(servo: &SupervisedServo, cell: &mut Cell) -> Result<String> {
    let Some(check) = servo.guards().iter().find_map(|g| match g {
        GuardKind::Parallax(p) => Some(p),
        _ => None,
    }) else {
        return Ok(String::new());
    };
    let mut seen = Vec::new();
    for motion in check.probes() {
        cell.move_tool(&motion)?;
        let image = cell.grab()?;
        let (silhouette, _) = servo.encoder().observe(&image)?;
        seen.push((image, silhouette));
        cell.move_tool(&ToolMotion::from_isometry(&motion.to_isometry().inverse()))?;
    }
    let [plus, minus] = seen.as_slice() else {
        return Ok(String::new());
    };
    let (plus, minus) = ((&plus.0, &plus.1), (&minus.0, &minus.1));
    let height = check.height_offset(plus, minus)?;
    let turn = check.yaw_offset(plus, minus)?;
    Ok(format!(
        "; the check reads {} mm, {}",
        height.map_or("no part".into(), |h| format!("{:+.2}", h * 1e3)),
        turn.map_or("no turn".into(), |t| format!("{:+.2}°", t.to_degrees()))
    ))
}

/// Fine-positions from where the tool is, then descends by the approach
/// height, as taught, and grasps.
fn run_trial(
    servo: &SupervisedServo,
    cell: &mut Cell,
    max_images: usize,
    name: &str,
    trial: usize,
) -> Result<Trial> {
    let mut log = Vec::new();
    let report = match servo.run(cell) {
        Ok(r) => r,
        Err(e) => {
            // A refused motion (e.g. into the table) fails the trial.
            log.push(format!("{name}: trial {trial}: {e}"));
            let (mm, deg, positioned, grasped) = (0.0, 0.0, false, false);
            return Ok(Trial {
                images: max_images,
                converged: false,
                untrusted: false,
                mm,
                deg,
                positioned,
                grasped,
                log,
            });
        }
    };
    let e = Truth::error(cell.testbed());
    let (xy, z) = (
        e.translation.xy().norm() * 1e3,
        (e.translation.z + DEFAULT_APPROACH) * 1e3,
    );
    let mm = xy.max(z.abs());
    let deg = e.yaw.abs().to_degrees();
    let positioned = mm <= 0.5 && deg <= 0.5;
    if !report.converged() || !positioned {
        let why = if report.outcome == Outcome::Untrusted {
            check_readings(servo, cell)?
        } else {
            String::new()
        };
        log.push(format!(
            "{name}: trial {trial}: {} after {} images ({xy:.2} mm in x/y, {z:+.2} mm in height, {deg:.2}°){why}",
            report.outcome, report.images
        ));
    }
    let mut grasped = false;
    match cell.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)) {
        Ok(_) => {
            let g = cell.testbed_mut().grasp();
            grasped = g.success;
            if !g.success {
                log.push(format!(
                    "{name}: trial {trial}: grasp {:?}, rise {:.2} mm, slip {:.2} mm ({mm:.2} mm, {deg:.2}°)",
                    g.failure,
                    g.rise * 1e3,
                    g.slip * 1e3
                ));
            }
        }
        Err(e) => log.push(format!("{name}: trial {trial}: descent: {e}")),
    }
    Ok(Trial {
        images: report.images,
        converged: report.converged(),
        untrusted: report.outcome == Outcome::Untrusted,
        mm,
        deg,
        positioned,
        grasped,
        log,
    })
}

struct Row {
    name: String,
    coding: String,
    teaching: usize,
    positioned: usize,
    false_successes: usize,
    grasped: usize,
    trials: usize,
    median_images: usize,
    max_images: usize,
    worst_mm: f64,
    worst_deg: f64,
}

/// Teaching progress in the bar's message.
struct Teaching<'a> {
    bar: &'a ProgressBar,
    name: &'a str,
}

impl Observer for Teaching<'_> {
    fn teaching(&mut self, e: &TeachEvent) {
        self.bar.set_message(format!(
            "{}: teaching, image {}/{}",
            self.name, e.image, e.planned
        ));
    }
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut recorder = record_arg::recorder(&mut args)?;
    let mut flag = |name: &str| {
        let i = args.iter().position(|a| a == name);
        i.map(|i| args.remove(i)).is_some()
    };
    let outline = if flag("--thresholded") {
        Outline::Thresholded
    } else {
        Outline::default()
    };
    let appearance = flag("--appearance");
    let threads = threads_arg::threads(&mut args)?;
    // `--tables` or `--tables=NAME,NAME`: all seven tables or those named.
    let on_tables = args
        .iter()
        .position(|a| a == "--tables" || a.starts_with("--tables="))
        .map(|i| args.remove(i));
    let mut args = args.into_iter();
    let trials: usize = args.next().map_or(Ok(20), |s| s.parse())?;
    let mut parts: Vec<PartSpec> = catalogue();
    parts.push(l_bracket()?);
    parts.push(cross()?);
    parts.push(notched_disc()?);
    let chosen: Vec<String> = args.collect();
    let picked: Vec<PartSpec> = if chosen.is_empty() {
        parts
    } else {
        chosen
            .iter()
            .map(|c| match c.as_str() {
                "l" => Ok(parts[20].clone()),
                "cross" => Ok(parts[21].clone()),
                "disc" => Ok(parts[22].clone()),
                i => Ok(parts[i.parse::<usize>()?].clone()),
            })
            .collect::<Result<_>>()?
    };
    std::fs::create_dir_all("out/catalogue")?;
    if on_tables.is_some() {
        let only: Vec<String> = on_tables
            .iter()
            .filter_map(|a| a.strip_prefix("--tables="))
            .flat_map(|names| names.split(','))
            .map(str::to_string)
            .collect();
        return tables::run(&picked, trials, threads, outline, &only);
    }
    // The nominal cell, then (with `--appearance`) each appearance.
    let mut conditions = vec![Appearance {
        name: "nominal",
        lighting: Lighting::default(),
        render: RenderConfig::default(),
    }];
    if appearance {
        conditions.extend(appearances());
    }
    let mut appearance_rows = Vec::new();
    let mut nominal_results = Vec::new();
    let bar = ProgressBar::new((picked.len() * (trials * conditions.len() + 1)) as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} {msg} [{elapsed_precise}]",
    )?);
    let mut renderer = Some(Renderer::new(RenderConfig::default())?);
    let mut rows = Vec::new();
    let mut views = Vec::new();
    for (k, part) in picked.iter().enumerate() {
        bar.set_message(format!("{}: teaching", part.name));
        let scenario = Scenario::builder()
            .parts(vec![part.clone()])
            .seed(100 + k as u64)
            .build()?;
        let mut cell = Cell::new(
            Testbed::new(scenario.clone())?,
            renderer.take().expect("renderer"),
        );
        Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
        let goal_image = cell.grab()?;
        let mut config = SupervisedConfig::default();
        config.encoder.outline = outline;
        let mut teaching = Teaching {
            bar: &bar,
            name: &part.name,
        };
        let servo = match SupervisedServo::teach_observed(
            &mut cell,
            Preprocessor::default(),
            &config,
            &mut teaching,
        ) {
            Ok(s) => s,
            // A typed refusal at teaching (e.g. an orientation reading the
            // taught turns do not move as they should): the part has no
            // row, and its runs are skipped.
            Err(e @ ServoError::Unrepeatable { .. }) => {
                bar.suspend(|| eprintln!("{}: refused at teaching: {e}", part.name));
                bar.inc((trials * conditions.len() + 1) as u64);
                renderer = Some(cell.into_parts().1);
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        views.push((
            goal_image.clone(),
            Preprocessor::default().silhouette(&goal_image)?,
        ));
        bar.inc(1);
        bar.set_message(part.name.clone());
        // Every trial on a fresh testbed, spread over the worker threads:
        // the same results for any thread count; under each condition the
        // same starts, the part where it was taught.
        let mut by_condition = Vec::new();
        for c in &conditions {
            let seen = Scenario::builder()
                .parts(vec![part.clone()])
                .lighting(c.lighting)
                .seed(100 + k as u64)
                .build()?;
            let results = run_batch(
                trials,
                threads,
                &c.render,
                |_| Testbed::new(seen.clone()),
                |trial, cell| -> Result<Trial> {
                    Truth::place_tool(cell.testbed_mut(), &coarse_start(2024 + k as u64, trial))?;
                    let name = format!("{} ({})", part.name, c.name);
                    let result = run_trial(&servo, cell, config.limits.max_images, &name, trial);
                    bar.inc(1);
                    result
                },
            )?;
            for t in &results {
                for line in &t.log {
                    bar.suspend(|| eprintln!("{line}"));
                }
            }
            by_condition.push(Tally::of(&results));
            if by_condition.len() == 1 {
                nominal_results = results;
            }
        }
        appearance_rows.push((part.name.clone(), by_condition));
        let results = std::mem::take(&mut nominal_results);
        if let Some(r) = recorder.as_mut() {
            // The first trial once more, recorded, on the teaching cell.
            cell.testbed_mut().reset()?;
            Truth::place_tool(cell.testbed_mut(), &coarse_start(2024 + k as u64, 0))?;
            r.robot_description(cell.testbed())?;
            let mut seen = Recorded::new(&mut cell, r, Preprocessor::default())
                .after_grab(|cell: &Cell, r| r.testbed(cell.testbed()));
            if let Ok(report) = servo.run(&mut seen) {
                seen.recorder()
                    .stage(&format!("{}: trial 0", part.name), &report);
            }
        }
        let false_successes = Tally::of(&results).false_successes;
        let (mut positioned, mut grasped, mut worst_mm, mut worst_deg) = (0, 0, 0.0f64, 0.0f64);
        let mut images = Vec::new();
        for t in &results {
            positioned += usize::from(t.positioned);
            grasped += usize::from(t.grasped);
            worst_mm = worst_mm.max(t.mm);
            worst_deg = worst_deg.max(t.deg);
            images.push(t.images);
        }
        images.sort_unstable();
        rows.push(Row {
            name: part.name.clone(),
            coding: servo.encoder().source().to_string(),
            teaching: servo.teaching_images(),
            positioned,
            false_successes,
            grasped,
            trials,
            median_images: images.get(trials / 2).copied().unwrap_or(0),
            max_images: images.last().copied().unwrap_or(0),
            worst_mm,
            worst_deg,
        });
        renderer = Some(cell.into_parts().1);
    }
    bar.finish_and_clear();

    let mut table = String::from(
        "| part | orientation coding | teaching images | within 0.5 mm / 0.5° | false successes | median images | max images | worst error | grasped |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &rows {
        writeln!(
            table,
            "| {} | {} | {} | {}/{} | {} | {} | {} | {:.2} mm, {:.2}° | {}/{} |",
            r.name,
            r.coding,
            r.teaching,
            r.positioned,
            r.trials,
            r.false_successes,
            r.median_images,
            r.max_images,
            r.worst_mm,
            r.worst_deg,
            r.grasped,
            r.trials
        )?;
    }
    print!("{table}");
    std::fs::write("out/catalogue/table.md", &table)?;
    if appearance {
        let table = appearance_table(&conditions, &appearance_rows, trials)?;
        print!("\n{table}");
        std::fs::write("out/catalogue/appearance.md", &table)?;
    }
    montage(&views)?.save("out/catalogue/goal_views.png")?;
    record_arg::finish(recorder)?;
    Ok(())
}

/// What the runs of one part under one condition gave.
#[derive(Clone, Copy, Default)]
struct Tally {
    positioned: usize,
    false_successes: usize,
    /// `Untrusted` although within tolerance.
    refused_good: usize,
    grasped: usize,
    worst_mm: f64,
    worst_deg: f64,
}

impl Tally {
    fn of(trials: &[Trial]) -> Self {
        trials.iter().fold(Tally::default(), |t, r| Tally {
            positioned: t.positioned + usize::from(r.positioned),
            false_successes: t.false_successes + usize::from(r.converged && !r.positioned),
            refused_good: t.refused_good + usize::from(r.untrusted && r.positioned),
            grasped: t.grasped + usize::from(r.grasped),
            worst_mm: t.worst_mm.max(r.mm),
            worst_deg: t.worst_deg.max(r.deg),
        })
    }

    fn add(self, o: Tally) -> Tally {
        Tally {
            positioned: self.positioned + o.positioned,
            false_successes: self.false_successes + o.false_successes,
            refused_good: self.refused_good + o.refused_good,
            grasped: self.grasped + o.grasped,
            worst_mm: self.worst_mm.max(o.worst_mm),
            worst_deg: self.worst_deg.max(o.worst_deg),
        }
    }
}

/// Parts down, conditions across; each cell "within · false successes ·
/// good runs refused · grasped" of `trials` starts, then the totals and worst errors per
/// condition.
fn appearance_table(
    conditions: &[Appearance],
    rows: &[(String, Vec<Tally>)],
    trials: usize,
) -> Result<String> {
    let mut t = String::new();
    writeln!(
        t,
        "Each cell: within 0.5 mm / 0.5° · false successes · good runs refused (`Untrusted` within) · grasped, of {trials} starts.\n"
    )?;
    write!(t, "| part |")?;
    for c in conditions {
        write!(t, " {} |", c.name)?;
    }
    writeln!(t, "\n|---|{}", "---|".repeat(conditions.len()))?;
    let mut totals = vec![Tally::default(); conditions.len()];
    for (name, tallies) in rows {
        write!(t, "| {name} |")?;
        for (i, c) in tallies.iter().enumerate() {
            let mark = if c.false_successes > 0 { "**" } else { "" };
            write!(
                t,
                " {} · {mark}{}{mark} · {} · {} |",
                c.positioned, c.false_successes, c.refused_good, c.grasped
            )?;
            totals[i] = totals[i].add(*c);
        }
        writeln!(t)?;
    }
    let all = rows.len() * trials;
    write!(t, "| **all ({all})** |")?;
    for c in &totals {
        write!(
            t,
            " {} · {} · {} · {} |",
            c.positioned, c.false_successes, c.refused_good, c.grasped
        )?;
    }
    write!(t, "\n| worst error |")?;
    for c in &totals {
        write!(t, " {:.2} mm, {:.2}° |", c.worst_mm, c.worst_deg)?;
    }
    writeln!(t)?;
    Ok(t)
}

/// Goal views at half size, each beside its silhouette, four pairs a row.
fn montage(views: &[(RgbImage, Mask)]) -> Result<RgbImage> {
    let (w, h) = (160u32, 120u32);
    let cols = 4u32;
    let rows = (views.len() as u32).div_ceil(cols).max(1);
    let mut out = RgbImage::from_pixel(cols * 2 * w, rows * h, Rgb([255, 255, 255]));
    for (i, (image, mask)) in views.iter().enumerate() {
        let (cx, cy) = ((i as u32 % cols) * 2 * w, (i as u32 / cols) * h);
        for y in 0..h {
            for x in 0..w {
                let (sx, sy) = (x * image.width() / w, y * image.height() / h);
                out.put_pixel(cx + x, cy + y, *image.get_pixel(sx, sy));
                let on = mask.get(sx.min(mask.width() - 1), sy.min(mask.height() - 1));
                let v = if on { 255 } else { 0 };
                out.put_pixel(cx + w + x, cy + y, Rgb([v, v, v]));
            }
        }
    }
    Ok(out)
}
