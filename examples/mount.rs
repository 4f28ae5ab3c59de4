//! The mount check on the simulated cell (issue 38): the gripper's fingers in
//! the hand camera's view tell a moved camera from a moved part.
//!
//! `cargo run --release --all-features --example mount`: taught at the goal
//! view of seeded cells (with the images of a sweep over the coarse-start
//! range), the check reads every image of seeded coarse starts
//! - under the appearance changes of the robust-default work and with the
//!   fingers opened and closed (each a false alarm if it fires), and
//! - with the camera's mount changed by ×0.1, ×0.25, ×0.5 and ×1 of a bump of
//!   (7, −6, 5) mm and (6°, −6°, 6°) (10.5 mm, 10.4°) and by 20 seeded random
//!   mounts (each a miss if it does not fire).
//!
//! Prints the table of `docs/results/mount.md`.

#[path = "support/coarse_start.rs"]
mod coarse_start;

use coarse_start::{approach, coarse_start};
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::servo::{HandCamera, MountCheck, MountCheckConfig};
use eyeinhand::sim::render::{Defocus, RenderConfig, Renderer, SensorNoise, Soiling};
use eyeinhand::sim::{Cell, Lighting, Scenario, Testbed, Truth, default_camera_mount};
use rand::{Rng, SeedableRng};

/// Cells (scenario seeds), and coarse starts read in each condition.
const CELLS: [u64; 3] = [3, 11, 29];
const STARTS: usize = 8;

/// The large bump: translation in metres and rotation vector in radians, in
/// the camera frame.
fn bump(scale: f64) -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(0.007, -0.006, 0.005) * scale,
        Vector3::new(6f64, -6.0, 6.0).map(f64::to_radians) * scale,
    )
}

/// A seeded random mount change: up to 1.5 mm and 1.5° about each axis.
fn random_change(seed: u64) -> Isometry3<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut u = |a: f64| rng.random_range(-a..=a);
    let t = Vector3::new(u(1.5e-3), u(1.5e-3), u(1.5e-3));
    let r = Vector3::new(u(1.5), u(1.5), u(1.5)).map(f64::to_radians);
    Isometry3::new(t, r)
}

fn cell(
    seed: u64,
    mount: Isometry3<f64>,
    lighting: Lighting,
    render: RenderConfig,
) -> anyhow::Result<Cell> {
    let scenario = Scenario::builder()
        .seed(seed)
        .camera_mount(mount)
        .lighting(lighting)
        .build()?;
    Ok(Cell::new(Testbed::new(scenario)?, Renderer::new(render)?))
}

/// The teaching sweep's poses: the goal and the corners of the coarse range.
fn sweep() -> Vec<Isometry3<f64>> {
    let mut poses = Vec::new();
    for (dx, dy) in [(-5e-3, -5e-3), (5e-3, -5e-3), (-5e-3, 5e-3), (5e-3, 5e-3)] {
        for (dz, th) in [(-15e-3, -12f64), (15e-3, 12.0)] {
            poses.push(approach(dx, dy, dz, th.to_radians()));
        }
    }
    poses
}

fn teach(seed: u64) -> anyhow::Result<MountCheck> {
    let mut c = cell(
        seed,
        default_camera_mount(),
        Lighting::default(),
        RenderConfig::default(),
    )?;
    Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
    let goal = c.grab()?;
    let mut teaching = Vec::new();
    for p in sweep() {
        Truth::place_tool(c.testbed_mut(), &p)?;
        teaching.push(c.grab()?);
    }
    Ok(MountCheck::teach(
        &goal,
        &teaching,
        MountCheckConfig::default(),
    )?)
}

/// How many of the starts' images the check calls changed, and the largest
/// shift (px) and turn (°) it read.
fn read(
    check: &MountCheck,
    c: &mut Cell,
    seed: u64,
    opening: Option<f64>,
) -> anyhow::Result<(usize, f64, f64, f64)> {
    let (mut fired, mut shift, mut shift_y, mut turn) = (0, 0f64, 0f64, 0f64);
    for trial in 0..STARTS {
        Truth::place_tool(c.testbed_mut(), &coarse_start(seed, trial))?;
        if let Some(w) = opening {
            c.testbed_mut().open_gripper(w);
        }
        let r = check.measure(&c.grab()?)?;
        fired += usize::from(r.changed);
        shift = shift.max(r.shift[0].abs());
        shift_y = shift_y.max(r.shift[1].abs());
        turn = turn.max(r.turn.abs().to_degrees());
    }
    Ok((fired, shift, shift_y, turn))
}

