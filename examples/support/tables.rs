//! `--tables` of the catalogue example (issue 43): every part on the
//! tables of `table_looks.rs`, the front end learning each table at
//! teaching; a part it cannot tell from a table is refused there with
//! `VisionError::Indistinguishable`, one whose orientation reading the table
//! misleads with `ServoError::Unrepeatable`, never run. Writes each table's goal
//! views beside their learned silhouettes to `out/catalogue/tables-NAME.png`.

use super::coarse_start::{approach, coarse_start};
use super::table_looks::tables;
use super::{Trial, montage, run_trial};
use anyhow::Result;
use eyeinhand::prelude::*;
use eyeinhand::servo::{Outline, ServoError, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::parts::{PartSpec, catalogue};
use eyeinhand::sim::run_batch;
use eyeinhand::vision::VisionError;
use std::fmt::Write as _;

/// Per table: parts taught, refused, and the trials' tallies.
#[derive(Default)]
struct Tally {
    taught: usize,
    refused: Vec<String>,
    failed: Vec<String>,
    trials: usize,
    positioned: usize,
    false_successes: usize,
    grasped: usize,
}

/// Runs `trials` seeded coarse starts of every part on every table and
/// writes `out/catalogue/tables.md`.
/// `only`: the names of the tables to run, all when empty.
pub fn run(
    parts: &[PartSpec],
    trials: usize,
    threads: usize,
    outline: Outline,
    only: &[String],
) -> Result<()> {
    let mut renderer = Some(Renderer::new(RenderConfig::default())?);
    let mut detail = String::from(
        "| table | part | teaching | within 0.5 mm / 0.5° | false successes | grasped |\n|---|---|---|---|---|---|\n",
    );
    let mut summary = Vec::new();
    // A part's seeds follow its place in the whole list (the catalogue,
    // then the two user parts), so that a part run alone meets the cell
    // and the starts it meets in the run of every part.
    let mut every: Vec<String> = catalogue().into_iter().map(|p| p.name).collect();
    every.extend([super::l_bracket()?.name, super::cross()?.name]);
    for (name, look) in tables()? {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let mut tally = Tally::default();
        let mut views = Vec::new();
        for (i, part) in parts.iter().enumerate() {
            let k = every.iter().position(|n| *n == part.name).unwrap_or(i);
            let scenario = Scenario::builder()
                .parts(vec![part.clone()])
                .seed(100 + k as u64)
                .table(look.clone())
                .build()?;
            let mut cell = Cell::new(
                Testbed::new(scenario.clone())?,
                renderer.take().expect("renderer"),
            );
            Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
            let goal = cell.grab()?;
            let mut config = SupervisedConfig::default();
            config.encoder.outline = outline;
            let taught = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config);
            renderer = Some(cell.into_parts().1);
            let servo = match taught {
                Ok(servo) => servo,
                Err(
                    e @ (ServoError::Vision(VisionError::Indistinguishable { .. })
                    | ServoError::Unrepeatable { .. }),
                ) => {
                    eprintln!("{name}: {}: refused at teaching: {e}", part.name);
                    writeln!(
                        detail,
                        "| {name} | {} | refused: {e} | — | — | — |",
                        part.name
                    )?;
                    tally.refused.push(part.name.clone());
                    continue;
                }
                Err(e) => {
                    eprintln!("{name}: {}: teaching failed: {e}", part.name);
                    writeln!(
                        detail,
                        "| {name} | {} | failed: {e} | — | — | — |",
                        part.name
                    )?;
                    tally.failed.push(part.name.clone());
                    continue;
                }
            };
            tally.taught += 1;
            let front_end = servo.encoder().front_end();
            let contrast = front_end.part_contrast(&goal)?;
            views.push((goal.clone(), front_end.silhouette(&goal)?));
            let results: Vec<Trial> = run_batch(
                trials,
                threads,
                &RenderConfig::default(),
                |_| Testbed::new(scenario.clone()),
                |trial, cell| -> Result<Trial> {
                    Truth::place_tool(cell.testbed_mut(), &coarse_start(2024 + k as u64, trial))?;
                    run_trial(&servo, cell, config.limits.max_images, &part.name, trial)
                },
            )?;
            let mut row = (0, 0, 0);
            for t in &results {
                for line in &t.log {
                    eprintln!("{name}: {line}");
                }
                row.0 += usize::from(t.positioned);
                row.1 += usize::from(t.converged && !t.positioned);
                row.2 += usize::from(t.grasped);
            }
            writeln!(
                detail,
                "| {name} | {} | {} images, contrast {contrast} | {}/{trials} | {} | {}/{trials} |",
                part.name,
                servo.teaching_images(),
                row.0,
                row.1,
                row.2
            )?;
            eprintln!(
                "{name}: {}: contrast {contrast}, {}/{trials} positioned, {} false, {}/{trials} grasped",
                part.name, row.0, row.1, row.2
            );
            tally.trials += trials;
            tally.positioned += row.0;
            tally.false_successes += row.1;
            tally.grasped += row.2;
        }
        if !views.is_empty() {
            // Each taught part's goal view beside its learned silhouette.
            montage(&views)?.save(format!("out/catalogue/tables-{name}.png"))?;
        }
        summary.push((name, tally));
    }
    let mut table = String::from(
        "| table | parts taught | refused at teaching | other teaching failures | within 0.5 mm / 0.5° | false successes | grasped |\n|---|---|---|---|---|---|---|\n",
    );
    for (name, t) in &summary {
        let pct = |n: usize| 100.0 * n as f64 / t.trials.max(1) as f64;
        let list = |v: &[String]| {
            if v.is_empty() {
                "0".to_string()
            } else {
                format!("{} ({})", v.len(), v.join(", "))
            }
        };
        writeln!(
            table,
            "| {name} | {}/{} | {} | {} | {}/{} ({:.1} %) | {} | {}/{} ({:.1} %) |",
            t.taught,
            parts.len(),
            list(&t.refused),
            list(&t.failed),
            t.positioned,
            t.trials,
            pct(t.positioned),
            t.false_successes,
            t.grasped,
            t.trials,
            pct(t.grasped)
        )?;
    }
    let out = format!("{table}\n{detail}");
    print!("{out}");
    std::fs::write("out/catalogue/tables.md", &out)?;
    Ok(())
}
