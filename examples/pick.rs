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
//!    touching pair, one more — and put away. A pick succeeds when the
//!    picker says `Picked`, which it does only when its grasp test (§9,
//!    `pick::GraspTester`) finds the part held firmly; `Truth` only scores
//!    (the requested part still in the hand after the test), and the two
//!    are compared.
//!
//! `cargo run --release --example pick [-- TABLES] [--clutter] [--clear]
//! [--recognise] [--table NAME] [--record PATH]` (default 10; `--table` puts teaching and
//! every table on one of `support/table_looks.rs`'s tables, e.g. `beige` or
//! `wood`, where the front end learns it; with `--record`, the first table's
//! overview and picks go to an MCAP file for Foxglove, with the arm's and the
//! parts' transforms at every hand image). `--clutter` draws same-coloured tables
//! instead (issue 39: two slats of one colour touching end to end, a 3-hole
//! slat across a 7-hole slat — red on red on odd tables — a red cube; the
//! servo's `Converged` scored against the truth at its last image, a
//! results table in `out/pick/results.md`); `--clear` clears such tables of
//! 8–12 parts with `Picker::clear` (`out/pick/clear.md`,
//! `out/pick/clear_before.png`, `out/pick/clear_after.png`); `--recognise`
//! scores the tables' recognition alone (`out/pick/recognise.md`).
//! `PICK_DEBUG=1` also writes every table's overview and each pick's last
//! hand image. Writes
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
use eyeinhand::pick::{
    ClearConfig, Clearance, CoarseMap, ForceTorqueSensor, PickError, PickOutcome, PickReport,
    Picker, Workcell, Wrench, teach_at_goal,
};
use eyeinhand::prelude::*;
use eyeinhand::recognise::{Detection, Label, Recogniser, RecogniserConfig};
use eyeinhand::record::Recorded;
use eyeinhand::servo::{Cycle, Observer, ServoError, SupervisedConfig};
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

/// Goal views turned by this many equal steps of a full turn are shown to
/// each skill (`PartSkill::with_turns`).
const TURN_VIEWS: u32 = 24;

