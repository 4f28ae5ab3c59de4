//! Reinforcement-learning fine-positioning on the simulated cell (paper
//! §6.1, §7.3, §7.4, Fig. 13), learning online — and recovering when the
//! camera is bumped.
//!
//! For the 3-hole slat and the cube:
//! 1. learn from scratch: every episode is a seeded coarse start (±5 mm,
//!    ±12°) that the servo fine-positions while it learns;
//! 2. learn again from the warm start (perturbation images around the goal,
//!    replayed as experiences);
//! 3. measure the learned servo (still learning, as §7.3 has it, and frozen).
//!
//! Then, for the slat, bump the camera mount (three seeded
//! `random_camera_mount`s of up to 10 mm and 0.1 rad per axis), show the goal
//! once (one image) and keep learning: the recovery curve, beside the
//! supervised servo taught before the bump.
//!
//! `Truth` places the starts (and the operator's goal) and scores; the servos
//! see images only.
//!
//! `cargo run --release --example reinforce [-- SCRATCH WARM EVAL BUMP] [--threads N] [--record PATH]`
//! (episodes of each phase; default 120 60 100 100). Learning is one
//! sequence of episodes on one cell; the runs of servos that do not learn
//! (frozen, or supervised) spread over `N` threads (`sim::run_batch`,
//! default: the cores), each on a fresh testbed from its own seeded start,
//! so their figures do not depend on `N`. Writes
//! `out/reinforce/learning_<part>.png` and `out/reinforce/recovery.png`;
//! with `--record`, the first episode from scratch of each part and the
//! first after each camera bump go to an MCAP file for Foxglove.

#[path = "support/chart.rs"]
mod chart;
#[path = "support/record_arg.rs"]
mod record_arg;
#[path = "support/threads_arg.rs"]
mod threads_arg;

use anyhow::{Context, Result};
use chart::save_chart;
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::record::{Recorded, Recorder};
use eyeinhand::servo::reinforce::{ReinforceConfig, ReinforceServo, WarmStartConfig};
use eyeinhand::servo::{EncoderConfig, Observer, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{
    Cell, DEFAULT_APPROACH, Scenario, Testbed, Truth, parts::catalogue, random_camera_mount,
    run_batch,
};
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const APPROACH: f64 = DEFAULT_APPROACH;
/// Episodes of the rolling success rate.
const WINDOW: usize = 20;
/// Print the progress every this many episodes.
const EVERY: usize = 20;

fn approach(dx: f64, dy: f64, dtheta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, -APPROACH),
        UnitQuaternion::identity(),
    ) * Isometry3::new(Vector3::new(dx, dy, 0.0), Vector3::new(0.0, 0.0, dtheta))
}

fn start(rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    approach(
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-12f64..12.0).to_radians(),
    )
}

fn within(cell: &Cell) -> bool {
    let e = Truth::error(cell.testbed());
    e.translation.xy().norm() <= 0.5e-3 && e.yaw.abs() <= 0.5f64.to_radians()
}

/// The scenario of `part` under `mount`.
fn scenario(part: usize, mount: Option<Isometry3<f64>>) -> Result<Scenario> {
    let mut b = Scenario::builder()
        .parts(vec![catalogue()[part].clone()])
        .seed(11);
    if let Some(m) = mount {
        b = b.camera_mount(m);
    }
    Ok(b.build()?)
}

/// A cell for `part` under `mount`, the tool at the goal.
fn cell(part: usize, mount: Option<Isometry3<f64>>, renderer: Renderer) -> Result<Cell> {
    let mut cell = Cell::new(Testbed::new(scenario(part, mount)?)?, renderer);
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0))?;
    Ok(cell)
}

/// Start `k` of the measuring runs of `seed`: its own stream, so that it
/// does not depend on which thread runs it.
fn measuring_start(seed: u64, k: usize) -> Isometry3<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k as u64);
    start(&mut rng)
}

