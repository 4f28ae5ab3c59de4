//! After the grasp (§9): seeded grasps of several parts, good and
//! deliberately poor, judged by the grasp test (test motions watched by the
//! hand camera and the wrist force/torque sensor), scored against the truth
//! of a brisk transport; the failed ones put down and retried, re-positioned
//! from the hand camera; the firm ones placed force-guarded at a drop-off
//! and checked by the overview camera.
//!
//! Per grasp: a fresh cell with one part at a seeded place and yaw; the
//! open gripper put at the part's grasp pose with a seeded error (as a
//! fine-positioning would leave it: good grasps within 0.3 mm, 0.5° and
//! 0.3 mm high; poor ones off-centre 1–4 mm, turned 2–8° and/or 1–3 mm
//! high); then
//! 1. the grasp test gives its verdict;
//! 2. the truth: a brisk transport (40 mm up, 100 mm across and back at
//!    0.25 m/s, then 0.5 s still); the part counts as held when it is
//!    still in the hand within 2 mm of where it was before;
//! 3. a grasp judged not firm is replayed in a fresh cell, put down
//!    (force-guarded where a load was felt), re-positioned from the hand
//!    camera and tried again, up to three attempts, each scored as in 2;
//! 4. a grasp judged firm is placed at the drop-off (its offset in the
//!    hand corrected from the hand camera, the tool as high above the
//!    table as when it closed on the part), force-guarded; then the open
//!    gripper goes back to the drop-off's grasp pose and the hand camera
//!    compares the part with the view taught there; a part seen off is
//!    re-grasped and placed again (`pick::Placer`); scored by the part's
//!    true pose and the truly largest press, and checked by the overview
//!    camera.
//!
//! Each part is taught once: its colour (from the approach view), its
//! hand view and image Jacobian ([`HandView`]), and its overview view at
//! the drop-off. `Truth` places the gripper and scores, nothing else.
//!
//! `cargo run --release --all-features --example grasp_verdict [-- GRASPS [SEED [REGRASPS [WITHIN_MM WITHIN_DEG [STEP_UM]]]]]`
//! (default 200 grasps, seed 40, `pick::PlacerConfig`'s re-grasps and
//! `within`, `pick::PlaceConfig::step`); writes `docs/results/grasp.md`.

use anyhow::{Context, Result};
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::pick::hand_view::ViewFeatures;
use eyeinhand::pick::{
    ForceTorqueSensor, GraspCheck, GraspTestConfig, GraspTester, GraspVerdict, Gripper, HandError,
    HandView, OverviewCheck, PlaceConfig, Placer, PlacerConfig, Workcell, Wrench, place,
};
use eyeinhand::servo::{Arm, Dof, HandCamera, ToolMotion};
use eyeinhand::sim::parts::{PartColour, PartSpec};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::scene::PhysicsConfig;
use eyeinhand::sim::{
    Cell, DEFAULT_APPROACH, MotionConfig, Placement, Scenario, SimError, Testbed, Truth,
};
use eyeinhand::vision::{ColourKey, Preprocessor, Target};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

/// The arm's speed for the test motions and the transport: brisk.
fn brisk() -> MotionConfig {
    MotionConfig {
        speed: 0.25,
        angular_speed: 2.5,
        settle_time: 0.05,
    }
}

/// The drop-off: the part's pose on the table, world frame.
fn drop_off() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.23, 0.08, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4),
    )
}

/// Attempts per grasp, the first included.
const ATTEMPTS: usize = 3;

/// Re-positioning steps from the hand camera before each retry.
const REPOSITION_STEPS: usize = 2;

