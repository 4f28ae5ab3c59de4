//! Why the parallax check refuses good runs (issue 37): its reading at the
//! true goal under each appearance of `support/appearances.rs`. For each
//! part the default supervised servo is taught on the nominal cell; then,
//! with the tool placed exactly at the goal by `Truth` (and, nominal only,
//! 1 mm below and above it), the check's two probe views are made and read.
//! At the goal the truth's height offset is zero, so whatever a reader
//! reads there is its own bias under that appearance, which the check adds
//! to every run's height error before comparing with its bound
//! (`ParallaxConfig::max_height_error`).
//!
//! Two readers of the same views, each in mm of tool z (down):
//! - *check*: the check's own (`ParallaxCheck::height_offset`: the
//!   sub-pixel coverage centres of the servo's silhouette at the servo's
//!   own, Otsu, threshold);
//! - *low cut*: the same centres of each view's own silhouette cut at the
//!   fixed `vision::subpixel_area::LOW_THRESHOLD`, a candidate reader
//!   (`docs/results/honesty.md`), scaled from this example's nominal
//!   views at ±1 mm;
//!
//! and, in degrees of tool turn, the check's second reading of the turn
//! (`ParallaxCheck::yaw_offset`: the part's edge directions), with the
//! nominal view turned by 0.6° beside, where the part's edges read one.
//!
//! `cargo run --release --example parallax_bias [-- PART ...]` (catalogue
//! indices or `disc` for the catalogue example's notched disc, default
//! every catalogue part; scene seed 100 + position in the list, as
//! the catalogue example's). Prints one Markdown row per part and
//! appearance, then how many part-appearances each reader reads beyond
//! 0.2, 0.3 and 0.5 mm.

#[path = "support/appearances.rs"]
mod appearances;
#[path = "support/user_parts.rs"]
// The L-bracket is the catalogue example's; only the disc is read here.
#[allow(dead_code)]
mod user_parts;
// Only the goal is placed here, no coarse start.
#[allow(dead_code)]
#[path = "support/coarse_start.rs"]
mod coarse_start;

use anyhow::{Context, Result, bail};
use appearances::appearances;
use coarse_start::approach;
use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::Vector2;
use eyeinhand::prelude::*;
use eyeinhand::servo::{
    Guard, GuardKind, ParallaxCheck, SupervisedConfig, SupervisedServo, ToolMotion,
};
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::{Lighting, render::Renderer};
use eyeinhand::vision::subpixel_area::LOW_THRESHOLD;
use eyeinhand::vision::{Mask, PreprocessorConfig, Threshold, subpixel_coverage};

/// The probe views at the pose the tool is at, the tool back after.
struct Views {
    plus: (RgbImage, Mask),
    minus: (RgbImage, Mask),
}

/// One pose's readings: the check's height (metres) and the low cut's
/// shift between the views (pixels).
struct Reading {
    check: Option<f64>,
    /// The check's second reading of the turn, radians.
    yaw: Option<f64>,
    low_cut: Option<Vector2<f64>>,
}

/// Both readers on the probe views at the tool's pose.
fn read(cell: &mut Cell, servo: &SupervisedServo, guard: &ParallaxCheck) -> Result<Reading> {
    let mut seen = Vec::new();
    for motion in guard.probes() {
        cell.move_tool(&motion)?;
        let image = cell.grab()?;
        let (silhouette, _) = servo.encoder().observe(&image)?;
        seen.push((image, silhouette));
        cell.move_tool(&ToolMotion::from_isometry(&motion.to_isometry().inverse()))?;
    }
    let minus = seen.pop().context("two probes")?;
    let plus = seen.pop().context("two probes")?;
    let views = Views { plus, minus };
    let plus = (&views.plus.0, &views.plus.1);
    let minus = (&views.minus.0, &views.minus.1);
    let check = guard.height_offset(plus, minus)?;
    let yaw = guard.yaw_offset(plus, minus)?;
    // The servo's front end with its threshold replaced.
    let cut = PreprocessorConfig {
        threshold: Threshold::Fixed(LOW_THRESHOLD),
        hysteresis: false,
        ..*servo.encoder().front_end().config()
    };
    let front = Preprocessor::new(cut)?;
    let centre = |(image, _): &(RgbImage, Mask)| -> Result<Option<Vector2<f64>>> {
        let balanced = servo.encoder().balance().and_then(|b| b.apply(image));
        let image = balanced.as_ref().unwrap_or(image);
        let own = front.silhouette(image)?;
        let c = subpixel_coverage(image, &own, cut.radius, &cut.threshold)?;
        Ok(c.centroid().map(|c| c.coords))
    };
    let low_cut = match (centre(&views.plus)?, centre(&views.minus)?) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    Ok(Reading {
        check,
        yaw,
        low_cut,
    })
}