/// `n` runs of a servo that does not learn, from the measuring starts of
/// `seed`, spread over `threads` worker threads, each on a fresh testbed
/// of `scenario`: the same curve for any thread count. `run` fine-positions
/// one start and says how many images it took; a run that fails is a miss
/// and, having no image count, is left out of the median.
fn measure<R>(scenario: &Scenario, seed: u64, n: usize, threads: usize, run: R) -> Result<Curve>
where
    R: Fn(&mut Cell) -> Option<usize> + Sync,
{
    let runs = run_batch(
        n,
        threads,
        &RenderConfig::default(),
        |_| Testbed::new(scenario.clone()),
        |k, cell| -> Result<(bool, Option<usize>)> {
            Truth::place_tool(cell.testbed_mut(), &measuring_start(seed, k))?;
            let images = run(cell);
            Ok((images.is_some() && within(cell), images))
        },
    )?;
    Ok(Curve {
        ok: runs.iter().map(|r| r.0).collect(),
        images: runs.iter().filter_map(|r| r.1).collect(),
    })
}

/// Per episode: success (by truth) and images.
#[derive(Default, Clone)]
struct Curve {
    ok: Vec<bool>,
    images: Vec<usize>,
}

impl Curve {
    fn rolling(&self, k: usize) -> f64 {
        let lo = (k + 1).saturating_sub(WINDOW);
        let w = &self.ok[lo..=k];
        w.iter().filter(|&&v| v).count() as f64 / w.len() as f64
    }
    /// Episodes until the rolling rate over a full window first reaches 95 %.
    fn episodes_to_95(&self) -> Option<usize> {
        (WINDOW - 1..self.ok.len())
            .find(|&k| self.rolling(k) >= 0.95)
            .map(|k| k + 1)
    }
    fn successes(&self) -> usize {
        self.ok.iter().filter(|&&v| v).count()
    }
    fn rate(&self) -> f64 {
        self.successes() as f64 / self.ok.len().max(1) as f64
    }
    fn median_images(&self) -> usize {
        let mut v = self.images.clone();
        v.sort_unstable();
        v.get(v.len() / 2).copied().unwrap_or(0)
    }
}

