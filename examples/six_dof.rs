//! Six degrees of freedom: the cascade of Fig. 10 (paper §6.2) on a slat,
//! a cube and a nut, in both variants: supervised ([`CascadeServo`], one
//! B-spline fuzzy controller per stage, §7.2) and reinforcement learning
//! ([`ReinforceCascadeServo`], a `graspLearnerCascade` of Q-learners,
//! §7.4).
//!
//! For each part: teach at the goal (the operator brings the gripper there
//! once, through `Truth`); the reinforcement-learning variant then learns
//! on the arm for `--episodes E` seeded episodes (default 60) and is
//! frozen. Both then fine-position from the same N seeded starts off in all
//! six degrees of freedom (±5 mm x/y, ±15 mm height, ±12° θ, ±8° tilt about
//! the tool's x and y axes) with the hand camera alone, descend and grasp
//! physically. `Truth` only places the starts and scores. Prints per stage
//! the images used and the error after it, a success table, and draws the
//! six errors over the images of the first run as
//! `out/six_dof/<variant>-<part>.png`.
//!
//! With `--record PATH`, run 0 of every part goes to an MCAP file for
//! Foxglove (images, silhouettes, states, motions, transforms, truth).
//!
//! Learning is one sequence of episodes on one cell; the scored runs are
//! spread over `--threads N` worker threads (`sim::run_batch`, default: the
//! cores), each on a fresh testbed, so the table is the same for any thread
//! count.
//!
//! `cargo run --release --example six_dof [-- N] [--mount SEED] [--variant supervised|reinforce]
//! [--part slat3|cube|nut] [--episodes E] [--learn-seed S] [--seed S] [--scene-seed S]
//! [--robust] [--threads N] [--record PATH]`
//! (default N = 20, both variants, all three parts; `--seed S` seeds the
//! starts (default 7), `--scene-seed S` the scenario (default 100); `--robust` teaches the
//! supervised cascade with `Outline::Subpixel` and renders with 4 samples a pixel;
//! `--learn-seed S` seeds
//! the reinforcement-learning variant's exploration, `ReinforceConfig::seed`,
//! default 0;
//! `--mount SEED` changes the camera mount by up to 10 mm and 0.1 rad per
//! axis from SEED: the supervised cascade is re-taught on it; the
//! reinforcement-learning one is taught and learns on the default mount,
//! then has its codings re-taught on the changed one and its tables keep
//! learning for `--episodes` more before it is scored — no calibration
//! either way).

#[path = "support/chart.rs"]
mod chart;
#[path = "support/record_arg.rs"]
mod record_arg;
#[path = "support/threads_arg.rs"]
mod threads_arg;

use anyhow::{Context, Result};
use chart::save_chart;
use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::record::Recorded;
use eyeinhand::servo::cascade::{CascadeConfig, CascadeServo, Stage};
use eyeinhand::servo::reinforce::{ROTATION, TRANSLATION};
use eyeinhand::servo::reinforce_cascade::{
    HEIGHT, ReinforceCascadeConfig, ReinforceCascadeServo, TILT_X, TILT_Y,
};
use eyeinhand::servo::{LearnerEvent, Observer, Outline, ServoReport};
use eyeinhand::sim::parts::{PartSpec, catalogue};
use eyeinhand::sim::render::RenderError;
use eyeinhand::sim::{DEFAULT_APPROACH, SimError, random_camera_mount, run_batch};
use plotters::prelude::*;
use rand::{Rng, SeedableRng};

/// The approach pose in the grasp frame, moved by
/// `T(dx, dy, dz) · Rz(θ) · R(rx, ry)` in the tool frame.
fn approach(p: [f64; 6]) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH)
        * Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, p[3])),
        )
        * Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_scaled_axis(Vector3::new(p[4], p[5], 0.0)),
        )
}