/// The operator's goal views for a skill's turn bias: the part alone where
/// it was taught (`pose`, scene seed `seed`), turned on the table by each of
/// [`TURN_VIEWS`] steps, the tool at its goal each time, with the tool's turn
/// about its own axis from the survey pose: the teaching jog's `jog_yaw`, less
/// the part's turn (the tool points down). A turn the arm cannot reach is
/// left out.
fn turned_goals(
    p: &PartSpec,
    seed: u64,
    pose: &Isometry3<f64>,
    jog_yaw: f64,
    mut renderer: Renderer,
) -> Result<(Vec<(f64, RgbImage)>, Renderer)> {
    let yaw = pose.rotation.euler_angles().2;
    let mut views = Vec::new();
    for k in 0..TURN_VIEWS {
        let turn = std::f64::consts::TAU * f64::from(k) / f64::from(TURN_VIEWS);
        let scenario = Scenario::builder()
            .table(table_look())
            .parts(vec![p.clone()])
            .placements(vec![Placement::At {
                x: pose.translation.x,
                y: pose.translation.y,
                yaw: yaw + turn,
            }])
            .seed(seed)
            .build()?;
        let mut c = Cell::new(Testbed::new(scenario)?, renderer);
        if Truth::place_tool(c.testbed_mut(), &approach()).is_ok() {
            views.push((jog_yaw - turn, c.grab()?));
        }
        renderer = c.into_parts().1;
    }
    Ok((views, renderer))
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
    let flag = |args: &mut Vec<String>, name: &str| {
        let at = args.iter().position(|a| a == name);
        at.map(|i| args.remove(i)).is_some()
    };
    let clutter = flag(&mut args, "--clutter");
    let clear = flag(&mut args, "--clear");
    let recognise_only = flag(&mut args, "--recognise");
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
    if recognise_only {
        bar.finish_and_clear();
        return recognise_tables(&recogniser, &parts, tables, clutter, take(&mut renderer)?);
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
            let (sample, skill) = match teach_at_goal(
                &mut c,
                &p.name,
                d.centre,
                &jog,
                &SupervisedConfig::default(),
                DESCEND,
                p.grasp_width + 0.01,
            ) {
                Err(PickError::Servo(e @ ServoError::Unrepeatable { .. })) => {
                    renderer = Some(c.into_parts().1);
                    bar.println(format!("{e}: taught again elsewhere"));
                    continue;
                }
                taught => taught?,
            };
            let clearance = clearance(p, &c.testbed().puma().fingers())?;
            let pose = Truth::part_pose(c.testbed(), 0).context("part")?;
            renderer = Some(c.into_parts().1);
            match skill.with_clearance(clearance) {
                Ok(skill) => {
                    let seed = 100 + k as u64 + 100 * place;
                    let (views, r) =
                        turned_goals(p, seed, &pose, jog.rotation.z, take(&mut renderer)?)?;
                    renderer = Some(r);
                    let views: Vec<(f64, &RgbImage)> = views.iter().map(|(y, v)| (*y, v)).collect();
                    let skill = skill.with_turns(&views)?;
                    if let Some(t) = &skill.turns {
                        let most = t
                            .samples()
                            .iter()
                            .fold(0.0f64, |m, s| m.max(s.remaining[2].abs()));
                        bar.println(format!(
                            "{}: {} of {} turned goal views read, height misread up to {:.2} mm",
                            p.name,
                            t.samples().len(),
                            views.len(),
                            most * 1e3
                        ));
                    }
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
    if clear {
        return clear_tables(&picker, &parts, tables, take(&mut renderer)?, recorder);
    }
    let bar = ProgressBar::new(tables);
    bar.set_style(ProgressStyle::with_template(
        "tables {bar:40} {pos}/{len} {msg} [{elapsed_precise}]",
    )?);
    let mut confusion: BTreeMap<(String, String), usize> = BTreeMap::new();
    let (mut apart, mut apart_ok, mut close, mut close_ok) = (0, 0, 0, 0);
    let (mut confident_wrong, mut confident_wrong_close) = (0, 0);
    let (mut requested, mut picked, mut wrong_lifted, mut false_picked) = (0, 0, 0, 0);
    let mut by_kind: BTreeMap<&'static str, (usize, usize)> = BTreeMap::new();
    let (mut converged, mut false_converged, mut raw_off) = (0, 0, 0);
    // [judged held firmly][truly held] counts, over the grasps tested.
    let mut verdict_vs_truth = [[0usize; 2]; 2];
    let mut failures = Vec::new();
    let mut stages: BTreeMap<String, usize> = BTreeMap::new();
    for t in 0..tables {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1000 + t);
        let Table {
            parts: chosen,
            placements,
            touching,
            wanted,
        } = if clutter {
            clutter_table(t, &mut rng, &parts, 6..=10)?
        } else {
            classic_table(t, &mut rng, &parts)?
        };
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
        let named = names(c.testbed(), &picker.recogniser, &found, &chosen)?;
        for (i, (p, name)) in chosen.iter().zip(named).enumerate() {
            let right = name == p.name;
            // Named as another part, not as ambiguous or unknown: a
            // confident misname.
            let misnamed = !right && picker.recogniser.find(&name).is_some();
            confident_wrong += usize::from(misnamed);
            confident_wrong_close += usize::from(misnamed && touching[i]);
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
        if std::env::var_os("PICK_DEBUG").is_some() {
            draw(&view, &found).save(format!("out/pick/overview_{t:02}.png"))?;
            for d in &found {
                eprintln!(
                    "table {t}: {} {:.2} at ({:.0}, {:.0}) {:?} hidden {:.2}",
                    picker.recogniser.label_name(&d.label),
                    d.confidence,
                    d.centre.x,
                    d.centre.y,
                    d.shape,
                    d.hidden
                );
            }
        }

        for (k, &i) in wanted.iter().enumerate() {
            let name = chosen[i].name.clone();
            bar.set_message(format!("table {t}: {name}"));
            requested += 1;
            let mut seq = Sequence { frames: Vec::new() };
            // Every part's height before the pick: the truth of a part
            // still in the hand after the grasp test is its rise.
            let heights: Vec<Option<f64>> = (0..chosen.len())
                .map(|j| Truth::part_pose(c.testbed(), j).map(|p| p.translation.z))
                .collect();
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
                _ => {
                    let alike = (0..chosen.len())
                        .filter(|&j| chosen[j].name == name)
                        .collect();
                    let mut w = Watched::new(&mut c, alike);
                    let result = picker.pick_observed(&mut w, &name, &mut seq);
                    // The servo's verdict against the truth at its last image
                    // (the first hand image is the orient stage's).
                    if let Some(servo) = result.as_ref().ok().and_then(|r| r.servo.as_ref())
                        && servo.converged()
                    {
                        converged += 1;
                        let off = |e: &[f64; 3]| e[0] > 0.5 || e[1].abs() > 0.5 || e[2].abs() > 0.5;
                        // At the servo's last image, and at the view after it
                        // (the turn bias taken back), which the grasp starts from.
                        raw_off += usize::from(w.errors.get(servo.images).is_some_and(off));
                        if let Some(e) = w.errors.get(servo.images + 1) {
                            false_converged += usize::from(off(e));
                            if off(e) {
                                let before = w.errors[servo.images];
                                let back = result.as_ref().ok().and_then(|r| r.taken_back);
                                failures.push(format!(
                                    "table {t} {name}: Converged {:.2} mm across, {:.2} mm in height, {:.2}° off \
                                     (at the servo's last image {:.2}, {:.2}, {:.2}; taken back {:?})",
                                    e[0], e[1], e[2], before[0], before[1], before[2],
                                    back.map(|b| [b.translation.z * 1e3, b.rotation.z.to_degrees()])
                                ));
                            }
                        }
                    }
                    // Where a refused run truly ended: a refusal of a good
                    // positioning costs a pick, of a bad one saves it.
                    if let Some(servo) = result.as_ref().ok().and_then(|r| r.servo.as_ref())
                        && servo.outcome == Outcome::Untrusted
                        && let Some(e) = w.errors.get(servo.images)
                    {
                        failures.push(format!(
                            "table {t} {name}: Untrusted at {:.2} mm across, {:.2} mm in height, {:.2}° off",
                            e[0], e[1], e[2]
                        ));
                    }
                    result
                }
            };
            if let Some(last) = seq
                .frames
                .last()
                .filter(|_| std::env::var_os("PICK_DEBUG").is_some())
            {
                last.save(format!("out/pick/last_{t:02}_{k}.png"))?;
            }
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
            // Success as the picker says it (by its grasp test, §9, not
            // the truth); the truth scores it: the part lifted at the
            // grasp, still 5 mm above where it lay after the test motions.
            let check = result.as_ref().ok().and_then(|r| r.grasp_check.as_ref());
            if let (Some(check), Some(r)) = (check, recorder.as_mut().filter(|_| t == 0)) {
                r.grasp_check(check)?;
            }
            let ok = matches!(&result, Ok(r) if r.outcome == PickOutcome::Picked);
            let held = Truth::held(c.testbed()).filter(|&h| {
                let now = Truth::part_pose(c.testbed(), h).map(|p| p.translation.z);
                matches!((now, heights[h]), (Some(z), Some(z0)) if z - z0 > 0.005)
            });
            let truth_ok = held.is_some_and(|h| chosen[h].name == name);
            if check.is_some() {
                verdict_vs_truth[usize::from(ok)][usize::from(truth_ok)] += 1;
            }
            false_picked += usize::from(ok && !truth_ok);
            if ok && !truth_ok {
                let inside = Truth::held(c.testbed());
                let rise = inside.and_then(|h| {
                    Some(Truth::part_pose(c.testbed(), h)?.translation.z - heights[h]?)
                });
                failures.push(format!(
                    "table {t} {name}: Picked, but the truth holds {:?} (risen {:?} m)",
                    inside.map(|h| &chosen[h].name),
                    rise
                ));
            }
            wrong_lifted += usize::from(held.is_some_and(|h| chosen[h].name != name));
            let kind = match (clutter, k) {
                (true, 0) => "the stack's top",
                (true, 1) => "one of the touching pair",
                (true, _) => "the cube of the same colour",
                (false, _) => "all",
            };
            let e = by_kind.entry(kind).or_default();
            e.0 += 1;
            e.1 += usize::from(ok);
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
        "picked the requested part (the picker's Picked, by its grasp test): {picked}/{requested} ({:.1} %); \
         Picked without the requested part in the hand (false successes): {false_picked}",
        pct(picked, requested)
    );
    let [[neither, truth_only], [false_success, both]] = verdict_vs_truth;
    println!(
        "grasp test against the truth over the {} grasps tested (the requested part held): \
         both {both}, neither {neither}, only the truth {truth_only}, only the test \
         {false_success} (false successes)",
        neither + truth_only + false_success + both
    );
    for f in &failures {
        println!("  failed: {f}");
    }
    let mut md = format!(
        "| {tables} tables (`-- {tables}{}`) | |\n|---|---|\n",
        if clutter { " --clutter" } else { "" }
    );
    md += &format!(
        "| parts lying apart, named correctly | {apart_ok} / {apart} ({:.1} %) |\n",
        pct(apart_ok, apart)
    );
    md += &format!(
        "| parts touching or overlapping, named correctly | {close_ok} / {close} ({:.1} %) |\n",
        pct(close_ok, close)
    );
    md += &format!(
        "| misnamed as another part (confidently) | {confident_wrong} ({confident_wrong_close} touching) |\n"
    );
    for (kind, (n, ok)) in &by_kind {
        md += &format!(
            "| requested: {kind}, picked | {ok} / {n} ({:.1} %) |\n",
            pct(*ok, *n)
        );
    }
    md += &format!(
        "| requested parts picked | {picked} / {requested} ({:.1} %) |\n",
        pct(picked, requested)
    );
    md += &format!("| wrong parts lifted | {wrong_lifted} |\n");
    md += &format!("| `Picked` without the requested part in the hand | {false_picked} |\n");
    md += &format!(
        "| servo `Converged`; of them > 0.5 mm / 0.5° off (at the servo's last image) | {converged}; {false_converged} ({raw_off}) |\n"
    );
    println!("\n{md}");
    std::fs::write("out/pick/results.md", md)?;
    println!(
        "wrote out/pick/overview.png, out/pick/hand_*.png, out/pick/coarse_map.json, out/pick/results.md"
    );
    record_arg::finish(recorder)?;
    Ok(())
}

/// The names the recogniser gave the table's parts, one detection to a
/// part: a part takes the nearest free detection of its own name within
/// 8 px of its true grasp point, else the nearest free one within 8 px
/// (a wrong name), else it is `(missed)`. One to one, so the part under a
/// stack is not scored by the detection of the part on top of it.
fn names(
    testbed: &Testbed,
    recogniser: &Recogniser,
    found: &[Detection],
    parts: &[PartSpec],
) -> Result<Vec<String>> {
    let at: Vec<Option<eyeinhand::nalgebra::Point2<f64>>> = parts
        .iter()
        .enumerate()
        .map(|(i, p)| truth_pixel(testbed, i, p))
        .collect::<Result<_>>()?;
    let mut used = vec![false; found.len()];
    let mut names: Vec<Option<String>> = vec![None; parts.len()];
    for own in [true, false] {
        for (i, p) in parts.iter().enumerate() {
            let Some(at) = at[i].filter(|_| names[i].is_none()) else {
                continue;
            };
            let nearest = found
                .iter()
                .enumerate()
                .filter(|(k, d)| {
                    !used[*k]
                        && (d.centre - at).norm() < 8.0
                        && (!own || recogniser.label_name(&d.label) == p.name)
                })
                .min_by(|a, b| {
                    (a.1.centre - at)
                        .norm()
                        .total_cmp(&(b.1.centre - at).norm())
                });
            if let Some((k, d)) = nearest {
                used[k] = true;
                names[i] = Some(recogniser.label_name(&d.label));
            }
        }
    }
    Ok(names
        .into_iter()
        .map(|n| n.unwrap_or_else(|| "(missed)".to_owned()))
        .collect())
}

/// Where part `i`'s grasp point truly lies in the overview, if in view.
fn truth_pixel(
    testbed: &Testbed,
    i: usize,
    p: &PartSpec,
) -> Result<Option<eyeinhand::nalgebra::Point2<f64>>> {
    let camera = testbed.overview_snapshot().camera;
    let pose = Truth::part_pose(testbed, i).context("part")?;
    Ok(project(
        &camera,
        &Point3::from((pose * p.grasp).translation.vector),
    ))
}

/// `--recognise`: the tables' recognition alone (no skills taught, no
/// picks), scored as in the full run; every miss printed with the
/// table's detections, and `out/pick/recognise.md` written.
fn recognise_tables(
    recogniser: &Recogniser,
    parts: &[PartSpec],
    tables: u64,
    clutter: bool,
    mut renderer: Renderer,
) -> Result<()> {
    let (mut apart, mut apart_ok, mut close, mut close_ok, mut misnamed) = (0, 0, 0, 0, 0);
    let mut confusion: BTreeMap<(String, String), usize> = BTreeMap::new();
    for t in 0..tables {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1000 + t);
        let table = if clutter {
            clutter_table(t, &mut rng, parts, 6..=10)?
        } else {
            classic_table(t, &mut rng, parts)?
        };
        let scenario = Scenario::builder()
            .table(table_look())
            .parts(table.parts.clone())
            .placements(table.placements)
            .seed(2000 + t)
            .build()?;
        let Ok(testbed) = Testbed::new(scenario) else {
            continue;
        };
        let mut c = Cell::new(testbed, renderer);
        c.survey()?;
        let view = c.overview()?;
        let found = recogniser.recognise(&view)?;
        let mut missed = false;
        let named = names(c.testbed(), recogniser, &found, &table.parts)?;
        for (i, (p, name)) in table.parts.iter().zip(named).enumerate() {
            let right = name == p.name;
            missed |= !right;
            misnamed += usize::from(!right && recogniser.find(&name).is_some());
            if table.touching[i] {
                close += 1;
                close_ok += usize::from(right);
            } else {
                apart += 1;
                apart_ok += usize::from(right);
            }
            if !right {
                let at = truth_pixel(c.testbed(), i, p)?.map(|a| (a.x.round(), a.y.round()));
                println!("table {t}: {} (part {i}, at {at:?}) named {name}", p.name);
            }
            *confusion.entry((p.name.clone(), name)).or_default() += 1;
        }
        if missed {
            draw(&view, &found).save(format!("out/pick/recognise_{t:02}.png"))?;
            for d in &found {
                println!(
                    "  table {t}: {} {:.2} at ({:.0}, {:.0}) {:?} hidden {:.2}",
                    recogniser.label_name(&d.label),
                    d.confidence,
                    d.centre.x,
                    d.centre.y,
                    d.shape,
                    d.hidden
                );
            }
        }
        renderer = c.into_parts().1;
    }
    let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
    let mut md = format!(
        "| {tables} tables (`-- {tables}{} --recognise`) | |\n|---|---|\n",
        if clutter { " --clutter" } else { "" }
    );
    md += &format!(
        "| parts lying apart, named correctly | {apart_ok} / {apart} ({:.1} %) |\n",
        pct(apart_ok, apart)
    );
    md += &format!(
        "| parts touching or overlapping, named correctly | {close_ok} / {close} ({:.1} %) |\n",
        pct(close_ok, close)
    );
    md += &format!("| misnamed as another part (confidently) | {misnamed} |\n");
    for ((truth, said), n) in confusion.iter().filter(|((a, b), _)| a != b) {
        md += &format!("| {truth} named {said} | {n} |\n");
    }
    println!("\n{md}");
    std::fs::write("out/pick/recognise.md", md)?;
    Ok(())
}

/// The cell, with the tool's error to one part's goal pose taken at every
/// hand image, and the part held after every grasp: the truth, for
/// scoring only (the picker sees a `Workcell`).
struct Watched<'a> {
    cell: &'a mut Cell,
    /// The parts of the requested name (alike parts count alike).
    parts: Vec<usize>,
    /// Across (mm), height (mm, + above), yaw (degrees, reduced by the
    /// part's symmetry) at each hand image.
    errors: Vec<[f64; 3]>,
    /// The part the truth says each grasp lifted, if any.
    lifted: Vec<Option<usize>>,
}

impl<'a> Watched<'a> {
    fn new(cell: &'a mut Cell, parts: Vec<usize>) -> Self {
        Watched {
            cell,
            parts,
            errors: Vec::new(),
            lifted: Vec::new(),
        }
    }

    /// The error to the nearest of the parts.
    fn error(&self) -> Option<[f64; 3]> {
        self.parts
            .iter()
            .filter_map(|&i| self.error_to(i))
            .min_by(|a, b| a[0].total_cmp(&b[0]))
    }

    fn error_to(&self, part: usize) -> Option<[f64; 3]> {
        let tb = self.cell.testbed();
        let spec = &tb.scenario().parts[part];
        let goal = Truth::part_pose(tb, part)? * spec.grasp * approach();
        let rel = goal.inverse() * tb.tool_pose();
        let period = std::f64::consts::TAU / f64::from(spec.symmetry.max(1));
        let twist = (2.0 * rel.rotation.k.atan2(rel.rotation.w)).rem_euclid(period);
        let yaw = if twist > period / 2.0 {
            twist - period
        } else {
            twist
        };
        let t = rel.translation.vector;
        Some([t.xy().norm() * 1e3, -t.z * 1e3, yaw.to_degrees()])
    }
}

impl Arm for Watched<'_> {
    type Error = <Cell as Arm>::Error;
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), Self::Error> {
        self.cell.move_tool(motion)
    }
}