fn bar(n: usize, label: &str) -> ProgressBar {
    let pb = ProgressBar::new(n as u64);
    pb.set_style(
        ProgressStyle::with_template("{prefix:>22} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_prefix(label.to_owned());
    pb
}

/// `n` episodes from seeded starts; prints every `EVERY`. The first goes
/// to `recorder` when one is given.
fn episodes(
    servo: &mut ReinforceServo,
    cell: &mut Cell,
    rng: &mut ChaCha8Rng,
    n: usize,
    label: &str,
    mut recorder: Option<&mut Recorder>,
) -> Result<Curve> {
    let pb = bar(n, label);
    let mut curve = Curve::default();
    for k in 0..n {
        Truth::place_tool(cell.testbed_mut(), &start(rng))?;
        let report = match recorder.as_deref_mut() {
            Some(r) if k == 0 => {
                r.robot_description(cell.testbed())?;
                let mut seen = Recorded::new(&mut *cell, r, Preprocessor::default())
                    .after_grab(|cell: &Cell, r| r.testbed(cell.testbed()));
                let report = servo.run(&mut seen)?;
                seen.recorder()
                    .stage(&format!("{label}: episode 0"), &report);
                report
            }
            _ => servo.run(cell)?,
        };
        curve.ok.push(within(cell));
        curve.images.push(report.images);
        pb.inc(1);
        if (k + 1) % EVERY == 0 {
            let block = Curve {
                ok: curve.ok[k + 1 - EVERY..].to_vec(),
                images: curve.images[k + 1 - EVERY..].to_vec(),
            };
            pb.println(format!(
                "{label:>22}: episodes {:3}-{:3}: {:5.1} % within 0.5 mm/0.5°, median {} images",
                k + 2 - EVERY,
                k + 1,
                100.0 * block.rate(),
                block.median_images()
            ));
        }
    }
    pb.finish_and_clear();
    Ok(curve)
}

fn draw_learning(path: &str, title: &str, curves: &[(&str, &Curve, RGBColor)]) -> Result<()> {
    save_chart(path, (900, 640), |root| {
        root.fill(&WHITE)?;
        let n = curves.iter().map(|c| c.1.ok.len()).max().unwrap_or(1);
        let (upper, lower) = root.split_vertically(320);
        let mut top = ChartBuilder::on(&upper)
            .caption(title, ("sans-serif", 22))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0..n, 0.0..100.0)?;
        top.configure_mesh()
            .x_desc("episode")
            .y_desc(format!("success, last {WINDOW} [%]"))
            .draw()?;
        for &(label, curve, colour) in curves {
            top.draw_series(LineSeries::new(
                (0..curve.ok.len()).map(|k| (k + 1, 100.0 * curve.rolling(k))),
                colour.stroke_width(2),
            ))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
        top.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        let most = curves
            .iter()
            .flat_map(|c| c.1.images.iter().copied())
            .max()
            .unwrap_or(1);
        let mut bottom = ChartBuilder::on(&lower)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0..n, 0..most + 1)?;
        bottom
            .configure_mesh()
            .x_desc("episode")
            .y_desc("images per episode")
            .draw()?;
        for &(_, curve, colour) in curves {
            bottom.draw_series(
                curve
                    .images
                    .iter()
                    .enumerate()
                    .map(|(k, &i)| Circle::new((k + 1, i), 2, colour.filled())),
            )?;
        }
        Ok(())
    })
}

fn draw_recovery(path: &str, rows: &[(u64, Curve, f64)]) -> Result<()> {
    save_chart(path, (900, 420), |root| {
        root.fill(&WHITE)?;
        let n = rows.iter().map(|r| r.1.ok.len()).max().unwrap_or(1);
        let mut chart = ChartBuilder::on(root)
            .caption(
                "3-hole slat after a camera bump: RL keeps learning (lines) vs supervised (dashes)",
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0..n, 0.0..100.0)?;
        chart
            .configure_mesh()
            .x_desc("episodes after the bump")
            .y_desc(format!("success, last {WINDOW} [%]"))
            .draw()?;
        let colours = [RED, BLUE, RGBColor(0, 140, 0), MAGENTA, CYAN];
        for (i, (seed, curve, supervised)) in rows.iter().enumerate() {
            let colour = colours[i % colours.len()];
            chart
                .draw_series(LineSeries::new(
                    (0..curve.ok.len()).map(|k| (k + 1, 100.0 * curve.rolling(k))),
                    colour.stroke_width(2),
                ))?
                .label(format!(
                    "mount {seed}: RL; supervised {:.0} %",
                    100.0 * supervised
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
            let y = 100.0 * supervised + i as f64 * 0.8;
            chart.draw_series(
                (0..n)
                    .step_by(6)
                    .map(|k| PathElement::new(vec![(k, y), ((k + 3).min(n), y)], colour)),
            )?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::MiddleRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut recorder = record_arg::recorder(&mut args)?;
    let threads = threads_arg::threads(&mut args)?;
    let arg = |i: usize, default: usize| -> Result<usize> {
        args.get(i - 1)
            .map_or(Ok(default), |s| s.parse().context("episodes"))
    };
    let (scratch, warm_n, eval, bump) = (arg(1, 120)?, arg(2, 60)?, arg(3, 100)?, arg(4, 100)?);
    std::fs::create_dir_all("out/reinforce")?;
    let mut slat_servo = None;
    for (part, file) in [(6usize, "slat"), (0, "cube")] {
        let name = catalogue()[part].name.clone();
        // A fresh renderer per part: one reused across scenes with other
        // parts was seen to keep drawing the previous part's mesh.
        let mut c = cell(part, None, Renderer::new(RenderConfig::default())?)?;
        println!("\n== {name} ({}) ==", c.renderer().adapter());
        let config = ReinforceConfig {
            seed: 1,
            ..ReinforceConfig::default()
        };
        let taught = ReinforceServo::teach(
            &mut c,
            Preprocessor::default(),
            &EncoderConfig::default(),
            config,
        )?;
        println!(
            "goal view taught from {} image(s); orientation by {}",
            taught.encoder().teaching_images(),
            taught.encoder().source()
        );

        // 1. From scratch.
        let mut servo = taught.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        let from_scratch = episodes(
            &mut servo,
            &mut c,
            &mut rng,
            scratch,
            "from scratch",
            recorder.as_mut(),
        )?;

        // 2. Warm start.
        let mut servo = taught.clone();
        Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0))?;
        let w = servo.warm_start(&mut c, &WarmStartConfig::default())?;
        println!(
            "warm start: {} images, {} experiences ({} grid points skipped)",
            w.images, w.experiences, w.skipped
        );
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        let warm = episodes(&mut servo, &mut c, &mut rng, warm_n, "warm start", None)?;

        // 3. The learned servo, still learning and frozen.
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let learning = episodes(
            &mut servo,
            &mut c,
            &mut rng,
            eval,
            "learned (learning)",
            None,
        )?;
        // Frozen, nothing changes from run to run: the runs spread over
        // the worker threads, each with its own copy.
        let mut frozen = servo.clone();
        frozen.set_frozen(true);
        let frozen_curve = measure(&scenario(part, None)?, 99, eval, threads, |cell| {
            frozen.clone().run(cell).ok().map(|r| r.images)
        })?;

        let fmt = |v: Option<usize>| v.map_or(String::from("not reached"), |k| k.to_string());
        println!(
            "{name}: episodes to ≥ 95 % (last {WINDOW}): from scratch {}, warm-started {} (+{} images)",
            fmt(from_scratch.episodes_to_95()),
            fmt(warm.episodes_to_95()),
            w.images
        );
        println!(
            "{name}: learned, still learning: {:.1} % within 0.5 mm/0.5° over {eval}, median {} images; frozen: {:.1} %, median {}",
            100.0 * learning.rate(),
            learning.median_images(),
            100.0 * frozen_curve.rate(),
            frozen_curve.median_images()
        );
        let path = format!("out/reinforce/learning_{file}.png");
        draw_learning(
            &path,
            &format!("{name}: learning online"),
            &[
                ("from scratch", &from_scratch, RED),
                ("warm start", &warm, BLUE),
            ],
        )?;
        println!("wrote {path}");
        let mut saved = Vec::new();
        servo.save(&mut saved)?;
        std::fs::write(format!("out/reinforce/servo_{file}.json"), &saved)?;
        if part == 6 {
            slat_servo = Some(servo);
        }
    }

    // 4. Bump the camera (slat).
    let learned = slat_servo.context("slat servo")?;
    let mut c = cell(6, None, Renderer::new(RenderConfig::default())?)?;
    let supervised = SupervisedServo::teach(
        &mut c,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )?;
    let mut rows = Vec::new();
    println!("\n== camera bumps (3-hole slat) ==");
    for seed in [3u64, 5, 7] {
        let mount = random_camera_mount(seed, 0.01, 0.1);
        let bumped = scenario(6, Some(mount))?;
        c = cell(6, Some(mount), c.into_parts().1)?;
        // The supervised servo taught before the bump, under the same bump.
        let trials = 20;
        let sup_ok = measure(&bumped, 7, trials, threads, |cell| {
            supervised.run(cell).ok().map(|r| r.images)
        })?
        .successes();
        // RL with the old goal view (nothing shown): frozen, to see it.
        let mut stale = learned.clone();
        stale.set_frozen(true);
        let stale_ok = measure(&bumped, 7, 10, threads, |cell| {
            stale.clone().run(cell).ok().map(|r| r.images)
        })?
        .successes();
        // The operator shows the goal once; the RL servo keeps learning.
        let mut servo = learned.clone();
        Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0))?;
        servo.set_goal_view(&mut c)?;
        let mut rng = ChaCha8Rng::seed_from_u64(31 + seed);
        let curve = episodes(
            &mut servo,
            &mut c,
            &mut rng,
            bump,
            &format!("mount {seed}"),
            recorder.as_mut(),
        )?;
        let first = Curve {
            ok: curve.ok[..10.min(curve.ok.len())].to_vec(),
            images: Vec::new(),
        };
        println!(
            "mount {seed}: supervised (taught before the bump) {sup_ok}/{trials}; RL with the old goal view {stale_ok}/10; \
             RL after one goal image: first 10 episodes {:.0} %, episodes to ≥ 95 % (last {WINDOW}) {}, overall {:.1} %, median {} images",
            100.0 * first.rate(),
            curve
                .episodes_to_95()
                .map_or(String::from("not reached"), |k| k.to_string()),
            100.0 * curve.rate(),
            curve.median_images()
        );
        rows.push((seed, curve, sup_ok as f64 / trials as f64));
    }
    draw_recovery("out/reinforce/recovery.png", &rows)?;
    println!("wrote out/reinforce/recovery.png");
    record_arg::finish(recorder)?;
    Ok(())
}
