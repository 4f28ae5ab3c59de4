//! Honesty under bias: how many runs of the default supervised servo claim
//! a success they did not reach when the appearance changes after
//! teaching, with and without the outline-agreement guard
//! (`servo::OutlineAgreement`, `src/servo/trust.rs`).
//!
//! For each part: teach [`SupervisedServo`] with the thresholded outline
//! (`Outline::Thresholded`, the only outline the guard checks) and one
//! sample a pixel — the defaults before issue 37 made the sub-pixel outline
//! and a 4-sample camera the defaults — under the nominal light (its
//! teaching sweep teaches the guard too). Then change the
//! appearance and fine-position from N seeded starts (±5 mm, ±15 mm height,
//! ±12°). A run is *within* when `Truth` puts it within 0.5 mm in x/y and
//! height and 0.5° in θ; a *false success* reports `Converged` outside
//! that. The guard's `Untrusted` replaces `Converged` in the run loop, so
//! without the guard every `Untrusted` run would have claimed success.
//!
//! `cargo run --release --example honesty [-- N] [--seed S] [--verbose]` (default N = 20,
//! seed 300 for the scenes and the starts).

use anyhow::{Context, Result};
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::servo::{Outcome, Outline, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::render::{Defocus, SensorNoise};
use eyeinhand::sim::{DEFAULT_APPROACH, Lighting};
use rand::{Rng, SeedableRng};

/// The approach pose moved by (dx, dy, dz) and turned by θ in the tool
/// frame.
fn approach(p: [f64; 4]) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH)
        * Isometry3::new(Vector3::new(p[0], p[1], p[2]), Vector3::new(0.0, 0.0, p[3]))
}

/// One appearance after teaching.
struct Appearance {
    name: &'static str,
    lighting: Lighting,
    render: RenderConfig,
}

/// The camera the guard is measured on: one sample a pixel, the default
/// before issue 37 (whose thresholded outline is what the guard checks).
fn base() -> RenderConfig {
    RenderConfig {
        samples: 1,
        ..RenderConfig::default()
    }
}

fn appearances() -> Vec<Appearance> {
    let nominal = Lighting::default();
    let light = |name, lighting| Appearance {
        name,
        lighting,
        render: base(),
    };
    let camera = |name, render| Appearance {
        name,
        lighting: nominal,
        render,
    };
    let warm = [1.0, 0.8, 0.55];
    vec![
        light("nominal", nominal),
        light(
            "intensity ×0.5",
            Lighting {
                intensity: 0.5 * nominal.intensity,
                ..nominal
            },
        ),
        light(
            "intensity ×1.6",
            Lighting {
                intensity: 1.6 * nominal.intensity,
                ..nominal
            },
        ),
        light(
            "warm light",
            Lighting {
                colour: warm,
                ..nominal
            },
        ),
        light(
            "low light angle (16°)",
            Lighting {
                direction: Vector3::new(1.0, 0.3, -0.3),
                ..nominal
            },
        ),
        camera(
            "noise 8/255",
            RenderConfig {
                noise: Some(SensorNoise {
                    sigma: 8.0 / 255.0,
                    seed: 1,
                }),
                ..base()
            },
        ),
        camera(
            "defocus 2 px",
            RenderConfig {
                defocus: Some(Defocus { sigma: 2.0 }),
                ..base()
            },
        ),
        Appearance {
            name: "warm ×0.7 defocus 1.5 noise 6",
            lighting: Lighting {
                colour: warm,
                intensity: 0.7 * nominal.intensity,
                ..nominal
            },
            render: RenderConfig {
                defocus: Some(Defocus { sigma: 1.5 }),
                noise: Some(SensorNoise {
                    sigma: 6.0 / 255.0,
                    seed: 2,
                }),
                ..base()
            },
        },
    ]
}

fn within(cell: &Cell) -> bool {
    let e = Truth::error(cell.testbed());
    e.translation.xy().norm() <= 0.5e-3
        && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
        && e.yaw.abs() <= 0.5f64.to_radians()
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let seed: u64 = match args.iter().position(|a| a == "--seed") {
        Some(i) => {
            let s = args.get(i + 1).context("--seed needs a value")?.parse()?;
            args.drain(i..i + 2);
            s
        }
        None => 300,
    };
    // `--verbose`: every run that claimed success (or would have, without
    // the guard), its outcome and true error, on stderr.
    let verbose = args
        .iter()
        .position(|a| a == "--verbose")
        .map(|i| args.remove(i))
        .is_some();
    let trials: usize = match args.first() {
        Some(a) => a.parse().context("N must be a number of starts")?,
        None => 20,
    };
    let mut config = SupervisedConfig::default();
    config.encoder.outline = Outline::Thresholded;
    println!(
        "| part | appearance | within | converged | false successes without the guard | untrusted | false successes with it | good runs refused |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut totals = [0usize; 6];
    for index in [6, 0, 18] {
        let part = catalogue()[index].clone();
        let scenario = |lighting| -> Result<Scenario> {
            Ok(Scenario::builder()
                .parts(vec![part.clone()])
                .lighting(lighting)
                .seed(seed)
                .build()?)
        };
        let mut cell = Cell::new(
            Testbed::new(scenario(Lighting::default())?)?,
            Renderer::new(base())?,
        );
        Truth::place_tool(cell.testbed_mut(), &approach([0.0; 4]))?;
        let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for a in appearances() {
            let mut cell = Cell::new(
                Testbed::new(scenario(a.lighting)?)?,
                Renderer::new(a.render)?,
            );
            let (mut ok, mut converged, mut false_before, mut untrusted, mut false_after) =
                (0, 0, 0, 0, 0);
            let mut refused_good = 0;
            for _ in 0..trials {
                let start = [
                    rng.random_range(-5e-3..5e-3),
                    rng.random_range(-5e-3..5e-3),
                    rng.random_range(-15e-3..15e-3),
                    rng.random_range(-12f64..12.0).to_radians(),
                ];
                Truth::place_tool(cell.testbed_mut(), &approach(start))?;
                let report = servo.run(&mut cell)?;
                let good = within(&cell);
                ok += usize::from(good);
                // Without the guard, its `Untrusted` would have been `Converged`.
                let claimed = matches!(report.outcome, Outcome::Converged | Outcome::Untrusted);
                if !claimed {
                    continue;
                }
                converged += 1;
                false_before += usize::from(!good);
                if report.outcome == Outcome::Untrusted {
                    untrusted += 1;
                    refused_good += usize::from(good);
                } else {
                    false_after += usize::from(!good);
                }
                if verbose {
                    let e = Truth::error(cell.testbed());
                    eprintln!(
                        "{} {}: {}, within {good}, off {:.2} mm x/y, {:.2} mm z, {:.2}°",
                        part.name,
                        a.name,
                        report.outcome,
                        e.translation.xy().norm() * 1e3,
                        (e.translation.z + DEFAULT_APPROACH) * 1e3,
                        e.yaw.to_degrees(),
                    );
                }
            }
            println!(
                "| {} | {} | {ok}/{trials} | {converged} | {false_before} | {untrusted} | {false_after} | {refused_good} |",
                part.name, a.name
            );
            for (t, v) in totals.iter_mut().zip([
                ok,
                converged,
                false_before,
                untrusted,
                false_after,
                refused_good,
            ]) {
                *t += v;
            }
        }
    }
    println!(
        "| all | all | {} | {} | {} | {} | {} | {} |",
        totals[0], totals[1], totals[2], totals[3], totals[4], totals[5]
    );
    Ok(())
}
