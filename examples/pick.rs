//! The complete task of the paper's §8 (Fig. 15–17) on seeded cluttered
//! tables: recognise, move coarsely, fine-position, grasp.
//!
//! 1. Teach once: the recogniser from six top views of every catalogue
//!    part alone; for the pickable parts (slats, cubes, nuts) the
//!    fine-positioning skill at the goal, where the operator jogged the arm
//!    from the survey pose (through `Truth`, as a person would) — each jog
//!    is also one sample of the coarse map overview pixel → arm motion;
//!    a skill whose orientation code does not repeat as the part does
//!    (`Clearance::fits`) is taught again with the part elsewhere.
//! 2. Tables: 6–10 catalogue parts, a pair touching side by side, on every
//!    other table a 3-hole slat lying across a 7-hole slat (Fig. 15), the
//!    rest at random — distractors of the same colour included.
//! 3. On each table: recognition scored against the truth (a confusion
//!    table, apart and touching counted separately), then the requested
//!    parts picked one after another — the top slat of a stack, one of the
//!    touching pair, one more — and put away. `Truth` only scores.
//!
//! `cargo run --release --example pick [-- TABLES] [--record PATH] [--table NAME]`
//! (default 10; `--table` puts teaching and every table on one of
//! `support/table_looks.rs`'s tables, e.g. `beige` or `wood`, where the
//! front end learns it; with `--record`, the first table's overview and picks go to an MCAP
//! file for Foxglove, with the arm's and the parts' transforms at every
//! hand image). Writes
//! `out/pick/overview.png` (the first table, detections drawn: a cross at
//! each centre, a line along each axis, white for named parts, magenta for
//! ambiguous, black for unknown) and the hand-camera sequence of its first
//! pick with the selected silhouette beside each image (as Fig. 16) as
//! `out/pick/hand_NN.png`.

#[path = "support/record_arg.rs"]
mod record_arg;
#[path = "support/table_looks.rs"]
mod table_looks;

use anyhow::{Context, Result};
use eyeinhand::image::{Rgb, RgbImage};
use eyeinhand::nalgebra::{Isometry3, Point3};
use eyeinhand::pick::{Clearance, CoarseMap, PickOutcome, Picker, Workcell, teach_at_goal};
use eyeinhand::prelude::*;
use eyeinhand::recognize::{Detection, Label, Recogniser, RecogniserConfig};
use eyeinhand::record::Recorded;
use eyeinhand::servo::{Cycle, Observer, SupervisedConfig};
use eyeinhand::sim::parts::{PartSpec, catalogue};
use eyeinhand::sim::render::project;
use eyeinhand::sim::scene::FingerModel;
use eyeinhand::sim::{DEFAULT_APPROACH, Placement};
use indicatif::{ProgressBar, ProgressStyle};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;

/// From the goal to the grasp pose: the full approach. A positioning that
/// ended low would put a finger into the table, which the arm refuses, and
/// the pick then descends less (`pick::DESCEND_BACKOFF`); descending 1 mm
/// less on every pick instead left slats grasped up to 2.4 mm above their
/// grasp height, where 4 of 43 were not lifted (20 tables).
const DESCEND: f64 = DEFAULT_APPROACH;

/// Top views taught per part, each alone at a seeded place.
const VIEWS: u64 = 6;

/// Places a skill is taught at, at most, until its orientation code
/// repeats as the part does (`Clearance::fits`).
const TEACHING_PLACES: u64 = 3;

fn approach() -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH)
}

/// The table of `--table` (the grey one without it), for every scenario.
static TABLE: std::sync::OnceLock<eyeinhand::sim::TableLook> = std::sync::OnceLock::new();

fn table_look() -> eyeinhand::sim::TableLook {
    TABLE.get().cloned().unwrap_or_default()
}

fn alone(part: &PartSpec, seed: u64) -> Result<Scenario> {
    Ok(Scenario::builder()
        .table(table_look())
        .parts(vec![part.clone()])
        .seed(seed)
        .build()?)
}

