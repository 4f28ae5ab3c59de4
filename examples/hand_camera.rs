//! The paper's Fig. 3: the hand camera's view of a cube before and after
//! fine-positioning. The "after" pose is the grasp pose straight above the
//! yellow cube; the "before" pose is off by a known offset (25 mm, 15 mm,
//! 40 mm higher, turned 20°). Both views are written as PNG under `out/`.
//!
//! `cargo run --example hand_camera [-- --record PATH]`: with `--record`,
//! the two views (with their silhouettes and the camera poses) and the top
//! view also go to an MCAP file for Foxglove.

#[path = "../tests/render_scene/mod.rs"]
mod render_scene;

use anyhow::Context;
use eyeinhand::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use eyeinhand::record::{self, Recorder};
use eyeinhand::servo::{Cycle, Observer};
use eyeinhand::sim::render::{Intrinsics, RenderConfig, Renderer, hand_camera, overview_camera};
use eyeinhand::vision::Preprocessor;
use render_scene::{cell, tool_pose_over};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mut recorder = match args.iter().position(|a| a == "--record") {
        Some(i) => Some(Recorder::create(
            args.get(i + 1).context("--record needs a PATH")?,
        )?),
        None => None,
    };
    let front_end = Preprocessor::default();
    let mut renderer = Renderer::new(RenderConfig::default())?;
    println!("adapter: {}", renderer.adapter());
    // The camera sits 4 cm beside the tool axis, tilted to look at the
    // space between the jaws 20 cm ahead (Fig. 2).
    let mount = Isometry3::from_parts(
        Vector3::new(0.0, -0.04, 0.0).into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -(0.04f64).atan2(0.2)),
    );
    let intrinsics = Intrinsics::default();
    let goal = tool_pose_over(0.0, 0.0, 0.2, 0.3);
    let offset = Isometry3::new(
        Vector3::new(0.025, 0.015, -0.04),
        Vector3::new(0.0, 0.0, 20f64.to_radians()),
    );
    std::fs::create_dir_all("out").context("creating out/")?;
    for (index, (name, tool)) in [("before", goal * offset), ("after", goal)]
        .into_iter()
        .enumerate()
    {
        let scene = cell(7, hand_camera(&tool, &mount, &intrinsics));
        let path = format!("out/fig3_{name}.png");
        let image = renderer.render(&scene)?;
        image
            .save(&path)
            .with_context(|| format!("writing {path}"))?;
        println!("wrote {path}");
        if let Some(r) = recorder.as_mut() {
            let silhouette = front_end.silhouette(&image)?;
            r.cycle(&Cycle {
                index,
                image: &image,
                silhouette: &silhouette,
                state: None,
                motion: None,
            });
            r.transforms(
                record::TF,
                &[
                    (record::WORLD_FRAME, "tool", tool),
                    (
                        record::WORLD_FRAME,
                        record::HAND_CAMERA_FRAME,
                        scene.camera.pose,
                    ),
                ],
            )?;
        }
    }
    // And the top view of the §8 recognition step (Fig. 15a).
    let top = overview_camera(&render_scene::on_table(0.01, 0.0), 0.45, &intrinsics);
    let overview = renderer.render(&cell(7, top))?;
    overview.save("out/overview.png")?;
    println!("wrote out/overview.png");
    if let Some(r) = recorder {
        let mut r = r;
        r.png(record::OVERVIEW_IMAGE, "overview_camera", &overview)?;
        let summary = r.finish()?;
        println!(
            "recorded {} messages: open the file in Foxglove",
            summary.messages
        );
    }
    Ok(())
}
