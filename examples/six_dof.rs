//! Six degrees of freedom: the cascade of Fig. 10 (paper §6.2) on a slat,
//! a cube and a nut.
//!
//! For each part: teach a [`CascadeServo`] at the goal (the operator brings
//! the gripper there once, through `Truth`), then fine-position from N
//! seeded starts off in all six degrees of freedom (±5 mm x/y, ±15 mm
//! height, ±12° θ, ±8° tilt about the tool's x and y axes) with the hand
//! camera alone, descend and grasp physically. `Truth` only places the
//! starts and scores. Prints per stage the images used and the error after
//! it, a success table, and draws the six errors over the images of the
//! first run as `out/six_dof/<part>.png`.
//!
//! With `--record PATH`, run 0 of every part goes to an MCAP file for
//! Foxglove (images, silhouettes, states, motions, transforms, truth).
//!
//! `cargo run --release --example six_dof [-- N] [--mount SEED] [--record PATH]` (default
//! N = 20; `--mount SEED` changes the camera mount by up to 10 mm and
//! 0.1 rad per axis from SEED and re-teaches: no calibration).

#[path = "support/record_arg.rs"]
mod record_arg;

use anyhow::{Context, Result};
use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::record::Recorded;
use eyeinhand::servo::Observer;
use eyeinhand::servo::cascade::{CascadeConfig, CascadeServo, Stage};
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::render::RenderError;
use eyeinhand::sim::{DEFAULT_APPROACH, SimError, random_camera_mount};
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
    fn joint_positions(&self) -> Vec<f64> {
        self.cell.joint_positions()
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

fn plot(path: &str, title: &str, trajectory: &[[f64; 6]], trace: &[Option<Stage>]) -> Result<()> {
    let root = BitMapBackend::new(path, (900, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let n = trajectory.len().max(2);
    let top = trajectory
        .iter()
        .flat_map(|e| e.iter().map(|v| v.abs()))
        .fold(1.0f64, f64::max);
    let mut chart = ChartBuilder::on(&root)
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
    // The active stage of each image, as a marker row at the bottom.
    chart.draw_series(trace.iter().enumerate().filter_map(|(i, s)| {
        s.map(|s| {
            let c = match s {
                Stage::Perspective => CYAN,
                Stage::Translation => RED,
                Stage::Rotation => MAGENTA,
                Stage::Height => GREEN,
            };
            Circle::new((i, -0.9 * top), 4, c.filled())
        })
    }))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut recorder = record_arg::recorder(&mut args)?;
    let mount = match args.iter().position(|a| a == "--mount") {
        Some(i) => {
            let seed: u64 = args
                .get(i + 1)
                .context("--mount needs a seed")?
                .parse()
                .context("--mount SEED")?;
            Some(random_camera_mount(seed, 0.01, 0.1))
        }
        None => None,
    };
    let trials: usize = match args.first().filter(|a| !a.starts_with("--")) {
        Some(a) => a.parse().context("N must be a number of starts")?,
        None => 20,
    };
    if mount.is_some() {
        println!(
            "camera mount changed (up to 10 mm and 0.1 rad per axis): re-taught, not calibrated"
        );
    }
    std::fs::create_dir_all("out/six_dof")?;
    let parts = catalogue();
    let mut renderer = Some(Renderer::new(RenderConfig::default())?);
    let mut table = Vec::new();
    for index in [6, 0, 17] {
        let part = parts[index].clone();
        let mut builder = Scenario::builder().parts(vec![part.clone()]).seed(100);
        if let Some(m) = mount {
            builder = builder.camera_mount(m);
        }
        let scenario = builder.build()?;
        let mut cell = Cell::new(
            Testbed::new(scenario)?,
            renderer.take().context("renderer")?,
        );
        Truth::place_tool(cell.testbed_mut(), &approach([0.0; 6]))?;
        let taught = std::time::Instant::now();
        let servo = CascadeServo::teach(
            &mut cell,
            Preprocessor::default(),
            &CascadeConfig::default(),
        )?;
        println!(
            "{}: taught from {} images ({} for x/y/θ/height, orientation by {}) in {:.1} s",
            part.name,
            servo.teaching_images(),
            servo.planar().teaching_images(),
            servo.planar().encoder().source(),
            taught.elapsed().as_secs_f64()
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut ok, mut converged, mut grasped) = (0, 0, 0);
        let mut images = Vec::new();
        // Per stage: images used, and the error it corrects after its last visit.
        let mut used = vec![Vec::new(); 4];
        let mut after = vec![Vec::new(); 4];
        let ran = std::time::Instant::now();
        for trial in 0..trials {
            let start = [
                rng.random_range(-5e-3..5e-3),
                rng.random_range(-5e-3..5e-3),
                rng.random_range(-15e-3..15e-3),
                rng.random_range(-12f64..12.0).to_radians(),
                rng.random_range(-8f64..8.0).to_radians(),
                rng.random_range(-8f64..8.0).to_radians(),
            ];
            Truth::place_tool(cell.testbed_mut(), &approach(start))?;
            let mut scored = Scored {
                cell: &mut cell,
                trajectory: Vec::new(),
            };
            let report = match recorder.as_mut() {
                Some(r) if trial == 0 => {
                    r.robot_description(scored.cell.testbed())?;
                    let mut seen = Recorded::new(&mut scored, r, Preprocessor::default())
                        .after_grab(|s: &Scored, r| r.testbed(s.cell.testbed()));
                    let report = servo.run(&mut seen)?;
                    seen.recorder()
                        .stage(&format!("{}: run 0", part.name), &report.servo);
                    report
                }
                _ => servo.run(&mut scored)?,
            };
            let trajectory = scored.trajectory;
            for (k, stage) in Stage::ALL.into_iter().enumerate() {
                used[k].push(report.images_in(stage) as f64);
                let last = report.trace.iter().rposition(|s| *s == Some(stage));
                if let Some(e) = last.and_then(|i| trajectory.get(i + 1)) {
                    after[k].push(match stage {
                        Stage::Perspective => e[4].hypot(e[5]),
                        Stage::Translation => e[0].hypot(e[1]),
                        Stage::Rotation => e[3].abs(),
                        Stage::Height => e[2].abs(),
                    });
                }
            }
            let e = Truth::error(cell.testbed());
            let good = e.translation.xy().norm() <= 0.5e-3
                && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
                && e.yaw.abs() <= 0.5f64.to_radians()
                && e.tilt <= 0.5f64.to_radians();
            if !good || report.servo.images > 12 {
                // The active stage per image: p(erspective), x(/y), θ, h(eight).
                let trace: String = report
                    .trace
                    .iter()
                    .map(|s| s.map_or('-', |s| s.name().chars().next().unwrap_or('?')))
                    .collect();
                println!(
                    "  run {trial}: {} after {} images ({trace}), off by {:.2} mm x/y, {:.2} mm z, {:.2}° θ, {:.2}° tilt",
                    report.servo.outcome,
                    report.servo.images,
                    e.translation.xy().norm() * 1e3,
                    (e.translation.z + DEFAULT_APPROACH) * 1e3,
                    e.yaw.to_degrees(),
                    e.tilt.to_degrees()
                );
            }
            ok += usize::from(good);
            converged += usize::from(report.converged());
            images.push(report.servo.images as f64);
            if trial == 0 {
                let tag = if mount.is_some() { "-mount" } else { "" };
                let path = format!("out/six_dof/{}{tag}.png", part.name);
                plot(
                    &path,
                    &format!("{}: the six errors over the images of run 0", part.name),
                    &trajectory,
                    &report.trace,
                )?;
                println!("  run 0 drawn to {path}");
            }
            // A descent the table stops is a failed grasp.
            if cell.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).is_ok() {
                grasped += usize::from(cell.testbed_mut().grasp().success);
            }
            cell.testbed_mut().reset()?;
        }
        println!("  {trials} runs in {:.1} s", ran.elapsed().as_secs_f64());
        for (k, stage) in Stage::ALL.into_iter().enumerate() {
            let unit = if matches!(stage, Stage::Translation | Stage::Height) {
                "mm"
            } else {
                "°"
            };
            println!(
                "  {:<11} median {:.0} images (mean {:.1}); its error after its last visit: {}",
                stage.name(),
                median(used[k].clone()),
                used[k].iter().sum::<f64>() / trials.max(1) as f64,
                if after[k].is_empty() {
                    String::from("never visited")
                } else {
                    format!("median {:.3} {unit}", median(after[k].clone()))
                },
            );
        }
        table.push((
            part.name.clone(),
            servo.teaching_images(),
            ok,
            converged,
            grasped,
            median(images),
        ));
        renderer = Some(cell.into_parts().1);
    }
    println!("\npart          teach  within 0.5 mm/0.5°/0.5°  converged  grasped  median images");
    for (name, teach, ok, converged, grasped, images) in table {
        println!(
            "{name:<13} {teach:>5}  {:>12}/{trials:<11} {converged:>6}/{trials:<3} {grasped:>4}/{trials:<3} {images:>6.0}",
            ok
        );
    }
    record_arg::finish(recorder)?;
    Ok(())
}