/// The six true errors: x, y, z (mm), θ, tilt about the grasp's x and y
/// (degrees).
fn errors(cell: &Cell) -> [f64; 6] {
    let rel = Truth::grasp_pose(cell.testbed()).inverse() * cell.testbed().tool_pose();
    let e = Truth::error(cell.testbed());
    let axis = rel.rotation * Vector3::z();
    [
        e.translation.x * 1e3,
        e.translation.y * 1e3,
        (e.translation.z + DEFAULT_APPROACH) * 1e3,
        e.yaw.to_degrees(),
        (-axis.y).atan2(axis.z).to_degrees(),
        axis.x.atan2(axis.z).to_degrees(),
    ]
}

/// The cell as the servo sees it, with the true errors at every image
/// kept aside for the plot (the servo never sees them).
struct Scored<'a> {
    cell: &'a mut Cell,
    trajectory: Vec<[f64; 6]>,
}

impl Arm for Scored<'_> {
    type Error = SimError;
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), SimError> {
        self.cell.move_tool(motion)
    }
}

impl HandCamera for Scored<'_> {
    type Error = RenderError;
    fn grab(&mut self) -> Result<RgbImage, RenderError> {
        self.trajectory.push(errors(self.cell));
        self.cell.grab()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn plot(path: &str, title: &str, trajectory: &[[f64; 6]], trace: &[Vec<Stage>]) -> Result<()> {
    save_chart(path, (900, 480), |root| {
        root.fill(&WHITE)?;
        let n = trajectory.len().max(2);
        let top = trajectory
            .iter()
            .flat_map(|e| e.iter().map(|v| v.abs()))
            .fold(1.0f64, f64::max);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0..n - 1, -top..top)?;
        chart
        .configure_mesh()
        .x_desc(
            "image (dots: the active stage; cyan perspective, red x/y, magenta θ, green height)",
        )
        .y_desc("error [mm, °]")
        .draw()?;
        let names = [
            "x [mm]",
            "y [mm]",
            "z [mm]",
            "θ [°]",
            "tilt x [°]",
            "tilt y [°]",
        ];
        let colours = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK];
        for k in 0..6 {
            let colour = colours[k];
            chart
                .draw_series(LineSeries::new(
                    trajectory.iter().enumerate().map(|(i, e)| (i, e[k])),
                    colour.stroke_width(2),
                ))?
                .label(names[k])
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
        // The active stages of each image, as marker rows at the bottom.
        chart.draw_series(trace.iter().enumerate().flat_map(|(i, stages)| {
            stages.iter().map(move |s| {
                let (c, row) = match s {
                    Stage::Perspective => (CYAN, 0.0),
                    Stage::Translation => (RED, 1.0),
                    Stage::Rotation => (MAGENTA, 2.0),
                    Stage::Height => (GREEN, 3.0),
                };
                Circle::new((i, (-0.9 + 0.06 * row) * top), 4, c.filled())
            })
        }))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// The active stages of every image of a run: the stages of the actions
/// taken on it (none on the last image). A reinforcement-learning run tells
/// each action ([`Observer::learner`]: several stages where the modes of a
/// learner act together); the supervised cascade tells each visit of a
/// stage when it ends ([`Observer::stage`]: one stage on each of the images
/// it acted on).
#[derive(Default)]
struct Trace {
    images: Vec<Vec<Stage>>,
    acting: Vec<Stage>,
}

impl Observer for Trace {
    fn learner(&mut self, e: &LearnerEvent) {
        let stage = match e.mode {
            TILT_X | TILT_Y => Stage::Perspective,
            TRANSLATION => Stage::Translation,
            ROTATION => Stage::Rotation,
            HEIGHT => Stage::Height,
            _ => return,
        };
        if !self.acting.contains(&stage) {
            self.acting.push(stage);
        }
    }

    fn stage(&mut self, name: &str, visit: &ServoReport) {
        if let Some(stage) = Stage::ALL.into_iter().find(|s| s.name() == name) {
            let n = self.images.len();
            for image in &mut self.images[n.saturating_sub(visit.images)..] {
                image.push(stage);
            }
        }
    }

    fn cycle(&mut self, _: &eyeinhand::servo::Cycle<'_>) {
        self.images.push(std::mem::take(&mut self.acting));
    }
}

/// A taught variant and what the table says of it.
struct Taught<'a, S> {
    servo: &'a S,
    name: &'static str,
    teaching_images: usize,
}

/// A seeded start off in all six degrees of freedom.
fn start(rng: &mut impl Rng) -> [f64; 6] {
    [
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-15e-3..15e-3),
        rng.random_range(-12f64..12.0).to_radians(),
        rng.random_range(-8f64..8.0).to_radians(),
        rng.random_range(-8f64..8.0).to_radians(),
    ]
}

/// The scene of `part` under `mount`.
fn scenario(part: &PartSpec, mount: Option<Isometry3<f64>>, seed: u64) -> Result<Scenario> {
    let mut builder = Scenario::builder().parts(vec![part.clone()]).seed(seed);
    if let Some(m) = mount {
        builder = builder.camera_mount(m);
    }
    Ok(builder.build()?)
}

/// The cell of `scenario`, the tool at the goal.
fn cell(scenario: &Scenario, renderer: Renderer) -> Result<Cell> {
    let mut cell = Cell::new(Testbed::new(scenario.clone())?, renderer);
    Truth::place_tool(cell.testbed_mut(), &approach([0.0; 6]))?;
    Ok(cell)
}

/// `episodes` learning episodes from seeded starts (seed `seed`); prints
/// the success rate per block of 20.
fn learn(
    servo: &mut ReinforceCascadeServo,
    cell: &mut Cell,
    episodes: usize,
    seed: u64,
) -> Result<()> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let bar = indicatif::ProgressBar::new(episodes as u64);
    let mut blocks = Vec::new();
    let mut ok = 0;
    for k in 0..episodes {
        Truth::place_tool(cell.testbed_mut(), &approach(start(&mut rng)))?;
        servo.run(cell)?;
        ok += usize::from(within(cell));
        cell.testbed_mut().reset()?;
        bar.inc(1);
        if (k + 1) % 20 == 0 || k + 1 == episodes {
            blocks.push(format!("{ok}/{}", (k % 20) + 1));
            ok = 0;
        }
    }
    bar.finish_and_clear();
    println!(
        "  learned {episodes} episodes; within per block of 20: {}",
        blocks.join(", ")
    );
    Ok(())
}