/// The parts: several shapes, a light and a heavy one, low-friction ones
/// (part and finger pads both slippery: rapier averages the two
/// coefficients). Each with the finger pads' friction.
fn parts() -> Vec<(&'static str, PartSpec, f64)> {
    let pads = PhysicsConfig::default().finger_friction;
    let with = |mut p: PartSpec, name: &str, density: f64, friction: f64| {
        p.name = name.into();
        p.density = density;
        p.friction = friction;
        p
    };
    vec![
        ("cube", PartSpec::cube(PartColour::Red), pads),
        ("slat 5", PartSpec::slat(5, PartColour::Blue), pads),
        ("nut", PartSpec::nut(PartColour::Yellow), pads),
        (
            "light cube (200 kg/m³)",
            with(PartSpec::cube(PartColour::Yellow), "cube-light", 200.0, 0.8),
            pads,
        ),
        (
            "heavy slat 7 (7800 kg/m³)",
            with(
                PartSpec::slat(7, PartColour::Orange),
                "slat7-steel",
                7800.0,
                0.8,
            ),
            pads,
        ),
        (
            "slippery slat 3 (friction 0.1)",
            with(
                PartSpec::slat(3, PartColour::Green),
                "slat3-oily",
                700.0,
                0.1,
            ),
            0.1,
        ),
        (
            "slippery heavy cube (7800 kg/m³, friction 0.1)",
            with(PartSpec::cube(PartColour::Blue), "cube-oily", 7800.0, 0.1),
            0.1,
        ),
    ]
}

/// A part taught once.
struct Taught {
    label: &'static str,
    spec: PartSpec,
    pads: f64,
    hand: Preprocessor,
    view: HandView,
    /// The hand view taught at the drop-off (the part put there by hand,
    /// the open gripper at its grasp): what a placed part is checked
    /// against, under the drop-off's own light and background.
    drop_view: HandView,
    overview: Preprocessor,
    placed: OverviewCheck,
}

/// How one grasp was set up.
#[derive(Clone, Copy)]
struct Setup {
    part: usize,
    seed: u64,
    poor: bool,
    offset: Isometry3<f64>,
    at: (f64, f64, f64),
}

fn setup(i: usize, parts: usize, seed: u64) -> Setup {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (i as u64).wrapping_mul(0x9E37_79B9));
    let poor = i % 2 == 1;
    let (mut off, mut turn, mut high) = (
        rng.random_range(0.0..0.0003),
        rng.random_range(-0.5f64..0.5).to_radians(),
        rng.random_range(0.0..0.0003),
    );
    if poor {
        // At least one defect, each of the three with probability ½.
        let mut which = rng.random_range(1u8..8);
        if which & 1 != 0 {
            off = rng.random_range(0.001..0.004);
        }
        which >>= 1;
        if which & 1 != 0 {
            turn =
                rng.random_range(2.0f64..8.0).to_radians() * if rng.random() { 1.0 } else { -1.0 };
        }
        which >>= 1;
        if which & 1 != 0 {
            high = rng.random_range(0.001..0.003);
        }
    }
    let dir = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let offset = Isometry3::from_parts(
        Translation3::new(off * dir.cos(), off * dir.sin(), -high),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn),
    );
    let at = (
        0.29 + rng.random_range(-0.02..0.02),
        -0.05 + rng.random_range(-0.03..0.03),
        rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
    );
    Setup {
        part: i % parts,
        seed: seed.wrapping_add(i as u64),
        poor,
        offset,
        at,
    }
}

fn scenario(spec: &PartSpec, pads: f64, placement: Placement, seed: u64) -> Result<Scenario> {
    Ok(Scenario::builder()
        .parts(vec![spec.clone()])
        .placements(vec![placement])
        .physics(PhysicsConfig {
            finger_friction: pads,
            ..PhysicsConfig::default()
        })
        .seed(seed)
        .build()?)
}

fn cell(scenario: Scenario, renderer: Renderer) -> Result<Cell> {
    let mut testbed = Testbed::new(scenario)?;
    testbed.set_motion(brisk())?;
    Ok(Cell::new(testbed, renderer))
}

fn hand_err(e: SimError) -> HandError {
    HandError::Gripper(Box::new(e))
}

/// The open width for a part: its grasp width and 5 mm on each side.
fn open_width(spec: &PartSpec) -> f64 {
    spec.grasp_width + 0.01
}

