//! The simulated PUMA 260 cell (feature `sim`): the testbed that stands in
//! for the paper's arm, gripper, hand camera and assembly table (§2, Fig. 1
//! and 2).
//!
//! * A [`Scenario`] says what is on the table and how: the parts, their
//!   placement (random position and yaw from a seed, or fixed, on top of or
//!   beside another), the target part, the camera mount (the hand-eye
//!   transform, randomisable: the controllers never read it), the camera
//!   intrinsics and lighting for the renderer, the table's look (the
//!   paper's grey, a colour or a tiled image: [`TableLook`]), and the start
//!   pose of the tool relative to the target (the coarse positioning of §2
//!   done).
//! * A [`Testbed`] runs it: it implements [`crate::servo::Arm`] (tool-frame
//!   motions through the inverse kinematics of [`puma`], physics running
//!   while the gripper moves), grasps physically ([`Testbed::grasp`], see
//!   [`scene`]) and describes itself to the renderer as a
//!   [`SceneSnapshot`] from the hand camera ([`Testbed::hand_snapshot`]) or
//!   from above ([`Testbed::overview_snapshot`]).
//! * [`Truth`] is the only way to the true pose of the tool relative to the
//!   target's grasp pose: for teaching (bringing the gripper to the goal
//!   once, as an operator would) and scoring. Nothing in `vision`, `eigen`,
//!   `fuzzy`, `learn` or `servo` names it (DESIGN: "the one principle").
//!
//! The arm's base is the world origin, the table top the plane z = 0.
//!
//! ```
//! use eyeinhand::servo::{Arm, Dof};
//! use eyeinhand::sim::{Scenario, Testbed, Truth};
//! use eyeinhand::sim::parts::catalogue;
//!
//! // A red cube and two distractors, placed from seed 7.
//! let parts = catalogue();
//! let scenario = Scenario::builder()
//!     .parts(vec![parts[0].clone(), parts[7].clone(), parts[17].clone()])
//!     .target(0)
//!     .seed(7)
//!     .build()?;
//! let mut testbed = Testbed::new(scenario)?;
//! // The tool starts 30 mm above the grasp pose (tool z points down).
//! let e = Truth::error(&testbed);
//! assert!((e.translation.z + 0.03).abs() < 1e-3, "{e:?}");
//! // Move 30 mm along the approach axis and grasp.
//! testbed.move_tool(&Dof::Tz.motion(0.03))?;
//! assert!(Truth::error(&testbed).distance < 1e-3);
//! let report = testbed.grasp();
//! assert!(report.success, "{report:?}");
//! # Ok::<(), eyeinhand::sim::SimError>(())
//! ```

mod batch;
mod cell;
mod error;
mod frames;
pub mod mesh;
pub mod parts;
mod polygon;
pub mod puma;
mod rapier_math;
pub mod render;
pub mod scene;
pub mod snapshot;
mod table;
mod wrist;

pub use batch::{BatchError, MAX_BATCH_THREADS, run_batch};
pub use cell::{Cell, CellError, survey_pose};
pub use error::SimError;
pub use frames::Frame;
pub use mesh::TriMesh;
pub use snapshot::{
    Instance, Lighting, Material, MeshId, PinholeCamera, SceneSnapshot, Surface, TextureId,
};
pub use table::{
    PATTERN_SIDE, TableLook, TableTexture, printed_texture, wood_texture, woven_texture,
};
pub use wrist::WristConfig;

use crate::servo::{Arm, Calibration, CameraIntrinsics, ToolMotion};
use image::RgbImage;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parts::PartSpec;
use puma::Puma;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use render::Intrinsics;
use scene::{GraspConfig, GraspReport, PhysicsConfig, Scene};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::Arc;

/// Where a part goes on the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Placement {
    /// Random position in [`Scenario::region`] and random yaw, from the
    /// scenario's seed, not overlapping earlier randomly placed parts.
    Random,
    /// At (`x`, `y`) metres with yaw `yaw` radians.
    At {
        /// World x, metres.
        x: f64,
        /// World y, metres.
        y: f64,
        /// Rotation about the vertical, radians.
        yaw: f64,
    },
    /// On top of an earlier part `of`, offset by (`dx`, `dy`) in its frame
    /// and turned by `yaw` relative to it.
    OnTop {
        /// Index of the part below (must come earlier in the list).
        of: usize,
        /// Offset along the lower part's x, metres.
        dx: f64,
        /// Offset along the lower part's y, metres.
        dy: f64,
        /// Yaw relative to the lower part, radians.
        yaw: f64,
    },
    /// Beside an earlier part `of`, with the same yaw, on its +y side with
    /// `gap` metres between their footprints (0 = touching).
    Beside {
        /// Index of the neighbour (must come earlier in the list).
        of: usize,
        /// Gap between the footprints, metres.
        gap: f64,
    },
}

/// The rectangle of the table where random placements go (world x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableRegion {
    /// Centre, metres.
    pub centre: [f64; 2],
    /// Half extents, metres.
    pub half_extents: [f64; 2],
}