/// What the operator tells a skill about its grasp: the fingers' boxes
/// (the gripper's own), the part's symmetry, and for a slat the slide
/// along it that keeps both fingers on its straight sides, at most 30 mm:
/// grasps as far out as the sides allow lifted 5- and 7-hole slats 8 of 8
/// times, but the footprints, mapped into the image by the Jacobian's
/// linear part, are not to be trusted that far out (on table 18 a 44 mm
/// slide judged clear came down on a neighbour).
fn clearance(p: &PartSpec, fingers: &[FingerModel; 2]) -> Result<Clearance> {
    let h = fingers[0].half_extents;
    let slide = if p.name.starts_with("slat") {
        let (lo, hi) = p.geometry.mesh()?.bounds().context("mesh")?;
        let straight = f64::from(hi[0] - lo[0]) / 2.0 - p.grasp_width / 2.0;
        (straight - h[0]).clamp(0.0, 0.03)
    } else {
        0.0
    };
    Ok(Clearance {
        finger: [2.0 * h[0], 2.0 * h[1]],
        slide,
        symmetry: p.symmetry,
    })
}

/// Whether a part is picked in this run: slats, cubes and nuts (bolts are
/// distractors: their moment axis cannot tell head from tip).
fn pickable(p: &PartSpec) -> bool {
    !p.name.starts_with("bolt")
}

/// Saves the hand-camera image and the selected silhouette side by side.
struct Sequence {
    frames: Vec<RgbImage>,
}

impl Observer for Sequence {
    fn cycle(&mut self, cycle: &Cycle<'_>) {
        let (w, h) = (cycle.image.width(), cycle.image.height());
        let mut out = RgbImage::new(2 * w, h);
        for (x, y, p) in cycle.image.enumerate_pixels() {
            out.put_pixel(x, y, *p);
            let v = if cycle.silhouette.get(x, y) { 255 } else { 0 };
            out.put_pixel(w + x, y, Rgb([v, v, v]));
        }
        self.frames.push(out);
    }
}

