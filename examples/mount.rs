//! The mount check on the simulated cell (issue 38): the gripper's fingers in
//! the hand camera's view tell a moved camera from a moved part.
//!
//! `cargo run --release --all-features --example mount [-- --sweepless | --check]`
//! (`--sweepless`: the servo table of IBVS and the Q-learner alone; `--check`: the
//! tables of the check alone): taught at the goal
//! view of seeded cells (with the images of a sweep over the coarse-start
//! range), the check reads every image of seeded coarse starts
//! - under the appearance changes of the robust-default work and with the
//!   fingers opened and closed (each a false alarm if it fires), and
//! - with the camera's mount changed by ×0.1, ×0.25, ×0.5 and ×1 of a bump of
//!   (7, −6, 5) mm and (6°, −6°, 6°) (10.5 mm, 10.4°) and by 20 seeded random
//!   mounts (each a miss if it does not fire).
//!
//! Then each servo (supervised, Q-learning, the six-DOF cascade and its RL
//! cascade, IBVS),
//! taught on the slat's cell under the taught mount, runs seeded starts
//! under the taught mount and every changed one: how often the run ends
//! `MountChanged`, and how often it claims `Converged` while `Truth` has the
//! tool outside 0.5 mm / 0.5° (a false success).
//!
//! Prints the tables of `docs/results/mount.md`.

#[path = "support/coarse_start.rs"]
mod coarse_start;

use coarse_start::{approach, coarse_start};
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::servo::ibvs::{Calibration, IbvsConfig, IbvsServo};
use eyeinhand::servo::mount::{Recovering, Recovery, RecoveryConfig};
use eyeinhand::servo::reinforce::{ReinforceConfig, ReinforceServo, WarmStartConfig};
use eyeinhand::servo::{
    CascadeConfig, CascadeServo, EncoderConfig, HandCamera, MountCheck, MountCheckConfig, Outcome,
    ReinforceCascadeConfig, ReinforceCascadeServo, Servo, SupervisedConfig, SupervisedServo,
};
use eyeinhand::sim::parts::catalogue;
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

/// The mount changes: the bump's four sizes, then the 20 random mounts.
fn changes() -> Vec<(String, Isometry3<f64>)> {
    let mut changes: Vec<(String, Isometry3<f64>)> = [0.1, 0.25, 0.5, 1.0]
        .into_iter()
        .map(|s| (format!("bump ×{s}"), bump(s)))
        .collect();
    changes.extend((0..20).map(|k| (format!("random {k}"), random_change(1000 + k))));
    changes
}

fn main() -> anyhow::Result<()> {
    // `--sweepless`: the servo table alone, for the servos whose mount
    // check comes from a short sweep of its own (IBVS, the Q-learner).
    if std::env::args().any(|a| a == "--sweepless") {
        return servos(&changes(), true);
    }
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--recover") {
        let which = args.get(i + 1).map_or("all", String::as_str);
        let count = args.get(i + 2).and_then(|n| n.parse().ok()).unwrap_or(24);
        return recoveries(which, &changes()[..count.min(24)]);
    }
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
                colour: [1.0, 0.8, 0.55],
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
    let changes = changes();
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
    println!();
    if std::env::args().any(|a| a == "--check") {
        return Ok(());
    }
    servos(&changes, false)
}

/// The slat's cell of the servo runs, under `mount`.
fn slat_cell(mount: Isometry3<f64>) -> anyhow::Result<Cell> {
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(11)
        .camera_mount(mount)
        .build()?;
    Ok(Cell::new(
        Testbed::new(scenario)?,
        Renderer::new(RenderConfig::default())?,
    ))
}

/// The slat's top face: the plane IBVS is calibrated for.
const SLAT_THICKNESS: f64 = 0.004;

/// IBVS's calibration, exact for the taught mount.
fn true_calibration(testbed: &Testbed) -> anyhow::Result<Calibration> {
    Truth::ibvs_calibration(testbed, SLAT_THICKNESS).ok_or_else(|| anyhow::anyhow!("no target"))
}

/// Seeded starts of the servo runs: ±4 mm, ±10°, at the approach height.
fn servo_start(seed: u64) -> Isometry3<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    approach(
        rng.random_range(-4e-3..4e-3),
        rng.random_range(-4e-3..4e-3),
        0.0,
        rng.random_range(-10f64..10.0).to_radians(),
    )
}

/// Whether the tool is within 0.5 mm and 0.5° of the goal (the height too
/// where the servo controls it).
fn within(cell: &Cell, height: bool) -> bool {
    let e = Truth::error(cell.testbed());
    e.translation.xy().norm() <= 0.5e-3
        && e.yaw.abs() <= 0.5f64.to_radians()
        && (!height || (e.translation.z + eyeinhand::sim::DEFAULT_APPROACH).abs() <= 0.5e-3)
}