impl Default for TableRegion {
    /// Centre (0.27, 0.0) m, half extents (0.07, 0.1) m: in front of the
    /// arm, within its reach with the tool pointing down at table height
    /// (the wrist centre then reaches about 0.378 m from the base axis).
    fn default() -> Self {
        Self {
            centre: [0.27, 0.0],
            half_extents: [0.07, 0.1],
        }
    }
}

/// How tool motions are executed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionConfig {
    /// Linear tool speed, m/s. Default 0.1.
    pub speed: f64,
    /// Angular tool speed, rad/s. Default 1.
    pub angular_speed: f64,
    /// Simulated time to settle after a motion, seconds. Default 0.02.
    pub settle_time: f64,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            speed: 0.1,
            angular_speed: 1.0,
            settle_time: 0.02,
        }
    }
}

/// The camera mount of the paper's self-viewing hand camera: 50 mm behind
/// the fingers' plane and 20 mm below the flange, looking at the point
/// [`DEFAULT_APPROACH`] + 5 mm beyond the fingertips, image x along the
/// tool's x (the long axis of a part grasped across its width), so that a
/// part seen from the approach pose lies along the image's long side; the
/// left finger shows at the image's left edge. Camera frame: x right, y
/// down, z along the optical axis.
///
/// With [`default_hand_camera`] and [`DEFAULT_APPROACH`], every catalogue
/// part's view stays inside the image from ±15 mm in height, ±5 mm and
/// ±12° around the approach pose (the longest, the 7-hole slat, spans
/// about 80 % of the width).
pub fn default_camera_mount() -> Isometry3<f64> {
    let eye = Point3::new(-0.05, 0.0, 0.02);
    let look = Point3::new(0.0, 0.0, FINGERTIP + DEFAULT_APPROACH + 0.005);
    // The eye, target and up of this constant mount are never degenerate.
    render::look_at_pose(&eye, &look, &Vector3::new(0.0, 1.0, 0.0))
        .unwrap_or_else(Isometry3::identity)
}

/// Distance of the tool point (between the fingertips) from the flange
/// along the tool axis, metres (see `assets/puma260.urdf`).
const FINGERTIP: f64 = 0.07;

/// The height of the fine-positioning (approach) pose above the grasp pose
/// that the default camera is aimed for, metres: 70 mm.
pub const DEFAULT_APPROACH: f64 = 0.07;

/// The default hand camera: 640 × 480 pixels with a 70° horizontal field of
/// view.
///
/// Why 640 × 480 and not 320 × 240: from the 70 mm approach a nut spans
/// about 27 pixels at 320 × 240, and its eigenspace code then moves in
/// steps of about half a degree (a 1° turn reads as 0.1°–0.6°), so the
/// 0.5° goal cannot be judged from the image; at 640 × 480 the same turn
/// reads as 0.9°–1.0° and the 6-fold symmetry is found for every nut
/// colour. A frame costs about three times as much to draw.
pub fn default_hand_camera() -> Intrinsics {
    Intrinsics::from_fov(640, 480, 70f64.to_radians())
}

/// The nominal mount perturbed by up to `translation` metres per axis and
/// `rotation` radians about each axis, from `seed`: a changed hand-eye
/// transform, for showing that the method needs no calibration.
pub fn random_camera_mount(seed: u64, translation: f64, rotation: f64) -> Isometry3<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = |a: f64| {
        if a > 0.0 {
            rng.random_range(-a..=a)
        } else {
            0.0
        }
    };
    let dt = Vector3::new(u(translation), u(translation), u(translation));
    let dr = Vector3::new(u(rotation), u(rotation), u(rotation));
    default_camera_mount()
        * Isometry3::from_parts(Translation3::from(dt), UnitQuaternion::from_scaled_axis(dr))
}

/// A complete description of one episode's cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The parts on the table. Default: a cube, a 5-hole slat and a nut.
    pub parts: Vec<PartSpec>,
    /// Where each part goes, one per part. Default: all [`Placement::Random`].
    pub placements: Vec<Placement>,
    /// Index of the part to grasp. Default 0.
    pub target: usize,
    /// Where random placements go. Default [`TableRegion::default`].
    pub region: TableRegion,
    /// Pose of the hand camera in the flange frame. Default
    /// [`default_camera_mount`].
    pub camera_mount: Isometry3<f64>,
    /// Hand camera intrinsics. Default [`default_hand_camera`].
    pub camera: Intrinsics,
    /// Lighting for the renderer. Default [`Lighting::default`].
    pub lighting: Lighting,
    /// Start pose of the tool in the target's grasp frame. Default 30 mm
    /// above the grasp pose (translation (0, 0, −0.03): the tool z points
    /// down).
    pub start: Isometry3<f64>,
    /// Grey level of the table in [0, 1], where [`Scenario::table`] is
    /// [`TableLook::Grey`]. Default 0.45.
    pub table_grey: f32,
    /// How the table top looks beneath its grain. Default
    /// [`TableLook::Grey`].
    pub table: TableLook,
    /// Physics. Default [`PhysicsConfig::default`].
    pub physics: PhysicsConfig,
    /// Grasp. Default [`GraspConfig::default`].
    pub grasp: GraspConfig,
    /// Motion execution. Default [`MotionConfig::default`].
    pub motion: MotionConfig,
    /// Seed of every random choice (placement, table texture). Default 0.
    pub seed: u64,
}

