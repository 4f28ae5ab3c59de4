//! The image front end on one image: `cargo run --release --example
//! silhouette [-- IMAGE.png] [--record PATH]`.
//!
//! Without an argument it synthesises a seeded hand-camera-like view (a
//! coloured slat with a specular highlight and a cube on a grey, granular
//! table) and writes it to `out/input.png`. It then runs the default
//! front end, writes every stage of the paper's Fig. 4 (`out/filtered.png`,
//! `out/maxdiff.png`, `out/binary.png`, `out/cleaned.png`) and the final
//! silhouette `out/mask.png`, and prints the geometric features (and, for
//! the synthetic view, their error against the known pose). With
//! `--record PATH`, the image, its silhouette and its state also go to an
//! MCAP file for Foxglove (one cycle).

use anyhow::{Context, Result};
use eyeinhand::prelude::*;
#[cfg(feature = "record")]
use eyeinhand::servo::{Cycle, Observer, State};
use eyeinhand::vision::SyntheticScene;
use std::path::Path;
use std::time::Instant;

fn main() -> Result<()> {
    let out = Path::new("out");
    std::fs::create_dir_all(out).context("creating out/")?;
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let record = match args.iter().position(|a| a == "--record") {
        Some(i) => {
            let path = args.get(i + 1).context("--record needs a PATH")?.clone();
            args.drain(i..i + 2);
            Some(path)
        }
        None => None,
    };
    let (image, scene) = match args.first().cloned() {
        Some(path) => {
            let image = eyeinhand::image::open(&path)
                .with_context(|| format!("reading {path}"))?
                .to_rgb8();
            (image, None)
        }
        None => {
            let scene = SyntheticScene::hand_camera(640, 480, 7);
            let image = scene.render();
            image.save(out.join("input.png"))?;
            println!("synthesised a 640×480 hand-camera view: out/input.png");
            (image, Some(scene))
        }
    };

    let front_end = Preprocessor::default();
    let start = Instant::now();
    let mask = front_end.silhouette(&image)?;
    let features = front_end.features(&mask);
    let elapsed = start.elapsed();

    let stages = front_end.stages(&image)?;
    stages.filtered.save(out.join("filtered.png"))?;
    stages.max_diff.save(out.join("maxdiff.png"))?;
    stages.binary.to_luma().save(out.join("binary.png"))?;
    stages.cleaned.to_luma().save(out.join("cleaned.png"))?;
    mask.to_luma().save(out.join("mask.png"))?;
    println!(
        "{}×{} image, threshold {} → mask with {} pixels: out/mask.png ({:.2} ms)",
        image.width(),
        image.height(),
        stages.threshold,
        mask.count(),
        elapsed.as_secs_f64() * 1e3
    );

    if let Some(path) = &record {
        #[cfg(feature = "record")]
        {
            let mut r = eyeinhand::record::Recorder::create(path)?;
            let state = features.map(|f| State {
                centroid: f.centroid,
                area: f.area,
                orientation: f.orientation.unwrap_or(0.0),
                touches_border: false,
            });
            r.cycle(&Cycle {
                index: 0,
                image: &image,
                silhouette: &mask,
                state: state.as_ref(),
                motion: None,
            });
            r.finish()?;
            println!("recorded to {path}: open it in Foxglove");
        }
        #[cfg(not(feature = "record"))]
        anyhow::bail!("--record {path} needs the feature `record`");
    }

    let Some(f) = features else {
        println!("no part in view");
        return Ok(());
    };
    println!("area        {} px", f.area);
    println!("centroid    ({:.2}, {:.2}) px", f.centroid.x, f.centroid.y);
    match f.orientation {
        Some(theta) => println!("orientation {:.2}°", theta.to_degrees()),
        None => println!("orientation none (too round)"),
    }
    println!("elongation  {:.3}", f.elongation);
    if let (Some(scene), Some(theta)) = (scene, f.orientation) {
        let slat = &scene.parts[0];
        println!(
            "truth       centroid ({:.2}, {:.2}) px, axis {:.2}°: errors {:.3} px, {:.3}°",
            slat.centre.x,
            slat.centre.y,
            slat.angle.to_degrees(),
            (f.centroid - slat.centre).norm(),
            (theta - slat.angle).abs().to_degrees()
        );
    }
    Ok(())
}