impl HandCamera for Watched<'_> {
    type Error = <Cell as HandCamera>::Error;
    fn grab(&mut self) -> Result<RgbImage, Self::Error> {
        if let Some(e) = self.error() {
            self.errors.push(e);
        }
        self.cell.grab()
    }
}

impl ForceTorqueSensor for Watched<'_> {
    type Error = <Cell as ForceTorqueSensor>::Error;
    fn wrench(&mut self) -> Result<Wrench, Self::Error> {
        self.cell.wrench()
    }
}

impl Workcell for Watched<'_> {
    type CellError = <Cell as Workcell>::CellError;
    fn survey(&mut self) -> Result<(), Self::CellError> {
        self.cell.survey()
    }
    fn overview(&mut self) -> Result<RgbImage, Self::CellError> {
        self.cell.overview()
    }
    fn open_gripper(&mut self, width: f64) -> Result<(), Self::CellError> {
        self.cell.open_gripper(width)
    }
    fn grasp(&mut self) -> Result<bool, Self::CellError> {
        let closed = self.cell.grasp()?;
        self.lifted.push(Truth::held(self.cell.testbed()));
        Ok(closed)
    }
    fn put_away(&mut self) -> Result<(), Self::CellError> {
        self.cell.put_away()
    }
}

/// `--clear`: `tables` seeded tables of same-coloured clutter, 8–12 parts
/// each, cleared by `Picker::clear` with its default criteria; writes the
/// first table's overview before and after as `out/pick/clear_before.png`
/// and `out/pick/clear_after.png`.
fn clear_tables(
    picker: &Picker,
    parts: &[PartSpec],
    tables: u64,
    mut renderer: Renderer,
    recorder: Option<eyeinhand::record::Recorder>,
) -> Result<()> {
    let bar = ProgressBar::new(tables);
    bar.set_style(ProgressStyle::with_template(
        "clear {bar:40} {pos}/{len} {msg} [{elapsed_precise}]",
    )?);
    let (mut total, mut pickable_total, mut removed, mut empty, mut wrong) = (0, 0, 0, 0, 0);
    let mut left_why: BTreeMap<String, usize> = BTreeMap::new();
    let mut unexplained = 0;
    for t in 0..tables {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5000 + t);
        let table = clutter_table(t, &mut rng, parts, 8..=12)?;
        let scenario = Scenario::builder()
            .parts(table.parts.clone())
            .placements(table.placements)
            .seed(6000 + t)
            .build()?;
        let Ok(testbed) = Testbed::new(scenario) else {
            bar.inc(1);
            continue;
        };
        let mut c = Cell::new(testbed, renderer);
        if t == 0 {
            c.survey()?;
            let view = c.overview()?;
            draw(&view, &picker.recogniser.recognise(&view)?).save("out/pick/clear_before.png")?;
        }
        let n = table.parts.len();
        let mut w = Watched::new(&mut c, Vec::new());
        let report = picker.clear(&mut w, &ClearConfig::default())?;
        let lifted = w.lifted.clone();
        // The k-th grasp belongs to the k-th pick that closed the gripper.
        let grasped: Vec<&PickReport> = report
            .picks
            .iter()
            .filter(|p| {
                matches!(
                    p.outcome,
                    PickOutcome::Picked | PickOutcome::GraspFailed | PickOutcome::NotHeldFirmly(_)
                )
            })
            .collect();
        for (h, pick) in lifted.iter().zip(&grasped) {
            if let Some(h) = h.filter(|_| pick.picked()) {
                wrong += usize::from(table.parts[h].name != pick.part);
            }
        }
        let gone: std::collections::BTreeSet<usize> = lifted.iter().flatten().copied().collect();
        total += n;
        pickable_total += table.parts.iter().filter(|p| pickable(p)).count();
        removed += gone.len();
        empty += usize::from(gone.len() == n);
        for l in &report.left {
            *left_why.entry(format!("{:?}", l.why)).or_default() += 1;
        }
        // Every part still on the table is to be explained by a part left.
        unexplained += (n - gone.len()).saturating_sub(report.left.len());
        eprintln!(
            "table {t}: {n} parts, {} removed in {} picks; left: {:?}",
            gone.len(),
            report.picks.len(),
            report.left.iter().map(|l| &l.why).collect::<Vec<_>>()
        );
        if t == 0 {
            c.survey()?;
            let view = c.overview()?;
            draw(&view, &picker.recogniser.recognise(&view)?).save("out/pick/clear_after.png")?;
        }
        renderer = c.into_parts().1;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
    let mut md = format!("| {tables} tables (`-- {tables} --clear`), 8–12 parts | |\n|---|---|\n");
    md += &format!(
        "| parts removed | {removed} / {total} ({:.1} %; {pickable_total} have a skill) |\n",
        pct(removed, total)
    );
    md += &format!(
        "| tables left empty | {empty} / {tables} ({:.1} %) |\n",
        pct(empty, tables as usize)
    );
    md += &format!("| wrong parts lifted | {wrong} |\n");
    for (why, n) in &left_why {
        md += &format!("| left: {why} | {n} |\n");
    }
    md += &format!("| parts left without a reason | {unexplained} |\n");
    println!("\n{md}");
    std::fs::write("out/pick/clear.md", md)?;
    println!("wrote out/pick/clear_before.png, out/pick/clear_after.png, out/pick/clear.md");
    record_arg::finish(recorder)?;
    Ok(())
}