impl Default for Scenario {
    fn default() -> Self {
        let parts = vec![
            PartSpec::cube(parts::PartColour::Red),
            PartSpec::slat(5, parts::PartColour::Blue),
            PartSpec::nut(parts::PartColour::Yellow),
        ];
        Self {
            placements: vec![Placement::Random; parts.len()],
            parts,
            target: 0,
            region: TableRegion::default(),
            camera_mount: default_camera_mount(),
            camera: default_hand_camera(),
            lighting: Lighting::default(),
            start: Isometry3::translation(0.0, 0.0, -0.03),
            table_grey: 0.45,
            table: TableLook::Grey,
            physics: PhysicsConfig::default(),
            grasp: GraspConfig::default(),
            motion: MotionConfig::default(),
            seed: 0,
        }
    }
}

impl Scenario {
    /// A builder starting from [`Scenario::default`].
    pub fn builder() -> ScenarioBuilder {
        ScenarioBuilder {
            inner: Scenario::default(),
        }
    }

    /// Checks the scenario: a typed error for no parts, a placement count
    /// that differs from the part count, a target or placement reference out
    /// of range, non-finite poses, a table grey or colour outside [0, 1], or
    /// an invalid part.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: String| Err(SimError::InvalidInput { what });
        if self.parts.is_empty() {
            return bad("a scenario needs at least one part".into());
        }
        if self.placements.len() != self.parts.len() {
            return bad(format!(
                "{} placements for {} parts",
                self.placements.len(),
                self.parts.len()
            ));
        }
        if self.target >= self.parts.len() {
            return bad(format!(
                "target {} of {} parts",
                self.target,
                self.parts.len()
            ));
        }
        for (i, p) in self.placements.iter().enumerate() {
            let ok = match *p {
                Placement::Random => true,
                Placement::At { x, y, yaw } => [x, y, yaw].iter().all(|v| v.is_finite()),
                Placement::OnTop { of, dx, dy, yaw } => {
                    of < i && [dx, dy, yaw].iter().all(|v| v.is_finite())
                }
                Placement::Beside { of, gap } => of < i && gap.is_finite() && gap >= 0.0,
            };
            if !ok {
                return bad(format!("placement {i} is not finite or names a later part"));
            }
        }
        let finite = |p: &Isometry3<f64>| {
            p.translation
                .vector
                .iter()
                .chain(p.rotation.coords.iter())
                .all(|v| v.is_finite())
        };
        if !finite(&self.camera_mount) || !finite(&self.start) {
            return bad("camera mount or start pose not finite".into());
        }
        if !self
            .region
            .centre
            .iter()
            .chain(&self.region.half_extents)
            .all(|v| v.is_finite())
            || self.region.half_extents.iter().any(|v| *v < 0.0)
        {
            return bad("table region not finite".into());
        }
        let m = &self.motion;
        let finite = [m.speed, m.angular_speed, m.settle_time]
            .iter()
            .all(|v| v.is_finite());
        if !(finite && m.speed > 0.0 && m.angular_speed > 0.0 && m.settle_time >= 0.0) {
            return bad("motion speeds must be positive".into());
        }
        let c = &self.camera;
        if c.width == 0
            || c.height == 0
            || !(c.fx > 0.0 && c.fy > 0.0 && c.near > 0.0 && c.far > c.near)
        {
            return bad("camera intrinsics out of range".into());
        }
        if !(0.0..=1.0).contains(&self.table_grey) {
            return bad(format!("table grey {} not in [0, 1]", self.table_grey));
        }
        if let TableLook::Colour(c) = self.table
            && !c.iter().all(|v| (0.0..=1.0).contains(v))
        {
            return bad(format!("table colour {c:?} not in [0, 1]"));
        }
        self.parts.iter().try_for_each(PartSpec::validate)
    }
}

/// Builds a [`Scenario`]; [`ScenarioBuilder::build`] validates it.
#[derive(Debug, Clone)]
pub struct ScenarioBuilder {
    inner: Scenario,
}

impl ScenarioBuilder {
    /// The parts, all placed randomly (replace with
    /// [`ScenarioBuilder::placements`]).
    pub fn parts(mut self, parts: Vec<PartSpec>) -> Self {
        self.inner.placements = vec![Placement::Random; parts.len()];
        self.inner.parts = parts;
        self
    }

    /// One placement per part.
    pub fn placements(mut self, placements: Vec<Placement>) -> Self {
        self.inner.placements = placements;
        self
    }

    /// The part to grasp.
    pub fn target(mut self, target: usize) -> Self {
        self.inner.target = target;
        self
    }

    /// The seed of every random choice.
    pub fn seed(mut self, seed: u64) -> Self {
        self.inner.seed = seed;
        self
    }

    /// The hand camera's pose in the flange frame.
    pub fn camera_mount(mut self, mount: Isometry3<f64>) -> Self {
        self.inner.camera_mount = mount;
        self
    }