fn within(cell: &Cell) -> bool {
    let e = Truth::error(cell.testbed());
    e.translation.xy().norm() <= 0.5e-3
        && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
        && e.yaw.abs() <= 0.5f64.to_radians()
        && e.tilt <= 0.5f64.to_radians()
}

/// What the runs of one variant on one part gave.
struct Row {
    variant: &'static str,
    part: String,
    teach: usize,
    ok: usize,
    converged: usize,
    /// Reported converged while the truth was outside tolerance.
    false_successes: usize,
    grasped: usize,
    images: f64,
    max_images: usize,
}

/// What one scored run gave.
struct Run {
    report: ServoReport,
    /// The active stages per image.
    trace: Vec<Vec<Stage>>,
    /// The six true errors at every image.
    trajectory: Vec<[f64; 6]>,
    within: bool,
    grasped: bool,
    /// The run's line where it missed or took more than 12 images.
    line: Option<String>,
}

/// Fine-positions from `start` with the hand camera alone, then descends
/// and grasps.
/// The servo runs as a copy, so that runs on several threads share one
/// (the frozen reinforcement-learning servo, too, does not change).
fn run_from<S: Servo + Clone>(
    servo: &S,
    cell: &mut Cell,
    trial: usize,
    start: [f64; 6],
) -> Result<Run> {
    Truth::place_tool(cell.testbed_mut(), &approach(start))?;
    let mut scored = Scored {
        cell: &mut *cell,
        trajectory: Vec::new(),
    };
    let mut trace = Trace::default();
    let report = servo.clone().run_observed(&mut scored, &mut trace)?;
    let trace = trace.images;
    let trajectory = scored.trajectory;
    let e = Truth::error(cell.testbed());
    let good = within(cell);
    let line = (!good || report.images > 12).then(|| {
        // The active stages per image: p(erspective), x(/y), θ, h(eight).
        let stages: Vec<String> = trace
            .iter()
            .map(|s| {
                if s.is_empty() {
                    "-".to_owned()
                } else {
                    s.iter().filter_map(|s| s.name().chars().next()).collect()
                }
            })
            .collect();
        format!(
            "  run {trial}: {} after {} images ({}), off by {:.2} mm x/y, {:.2} mm z, {:.2}° θ, {:.2}° tilt",
            report.outcome,
            report.images,
            stages.join(" "),
            e.translation.xy().norm() * 1e3,
            (e.translation.z + DEFAULT_APPROACH) * 1e3,
            e.yaw.to_degrees(),
            e.tilt.to_degrees()
        )
    });
    // A descent the table stops is a failed grasp.
    let grasped = cell.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).is_ok()
        && cell.testbed_mut().grasp().success;
    Ok(Run {
        report,
        trace,
        trajectory,
        within: good,
        grasped,
        line,
    })
}

