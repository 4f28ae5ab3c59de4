//! Accuracy against teaching images (issue 11): for the 3-hole slat (moment
//! axis coding), the cube (eigenspace coding, 4-fold) and the nut
//! (eigenspace coding, 6-fold), teach the supervised x/y/θ/height servo at
//! the approach pose with perturbation designs of several sizes
//! ([`SupervisedConfig::teach_samples`], [`DESIGN_SIZES`]), and
//! fine-position from the same seeded coarse starts for every size (±5 mm
//! in x and y, ±12° in θ, ±15 mm in height) with the hand camera alone.
//! Success is within 0.5 mm in x, y and height and 0.5° (modulo the part's
//! symmetry), scored by `Truth`, which also places the goal and the starts.
//! The teaching images counted are the servo's own report
//! ([`SupervisedServo::teaching_images`]): the design plus the state
//! encoder's images (the goal view, and for the eigenspace coding its turn
//! about the tool axis). A size that fails to teach is a row naming the
//! error.
//!
//! `cargo run --release --example teaching_curve [-- TRIALS] [--threads N]`
//! (default 20 starts per part and size; the starts run on `N` threads,
//! `sim::run_batch`, default: the cores, each on a fresh testbed from its
//! own seeded stream, so the table does not depend on `N`). Writes `out/teaching_curve/table.md` and
//! `out/teaching_curve/curve.png` (success rate, median final translation
//! error and median images per run over teaching images, one line per
//! part). At the default 60 design points the rows repeat `catalogue`'s
//! for these parts (the same scenario and start seeds).

#[path = "support/chart.rs"]
mod chart;
#[path = "support/coarse_start.rs"]
mod coarse_start;
#[path = "support/threads_arg.rs"]
mod threads_arg;

use anyhow::{Result, ensure};
use chart::save_chart;
use coarse_start::{approach, coarse_start};
use eyeinhand::prelude::*;
use eyeinhand::servo::{Observer, ServoError, SupervisedConfig, SupervisedServo, TeachEvent};
use eyeinhand::sim::parts::{PartSpec, catalogue};
use eyeinhand::sim::{DEFAULT_APPROACH, run_batch};
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use std::fmt::Write as _;

/// The perturbation design sizes taught, per part. 4 is below the least
/// the crate accepts (8): its row shows the error teaching gives.
const DESIGN_SIZES: [usize; 11] = [4, 8, 10, 12, 16, 20, 24, 32, 45, 60, 80];

/// The catalogue indices of the 3-hole slat, the cube and the nut.
const PARTS: [usize; 3] = [5, 0, 17];

/// The middle of `v` once sorted (the upper of the two middle values for
/// an even count, as `catalogue` reports its median images).
fn median<T: PartialOrd + Copy>(v: &mut [T]) -> Option<T> {
    v.sort_unstable_by(|a, b| a.partial_cmp(b).expect("comparable"));
    v.get(v.len() / 2).copied()
}

/// What the runs from one taught servo gave.
struct Runs {
    coding: String,
    teaching: usize,
    positioned: usize,
    converged: usize,
    median_images: usize,
    max_images: usize,
    median_mm: f64,
    median_deg: f64,
    worst_mm: f64,
    worst_deg: f64,
}

struct Row {
    name: String,
    samples: usize,
    trials: usize,
    /// The runs, or why teaching failed.
    runs: Result<Runs, ServoError>,
}

/// Teaching progress in the bar's message.
struct Teaching<'a> {
    bar: &'a ProgressBar,
    label: &'a str,
}

impl Observer for Teaching<'_> {
    fn teaching(&mut self, e: &TeachEvent) {
        self.bar.set_message(format!(
            "{}: teaching, image {}/{}",
            self.label, e.image, e.planned
        ));
    }
}

/// What one trial did: its images, whether it converged, its final
/// errors, and what it has to say.
struct Trial {
    images: usize,
    converged: bool,
    mm: f64,
    deg: f64,
    log: Option<String>,
}

/// Where to teach and run: the part's scenario, its catalogue index (for
/// the starts) and the worker threads of the runs.
struct Setup<'a> {
    scenario: &'a Scenario,
    index: usize,
    threads: usize,
}