    /// The hand camera's intrinsics.
    pub fn camera(mut self, camera: Intrinsics) -> Self {
        self.inner.camera = camera;
        self
    }

    /// The lighting.
    pub fn lighting(mut self, lighting: Lighting) -> Self {
        self.inner.lighting = lighting;
        self
    }

    /// The start pose of the tool in the target's grasp frame.
    pub fn start(mut self, start: Isometry3<f64>) -> Self {
        self.inner.start = start;
        self
    }

    /// How the table top looks.
    pub fn table(mut self, table: TableLook) -> Self {
        self.inner.table = table;
        self
    }

    /// The region for random placements.
    pub fn region(mut self, region: TableRegion) -> Self {
        self.inner.region = region;
        self
    }

    /// The grasp settings.
    pub fn grasp(mut self, grasp: GraspConfig) -> Self {
        self.inner.grasp = grasp;
        self
    }

    /// The physics settings.
    pub fn physics(mut self, physics: PhysicsConfig) -> Self {
        self.inner.physics = physics;
        self
    }

    /// The motion settings.
    pub fn motion(mut self, motion: MotionConfig) -> Self {
        self.inner.motion = motion;
        self
    }

    /// The validated scenario.
    pub fn build(self) -> Result<Scenario, SimError> {
        self.inner.validate()?;
        Ok(self.inner)
    }
}

/// Mesh ids in snapshots: the table, the arm's visuals from this base, the
/// parts from this base.
const TABLE_MESH: MeshId = MeshId(1);
/// Texture id of a [`TableLook::Texture`] in snapshots.
const TABLE_TEXTURE: TextureId = TextureId(1);
const ARM_MESH_BASE: u64 = 100;
const PART_MESH_BASE: u64 = 1000;

/// The simulated cell running one [`Scenario`].
#[derive(Debug)]
pub struct Testbed {
    puma: Puma,
    scenario: Scenario,
    scene: Scene,
    q: [f64; 6],
    meshes: BTreeMap<MeshId, Arc<TriMesh>>,
    part_meshes: Vec<MeshId>,
    camera_link: Option<usize>,
    held: Option<usize>,
    last_grasp: Option<GraspReport>,
    wrist: wrist::Wrist,
}

/// Footprint of a part in its own frame: (x, y) lower and upper bounds and
/// the height of its top, metres.
fn footprint(mesh: &TriMesh) -> ([f64; 2], [f64; 2], f64) {
    let (lo, hi) = mesh.bounds().unwrap_or(([0.0; 3], [0.0; 3]));
    (
        [lo[0] as f64, lo[1] as f64],
        [hi[0] as f64, hi[1] as f64],
        hi[2] as f64,
    )
}

/// Whether two footprints (rectangles in their parts' frames, at yaw-only
/// world poses) overlap with `margin`, by separating axes.
fn footprints_overlap(
    a: &([f64; 2], [f64; 2]),
    pa: &Isometry3<f64>,
    b: &([f64; 2], [f64; 2]),
    pb: &Isometry3<f64>,
    margin: f64,
) -> bool {
    let corners = |f: &([f64; 2], [f64; 2]), p: &Isometry3<f64>| {
        let (lo, hi) = (f.0, f.1);
        [
            [lo[0] - margin, lo[1] - margin],
            [hi[0] + margin, lo[1] - margin],
            [hi[0] + margin, hi[1] + margin],
            [lo[0] - margin, hi[1] + margin],
        ]
        .map(|c| p * Point3::new(c[0], c[1], 0.0))
    };
    let (ca, cb) = (corners(a, pa), corners(b, pb));
    let axes = [
        pa.rotation * Vector3::x(),
        pa.rotation * Vector3::y(),
        pb.rotation * Vector3::x(),
        pb.rotation * Vector3::y(),
    ];
    axes.iter().all(|ax| {
        let proj = |c: &[Point3<f64>; 4]| {
            c.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let d = p.coords.dot(ax);
                    (lo.min(d), hi.max(d))
                })
        };
        let (a0, a1) = proj(&ca);
        let (b0, b1) = proj(&cb);
        a1 > b0 && b1 > a0
    })
}