/// One servo over the taught mount and every change: (runs, within,
/// mount changed, outside envelope, false successes) per row.
fn servo_rows<S: Servo>(
    servo: &mut S,
    height: bool,
    changes: &[(String, Isometry3<f64>)],
) -> anyhow::Result<Vec<[usize; 5]>> {
    let taught = [("taught mount".to_string(), Isometry3::identity())];
    let mut rows = Vec::new();
    for (k, (_, change)) in taught.iter().chain(changes).enumerate() {
        let mut c = slat_cell(default_camera_mount() * change)?;
        let mut row = [0; 5];
        let starts = if k == 0 { 6 } else { 3 };
        for trial in 0..starts {
            Truth::place_tool(c.testbed_mut(), &servo_start(100 * k as u64 + trial))?;
            let report = servo.run(&mut c)?;
            let ok = within(&c, height);
            row[0] += 1;
            row[1] += usize::from(ok);
            row[2] += usize::from(report.outcome == Outcome::MountChanged);
            row[3] += usize::from(report.outcome == Outcome::OutsideEnvelope);
            row[4] += usize::from(report.converged() && !ok);
        }
        rows.push(row);
    }
    Ok(rows)
}

/// The rows of the servos that teach from a sweep of their own: the
/// supervised servo, the six-DOF cascade and its RL cascade.
fn swept(
    c: &mut Cell,
    changes: &[(String, Isometry3<f64>)],
    table: &mut Vec<(&'static str, Vec<[usize; 5]>)>,
) -> anyhow::Result<()> {
    let front = Preprocessor::default;
    let mut supervised = SupervisedServo::teach(c, front(), &SupervisedConfig::default())?;
    table.push(("supervised", servo_rows(&mut supervised, true, changes)?));
    Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
    let mut cascade = CascadeServo::teach(c, front(), &CascadeConfig::default())?;
    let mut rl_cascade =
        ReinforceCascadeServo::new(cascade.clone(), ReinforceCascadeConfig::default())?;
    table.push(("six-DOF cascade", servo_rows(&mut cascade, true, changes)?));
    table.push((
        "six-DOF RL cascade (learning on)",
        servo_rows(&mut rl_cascade, true, changes)?,
    ));
    Ok(())
}

fn servos(changes: &[(String, Isometry3<f64>)], sweepless: bool) -> anyhow::Result<()> {
    let mut c = slat_cell(default_camera_mount())?;
    Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
    let front = Preprocessor::default;
    let mut table: Vec<(&str, Vec<[usize; 5]>)> = Vec::new();
    if !sweepless {
        swept(&mut c, changes, &mut table)?;
        Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
    }
    let calibration = true_calibration(c.testbed())?;
    let mut ibvs = IbvsServo::teach(&mut c, front(), calibration, IbvsConfig::default())?;
    table.push(("IBVS", servo_rows(&mut ibvs, false, changes)?));
    Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0))?;
    let mut rl = ReinforceServo::teach(
        &mut c,
        front(),
        &EncoderConfig::default(),
        ReinforceConfig::default(),
    )?;
    rl.warm_start(&mut c, &WarmStartConfig::default())?;
    table.push((
        "Q-learning (learning on)",
        servo_rows(&mut rl, false, changes)?,
    ));
    println!(
        "| servo | mount | runs | within 0.5 mm / 0.5° | `MountChanged` | `OutsideEnvelope` | false successes |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, rows) in &table {
        let sum = |from: usize| {
            rows[from..].iter().fold([0; 5], |mut a, r| {
                a.iter_mut().zip(r).for_each(|(a, r)| *a += r);
                a
            })
        };
        let groups = [
            ("taught", rows[..1].iter().fold([0; 5], |_, r| *r)),
            ("bump ×0.1", rows[1]),
            ("bump ×0.25", rows[2]),
            ("bump ×0.5", rows[3]),
            ("bump ×1", rows[4]),
            ("20 random", sum(5)),
        ];
        for (label, r) in groups {
            println!(
                "| {name} | {label} | {} | {} | {} | {} | {} |",
                r[0], r[1], r[2], r[3], r[4]
            );
        }
    }
    Ok(())
}

/// Runs per mount change in the recovery table: the first sees the change.
const RECOVERY_RUNS: usize = 3;