fn teach(
    label: &'static str,
    spec: PartSpec,
    pads: f64,
    renderer: Renderer,
) -> Result<(Taught, Renderer)> {
    let placement = Placement::At {
        x: 0.29,
        y: -0.05,
        yaw: 0.3,
    };
    let mut c = cell(scenario(&spec, pads, placement, 1)?, renderer)?;
    // Colour from the approach view, as a pick skill learns it.
    Truth::place_tool(
        c.testbed_mut(),
        &Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH),
    )?;
    let image = c.grab()?;
    let plain = Preprocessor::default();
    let key = ColourKey::learn(&image, &plain.silhouette(&image)?)?;
    let hand = plain.with_target(Target::colour(key))?;
    Truth::place_tool(c.testbed_mut(), &Isometry3::identity())?;
    let width = open_width(&spec);
    let view = HandView::teach(
        &mut c,
        &hand,
        spec.symmetry,
        |c: &mut Cell| Gripper::close(c).map(|_| ()).map_err(hand_err),
        |c: &mut Cell| Gripper::open(c, width).map_err(hand_err),
    )?;
    let (_, renderer) = c.into_parts();
    // The overview view at the drop-off, the part put there by hand.
    let d = drop_off();
    let yaw = d.rotation.euler_angles().2;
    let at = Placement::At {
        x: d.translation.x,
        y: d.translation.y,
        yaw,
    };
    let mut c = cell(scenario(&spec, pads, at, 1)?, renderer)?;
    c.survey()?;
    let image = c.overview()?;
    let overview = plain.with_target(Target::colour(key))?;
    let reference = overview
        .features(&overview.silhouette(&image)?)
        .context("the part is not in the overview")?;
    Truth::place_tool(c.testbed_mut(), &Isometry3::identity())?;
    Gripper::open(&mut c, width)?;
    let drop_view = HandView::teach(
        &mut c,
        &hand,
        spec.symmetry,
        |c: &mut Cell| Gripper::close(c).map(|_| ()).map_err(hand_err),
        |c: &mut Cell| Gripper::open(c, width).map_err(hand_err),
    )?;
    let (_, renderer) = c.into_parts();
    Ok((
        Taught {
            label,
            spec,
            pads,
            hand,
            view,
            drop_view,
            overview,
            placed: OverviewCheck {
                reference,
                max_shift: 1.0,
                max_turn: 1f64.to_radians(),
            },
        },
        renderer,
    ))
}

/// The truth: whether the part stays in the hand through a brisk
/// transport from the current pose.
fn transport(c: &mut Cell) -> Result<bool> {
    let before = Truth::part_pose(c.testbed(), 0).context("part")?;
    let tool = c.testbed().tool_pose();
    let rel0 = tool.inverse() * before;
    // Across towards the arm's base side and back, in the world frame.
    let across = tool.rotation.inverse() * Vector3::new(-0.07, 0.07, 0.0);
    let path = [
        Dof::Tz.motion(-0.04),
        ToolMotion {
            translation: across,
            rotation: Vector3::zeros(),
        },
        ToolMotion {
            translation: -across,
            rotation: Vector3::zeros(),
        },
    ];
    for m in &path {
        c.move_tool(m)?;
    }
    c.testbed_mut().wait(0.5);
    let after = Truth::part_pose(c.testbed(), 0).context("part")?;
    let rel1 = c.testbed().tool_pose().inverse() * after;
    let moved = (rel1.translation.vector - rel0.translation.vector).norm();
    Ok(moved < 0.002 && after.translation.z > before.translation.z + 0.03)
}

/// A grasp set up in a fresh cell: the open gripper at its offset.
fn set_up(t: &Taught, s: &Setup, renderer: Renderer) -> Result<Cell> {
    let placement = Placement::At {
        x: s.at.0,
        y: s.at.1,
        yaw: s.at.2,
    };
    let mut c = cell(scenario(&t.spec, t.pads, placement, s.seed)?, renderer)?;
    Truth::place_tool(c.testbed_mut(), &s.offset)?;
    Ok(c)
}

/// Records the truly largest press of the table while the placing
/// reads the sensor: the largest load the fingers carried since they
/// closed less the load they carry (after each motion, settled).
struct Watched<'a> {
    cell: &'a mut Cell,
    holding: bool,
    /// The largest true load carried since the fingers closed, newtons.
    carried: f64,
    press: f64,
    /// The tool-z motion after which the truly largest press was read
    /// (for the log: a step down, the step back, the one move).
    worst_move: f64,
    /// The part's true offset from the drop-off (mm, degrees) at each
    /// release, for the log.
    released: Vec<(f64, f64)>,
    /// The part's symmetry, for the turn's period.
    symmetry: u32,
}

impl Arm for Watched<'_> {
    type Error = SimError;
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), SimError> {
        self.cell.move_tool(motion)?;
        let before = self.press;
        self.score();
        if self.press > before {
            self.worst_move = motion.translation.z;
        }
        Ok(())
    }
}