fn yaw_pose(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

/// Random placements tried per part before giving up.
const PLACEMENT_ATTEMPTS: usize = 500;

/// The drop height above the resting height, metres: parts start just clear
/// of what they rest on and settle.
const DROP: f64 = 0.0002;

impl Testbed {
    /// Builds the cell: places the parts, lets them settle, and puts the
    /// tool at [`Scenario::start`] relative to the target's grasp pose with
    /// the fingers open for the target (`grasp_width / 2 + clearance`).
    pub fn new(scenario: Scenario) -> Result<Self, SimError> {
        scenario.validate()?;
        let puma = Puma::puma260()?;
        let mut meshes = BTreeMap::new();
        let table = TriMesh::cuboid([0.6, 0.6, 0.02]);
        meshes.insert(TABLE_MESH, Arc::new(table));
        for (j, v) in puma.visuals().iter().enumerate() {
            meshes.insert(MeshId(ARM_MESH_BASE + j as u64), Arc::new(v.mesh.clone()));
        }
        let mut part_meshes = Vec::with_capacity(scenario.parts.len());
        for (i, p) in scenario.parts.iter().enumerate() {
            let id = MeshId(PART_MESH_BASE + i as u64);
            meshes.insert(id, Arc::new(p.geometry.mesh()?));
            part_meshes.push(id);
        }
        let camera_link = puma.link_names().iter().position(|n| n == "hand_camera");
        let poses = Self::place(&scenario, &part_meshes, &meshes)?;
        let scene = Scene::new(&scenario.parts, &poses, puma.fingers(), &scenario.physics)?;
        let scenario_seed = scenario.seed;
        let mut testbed = Testbed {
            puma,
            scenario,
            scene,
            q: Puma::HOME,
            meshes,
            part_meshes,
            camera_link,
            held: None,
            last_grasp: None,
            wrist: wrist::Wrist::new(WristConfig {
                seed: scenario_seed,
                ..WristConfig::default()
            })?,
        };
        testbed.go_to_start()?;
        Ok(testbed)
    }

    fn place(
        scenario: &Scenario,
        ids: &[MeshId],
        meshes: &BTreeMap<MeshId, Arc<TriMesh>>,
    ) -> Result<Vec<Isometry3<f64>>, SimError> {
        let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
        let prints: Vec<_> = ids.iter().map(|id| footprint(&meshes[id])).collect();
        let mut poses: Vec<Isometry3<f64>> = Vec::with_capacity(ids.len());
        let region = scenario.region;
        for (i, placement) in scenario.placements.iter().enumerate() {
            let pose = match *placement {
                Placement::At { x, y, yaw } => yaw_pose(x, y, DROP, yaw),
                Placement::OnTop { of, dx, dy, yaw } => {
                    let below = poses[of];
                    let top = below.translation.z + prints[of].2;
                    let at = below * Point3::new(dx, dy, 0.0);
                    let below_yaw = below.rotation.euler_angles().2;
                    yaw_pose(at.x, at.y, top + DROP, below_yaw + yaw)
                }
                Placement::Beside { of, gap } => {
                    let nb = poses[of];
                    let dy = prints[of].1[1] - prints[i].0[1] + gap;
                    let at = nb * Point3::new(0.0, dy, 0.0);
                    let yaw = nb.rotation.euler_angles().2;
                    yaw_pose(at.x, at.y, DROP, yaw)
                }
                Placement::Random => {
                    let mut found = None;
                    for _ in 0..PLACEMENT_ATTEMPTS {
                        let x = region.centre[0]
                            + region.half_extents[0] * rng.random_range(-1.0..=1.0);
                        let y = region.centre[1]
                            + region.half_extents[1] * rng.random_range(-1.0..=1.0);
                        let yaw = rng.random_range(-PI..PI);
                        let cand = yaw_pose(x, y, DROP, yaw);
                        let clear = (0..i).all(|j| {
                            !footprints_overlap(
                                &(prints[i].0, prints[i].1),
                                &cand,
                                &(prints[j].0, prints[j].1),
                                &yaw_only(&poses[j]),
                                0.003,
                            )
                        });
                        if clear {
                            found = Some(cand);
                            break;
                        }
                    }
                    found.ok_or(SimError::Placement {
                        part: i,
                        attempts: PLACEMENT_ATTEMPTS,
                    })?
                }
            };
            poses.push(pose);
        }
        Ok(poses)
    }

    fn go_to_start(&mut self) -> Result<(), SimError> {
        let goal = Truth::grasp_pose(self) * self.scenario.start;
        let q = self.puma.ik_tool(&goal, &Puma::HOME)?;
        self.q = q;
        let travel = self.open_travel();
        self.scene.place_gripper(&self.puma.tool_pose(&q), travel);
        Ok(())
    }

    /// Finger travel with the gripper open for the target part.
    fn open_travel(&self) -> f64 {
        let target = &self.scenario.parts[self.scenario.target];
        let lim = self.puma.finger_limit();
        (target.grasp_width / 2.0 + self.scenario.grasp.clearance).clamp(lim.lower, lim.upper)
    }

    /// Rebuilds the cell from its scenario (the same seed gives the same
    /// cell).
    pub fn reset(&mut self) -> Result<(), SimError> {
        *self = Testbed::new(self.scenario.clone())?;
        Ok(())
    }

    /// The scenario it runs.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The arm model.
    pub fn puma(&self) -> &Puma {
        &self.puma
    }

    /// The current joint positions, radians.
    pub fn joints(&self) -> [f64; 6] {
        self.q
    }

    /// The tool pose from forward kinematics of the current joints (what
    /// the arm itself knows; nothing about the parts).
    pub fn tool_pose(&self) -> Isometry3<f64> {
        self.puma.tool_pose(&self.q)
    }

    /// Closes the gripper, lifts and holds: the physical grasp of the
    /// target part (see [`scene`]). The joints follow the lifted tool.
    pub fn grasp(&mut self) -> GraspReport {
        let report = self.scene.grasp(self.scenario.target, &self.scenario.grasp);
        if let Ok(q) = self.puma.ik_tool(&self.scene.tool_pose(), &self.q) {
            self.q = q;
        }
        report
    }

    /// Opens the fingers to `width` metres between them (each travels
    /// half of it), within their travel; a non-finite width opens fully.
    pub fn open_gripper(&mut self, width: f64) {
        let lim = self.puma.finger_limit();
        let travel = if width.is_finite() {
            (width / 2.0).clamp(lim.lower, lim.upper)
        } else {
            lim.upper
        };
        let tool = self.scene.tool_pose();
        self.scene.place_gripper(&tool, travel);
    }

    /// Closes the gripper on whatever is between the fingers, lifts and
    /// holds, as [`grasp`](Self::grasp) does for the target: the physics
    /// judges the part whose grasp point lies nearest the tool point (the
    /// one the fingers close on; of two stacked parts the upper one). The report says whether it rose and
    /// stayed; [`Truth::held`] says which part that was.
    pub fn grasp_here(&mut self) -> GraspReport {
        let tool = self.scene.tool_pose();
        let nearest = (0..self.scenario.parts.len())
            .filter_map(|i| {
                let p = self.scene.part_pose(i)? * self.scenario.parts[i].grasp;
                let d = (p.translation.vector - tool.translation.vector).norm();
                (p.translation.z < 1.0).then_some((i, d))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(usize::MAX, |(i, _)| i);
        let report = self.scene.grasp(nearest, &self.scenario.grasp);
        self.held = report.success.then_some(nearest);
        self.last_grasp = Some(report.clone());
        if let Ok(q) = self.puma.ik_tool(&self.scene.tool_pose(), &self.q) {
            self.q = q;
        }
        report
    }

    /// Closes the fingers on whatever is between them and holds them
    /// there, without lifting ([`Scene::close`]): the first step of a
    /// grasp that is then tested ([`crate::pick::GraspTester`]).
    pub fn close_gripper(&mut self) -> Result<(), scene::GraspFailure> {
        self.scene.close(&self.scenario.grasp)
    }

    /// Changes how tool motions are executed (e.g. brisker, for a
    /// transport): a typed error for non-positive speeds or a negative
    /// settle time.
    pub fn set_motion(&mut self, motion: MotionConfig) -> Result<(), SimError> {
        let mut s = self.scenario.clone();
        s.motion = motion;
        s.validate()?;
        self.scenario.motion = motion;
        Ok(())
    }

    /// The report of the last [`grasp_here`](Self::grasp_here), if any.
    pub fn last_grasp(&self) -> Option<&GraspReport> {
        self.last_grasp.as_ref()
    }

    /// Drops the part held since [`grasp_here`](Self::grasp_here) into a
    /// bin beyond the table (it leaves the cell) and opens the fingers
    /// fully; without a held part only the fingers open.
    pub fn put_away(&mut self) {
        let travel = self.puma.finger_limit().upper;
        match self.held.take() {
            Some(i) => self.scene.bin_part(i, travel),
            None => {
                let tool = self.scene.tool_pose();
                self.scene.place_gripper(&tool, travel);
            }
        }
    }

    /// Moves the tool to the world pose `pose` (the arm's own base frame,
    /// what a robot controller's absolute move takes) along a straight
    /// line with the physics running. Errors: unreachable poses and poses
    /// that put a finger into the table.
    pub fn move_tool_to_pose(&mut self, pose: &Isometry3<f64>) -> Result<(), SimError> {
        self.move_tool_to(pose)
    }

    /// Advances the physics by `seconds` with the arm still.
    pub fn wait(&mut self, seconds: f64) {
        self.scene.run(seconds.max(0.0));
    }

    /// The hand camera's pose: flange pose from forward kinematics times the
    /// scenario's camera mount.
    fn hand_camera_pose(&self) -> Isometry3<f64> {
        self.puma.flange_pose(&self.q) * self.scenario.camera_mount
    }

    fn instances(&self, with_camera_body: bool) -> Vec<Instance> {
        let mut out = Vec::new();
        out.push(Instance {
            mesh: TABLE_MESH,
            pose: Isometry3::translation(
                self.scenario.region.centre[0],
                self.scenario.region.centre[1],
                -0.02,
            ),
            material: self.table_material(),
        });
        for (i, p) in self.scenario.parts.iter().enumerate() {
            if let Some(pose) = self.scene.part_pose(i) {
                out.push(Instance {
                    mesh: self.part_meshes[i],
                    pose,
                    material: Material {
                        colour: p.colour,
                        specular: 0.25,
                        shininess: 32.0,
                        surface: Surface::Smooth,
                        soiled: true,
                    },
                });
            }
        }
        let links = self.puma.link_poses(&self.q, 0.0);
        let fingers = self.scene.finger_poses();
        let finger_links = self.puma.finger_links();
        for (j, v) in self.puma.visuals().iter().enumerate() {
            let pose = if let Some(k) = finger_links.iter().position(|&l| l == v.link) {
                fingers[k]
            } else if Some(v.link) == self.camera_link {
                if !with_camera_body {
                    continue;
                }
                self.hand_camera_pose() * v.origin
            } else {
                links[v.link] * v.origin
            };
            out.push(Instance {
                mesh: MeshId(ARM_MESH_BASE + j as u64),
                pose,
                material: v.material,
            });
        }
        out
    }

    /// The table top's look: its colour or image under the grain.
    fn table_material(&self) -> Material {
        let (seed, grain, contrast) = (self.scenario.seed, 0.002, 0.25);
        let granular = Surface::Granular {
            seed,
            grain,
            contrast,
        };
        let (colour, surface) = match &self.scenario.table {
            TableLook::Grey => ([self.scenario.table_grey; 3], granular),
            TableLook::Colour(c) => (*c, granular),
            TableLook::Texture(t) => (
                [1.0; 3],
                Surface::Image {
                    texture: TABLE_TEXTURE,
                    tile: t.tile(),
                    rotation: t.rotation(),
                    seed,
                    grain,
                    contrast,
                },
            ),
        };
        Material {
            colour,
            specular: 0.05,
            shininess: 8.0,
            surface,
            soiled: true,
        }
    }

    /// The images the table's material names.
    fn textures(&self) -> BTreeMap<TextureId, Arc<RgbImage>> {
        match &self.scenario.table {
            TableLook::Texture(t) => [(TABLE_TEXTURE, Arc::clone(t.image()))].into(),
            _ => BTreeMap::new(),
        }
    }

    /// What the hand camera sees: the table, the parts, the fingers and the
    /// arm (the camera's own housing left out), from the camera pose =
    /// flange pose × [`Scenario::camera_mount`].
    pub fn hand_snapshot(&self) -> SceneSnapshot {
        SceneSnapshot {
            meshes: self.meshes.clone(),
            textures: self.textures(),
            instances: self.instances(false),
            camera: self.scenario.camera.at(self.hand_camera_pose()),
            lighting: self.scenario.lighting,
        }
    }

    /// The whole cell from 0.9 m above the table region's centre, 640 × 480,
    /// looking straight down ([`render::overview_camera`]).
    pub fn overview_snapshot(&self) -> SceneSnapshot {
        let [cx, cy] = self.scenario.region.centre;
        let intrinsics = Intrinsics {
            fx: 600.0,
            fy: 600.0,
            near: 0.05,
            ..Intrinsics::from_fov(640, 480, 1.0)
        };
        SceneSnapshot {
            meshes: self.meshes.clone(),
            textures: self.textures(),
            instances: self.instances(true),
            camera: render::overview_camera(&Point3::new(cx, cy, 0.0), 0.9, &intrinsics),
            lighting: self.scenario.lighting,
        }
    }

    /// Moves the tool to the world pose `goal` (inverse kinematics nearest
    /// the current joints, then a straight-line motion with physics
    /// running, then settling).
    fn move_tool_to(&mut self, goal: &Isometry3<f64>) -> Result<(), SimError> {
        let q = self.puma.ik_tool(goal, &self.q)?;
        let reached = self.puma.tool_pose(&q);
        let travel = self.scene.finger_travel();
        let below_table = self.puma.fingers().iter().zip(travel).any(|(f, t)| {
            let centre = reached * f.at(t);
            let h = f.half_extents;
            [-1.0, 1.0].iter().any(|&sx| {
                [-1.0, 1.0].iter().any(|&sy| {
                    [-1.0, 1.0]
                        .iter()
                        .any(|&sz| (centre * Point3::new(sx * h[0], sy * h[1], sz * h[2])).z < 0.0)
                })
            })
        });
        if below_table {
            return Err(SimError::TableCollision);
        }
        let from = self.scene.tool_pose();
        let dist = (reached.translation.vector - from.translation.vector).norm();
        let angle = from.rotation.angle_to(&reached.rotation);
        let m = self.scenario.motion;
        let duration = (dist / m.speed).max(angle / m.angular_speed);
        self.scene.move_gripper(&reached, duration);
        self.scene.run(m.settle_time);
        self.q = q;
        Ok(())
    }
}

fn yaw_only(p: &Isometry3<f64>) -> Isometry3<f64> {
    yaw_pose(
        p.translation.x,
        p.translation.y,
        0.0,
        p.rotation.euler_angles().2,
    )
}

impl Arm for Testbed {
    type Error = SimError;

    /// Applies `motion` in the current tool frame: inverse kinematics to the
    /// new tool pose (nearest the current joints, within limits), refusing
    /// poses that would put a finger into the table, then a straight-line
    /// motion at [`MotionConfig::speed`] with the physics running.
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), SimError> {
        if !motion.is_finite() {
            return Err(SimError::InvalidInput {
                what: "tool motion not finite".into(),
            });
        }
        let goal = self.tool_pose() * motion.to_isometry();
        self.move_tool_to(&goal)
    }

    fn joint_positions(&self) -> Option<Vec<f64>> {
        Some(self.q.to_vec())
    }
}

/// The true pose error of the tool to the target's grasp pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseError {
    /// The tool point in the grasp frame, metres (z along the approach:
    /// negative is above the grasp pose).
    pub translation: Vector3<f64>,
    /// Length of `translation`, metres.
    pub distance: f64,
    /// Rotation of the tool about the approach axis relative to the grasp,
    /// reduced by the part's symmetry into (−π/n, π/n], radians.
    pub yaw: f64,
    /// Angle between the tool's approach axis and the grasp's, radians.
    pub tilt: f64,
}

/// Truth about the cell, for teaching and scoring only. Controllers never
/// see it: they get the testbed as an [`Arm`] (and a hand camera).
#[derive(Debug, Clone, Copy)]
pub struct Truth;

impl Truth {
    /// World pose of the target part's grasp (the goal of fine-positioning).
    pub fn grasp_pose(testbed: &Testbed) -> Isometry3<f64> {
        let s = &testbed.scenario;
        let part = testbed
            .scene
            .part_pose(s.target)
            .unwrap_or_else(Isometry3::identity);
        part * s.parts[s.target].grasp
    }

    /// World pose of part `i`, or `None` when out of range.
    pub fn part_pose(testbed: &Testbed, i: usize) -> Option<Isometry3<f64>> {
        testbed.scene.part_pose(i)
    }

    /// The gripper's load as a perfect wrist sensor would read it (tool
    /// frame, tared, no noise): for scoring the force-guarded placing.
    pub fn wrench(testbed: &Testbed) -> crate::pick::Wrench {
        testbed.true_wrench()
    }

    /// Mass of part `i`, kilograms (rapier's, from its collider and
    /// density); `None` when out of range.
    pub fn part_mass(testbed: &Testbed, i: usize) -> Option<f64> {
        testbed.scene.part_mass(i)
    }

    /// What a perfect calibration of the IBVS baseline would measure with
    /// the tool at the goal: the camera's intrinsics, the tool-to-camera
    /// transform and the depth along the optical axis of the target's
    /// plane `top` above the part's origin (for a slat, its thickness).
    /// `None` when the scenario has no target part.
    pub fn ibvs_calibration(testbed: &Testbed, top: f64) -> Option<Calibration> {
        let q = testbed.joints();
        let puma = testbed.puma();
        let hand_eye =
            puma.tool_pose(&q).inverse() * puma.flange_pose(&q) * testbed.scenario().camera_mount;
        let camera = testbed.tool_pose() * hand_eye;
        let part = testbed.scene.part_pose(testbed.scenario.target)?;
        let top = part * Point3::new(0.0, 0.0, top);
        let axis = camera.rotation * Vector3::z();
        let k = testbed.scenario().camera;
        Some(Calibration {
            intrinsics: CameraIntrinsics {
                fx: k.fx,
                fy: k.fy,
                cx: k.cx,
                cy: k.cy,
            },
            hand_eye,
            goal_depth: (top.z - camera.translation.z) / axis.z,
        })
    }

    /// The part held since the last successful [`Testbed::grasp_here`],
    /// if any (cleared by [`Testbed::put_away`]).
    pub fn held(testbed: &Testbed) -> Option<usize> {
        testbed.held
    }

    /// The tool motion (in the current tool frame) that brings the tool to
    /// `offset` in the grasp frame of part `i`: an operator jogging the
    /// arm to the goal when teaching. `None` for an index out of range.
    pub fn jog_to(testbed: &Testbed, i: usize, offset: &Isometry3<f64>) -> Option<ToolMotion> {
        let goal = testbed.scene.part_pose(i)? * testbed.scenario.parts[i].grasp * offset;
        let rel = testbed.tool_pose().inverse() * goal;
        Some(ToolMotion {
            translation: rel.translation.vector,
            rotation: rel.rotation.scaled_axis(),
        })
    }

    /// The tool pose relative to the target's grasp pose, reduced by the
    /// part's rotational symmetry.
    pub fn error(testbed: &Testbed) -> PoseError {
        let rel = Self::grasp_pose(testbed).inverse() * testbed.tool_pose();
        let n = testbed.scenario.parts[testbed.scenario.target]
            .symmetry
            .max(1) as f64;
        let q = rel.rotation;
        // Swing-twist: the twist about z is 2·atan2(q_z, q_w).
        let twist = 2.0 * q.k.atan2(q.w);
        let period = 2.0 * PI / n;
        let yaw = crate::angle::wrap_upper(twist, period);
        let z = q * Vector3::z();
        PoseError {
            translation: rel.translation.vector,
            distance: rel.translation.vector.norm(),
            yaw,
            tilt: z.z.clamp(-1.0, 1.0).acos(),
        }
    }

    /// Puts the tool at `offset` in the target's grasp frame (identity = the
    /// grasp pose) directly, without sweeping through the parts: the
    /// operator bringing the gripper to the goal when teaching.
    pub fn place_tool(testbed: &mut Testbed, offset: &Isometry3<f64>) -> Result<(), SimError> {
        let goal = Self::grasp_pose(testbed) * offset;
        let q = testbed.puma.ik_tool(&goal, &testbed.q)?;
        testbed.q = q;
        let travel = testbed.open_travel();
        testbed
            .scene
            .place_gripper(&testbed.puma.tool_pose(&q), travel);
        Ok(())
    }
}