/// Teaches `config` at the goal of `cell`, then runs `trials` seeded starts
/// (the same for every design size) on the setup's worker threads, each on
/// a fresh testbed.
fn measure(
    cell: &mut Cell,
    setup: &Setup,
    config: &SupervisedConfig,
    trials: usize,
    bar: &ProgressBar,
    label: &str,
) -> Result<Result<Runs, ServoError>> {
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
    let mut teaching = Teaching { bar, label };
    let servo =
        match SupervisedServo::teach_observed(cell, Preprocessor::default(), config, &mut teaching)
        {
            Ok(s) => s,
            Err(e) => {
                bar.suspend(|| eprintln!("{label}: teaching failed: {e}"));
                bar.inc(trials as u64 + 1);
                return Ok(Err(e));
            }
        };
    bar.inc(1);
    bar.set_message(label.to_owned());
    let results = run_batch(
        trials,
        setup.threads,
        &RenderConfig::default(),
        |_| Testbed::new(setup.scenario.clone()),
        |trial, cell| -> Result<Trial> {
            Truth::place_tool(
                cell.testbed_mut(),
                &coarse_start(2024 + setup.index as u64, trial),
            )?;
            let (images, converged, log) = match servo.run(cell) {
                Ok(report) => (
                    report.images,
                    report.converged(),
                    (!report.converged()).then(|| {
                        format!("{label}: {} after {} images", report.outcome, report.images)
                    }),
                ),
                // A refused motion (e.g. into the table) fails the run; its
                // error is scored where the arm stopped.
                Err(e) => (
                    config.limits.max_images,
                    false,
                    Some(format!("{label}: {e}")),
                ),
            };
            let e = Truth::error(cell.testbed());
            let mm = e
                .translation
                .xy()
                .norm()
                .max((e.translation.z + DEFAULT_APPROACH).abs())
                * 1e3;
            bar.inc(1);
            Ok(Trial {
                images,
                converged,
                mm,
                deg: e.yaw.abs().to_degrees(),
                log,
            })
        },
    )?;
    for line in results.iter().filter_map(|t| t.log.as_ref()) {
        bar.suspend(|| eprintln!("{line}"));
    }
    let mut images: Vec<usize> = results.iter().map(|t| t.images).collect();
    let mut mms: Vec<f64> = results.iter().map(|t| t.mm).collect();
    let mut degs: Vec<f64> = results.iter().map(|t| t.deg).collect();
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    Ok(Ok(Runs {
        coding: servo.encoder().source().to_string(),
        teaching: servo.teaching_images(),
        positioned: results
            .iter()
            .filter(|t| t.mm <= 0.5 && t.deg <= 0.5)
            .count(),
        converged: results.iter().filter(|t| t.converged).count(),
        median_images: median(&mut images).unwrap_or(0),
        max_images: images.iter().copied().max().unwrap_or(0),
        worst_mm: worst(&mms),
        worst_deg: worst(&degs),
        median_mm: median(&mut mms).unwrap_or(0.0),
        median_deg: median(&mut degs).unwrap_or(0.0),
    }))
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let threads = threads_arg::threads(&mut args)?;
    let trials: usize = args.first().map_or(Ok(20), |s| s.parse())?;
    ensure!(trials > 0, "TRIALS must be at least 1");
    let all = catalogue();
    let parts: Vec<(usize, &PartSpec)> = PARTS.iter().map(|&i| (i, &all[i])).collect();
    std::fs::create_dir_all("out/teaching_curve")?;
    let bar = ProgressBar::new((parts.len() * DESIGN_SIZES.len() * (trials + 1)) as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} {msg} [{elapsed_precise}]",
    )?);
    let mut renderer = Some(Renderer::new(RenderConfig::default())?);
    let mut rows = Vec::new();
    for &(index, part) in &parts {
        // The seeds of `catalogue` for this part, so the default design
        // size repeats its row.
        let scenario = Scenario::builder()
            .parts(vec![part.clone()])
            .seed(100 + index as u64)
            .build()?;
        for samples in DESIGN_SIZES {
            let label = format!("{}, {samples} design points", part.name);
            // A fresh cell per size: every size starts from the same cell.
            let mut cell = Cell::new(
                Testbed::new(scenario.clone())?,
                renderer.take().expect("renderer"),
            );
            let config = SupervisedConfig {
                teach_samples: samples,
                ..SupervisedConfig::default()
            };
            let setup = Setup {
                scenario: &scenario,
                index,
                threads,
            };
            let runs = measure(&mut cell, &setup, &config, trials, &bar, &label);
            renderer = Some(cell.into_parts().1);
            rows.push(Row {
                name: part.name.clone(),
                samples,
                trials,
                runs: runs?,
            });
        }
    }
    bar.finish_and_clear();

    let table = table(&rows)?;
    print!("{table}");
    std::fs::write("out/teaching_curve/table.md", &table)?;
    draw("out/teaching_curve/curve.png", &rows)?;
    println!("wrote out/teaching_curve/table.md and out/teaching_curve/curve.png");
    Ok(())
}