/// Scores `servo` from `trials` seeded starts (seed `seed`) on `threads` worker
/// threads, each run on a fresh testbed of `scenario`, so the table is the
/// same for any thread count; run 0 is drawn and, with a recorder, run once
/// more with `renderer` to be recorded.
fn score<S: Servo + Clone + Sync>(
    taught: Taught<'_, S>,
    scenario: &Scenario,
    renderer: &mut Option<Renderer>,
    (trials, threads, seed): (usize, usize, u64),
    render: &RenderConfig,
    (part, tag): (&str, &str),
    recorder: &mut Option<eyeinhand::record::Recorder>,
) -> Result<Row> {
    let servo = taught.servo;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let starts: Vec<[f64; 6]> = (0..trials).map(|_| start(&mut rng)).collect();
    let ran = std::time::Instant::now();
    let runs = run_batch(
        trials,
        threads,
        render,
        |_| Testbed::new(scenario.clone()),
        |trial, cell| run_from(servo, cell, trial, starts[trial]),
    )?;
    println!(
        "  {trials} runs in {:.1} s, threads: {threads}",
        ran.elapsed().as_secs_f64()
    );
    for line in runs.iter().filter_map(|r| r.line.as_ref()) {
        println!("{line}");
    }
    if let Some(first) = runs.first() {
        let path = format!("out/six_dof/{}-{part}{tag}.png", taught.name);
        plot(
            &path,
            &format!(
                "{} {part}: the six errors over the images of run 0",
                taught.name
            ),
            &first.trajectory,
            &first.trace,
        )?;
        println!("  run 0 drawn to {path}");
    }
    if let (Some(r), Some(&first)) = (recorder.as_mut(), starts.first()) {
        // On a fresh testbed, as the batch ran it.
        let testbed = Testbed::new(scenario.clone())?;
        let mut cell = Cell::new(testbed, renderer.take().context("renderer")?);
        Truth::place_tool(cell.testbed_mut(), &approach(first))?;
        r.robot_description(cell.testbed())?;
        let mut seen = Recorded::new(&mut cell, r, Preprocessor::default())
            .after_grab(|c: &Cell, r| r.testbed(c.testbed()));
        let report = servo.clone().run(&mut seen)?;
        seen.recorder()
            .stage(&format!("{} {part}: run 0", taught.name), &report);
        drop(seen);
        *renderer = Some(cell.into_parts().1);
    }
    // Per stage: images used, and the error it corrects after its last visit.
    for stage in Stage::ALL {
        let used: Vec<f64> = runs
            .iter()
            .map(|r| r.trace.iter().filter(|s| s.contains(&stage)).count() as f64)
            .collect();
        let mean = used.iter().sum::<f64>() / trials.max(1) as f64;
        let after: Vec<f64> = runs
            .iter()
            .filter_map(|r| {
                let last = r.trace.iter().rposition(|s| s.contains(&stage))?;
                let e = r.trajectory.get(last + 1)?;
                Some(match stage {
                    Stage::Perspective => e[4].hypot(e[5]),
                    Stage::Translation => e[0].hypot(e[1]),
                    Stage::Rotation => e[3].abs(),
                    Stage::Height => e[2].abs(),
                })
            })
            .collect();
        let unit = if matches!(stage, Stage::Translation | Stage::Height) {
            "mm"
        } else {
            "°"
        };
        println!(
            "  {:<11} median {:.0} images (mean {:.1}); its error after its last visit: {}",
            stage.name(),
            median(used),
            mean,
            if after.is_empty() {
                String::from("never visited")
            } else {
                format!("median {:.3} {unit}", median(after))
            },
        );
    }
    let images: Vec<f64> = runs.iter().map(|r| r.report.images as f64).collect();
    Ok(Row {
        variant: taught.name,
        part: part.to_owned(),
        teach: taught.teaching_images,
        ok: runs.iter().filter(|r| r.within).count(),
        converged: runs.iter().filter(|r| r.report.converged()).count(),
        false_successes: runs
            .iter()
            .filter(|r| r.report.converged() && !r.within)
            .count(),
        grasped: runs.iter().filter(|r| r.grasped).count(),
        max_images: images.iter().fold(0.0f64, |a, &b| a.max(b)) as usize,
        images: median(images),
    })
}