impl Watched<'_> {
    /// The true press of the table: the load it took off the fingers,
    /// from the most they carried in this hold (nothing while they are
    /// open; a part lifted off the table only adds to what they carry).
    fn score(&mut self) {
        if self.holding {
            let load = Truth::wrench(self.cell.testbed()).force.z;
            self.carried = self.carried.max(load);
            self.press = self.press.max(self.carried - load);
        }
    }
}

impl ForceTorqueSensor for Watched<'_> {
    type Error = SimError;
    fn wrench(&mut self) -> Result<Wrench, SimError> {
        self.cell.wrench()
    }
}

impl HandCamera for Watched<'_> {
    type Error = eyeinhand::sim::render::RenderError;
    fn grab(&mut self) -> Result<eyeinhand::image::RgbImage, Self::Error> {
        self.cell.grab()
    }
}

impl Gripper for Watched<'_> {
    type Error = SimError;
    fn close(&mut self) -> Result<bool, SimError> {
        self.holding = true;
        self.carried = f64::NEG_INFINITY;
        Gripper::close(self.cell)
    }
    fn open(&mut self, width: f64) -> Result<(), SimError> {
        // The press is scored while the fingers hold the part.
        if self.holding {
            let (e, yaw) = off_drop_truth(self.cell, self.symmetry)?;
            self.released.push((e * 1e3, yaw.to_degrees()));
        }
        self.holding = false;
        Gripper::open(self.cell, width)
    }
}

/// One placing's score.
struct Placed {
    touched: bool,
    error: f64,
    yaw: f64,
    press: f64,
    sensed: f64,
    overpressed: bool,
    /// The first placing's descent from the approach height, metres.
    descent: f64,
    /// Placings (the first and the re-placings) that felt the table
    /// already after the one move.
    early: usize,
    /// Re-grasps after the hand camera saw the part off the drop-off.
    regrasps: usize,
    /// Whether the hand camera's last look saw it placed.
    settled: bool,
    /// The tool-z motion after which the largest true press was read.
    worst_move: f64,
    /// The part's offset from the drop-off at each release (mm, degrees).
    released: Vec<(f64, f64)>,
    /// What the hand camera saw at each look (mm across, degrees).
    looks: Vec<Option<(f64, f64)>>,
    overview: bool,
}

fn place_part(
    t: &Taught,
    c: &mut Cell,
    in_hand: Option<&ViewFeatures>,
    grasped_at: f64,
    regrasps_allowed: usize,
    within: (f64, f64),
    step: f64,
) -> Result<Placed> {
    // Where the part is expected to touch the table: the tool as high
    // above it as when it closed on the part (the arm's own kinematics).
    let taught = drop_off() * t.spec.grasp;
    let mut goal = taught;
    goal.translation.z = grasped_at;
    // The part's offset in the hand, from the hand camera: the tool goes
    // where the taught grasp would have held it, in the plane of the table
    // (the height is the grasp's, above). Not its turn: the closed hand's
    // view told it 2–4° wrong (the fingers hide and the image edge clips
    // the silhouette), worse than the turn it would undo.
    let offset = in_hand
        .and_then(|seen| t.view.correction(&t.view.closed, seen))
        .map(|mut s| {
            s.translation.z = 0.0;
            s.rotation.z = 0.0;
            s
        })
        .unwrap_or_default();
    // Placing at the arm's default motion: a part held still creeps (turns)
    // with every physics step, and the default settles in fewer steps
    // after each of the descent's moves than the brisk motion of the test.
    c.testbed_mut().set_motion(MotionConfig::default())?;
    // Carry to 20 mm above the drop-off, then place, watched.
    let above = c.testbed().tool_pose().inverse() * goal * Translation3::new(0.0, 0.0, -0.02);
    c.move_tool(&ToolMotion {
        translation: above.translation.vector,
        rotation: above.rotation.scaled_axis(),
    })?;
    let to_grasp = c.testbed().tool_pose().inverse() * taught;
    let mut w = Watched {
        cell: c,
        holding: true,
        carried: f64::NEG_INFINITY,
        press: 0.0,
        worst_move: 0.0,
        released: Vec::new(),
        symmetry: t.spec.symmetry,
    };
    let carry = Dof::Tz.motion(0.02).to_isometry() * offset.to_isometry().inverse();
    let placer = Placer::new(
        t.drop_view.clone(),
        t.hand.clone(),
        open_width(&t.spec),
        PlacerConfig {
            regrasps: regrasps_allowed,
            within,
            place: PlaceConfig {
                step,
                ..PlaceConfig::default()
            },
            ..PlacerConfig::default()
        },
    )?;
    let report = placer.place(
        &mut w,
        &ToolMotion::from_isometry(&carry),
        &ToolMotion::from_isometry(&to_grasp),
    )?;
    let press = w.press.max(0.0);
    let worst_move = w.worst_move;
    let released = std::mem::take(&mut w.released);
    c.testbed_mut().wait(0.3);
    let (e, yaw) = off_drop_truth(c, t.spec.symmetry)?;
    let overview = t.placed.check(c, &t.overview)?.placed;
    Ok(Placed {
        touched: report.touched(),
        error: e,
        yaw,
        press,
        sensed: report.press(),
        overpressed: report.overpressed(),
        descent: report.placings.first().map_or(0.0, |p| p.descent),
        early: report.early(),
        regrasps: report.regrasps,
        settled: report.settled,
        worst_move,
        released,
        looks: report
            .looks
            .iter()
            .map(|l| {
                l.map(|[x, y, t]| {
                    (
                        (x.hypot(y) * 1e5).round() / 1e2,
                        (t.to_degrees() * 1e2).round() / 1e2,
                    )
                })
            })
            .collect(),
        overview,
    })
}