/// The overview with the detections drawn.
fn draw(image: &RgbImage, detections: &[Detection]) -> RgbImage {
    let mut out = image.clone();
    let mut dot = |x: f64, y: f64, c: Rgb<u8>| {
        let (x, y) = (x.round() as i64, y.round() as i64);
        if x >= 0 && y >= 0 && (x as u32) < out.width() && (y as u32) < out.height() {
            out.put_pixel(x as u32, y as u32, c);
        }
    };
    for d in detections {
        let c = match d.label {
            Label::Part(_) => Rgb([255, 255, 255]),
            Label::Ambiguous(_) => Rgb([255, 0, 255]),
            Label::Unknown => Rgb([0, 0, 0]),
        };
        for k in -4..=4 {
            dot(d.centre.x + f64::from(k), d.centre.y, c);
            dot(d.centre.x, d.centre.y + f64::from(k), c);
        }
        if let Some(a) = d.orientation {
            let half = d.shape.length / 2.0;
            for k in 0..=(2.0 * half) as i32 {
                let t = f64::from(k) - half;
                dot(d.centre.x + t * a.cos(), d.centre.y + t * a.sin(), c);
            }
        }
    }
    out
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut recorder = record_arg::recorder(&mut args)?;
    if let Some(i) = args.iter().position(|a| a == "--table") {
        let name = args.get(i + 1).context("--table needs a name")?.clone();
        args.drain(i..i + 2);
        let (_, look) = table_looks::tables()?
            .into_iter()
            .find(|(n, _)| *n == name)
            .with_context(|| format!("no table {name:?}"))?;
        TABLE.set(look).ok();
    }
    let tables: u64 = args.first().map_or(Ok(10), |s| s.parse())?;
    std::fs::create_dir_all("out/pick")?;
    let parts = catalogue();
    let mut renderer = Some(Renderer::new(RenderConfig::default())?);
    let take = |r: &mut Option<Renderer>| r.take().context("renderer");

    // 1. Teach once.
    let teaching = parts.len() * VIEWS as usize + parts.iter().filter(|p| pickable(p)).count();
    let bar = ProgressBar::new(teaching as u64);
    bar.set_style(ProgressStyle::with_template(
        "teach {bar:40} {pos}/{len} {msg} [{elapsed_precise}]",
    )?);
    let mut recogniser = Recogniser::new(RecogniserConfig::default())?;
    for p in &parts {
        bar.set_message(p.name.clone());
        let mut views = Vec::new();
        for seed in 1..=VIEWS {
            let mut c = Cell::new(Testbed::new(alone(p, seed)?)?, take(&mut renderer)?);
            c.survey()?;
            views.push(c.overview()?);
            renderer = Some(c.into_parts().1);
            bar.inc(1);
        }
        recogniser.teach(&p.name, &views)?;
    }
    let (mut samples, mut skills) = (Vec::new(), Vec::new());
    for (k, p) in parts.iter().enumerate().filter(|(_, p)| pickable(p)) {
        bar.set_message(format!("skill {}", p.name));
        // A skill whose code does not repeat as the part does was taught
        // where the fixed light shades the part unevenly through the
        // sweep: taught again elsewhere, as an operator moves the part.
        let mut taught = None;
        for place in 0..TEACHING_PLACES {
            let mut c = Cell::new(
                Testbed::new(alone(p, 100 + k as u64 + 100 * place)?)?,
                take(&mut renderer)?,
            );
            c.survey()?;
            let entry = recogniser.find(&p.name).context("taught")?;
            let view = c.overview()?;
            let seen = recogniser.recognise(&view)?;
            let d = seen
                .iter()
                .find(|d| d.label == Label::Part(entry))
                .with_context(|| format!("{} not recognised alone", p.name))?;
            let jog = Truth::jog_to(c.testbed(), 0, &approach()).context("part")?;
            let (sample, skill) = teach_at_goal(
                &mut c,
                &p.name,
                d.centre,
                &jog,
                &SupervisedConfig::default(),
                DESCEND,
                p.grasp_width + 0.01,
            )?;
            let clearance = clearance(p, &c.testbed().puma().fingers())?;
            renderer = Some(c.into_parts().1);
            match skill.with_clearance(clearance) {
                Ok(skill) => {
                    taught = Some((sample, skill));
                    break;
                }
                Err(e) => bar.println(format!("{e}: taught again elsewhere")),
            }
        }
        let (sample, skill) =
            taught.with_context(|| format!("{}: no teaching place fits", p.name))?;
        samples.push(sample);
        skills.push(skill);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let map = CoarseMap::fit(&samples)?;
    println!(
        "taught {} parts, {} skills; coarse map from {} arm motions, residual {:.2} mm",
        recogniser.entries().len(),
        skills.len(),
        map.samples().len(),
        map.residual() * 1e3
    );
    let picker = Picker {
        recogniser,
        map,
        skills,
    };
    let mut json = Vec::new();
    picker.map.save(&mut json)?;
    std::fs::write("out/pick/coarse_map.json", json)?;

    // 2–3. Seeded tables.
    let bar = ProgressBar::new(tables);
    bar.set_style(ProgressStyle::with_template(
        "tables {bar:40} {pos}/{len} {msg} [{elapsed_precise}]",
    )?);
    let mut confusion: BTreeMap<(String, String), usize> = BTreeMap::new();
    let (mut apart, mut apart_ok, mut close, mut close_ok) = (0, 0, 0, 0);
    let (mut requested, mut picked) = (0, 0);
    let mut failures = Vec::new();
    let mut stages: BTreeMap<String, usize> = BTreeMap::new();
    let slat = |n: usize| {
        parts
            .iter()
            .filter(move |p| p.name.starts_with(&format!("slat{n}-")))
    };
    for t in 0..tables {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1000 + t);
        let n = rng.random_range(6..=10);
        let mut chosen: Vec<PartSpec> = Vec::new();
        let mut placements = Vec::new();
        let mut pool: Vec<PartSpec> = parts.clone();
        pool.shuffle(&mut rng);
        // A touching pair: two slats end to end (a neighbour at a slat's
        // long side would leave no room for a finger).
        let pair: Vec<PartSpec> = pool
            .iter()
            .filter(|p| p.name.starts_with("slat"))
            .take(2)
            .cloned()
            .collect();
        let half = |p: &PartSpec| -> Result<f64> {
            let (lo, hi) = p.geometry.mesh()?.bounds().context("mesh")?;
            Ok(f64::from(hi[0] - lo[0]) / 2.0)
        };
        let (x, y, yaw) = (
            rng.random_range(0.24..0.30),
            rng.random_range(-0.05..0.05),
            rng.random_range(-3.1..3.1f64),
        );
        let d = half(&pair[0])? + half(&pair[1])?;
        for side in [-0.5, 0.5] {
            placements.push(Placement::At {
                x: x + side * d * yaw.cos(),
                y: y + side * d * yaw.sin(),
                yaw,
            });
        }
        chosen.extend(pair.iter().cloned());
        let first = 0;
        // Fig. 15: a 3-hole slat across a 7-hole slat of another colour.
        let stacked = t % 2 == 0;
        if stacked {
            let lower = slat(7).collect::<Vec<_>>()[rng.random_range(0..2)].clone();
            let upper = slat(3)
                .find(|p| p.color != lower.color && !chosen.iter().any(|c| c.name == p.name))
                .or_else(|| slat(3).find(|p| p.color != lower.color))
                .context("a 3-hole slat")?
                .clone();
            if !chosen
                .iter()
                .any(|c| c.name == lower.name || c.name == upper.name)
            {
                chosen.push(lower);
                placements.push(Placement::Random);
                chosen.push(upper);
                placements.push(Placement::OnTop {
                    of: chosen.len() - 2,
                    dx: rng.random_range(-0.015..0.015),
                    dy: 0.0,
                    yaw: rng.random_range(0.6..1.6),
                });
            }
        }
        let stack = (chosen.len() == 4).then_some(3);
        let rest: Vec<PartSpec> = pool
            .iter()
            .filter(|p| !chosen.iter().any(|c| c.name == p.name))
            .cloned()
            .collect();
        for p in rest {
            if chosen.len() >= n {
                break;
            }
            chosen.push(p);
            placements.push(Placement::Random);
        }
        let touching: Vec<bool> = (0..chosen.len())
            .map(|i| i < 2 || (stack.is_some() && (i == 2 || i == 3)))
            .collect();
        let scenario = Scenario::builder()
            .table(table_look())
            .parts(chosen.clone())
            .placements(placements)
            .seed(2000 + t)
            .build()?;
        let Ok(testbed) = Testbed::new(scenario) else {
            bar.inc(1);
            continue;
        };
        let mut c = Cell::new(testbed, take(&mut renderer)?);

        // Recognition, scored by the truth.
        c.survey()?;
        let view = c.overview()?;
        if let Some(r) = recorder.as_mut().filter(|_| t == 0) {
            r.robot_description(c.testbed())?;
            r.overview(c.testbed(), &view)?;
            r.testbed(c.testbed())?;
        }
        let found = picker.recogniser.recognise(&view)?;
        let camera = c.testbed().overview_snapshot().camera;
        for (i, p) in chosen.iter().enumerate() {
            let pose = Truth::part_pose(c.testbed(), i).context("part")?;
            let at = project(&camera, &Point3::from((pose * p.grasp).translation.vector));
            let name = at
                .and_then(|at| {
                    found
                        .iter()
                        .filter(|d| (d.centre - at).norm() < 8.0)
                        .min_by(|a, b| (a.centre - at).norm().total_cmp(&(b.centre - at).norm()))
                })
                .map_or("(missed)".to_owned(), |d| {
                    picker.recogniser.label_name(&d.label)
                });
            let right = name == p.name;
            if touching[i] {
                close += 1;
                close_ok += usize::from(right);
            } else {
                apart += 1;
                apart_ok += usize::from(right);
            }
            *confusion.entry((p.name.clone(), name)).or_default() += 1;
        }
        if t == 0 {
            draw(&view, &found).save("out/pick/overview.png")?;
        }

        // Picks: the stack's top, one of the touching pair, one more.
        let mut wanted: Vec<usize> = stack.into_iter().collect();
        wanted.push(first + rng.random_range(0..2));
        if let Some(extra) = (4..chosen.len()).find(|&i| pickable(&chosen[i])) {
            wanted.push(extra);
        }
        for (k, &i) in wanted.iter().enumerate() {
            let name = chosen[i].name.clone();
            bar.set_message(format!("table {t}: {name}"));
            requested += 1;
            let mut seq = Sequence { frames: Vec::new() };
            let result = match recorder.as_mut() {
                Some(r) if t == 0 => {
                    // Every hand image as the servo selects the target,
                    // with the arm's transforms and the parts' truth.
                    let front_end = picker
                        .skill(&name)
                        .map(|s| s.servo.encoder().front_end().clone())
                        .unwrap_or_default();
                    let mut seen = Recorded::new(&mut c, r, front_end)
                        .after_grab(|cell: &Cell, r| r.testbed(cell.testbed()));
                    let result = picker.pick_observed(&mut seen, &name, &mut seq);
                    if let Some(servo) = result.as_ref().ok().and_then(|p| p.servo.as_ref()) {
                        seen.recorder().stage(&format!("{name}: servo"), servo);
                    }
                    result
                }
                _ => picker.pick_observed(&mut c, &name, &mut seq),
            };
            if t == 0 && k == 0 {
                for (j, f) in seq.frames.iter().enumerate() {
                    f.save(format!("out/pick/hand_{j:02}.png"))?;
                }
            }
            let stage = match &result {
                Ok(r) => format!("{:?}", r.outcome),
                Err(e) => format!("error: {e}"),
            };
            *stages.entry(stage.clone()).or_default() += 1;
            let ok = matches!(&result, Ok(r) if r.outcome == PickOutcome::Picked)
                && Truth::held(c.testbed()) == Some(i);
            // The tool's error to the requested part's grasp, after the pick.
            let grasp = Truth::part_pose(c.testbed(), i).context("part")? * chosen[i].grasp;
            let e = grasp.inverse() * c.testbed().tool_pose();
            if ok {
                picked += 1;
            } else {
                failures.push(format!(
                    "table {t} {name}: {stage}, held {:?} ({:?}), tool {:.1} mm across, {:.1}° off the grasp",
                    Truth::held(c.testbed()).map(|h| chosen[h].name.clone()),
                    c.testbed().last_grasp().and_then(|g| g.failure),
                    e.translation.vector.xy().norm() * 1e3,
                    (2.0 * e.rotation.k.atan2(e.rotation.w)).to_degrees()
                ));
            }
            c.put_away()?;
        }
        renderer = Some(c.into_parts().1);
        bar.inc(1);
    }
    bar.finish_and_clear();

    println!("\nrecognition (true name → reported: count):");
    for ((truth, said), n) in &confusion {
        let mark = if truth == said { " " } else { "✗" };
        println!("  {mark} {truth:>14} → {said:<20} {n}");
    }
    let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
    println!(
        "named correctly: apart {apart_ok}/{apart} ({:.1} %), touching or overlapping {close_ok}/{close} ({:.1} %)",
        pct(apart_ok, apart),
        pct(close_ok, close)
    );
    println!("\npick outcomes:");
    for (s, n) in &stages {
        println!("  {s}: {n}");
    }
    println!(
        "picked the requested part: {picked}/{requested} ({:.1} %)",
        pct(picked, requested)
    );
    for f in &failures {
        println!("  failed: {f}");
    }
    println!("wrote out/pick/overview.png, out/pick/hand_*.png, out/pick/coarse_map.json");
    record_arg::finish(recorder)?;
    Ok(())
}