/// The value of `--flag VALUE`, taken out of `args`.
fn flag(args: &mut Vec<String>, flag: &str) -> Result<Option<String>> {
    let Some(i) = args.iter().position(|a| a == flag) else {
        return Ok(None);
    };
    let value = args
        .get(i + 1)
        .with_context(|| format!("{flag} needs a value"))?
        .clone();
    args.drain(i..i + 2);
    Ok(Some(value))
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut recorder = record_arg::recorder(&mut args)?;
    let mount = match flag(&mut args, "--mount")? {
        Some(seed) => Some(random_camera_mount(
            seed.parse().context("--mount SEED")?,
            0.01,
            0.1,
        )),
        None => None,
    };
    let variants: Vec<String> = match flag(&mut args, "--variant")? {
        Some(v) if v == "supervised" || v == "reinforce" => vec![v],
        Some(v) => anyhow::bail!("--variant {v}: supervised or reinforce"),
        None => vec!["supervised".into(), "reinforce".into()],
    };
    let episodes: usize = match flag(&mut args, "--episodes")? {
        Some(e) => e.parse().context("--episodes E")?,
        None => 60,
    };
    let mut reinforce = ReinforceCascadeConfig::default();
    if let Some(seed) = flag(&mut args, "--learn-seed")? {
        reinforce.planar.seed = seed.parse().context("--learn-seed S")?;
    }
    let names = ["slat3", "cube", "nut"];
    let only: Vec<usize> = match flag(&mut args, "--part")? {
        Some(name) => match names.iter().position(|n| *n == name) {
            Some(k) => vec![[6, 0, 17][k]],
            None => anyhow::bail!("--part {name}: slat3, cube or nut"),
        },
        None => vec![6, 0, 17],
    };
    let threads = threads_arg::threads(&mut args)?;
    let seed: u64 = match flag(&mut args, "--seed")? {
        Some(s) => s.parse().context("--seed S")?,
        None => 7,
    };
    let scene_seed: u64 = match flag(&mut args, "--scene-seed")? {
        Some(s) => s.parse().context("--scene-seed S")?,
        None => 100,
    };
    let trials: usize = match args.first() {
        Some(a) => a.parse().context("N must be a number of starts")?,
        None => 20,
    };
    if mount.is_some() {
        println!(
            "camera mount changed (up to 10 mm and 0.1 rad per axis): supervised re-taught, \
             reinforcement learning re-taught codings and learning on; not calibrated"
        );
    }
    std::fs::create_dir_all("out/six_dof")?;
    let tag = if mount.is_some() { "-mount" } else { "" };
    let parts = catalogue();
    // `--robust`: the outline placed to a fraction of a pixel and a camera
    // that integrates its pixels (the README's robust configuration).
    let robust = args
        .iter()
        .position(|a| a == "--robust")
        .map(|i| args.remove(i));
    let mut render = RenderConfig::default();
    let mut cascade = CascadeConfig::default();
    if robust.is_some() {
        render.samples = 4;
        cascade.planar.encoder.outline = Outline::Subpixel;
    }
    let mut renderer = Some(Renderer::new(render.clone())?);
    let mut table = Vec::new();
    for index in only {
        let part = parts[index].clone();
        let here = scenario(&part, None, scene_seed)?;
        let scored = scenario(&part, mount, scene_seed)?;
        for variant in &variants {
            let taught = std::time::Instant::now();
            let row = if variant == "supervised" {
                let mut c = cell(&scored, renderer.take().context("renderer")?)?;
                let servo = CascadeServo::teach(&mut c, Preprocessor::default(), &cascade)?;
                println!(
                    "{} supervised: taught from {} images ({} for x/y/θ/height, orientation by {}) in {:.1} s",
                    part.name,
                    servo.teaching_images(),
                    servo.planar().teaching_images(),
                    servo.planar().encoder().source(),
                    taught.elapsed().as_secs_f64()
                );
                renderer = Some(c.into_parts().1);
                let teaching_images = servo.teaching_images();
                score(
                    Taught {
                        servo: &servo,
                        name: "supervised",
                        teaching_images,
                    },
                    &scored,
                    &mut renderer,
                    (trials, threads, seed),
                    &render,
                    (&part.name, tag),
                    &mut recorder,
                )?
            } else {
                let mut c = cell(&here, renderer.take().context("renderer")?)?;
                let mut servo = ReinforceCascadeServo::teach(
                    &mut c,
                    Preprocessor::default(),
                    &ReinforceCascadeConfig::teaching(),
                    reinforce,
                )?;
                println!(
                    "{} reinforce: state codings taught from {} images in {:.1} s",
                    part.name,
                    servo.teaching_images(),
                    taught.elapsed().as_secs_f64()
                );
                let learning = std::time::Instant::now();
                learn(&mut servo, &mut c, episodes, 1000)?;
                if mount.is_some() {
                    c = cell(&scored, c.into_parts().1)?;
                    let images = servo.teaching_images();
                    servo.reteach(
                        &mut c,
                        Preprocessor::default(),
                        &ReinforceCascadeConfig::teaching(),
                    )?;
                    println!(
                        "  camera moved: codings re-taught ({images} images), the tables learning on"
                    );
                    learn(&mut servo, &mut c, episodes, 2000)?;
                }
                println!("  learning took {:.1} s", learning.elapsed().as_secs_f64());
                servo.set_frozen(true);
                renderer = Some(c.into_parts().1);
                let teaching_images = servo.teaching_images();
                score(
                    Taught {
                        servo: &servo,
                        name: "reinforce",
                        teaching_images,
                    },
                    &scored,
                    &mut renderer,
                    (trials, threads, seed),
                    &render,
                    (&part.name, tag),
                    &mut recorder,
                )?
            };
            table.push(row);
        }
    }
    println!(
        "\nvariant     part          teach  within 0.5 mm/0.5°/0.5°  converged  false successes  grasped  median images  max"
    );
    for r in table {
        println!(
            "{:<11} {:<13} {:>5}  {:>12}/{trials:<11} {:>6}/{trials:<3} {:>15}  {:>4}/{trials:<3} {:>6.0} {:>12}",
            r.variant,
            r.part,
            r.teach,
            r.ok,
            r.converged,
            r.false_successes,
            r.grasped,
            r.images,
            r.max_images
        );
    }
    record_arg::finish(recorder)?;
    Ok(())
}