/// The part's true offset from the drop-off: across (metres) and turned
/// (radians, modulo its symmetry).
fn off_drop_truth(c: &Cell, symmetry: u32) -> Result<(f64, f64), SimError> {
    let part = Truth::part_pose(c.testbed(), 0).ok_or(SimError::InvalidInput {
        what: "no part".into(),
    })?;
    let d = drop_off();
    let e = (part.translation.vector - d.translation.vector).xy().norm();
    let period = std::f64::consts::TAU / f64::from(symmetry.max(1));
    let dyaw = part.rotation.euler_angles().2 - d.rotation.euler_angles().2;
    let yaw = (dyaw + period / 2.0).rem_euclid(period) - period / 2.0;
    Ok((e, yaw.abs()))
}

/// After a verdict other than firm: put down, re-position from the hand
/// camera, try again. The attempts made and whether one held through the
/// transport.
fn retry(
    t: &Taught,
    tester: &GraspTester,
    c: &mut Cell,
    mut check: GraspCheck,
) -> Result<(usize, bool)> {
    let lift = tester.config().lift;
    let width = open_width(&t.spec);
    for attempt in 2..=ATTEMPTS {
        // Put down where it was grasped: force-guarded where a load is
        // felt, else just open.
        let loaded = check.least_load >= tester.config().min_load
            && check.verdict != GraspVerdict::NotGrasped;
        if loaded {
            // Back down to where it was grasped, force-guarded.
            let r = place(c, &Dof::Tz.motion(lift), &PlaceConfig::default())?;
            if !r.touched {
                Gripper::open(c, width)?;
            }
        } else {
            Gripper::open(c, width)?;
        }
        // To the grasp height again; where the arm refuses (a finger
        // would touch the table), the re-positioning below finds it.
        let down = lift
            + if loaded {
                PlaceConfig::default().withdraw
            } else {
                0.0
            };
        let _ = c.move_tool(&Dof::Tz.motion(down));
        Gripper::open(c, width)?;
        for _ in 0..REPOSITION_STEPS {
            let image = c.grab()?;
            let Some(f) = t.view.features(&t.hand.silhouette(&image)?, &t.hand) else {
                break;
            };
            let Some(m) = t.view.correction(&t.view.open, &f) else {
                break;
            };
            if c.move_tool(&m).is_err() {
                break;
            }
        }
        check = tester.grasp_and_check(c)?;
        if check.verdict == GraspVerdict::HeldFirmly {
            return Ok((attempt, transport(c)?));
        }
    }
    Ok((ATTEMPTS, false))
}

const VERDICTS: [GraspVerdict; 4] = [
    GraspVerdict::HeldFirmly,
    GraspVerdict::Slipping,
    GraspVerdict::Lost,
    GraspVerdict::NotGrasped,
];