/// The Markdown table, one row per part and design size.
fn table(rows: &[Row]) -> Result<String> {
    let mut table = String::from(
        "| part | orientation coding | design points | teaching images | within 0.5 mm / 0.5° | converged | median images | max images | median error | worst error |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        match &r.runs {
            Ok(u) => writeln!(
                table,
                "| {} | {} | {} | {} | {}/{} | {}/{} | {} | {} | {:.2} mm, {:.2}° | {:.2} mm, {:.2}° |",
                r.name,
                u.coding,
                r.samples,
                u.teaching,
                u.positioned,
                r.trials,
                u.converged,
                r.trials,
                u.median_images,
                u.max_images,
                u.median_mm,
                u.median_deg,
                u.worst_mm,
                u.worst_deg,
            )?,
            Err(e) => writeln!(
                table,
                "| {} | – | {} | – | teaching failed: {e} | – | – | – | – | – |",
                r.name, r.samples
            )?,
        }
    }
    Ok(table)
}

/// Success rate (top), median final translation error (middle, log
/// scale) and median images per run (bottom) over teaching images, one
/// line per part; sizes that failed to teach are left out. Dashes mark the
/// 100 images the issue allows.
fn draw(path: &str, rows: &[Row]) -> Result<()> {
    save_chart(path, (900, 960), |root| {
        root.fill(&WHITE)?;
        let root = root.titled(
            "supervised servo: accuracy over teaching images (dashes: 100 images)",
            ("sans-serif", 20),
        )?;
        let taught: Vec<(&Row, &Runs)> = rows
            .iter()
            .filter_map(|r| r.runs.as_ref().ok().map(|u| (r, u)))
            .collect();
        let most = taught.iter().map(|(_, u)| u.teaching).max().unwrap_or(0);
        let x_max = (most.max(100) + 10) as f64;
        let err_max = taught.iter().map(|(_, u)| u.median_mm).fold(1.0, f64::max) * 1.5;
        let images_max = taught
            .iter()
            .map(|(_, u)| u.median_images)
            .max()
            .unwrap_or(0)
            + 2;
        let mut names: Vec<&str> = taught.iter().map(|(r, _)| r.name.as_str()).collect();
        names.dedup();
        let colours = [RED, BLUE, RGBColor(0, 140, 0), MAGENTA, CYAN];
        let panels = root.split_evenly((3, 1));
        let chart = |area, y: std::ops::Range<f64>| {
            ChartBuilder::on(area)
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(60)
                .build_cartesian_2d(0f64..x_max, y)
        };
        let mut rate = chart(&panels[0], 0.0..105.0)?;
        let mut error = ChartBuilder::on(&panels[1])
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..x_max, (0.01f64..err_max).log_scale())?;
        let mut images = chart(&panels[2], 0.0..images_max as f64)?;
        let whole = |x: &f64| format!("{x:.0}");
        rate.configure_mesh()
            .x_desc("teaching images")
            .y_desc("within 0.5 mm / 0.5° [%]")
            .x_label_formatter(&whole)
            .y_label_formatter(&whole)
            .draw()?;
        error
            .configure_mesh()
            .x_desc("teaching images")
            .y_desc("median final error, mm (log)")
            .x_label_formatter(&whole)
            .draw()?;
        images
            .configure_mesh()
            .x_desc("teaching images")
            .y_desc("median images per run")
            .x_label_formatter(&whole)
            .y_label_formatter(&whole)
            .draw()?;
        for (i, name) in names.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let mine: Vec<&(&Row, &Runs)> =
                taught.iter().filter(|(r, _)| r.name == *name).collect();
            let at = |f: &dyn Fn(&Row, &Runs) -> f64| -> Vec<(f64, f64)> {
                mine.iter()
                    .map(|(r, u)| (u.teaching as f64, f(r, u)))
                    .collect()
            };
            let points = at(&|r, u| 100.0 * u.positioned as f64 / r.trials as f64);
            rate.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(format!("{name} ({})", mine[0].1.coding))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
            rate.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
            let points = at(&|_, u| u.median_mm.max(0.011));
            error.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?;
            error.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
            let points = at(&|_, u| u.median_images as f64);
            images.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?;
            images.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        let dashes = |lo: f64, hi: f64| {
            DashedLineSeries::new([(100.0, lo), (100.0, hi)], 6, 6, BLACK.into())
        };
        rate.draw_series(dashes(0.0, 105.0))?;
        error.draw_series(dashes(0.01, err_max))?;
        images.draw_series(dashes(0.0, images_max as f64))?;
        rate.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}