/// One servo with its recovery over the taught mount and every change:
/// (runs, first run `MountChanged`, at the goal and within, false
/// successes, recoveries that ended unrecovered, images of the first run).
fn recovery_rows<S: Servo + Clone>(
    taught: &Recovering<S>,
    height: bool,
    changes: &[(String, Isometry3<f64>)],
) -> anyhow::Result<Vec<[usize; 6]>> {
    let identity = [("taught mount".to_string(), Isometry3::identity())];
    let mut rows = Vec::new();
    for (k, (name, change)) in identity.iter().chain(changes).enumerate() {
        let mut servo = taught.clone();
        let mut c = slat_cell(default_camera_mount() * change)?;
        let mut row = [0; 6];
        for trial in 0..RECOVERY_RUNS {
            Truth::place_tool(c.testbed_mut(), &servo_start(100 * k as u64 + trial as u64))?;
            let r = servo.run(&mut c)?;
            let ok = within(&c, height);
            let e = Truth::error(c.testbed());
            eprintln!(
                "{name} run {trial}: servo {:?}, recovery {:?}, at goal {}, images {}, truth {:.2} mm {:.2}° dz {:.2} mm",
                r.servo.outcome,
                r.recovery.map(|x| (
                    x.result,
                    x.rounds,
                    x.view_change,
                    x.residual.map(|(p, t)| (p * 1e3, t.to_degrees()))
                )),
                r.at_goal,
                r.images,
                e.translation.xy().norm() * 1e3,
                e.yaw.to_degrees(),
                (e.translation.z + eyeinhand::sim::DEFAULT_APPROACH) * 1e3,
            );
            row[0] += 1;
            if trial == 0 {
                row[1] = usize::from(r.servo.outcome == Outcome::MountChanged);
                row[5] = r.images;
            }
            row[2] += usize::from(r.at_goal && ok);
            row[3] += usize::from(r.at_goal && !ok);
            row[4] += usize::from(r.recovery.is_some_and(|x| x.result.is_err()));
        }
        rows.push(row);
    }
    Ok(rows)
}

/// The recovery table: `which` servo (supervised, rl, cascade, ibvs or all)
/// over the taught mount and `changes`.
fn recoveries(which: &str, changes: &[(String, Isometry3<f64>)]) -> anyhow::Result<()> {
    let mut c = slat_cell(default_camera_mount())?;
    let goal = approach(0.0, 0.0, 0.0, 0.0);
    Truth::place_tool(c.testbed_mut(), &goal)?;
    let front = Preprocessor::default;
    let recovery = Recovery::teach(&mut c, front(), RecoveryConfig::default())?;
    eprintln!("taught relation {:?}", recovery.goal());
    let mut table: Vec<(&str, Vec<[usize; 6]>)> = Vec::new();
    let all = which == "all";
    if all || which == "supervised" {
        let s = SupervisedServo::teach(&mut c, front(), &SupervisedConfig::default())?;
        let w = Recovering::new(s, recovery.clone());
        table.push(("supervised", recovery_rows(&w, true, changes)?));
        Truth::place_tool(c.testbed_mut(), &goal)?;
    }
    if all || which == "rl" {
        let mut rl = ReinforceServo::teach(
            &mut c,
            front(),
            &EncoderConfig::default(),
            ReinforceConfig::default(),
        )?;
        rl.warm_start(&mut c, &WarmStartConfig::default())?;
        let w = Recovering::new(rl, recovery.clone());
        table.push((
            "Q-learning (learning on)",
            recovery_rows(&w, false, changes)?,
        ));
        Truth::place_tool(c.testbed_mut(), &goal)?;
    }
    if all || which == "cascade" {
        let s = CascadeServo::teach(&mut c, front(), &CascadeConfig::default())?;
        let w = Recovering::new(s, recovery.clone());
        table.push(("six-DOF cascade", recovery_rows(&w, true, changes)?));
        Truth::place_tool(c.testbed_mut(), &goal)?;
    }
    if all || which == "ibvs" {
        let calibration = true_calibration(c.testbed())?;
        let s = IbvsServo::teach(&mut c, front(), calibration, IbvsConfig::default())?;
        let w = Recovering::new(s, recovery.clone());
        table.push(("IBVS", recovery_rows(&w, false, changes)?));
    }
    println!(
        "| servo | mount | runs | detected (first run) | at the goal and within 0.5 mm / 0.5° | false successes | unrecovered | images, first run |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let names: Vec<&str> = std::iter::once("taught")
        .chain(changes.iter().map(|(n, _)| n.as_str()))
        .collect();
    for (servo, rows) in &table {
        for (name, r) in names.iter().zip(rows) {
            println!(
                "| {servo} | {name} | {} | {} | {} | {} | {} | {} |",
                r[0], r[1], r[2], r[3], r[4], r[5]
            );
        }
    }
    Ok(())
}