fn main() -> Result<()> {
    let mut parts = catalogue();
    parts.push(user_parts::notched_disc()?);
    let disc = parts.len() - 1;
    let chosen: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| {
            if s == "disc" {
                Ok(disc)
            } else {
                s.parse::<usize>()
            }
        })
        .collect::<Result<_, _>>()?;
    let chosen = if chosen.is_empty() {
        (0..disc).collect()
    } else {
        chosen
    };
    println!(
        "| part | appearance | check, mm | low cut, mm | edges' turn, ° |\n|---|---|---|---|---|"
    );
    // Part-appearances read beyond 0.2, 0.3 and 0.5 mm, per reader; the
    // edges' turn beyond 0.2°, 0.3° and 0.5°.
    let limits = [0.2e-3, 0.3e-3, 0.5e-3];
    let (mut beyond, mut cells) = ([[0usize; 3]; 2], 0usize);
    let (mut turned, mut reads_turn) = ([0usize; 3], 0usize);
    for (k, &i) in chosen.iter().enumerate() {
        let Some(part) = parts.get(i) else {
            bail!("no catalogue part {i}");
        };
        let scene = |lighting: Lighting| {
            Scenario::builder()
                .parts(vec![part.clone()])
                .lighting(lighting)
                .seed(100 + k as u64)
                .build()
        };
        let mut cell = Cell::new(
            Testbed::new(scene(Lighting::default())?)?,
            Renderer::new(RenderConfig::default())?,
        );
        Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
        let config = SupervisedConfig::default();
        let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config)?;
        let guard = servo
            .guards()
            .iter()
            .find_map(|g| match g {
                GuardKind::Parallax(p) => Some(p.clone()),
                _ => None,
            })
            .context("the default servo holds a parallax check")?;
        match guard.yaw_reading() {
            Some(y) => eprintln!(
                "{}: edges read the turn, fold {}, slope {:.3}, spread {:.3}°",
                part.name,
                eyeinhand::vision::FOLDS[y.fold],
                y.per_yaw,
                y.spread.to_degrees()
            ),
            None => eprintln!("{}: edges read no turn", part.name),
        }
        let at_turned = |cell: &mut Cell, dz: f64, turn: f64| -> Result<Reading> {
            Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, dz, turn))?;
            read(cell, &servo, &guard)
        };
        let at = |cell: &mut Cell, dz: f64| at_turned(cell, dz, 0.0);
        // The low cut's direction and scale, from the nominal views.
        let goal = at(&mut cell, 0.0)?.low_cut.context("goal")?;
        let lower = at(&mut cell, 1e-3)?;
        let higher = at(&mut cell, -1e-3)?;
        let direction = goal.normalize();
        let shift = |r: &Reading| r.low_cut.map(|s| s.dot(&direction));
        let per_metre =
            (shift(&lower).context("lower")? - shift(&higher).context("higher")?) / 2e-3;
        let height = |r: &Reading| shift(r).map(|s| (s - goal.norm()) / per_metre);
        let mm = |v: Option<f64>| v.map_or("no part".to_string(), |v| format!("{:+.2}", v * 1e3));
        let deg =
            |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{:+.2}", v.to_degrees()));
        let turned_by = at_turned(&mut cell, 0.0, 0.6f64.to_radians())?;
        for (name, r) in [
            ("nominal, 1 mm low", &lower),
            ("nominal, 1 mm high", &higher),
            ("nominal, turned 0.6°", &turned_by),
        ] {
            println!(
                "| {} | {name} | {} | {} | {} |",
                part.name,
                mm(r.check),
                mm(height(r)),
                deg(r.yaw)
            );
        }
        let mut renderer = Some(cell.into_parts().1);
        for c in std::iter::once(None).chain(appearances().into_iter().map(Some)) {
            let (name, lighting, render) = match &c {
                None => ("nominal", Lighting::default(), RenderConfig::default()),
                Some(c) => (c.name, c.lighting, c.render.clone()),
            };
            let renderer = match renderer.take() {
                Some(r) => r,
                None => Renderer::new(render)?,
            };
            let mut seen = Cell::new(Testbed::new(scene(lighting)?)?, renderer);
            let r = at(&mut seen, 0.0)?;
            println!(
                "| {} | {name} | {} | {} | {} |",
                part.name,
                mm(r.check),
                mm(height(&r)),
                deg(r.yaw)
            );
            if c.is_some() {
                cells += 1;
                if let Some(t) = r.yaw {
                    reads_turn += 1;
                    for (n, l) in turned.iter_mut().zip([0.2f64, 0.3, 0.5]) {
                        *n += usize::from(t.abs() > l.to_radians());
                    }
                }
                for (b, v) in beyond.iter_mut().zip([r.check, height(&r)]) {
                    for (n, l) in b.iter_mut().zip(limits) {
                        // A reading without a part counts as beyond.
                        *n += usize::from(v.is_none_or(|v| v.abs() > l));
                    }
                }
            }
        }
    }
    for (name, b) in ["check", "low cut"].iter().zip(beyond) {
        println!(
            "\n{name}: of {cells} part-appearances, read beyond 0.2 mm {}, 0.3 mm {}, 0.5 mm {}",
            b[0], b[1], b[2]
        );
    }
    println!(
        "\nedges' turn: of {reads_turn} part-appearances read, beyond 0.2° {}, 0.3° {}, 0.5° {}",
        turned[0], turned[1], turned[2]
    );
    Ok(())
}