fn main() -> Result<()> {
    // The positional argument `n`, named `name` in the error, or `default`.
    let arg = |n: usize, name: &str, default: u64| -> Result<u64> {
        std::env::args()
            .nth(n)
            .map_or(Ok(default), |a| a.parse())
            .with_context(|| format!("{name} must be a number"))
    };
    let grasps = usize::try_from(arg(1, "GRASPS", 200)?)?;
    let seed = arg(2, "SEED", 40)?;
    let regrasps_allowed =
        usize::try_from(arg(3, "REGRASPS", PlacerConfig::default().regrasps as u64)?)?;
    // How far off the hand camera may see a placed part and let it lie:
    // millimetres and degrees (default `PlacerConfig::within`).
    let settle_within = match (std::env::args().nth(4), std::env::args().nth(5)) {
        (Some(mm), Some(deg)) => (
            mm.parse::<f64>().context("WITHIN_MM must be a number")? * 1e-3,
            deg.parse::<f64>()
                .context("WITHIN_DEG must be a number")?
                .to_radians(),
        ),
        _ => PlacerConfig::default().within,
    };
    // The descent's step, micrometres (default `PlaceConfig::step`).
    let step = match std::env::args().nth(6) {
        Some(um) => um.parse::<f64>().context("STEP_UM must be a number")? * 1e-6,
        None => PlaceConfig::default().step,
    };
    let mut renderer = Renderer::new(RenderConfig::default())?;
    let mut taught = Vec::new();
    for (label, spec, pads) in parts() {
        let (t, r) = teach(label, spec, pads, renderer)?;
        renderer = r;
        taught.push(t);
    }
    let tester_config = GraspTestConfig::default();
    // Rows: verdict; columns: held after the transport, dropped.
    let mut table = [[0usize; 2]; 4];
    let mut per_part = vec![[0usize; 3]; taught.len()]; // grasps, agree, false firm
    let mut poor_rows = [[0usize; 2]; 2]; // [good, poor] × [agree, all]
    let (mut retried, mut recovered, mut attempts) = (0usize, 0usize, 0usize);
    let mut placings = Vec::new();
    let mut log = String::new();
    let mut logged = 0;
    for i in 0..grasps {
        let s = setup(i, taught.len(), seed);
        let t = &taught[s.part];
        let tester = GraspTester::new(tester_config.clone(), t.hand.clone())?;
        let mut c = set_up(t, &s, renderer)?;
        let grasped_at = c.testbed().tool_pose().translation.z;
        let check = tester.grasp_and_check(&mut c)?;
        let mass = Truth::part_mass(c.testbed(), 0).unwrap_or(0.0);
        let held = transport(&mut c)?;
        // The part in the closed hand after the transport, for placing it.
        let image = c.grab()?;
        let in_hand = t.view.features(&t.hand.silhouette(&image)?, &t.hand);
        if let Some(f) = &in_hand {
            // For the log only: the estimate against the truth.
            let est = t.view.correction(&t.view.closed, f);
            let part = Truth::part_pose(c.testbed(), 0).context("part")?;
            let truth = (c.testbed().tool_pose().inverse() * part * t.spec.grasp).inverse();
            writeln!(
                log,
                "    in hand: estimate {:?} truth t={:.2?} yaw={:.2}° angle={:?} ref={:?} part z={:.2}mm tool z={:.2}mm",
                est.map(|m| (m.translation * 1e3, m.rotation.z.to_degrees())),
                truth.translation.vector * 1e3,
                truth.rotation.euler_angles().2.to_degrees(),
                f.angle.map(f64::to_degrees),
                t.view.closed.angle.map(f64::to_degrees),
                part.translation.z * 1e3,
                c.testbed().tool_pose().translation.z * 1e3,
            )?;
        }
        let row = VERDICTS
            .iter()
            .position(|v| *v == check.verdict)
            .unwrap_or(3);
        table[row][usize::from(!held)] += 1;
        let firm = check.verdict == GraspVerdict::HeldFirmly;
        let agree = firm == held;
        per_part[s.part][0] += 1;
        per_part[s.part][1] += usize::from(agree);
        per_part[s.part][2] += usize::from(firm && !held);
        poor_rows[usize::from(s.poor)][0] += usize::from(agree);
        poor_rows[usize::from(s.poor)][1] += 1;
        writeln!(
            log,
            "{i:3} {:24} poor={} verdict={:12} held={held} slip={:.2}px turn={:.2}° area={:.3} load={:.3}N least={:.3}N weight={:.3}N",
            t.label,
            s.poor,
            check.verdict.to_string(),
            check.slip,
            check.turn.to_degrees(),
            check.area_change,
            check.load,
            check.least_load,
            mass * 9.81
        )?;
        eprint!(
            "{}",
            log.lines()
                .last()
                .map(|l| format!("{l}\n"))
                .unwrap_or_default()
        );
        if firm {
            let p = place_part(
                t,
                &mut c,
                in_hand.as_ref(),
                grasped_at,
                regrasps_allowed,
                settle_within,
                step,
            )?;
            writeln!(
                log,
                "    placed: touched={} error={:.2}mm yaw={:.2}° press={:.3}N sensed={:.3}N descent={:.3}mm early={} regrasps={} settled={} worst_move={:.4}mm released={:.2?} looks={:?} overview={}",
                p.touched,
                p.error * 1e3,
                p.yaw.to_degrees(),
                p.press,
                p.sensed,
                p.descent * 1e3,
                p.early,
                p.regrasps,
                p.settled,
                p.worst_move * 1e3,
                p.released,
                p.looks,
                p.overview
            )?;
            placings.push(p);
            let (_, r) = c.into_parts();
            renderer = r;
            eprint!("{}", &log[logged..]);
            logged = log.len();
        } else {
            let (_, r) = c.into_parts();
            // Replayed in a fresh cell (the same seed gives the same grasp)
            // and recovered there.
            let mut c = set_up(t, &s, r)?;
            let first = tester.grasp_and_check(&mut c)?;
            let (n, ok) = retry(t, &tester, &mut c, first)?;
            writeln!(log, "    retry: attempts={n} recovered={ok}")?;
            eprint!("{}", &log[logged..]);
            logged = log.len();
            retried += 1;
            recovered += usize::from(ok);
            attempts += n;
            let (_, r) = c.into_parts();
            renderer = r;
        }
    }
    std::fs::create_dir_all("docs/results")?;
    std::fs::create_dir_all("out/grasp_verdict")?;
    std::fs::write("out/grasp_verdict/log.txt", &log)?;
    let total = grasps.max(1);
    let agree: usize = table[0][0] + table[1..].iter().map(|r| r[1]).sum::<usize>();
    let false_firm = table[0][1];
    let mut md = String::new();
    writeln!(
        md,
        "# After the grasp (§9): grasp verdict, retry and placing\n"
    )?;
    writeln!(
        md,
        "`cargo run --release --all-features --example grasp_verdict -- {grasps} {seed} {regrasps_allowed}`: \
         {grasps} grasps, every other one deliberately poor (off-centre 1–4 mm, turned 2–8° \
         and/or 1–3 mm high, each defect with probability ½, at least one), the good ones \
         within 0.3 mm, 0.5° and 0.3 mm high; seven parts in turn. The verdict comes from the \
         grasp test alone (`pick::GraspTester`, defaults: 10 mm lift, test motions of 10 mm \
         out and back along x, y, z at 0.25 m/s, the hand camera and the wrist sensor with \
         its default noise); the truth is a brisk transport (40 mm up, 100 mm across and back \
         at 0.25 m/s, 0.5 s still): held when the part is still in the hand within 2 mm.\n"
    )?;
    writeln!(md, "## Verdict against the truth\n")?;
    writeln!(md, "| verdict | held after transport | dropped |")?;
    writeln!(md, "|---|---:|---:|")?;
    for (v, r) in VERDICTS.iter().zip(&table) {
        writeln!(md, "| {v} | {} | {} |", r[0], r[1])?;
    }
    writeln!(
        md,
        "\nAgreement (\"held firmly\" ⇔ held): **{agree}/{grasps} = {:.1} %**; judged held \
         firmly and then dropped (false successes): **{false_firm}/{grasps} = {:.1} %**.\n",
        100.0 * agree as f64 / total as f64,
        100.0 * false_firm as f64 / total as f64
    )?;
    writeln!(md, "| part | grasps | agreement | false firm |")?;
    writeln!(md, "|---|---:|---:|---:|")?;
    for (t, p) in taught.iter().zip(&per_part) {
        writeln!(md, "| {} | {} | {} | {} |", t.label, p[0], p[1], p[2])?;
    }
    writeln!(
        md,
        "\nGood grasps: {}/{} agree; poor grasps: {}/{} agree.\n",
        poor_rows[0][0], poor_rows[0][1], poor_rows[1][0], poor_rows[1][1]
    )?;
    writeln!(md, "## Retry after a verdict other than \"held firmly\"\n")?;
    writeln!(
        md,
        "Each such grasp replayed in a fresh cell, put down (force-guarded where a load was \
         felt), re-positioned from the hand camera ({REPOSITION_STEPS} steps by the taught \
         image Jacobian, `pick::HandView`) and tried again, up to {ATTEMPTS} attempts in all; \
         a success is a later verdict \"held firmly\" that then holds through the transport.\n"
    )?;
    writeln!(
        md,
        "Retried: {retried}; recovered: **{recovered}/{retried} = {:.1} %**; attempts per \
         retried grasp: {:.2} on average (the first included).\n",
        100.0 * recovered as f64 / retried.max(1) as f64,
        attempts as f64 / retried.max(1) as f64
    )?;
    let n = placings.len();
    let touched = placings.iter().filter(|p| p.touched).count();
    let within = placings
        .iter()
        .filter(|p| p.touched && p.error <= 0.001 && p.yaw <= 1f64.to_radians())
        .count();
    let worst_press = placings.iter().map(|p| p.press).fold(0.0, f64::max);
    let worst_sensed = placings.iter().map(|p| p.sensed).fold(0.0, f64::max);
    let worst_error = placings.iter().map(|p| p.error).fold(0.0, f64::max);
    let worst_yaw = placings.iter().map(|p| p.yaw).fold(0.0, f64::max);
    let ok_overview = placings.iter().filter(|p| p.overview).count();
    let overpressed = placings.iter().filter(|p| p.overpressed).count();
    let regrasped = placings.iter().filter(|p| p.regrasps > 0).count();
    let regrasps: usize = placings.iter().map(|p| p.regrasps).sum();
    let place = PlaceConfig::default();
    let early: usize = placings.iter().map(|p| p.early).sum();
    let settled = placings.iter().filter(|p| p.settled).count();
    let settled_false = placings
        .iter()
        .filter(|p| p.settled && !(p.error <= 0.001 && p.yaw <= 1f64.to_radians()))
        .count();
    let overview_false = placings
        .iter()
        .filter(|p| p.overview && !(p.error <= 0.001 && p.yaw <= 1f64.to_radians()))
        .count();
    writeln!(md, "## Placing the grasps judged \"held firmly\"\n")?;
    writeln!(
        md,
        "Carried to the drop-off (its offset in the hand corrected from the hand camera, the \
         tool as high above the table as when it closed on the part), {} mm above it, one \
         move down to {} mm above, then {} µm steps until the wrist sensor felt the table take \
         {} N, one step back, opened (`pick::PlaceConfig` defaults: pressing bounded by \
         `max_press` = {} N); then the open gripper back at the drop-off's grasp pose, a look \
         with the hand camera against the view taught there, and where the part lies more \
         than {:.2} mm or {:.2}° off, re-grasped there and placed again (up to {regrasps_allowed} \
         times; `pick::Placer`).\n",
        place.approach * 1e3,
        place.fine * 1e3,
        step * 1e6,
        place.contact,
        place.max_press,
        settle_within.0 * 1e3,
        settle_within.1.to_degrees()
    )?;
    writeln!(
        md,
        "Placings: {n}; table felt: {touched}; within 1 mm and 1° of the drop-off: \
         **{within}/{n} = {:.1} %** (worst {:.2} mm, {:.2}°); largest true press into the \
         table: **{worst_press:.3} N** (largest sensed, `PlaceReport::press`: {worst_sensed:.3} N; \
         placings reported beyond `max_press`: {overpressed}; placings and re-placings that felt \
         the table already after the one move: {early}); hand camera's last look saw it placed (`PlacerReport::settled`): {settled}/{n}, of them outside 1 mm or 1°: {settled_false}; \
         overview check passed: {ok_overview}/{n}, of them outside 1 mm or 1°: {overview_false}; \
         re-grasped: {regrasped} placings, {regrasps} re-grasps.\n",
        100.0 * within as f64 / n.max(1) as f64,
        worst_error * 1e3,
        worst_yaw.to_degrees()
    )?;
    std::fs::write("docs/results/grasp.md", &md)?;
    print!("{md}");
    Ok(())
}