fn main() -> anyhow::Result<()> {
    let checks: Vec<MountCheck> = CELLS.iter().map(|&s| teach(s)).collect::<Result<_, _>>()?;
    let nominal = Lighting::default();
    let sensor = RenderConfig::default();
    let appearances: Vec<(&str, Lighting, RenderConfig, Option<f64>)> = vec![
        ("nominal", nominal, sensor.clone(), None),
        (
            "intensity ×0.5",
            Lighting {
                intensity: 0.5,
                ..nominal
            },
            sensor.clone(),
            None,
        ),
        (
            "intensity ×1.5",
            Lighting {
                intensity: 1.5,
                ..nominal
            },
            sensor.clone(),
            None,
        ),
        (
            "warm light",
            Lighting {
                color: [1.0, 0.8, 0.55],
                ..nominal
            },
            sensor.clone(),
            None,
        ),
        (
            "low light angle",
            Lighting {
                direction: Vector3::new(1.0, 0.3, -0.35),
                ..nominal
            },
            sensor.clone(),
            None,
        ),
        (
            "sensor noise",
            nominal,
            RenderConfig {
                noise: Some(SensorNoise::default()),
                ..sensor.clone()
            },
            None,
        ),
        (
            "defocus 1 px",
            nominal,
            RenderConfig {
                defocus: Some(Defocus { sigma: 1.0 }),
                ..sensor.clone()
            },
            None,
        ),
        (
            "defocus 2 px",
            nominal,
            RenderConfig {
                defocus: Some(Defocus { sigma: 2.0 }),
                ..sensor.clone()
            },
            None,
        ),
        (
            "soiling",
            nominal,
            RenderConfig {
                soiling: Some(Soiling::default()),
                ..sensor.clone()
            },
            None,
        ),
        ("fingers closed", nominal, sensor.clone(), Some(0.0)),
        ("fingers open 30 mm", nominal, sensor.clone(), Some(0.03)),
        (
            "fingers fully open",
            nominal,
            sensor.clone(),
            Some(f64::INFINITY),
        ),
    ];
    println!(
        "| appearance (taught mount) | false alarms | largest x shift read, px | largest y shift read, px | largest turn read, ° |"
    );
    println!("|---|---|---|---|---|");
    let mut alarms = 0;
    for (name, lighting, render, opening) in appearances {
        let (mut fired, mut shift, mut shift_y, mut turn) = (0, 0f64, 0f64, 0f64);
        for (check, &seed) in checks.iter().zip(&CELLS) {
            let mut c = cell(seed, default_camera_mount(), lighting, render.clone())?;
            let (f, s, sy, t) = read(check, &mut c, seed, opening)?;
            fired += f;
            shift = shift.max(s);
            shift_y = shift_y.max(sy);
            turn = turn.max(t);
        }
        alarms += fired;
        println!(
            "| {name} | {fired} / {} | {shift:.2} | {shift_y:.2} | {turn:.2} |",
            CELLS.len() * STARTS
        );
    }
    println!();
    println!(
        "| mount change | translation, mm | rotation, ° | detected | smallest shift read, px |"
    );
    println!("|---|---|---|---|---|");
    let mut changes: Vec<(String, Isometry3<f64>)> = [0.1, 0.25, 0.5, 1.0]
        .into_iter()
        .map(|s| (format!("bump ×{s}"), bump(s)))
        .collect();
    changes.extend((0..20).map(|k| (format!("random {k}"), random_change(1000 + k))));
    let (mut detected, mut total) = (0, 0);
    for (name, change) in &changes {
        let (mut fired, mut least) = (0, f64::INFINITY);
        for (check, &seed) in checks.iter().zip(&CELLS) {
            let mut c = cell(
                seed,
                default_camera_mount() * change,
                nominal,
                sensor.clone(),
            )?;
            for trial in 0..STARTS {
                Truth::place_tool(c.testbed_mut(), &coarse_start(seed, trial))?;
                let r = check.measure(&c.grab()?)?;
                fired += usize::from(r.changed);
                least = least.min(r.shift[0].hypot(r.shift[1]));
            }
        }
        detected += fired;
        total += CELLS.len() * STARTS;
        println!(
            "| {name} | {:.2} | {:.2} | {fired} / {} | {least:.2} |",
            change.translation.vector.norm() * 1e3,
            change.rotation.angle().to_degrees(),
            CELLS.len() * STARTS
        );
    }
    println!();
    println!("false alarms {alarms}; detected {detected} of {total}");
    Ok(())
}