/// One seeded table: the parts, where they lie, which touch another, and
/// the parts to request, in order.
struct Table {
    parts: Vec<PartSpec>,
    placements: Vec<Placement>,
    touching: Vec<bool>,
    wanted: Vec<usize>,
}

/// Half the length of a part's mesh along its x axis, metres.
fn half(p: &PartSpec) -> Result<f64> {
    let (lo, hi) = p.geometry.mesh()?.bounds().context("mesh")?;
    Ok(f64::from(hi[0] - lo[0]) / 2.0)
}

/// The first tables of this example: a pair of slats touching end to
/// end, on every other table a 3-hole slat across a 7-hole slat of another
/// colour (Fig. 15), the rest at random; requests: the stack's top, one
/// of the pair, one more.
fn classic_table(t: u64, rng: &mut rand_chacha::ChaCha8Rng, parts: &[PartSpec]) -> Result<Table> {
    let slat = |n: usize| {
        parts
            .iter()
            .filter(move |p| p.name.starts_with(&format!("slat{n}-")))
    };
    let n = rng.random_range(6..=10);
    let mut chosen: Vec<PartSpec> = Vec::new();
    let mut placements = Vec::new();
    let mut pool: Vec<PartSpec> = parts.to_vec();
    pool.shuffle(rng);
    // A touching pair: two slats end to end (a neighbour at a slat's
    // long side would leave no room for a finger).
    let pair: Vec<PartSpec> = pool
        .iter()
        .filter(|p| p.name.starts_with("slat"))
        .take(2)
        .cloned()
        .collect();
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
    let stacked = t.is_multiple_of(2);
    if stacked {
        let lower = slat(7).collect::<Vec<_>>()[rng.random_range(0..2)].clone();
        let upper = slat(3)
            .find(|p| p.colour != lower.colour && !chosen.iter().any(|c| c.name == p.name))
            .or_else(|| slat(3).find(|p| p.colour != lower.colour))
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
    // Requests: the stack's top, one of the touching pair, one more.
    let mut wanted: Vec<usize> = stack.into_iter().collect();
    wanted.push(first + rng.random_range(0..2));
    if let Some(extra) = (4..chosen.len()).find(|&i| pickable(&chosen[i])) {
        wanted.push(extra);
    }
    Ok(Table {
        parts: chosen,
        placements,
        touching,
        wanted,
    })
}

/// Same-coloured clutter (issue 39), `n` parts: two slats of one colour
/// touching end to end, a 3-hole slat lying across a 7-hole slat — of the
/// same colour (red on red) on odd tables, of another on even ones — a
/// cube of the stack's or the pair's colour, the rest at random.
/// Requests: the stack's top, one of the pair, the cube.
fn clutter_table(
    t: u64,
    rng: &mut rand_chacha::ChaCha8Rng,
    parts: &[PartSpec],
    n: std::ops::RangeInclusive<usize>,
) -> Result<Table> {
    let by = |name: &str| -> Result<PartSpec> {
        parts
            .iter()
            .find(|p| p.name == name)
            .cloned()
            .with_context(|| format!("{name} in the catalogue"))
    };
    let n = rng.random_range(n);
    let same_stack = t % 2 == 1;
    // The pair: red 3 and red 7 end to end where the stack is not red,
    // else two alike slats of one colour.
    let pair = if same_stack {
        let name = ["slat3-green", "slat5-blue", "slat5-yellow"][rng.random_range(0..3)];
        [by(name)?, by(name)?]
    } else {
        [by("slat3-red")?, by("slat7-red")?]
    };
    let (lower, upper) = if same_stack {
        (by("slat7-red")?, by("slat3-red")?)
    } else {
        (by("slat7-orange")?, by("slat3-green")?)
    };
    let cube = by("cube-red")?;
    let (x, y, yaw) = (
        rng.random_range(0.22..0.30),
        rng.random_range(-0.06..0.0),
        rng.random_range(-3.1..3.1f64),
    );
    let d = half(&pair[0])? + half(&pair[1])?;
    let mut chosen: Vec<PartSpec> = pair.to_vec();
    let mut placements: Vec<Placement> = [-0.5, 0.5]
        .iter()
        .map(|side| Placement::At {
            x: x + side * d * yaw.cos(),
            y: y + side * d * yaw.sin(),
            yaw,
        })
        .collect();
    chosen.push(lower);
    placements.push(Placement::At {
        x: rng.random_range(0.22..0.30),
        y: rng.random_range(0.04..0.09),
        yaw: rng.random_range(-3.1..3.1f64),
    });
    chosen.push(upper);
    placements.push(Placement::OnTop {
        of: 2,
        dx: rng.random_range(-0.015..0.015),
        dy: 0.0,
        yaw: rng.random_range(0.6..1.6),
    });
    chosen.push(cube);
    placements.push(Placement::Random);
    let mut pool: Vec<PartSpec> = parts
        .iter()
        .filter(|p| !chosen.iter().any(|c| c.name == p.name))
        .cloned()
        .collect();
    pool.shuffle(rng);
    for p in pool {
        if chosen.len() >= n {
            break;
        }
        chosen.push(p);
        placements.push(Placement::Random);
    }
    let touching: Vec<bool> = (0..chosen.len()).map(|i| i < 4).collect();
    Ok(Table {
        parts: chosen,
        placements,
        touching,
        wanted: vec![3, rng.random_range(0..2), 4],
    })
}
