//! The physical cell: a rapier world with the table, the parts resting on
//! it and the two gripper fingers, and the physical grasp check.
//!
//! The arm itself is position-controlled, as the PUMA's joint servos are:
//! its links are not simulated (they stay clear of the parts) and the
//! fingers are kinematic (position-based) boxes that follow the tool pose
//! from forward kinematics. Parts are dynamic bodies; so whether a grasp
//! holds is decided by contact and friction, not by a rule.
//!
//! A grasp ([`Scene::grasp`]) from the current tool pose:
//! 1. **Check**: if the open fingers already intersect a part or the table,
//!    the descent to this pose would have crashed: failure
//!    [`GraspFailure::FingersCollide`].
//! 2. **Close**: each finger moves in at [`GraspConfig::close_speed`] until
//!    it presses [`GraspConfig::squeeze`] deep into a part, and then holds
//!    that depth: it follows a part pushed away from it and gives way to a
//!    part pushed into it (a force-limited gripper, modelled by position:
//!    the grip force is the soft contact's at that depth). Closing ends
//!    when both fingers hold their depth. A finger that closes fully
//!    without touching anything: [`GraspFailure::Missed`].
//! 3. **Lift** the tool straight up by [`GraspConfig::lift`] at
//!    [`GraspConfig::lift_speed`], then **hold** for
//!    [`GraspConfig::hold_time`].
//! 4. **Success** when the target part rose by at least
//!    [`GraspConfig::min_rise`] (default 25 mm of the 30 mm lift) and, while
//!    held, moved less than [`GraspConfig::max_slip`] (default 2 mm)
//!    relative to the tool.
//!
//! Steps are [`PhysicsConfig::dt`] = 1/240 s; rapier's length unit is set
//! to the parts' scale (2 cm) so that its contact tolerances are fractions of
//! a millimetre.
//!
//! ## Why the fingers press to a depth, sensed fresh every step
//!
//! A closing finger moves 0.42 mm per step, about its squeeze (0.5 mm), and
//! the fingers reach only 3 mm up the side of a 4 mm slat. Once a finger is
//! more than about 1.5 mm inside a slat, the deepest contact's normal runs
//! across the slat's top edge, tilted some 30° down: the fingers wedge the
//! slat onto the table instead of clamping it, and it stays behind when
//! they lift (`NotLifted` with rise 0, which grasps 0.1 mm off-centre hit in
//! 4 of 24 directions). Three things let the fingers sink that far, and
//! each is ruled out:
//! - **Stale contacts.** Rapier recycles a pair's contact points, skipping
//!   contact detection, while the pair has moved less than 1 mm (0.05
//!   length units) since its last full update: over two finger steps. On
//!   recycled points a finger sank 2 mm into a slat before the solver saw
//!   it. Pairs with active physics hooks are never recycled, so the finger
//!   colliders declare the solver-contact hook (the world steps with no
//!   hook, so nothing is modified). Parts at rest and on each other keep
//!   recycling: its frozen contact anchors are what keeps a nut from
//!   creeping 0.15 mm in 2 s.
//! - **Late touch.** The narrow phase's contacts are computed at the start
//!   of a step, before that step's finger motion, so a touch sensed from
//!   them is a step old, and a squeeze counted from the finger's travel at
//!   that moment overshoots by up to a step. The finger's depth is instead
//!   measured by a geometric query at the current poses.
//! - **Ratcheting.** Stopping each finger for good once it has pressed in
//!   lets the first finger push the part into the second finger's depth,
//!   and neither gives way: 0.1 mm off-centre, the fingers ended up 2.4 mm
//!   narrower than the slat instead of 1 mm. A finger that holds a depth
//!   keeps the sum near twice the squeeze and centres the part between
//!   the jaws, as a real gripper's jaws do.
//!
//! ```
//! use eyeinhand::sim::parts::{PartColour, PartSpec};
//! use eyeinhand::sim::puma::Puma;
//! use eyeinhand::sim::scene::{GraspConfig, PhysicsConfig, Scene};
//! use eyeinhand::nalgebra::Isometry3;
//!
//! let cube = PartSpec::cube(PartColour::Red);
//! let at = Isometry3::translation(0.27, 0.0, 0.0);
//! let puma = Puma::puma260()?;
//! let fingers = puma.fingers();
//! let mut scene = Scene::new(&[cube.clone()], &[at], fingers, &PhysicsConfig::default())?;
//! // Put the open gripper at the cube's grasp pose, as an operator would.
//! let open = cube.grasp_width / 2.0 + GraspConfig::default().clearance;
//! scene.place_gripper(&(at * cube.grasp), open);
//! let report = scene.grasp(0, &GraspConfig::default());
//! assert!(report.success, "{report:?}");
//! assert!(report.rise > 0.025);
//! # Ok::<(), eyeinhand::sim::SimError>(())
//! ```

use super::SimError;
use super::parts::PartSpec;
use super::rapier_math::{pose_from_rapier, pose_to_rapier, vec_from_rapier};
use nalgebra::{Isometry3, Translation3, Vector3};
use rapier3d::parry::query;
use rapier3d::prelude::*;

/// Physics settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicsConfig {
    /// Time step, seconds. Default 1/240.
    pub dt: f64,
    /// Constraint solver iterations (substeps) per step. Default 8: with 4,
    /// a long slat could creep 0.1 mm in 2 s.
    pub solver_iterations: usize,
    /// Friction coefficient of the table. Default 0.6.
    pub table_friction: f64,
    /// Friction coefficient of the finger pads. Default 0.9.
    pub finger_friction: f64,
    /// Simulated time to let the parts settle after placing them, seconds.
    /// Default 0.5.
    pub settle_time: f64,
    /// Natural frequency of the soft contacts between moving bodies, Hz
    /// (twice this against the table). Default 120.
    pub contact_frequency: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            dt: 1.0 / 240.0,
            solver_iterations: 8,
            table_friction: 0.6,
            finger_friction: 0.9,
            settle_time: 0.5,
            contact_frequency: 120.0,
        }
    }
}

/// How the gripper grasps and when a grasp counts as a success.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspConfig {
    /// Gap between each open finger and the part's grasp faces, metres: the
    /// open travel is `grasp_width / 2 + clearance`. Default 0.005.
    pub clearance: f64,
    /// Closing speed of each finger, m/s. Default 0.1 (the URDF's limit).
    pub close_speed: f64,
    /// How deep each closed finger presses into the part, metres: with the
    /// soft contacts, this sets the grip force. Default 0.0005.
    pub squeeze: f64,
    /// Lift height, metres. Default 0.03.
    pub lift: f64,
    /// Lift speed, m/s. Default 0.1.
    pub lift_speed: f64,
    /// Hold time after the lift, seconds. Default 0.5.
    pub hold_time: f64,
    /// Least rise of the part for success, metres. Default 0.025.
    pub min_rise: f64,
    /// Most motion of the part relative to the tool while held, metres.
    /// Default 0.002.
    pub max_slip: f64,
}

impl Default for GraspConfig {
    fn default() -> Self {
        Self {
            clearance: 0.005,
            close_speed: 0.1,
            squeeze: 0.0005,
            lift: 0.03,
            lift_speed: 0.1,
            hold_time: 0.5,
            min_rise: 0.025,
            max_slip: 0.002,
        }
    }
}

/// Why a grasp failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspFailure {
    /// The open fingers intersect a part or the table at the grasp pose.
    FingersCollide,
    /// A finger closed fully without touching a part.
    Missed,
    /// The target part did not rise with the gripper.
    NotLifted,
    /// The target part moved in the gripper while held.
    Slipped,
}

/// The outcome of one grasp attempt.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspReport {
    /// Whether the target part rose with the gripper and stayed.
    pub success: bool,
    /// Why not, if not.
    pub failure: Option<GraspFailure>,
    /// Rise of the target part, metres.
    pub rise: f64,
    /// Largest motion of the target part relative to the tool while held,
    /// metres.
    pub slip: f64,
    /// Simulated seconds the attempt took.
    pub duration: f64,
}

/// One finger as a box moving with the tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerModel {
    /// Half extents of the finger box, metres.
    pub half_extents: [f64; 3],
    /// Pose of the box centre in the tool frame at zero travel (closed).
    pub closed: Isometry3<f64>,
    /// Unit direction of opening in the tool frame.
    pub axis: Vector3<f64>,
}

impl FingerModel {
    /// Pose of the box centre in the tool frame at `travel` metres open.
    pub fn at(&self, travel: f64) -> Isometry3<f64> {
        Translation3::from(self.axis * travel) * self.closed
    }
}

#[derive(Debug, Clone, Copy)]
struct Finger {
    model: FingerModel,
    body: RigidBodyHandle,
    collider: ColliderHandle,
}

/// The rapier world of the cell.
pub struct Scene {
    world: PhysicsWorld,
    dt: f64,
    table: ColliderHandle,
    parts: Vec<(RigidBodyHandle, ColliderHandle)>,
    fingers: [Finger; 2],
    tool: Isometry3<f64>,
    travel: [f64; 2],
    time: f64,
    /// Each part's linear velocity before the last step, for its momentum
    /// change (see [`Scene::gripper_load`]).
    before_step: Vec<Vector3<f64>>,
    /// The gripper's load of the last [`LOAD_WINDOW`] steps (force, torque
    /// about the tool point; world frame), newest last.
    loads: std::collections::VecDeque<(Vector3<f64>, Vector3<f64>)>,
}

/// Steps over which [`Scene::gripper_load`] averages: 4 (17 ms at the
/// default step), a wrist sensor's low-pass that evens out the solver's
/// step-to-step jitter of a clamped part; shorter than the settling after
/// a motion (the testbed's [`crate::sim::MotionConfig::settle_time`]), so
/// that a reading after a motion does not hold its stop.
pub const LOAD_WINDOW: usize = 4;

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("parts", &self.parts.len())
            .field("tool", &self.tool)
            .field("travel", &self.travel)
            .field("time", &self.time)
            .finish()
    }
}

/// Half thickness of the table slab, metres; its top is the plane z = 0.
const TABLE_HALF_THICKNESS: f32 = 0.02;

/// A finger holds its squeeze when its depth is within this fraction of
/// [`GraspConfig::squeeze`]: the solver pushes a clamped part back and forth
/// by some hundredths of a millimetre, so an exact depth is never met.
const SQUEEZE_TOLERANCE: f64 = 0.1;

/// Simulated time the fingers get, beyond closing their full travel, to
/// settle on their squeeze, seconds; a part still settling then is lifted
/// as it is held.
const SQUEEZE_SETTLE_TIME: f64 = 0.1;

/// Distance within which a finger counts as touching a part, metres.
const TOUCH_DISTANCE: f32 = 1e-4;

impl Scene {
    /// A world with the table (top at z = 0), `parts` at `poses` (world,
    /// z up) and the gripper parked far above, settled for
    /// [`PhysicsConfig::settle_time`].
    pub fn new(
        parts: &[PartSpec],
        poses: &[Isometry3<f64>],
        fingers: [FingerModel; 2],
        config: &PhysicsConfig,
    ) -> Result<Self, SimError> {
        if parts.len() != poses.len() {
            return Err(SimError::InvalidInput {
                what: format!("{} parts but {} poses", parts.len(), poses.len()),
            });
        }
        if !(config.dt.is_finite() && config.dt > 0.0 && config.dt <= 0.05) {
            return Err(SimError::InvalidInput {
                what: "time step must be in (0, 0.05] s".into(),
            });
        }
        let positive = config.contact_frequency.is_finite() && config.contact_frequency > 0.0;
        let settle = config.settle_time.is_finite() && config.settle_time >= 0.0;
        if !(positive && settle) {
            return Err(SimError::InvalidInput {
                what: "contact frequency must be positive and settle time non-negative".into(),
            });
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = config.dt as f32;
        world.integration_parameters.length_unit = 0.02;
        world.integration_parameters.num_solver_iterations = config.solver_iterations.max(1);
        // Stiffer than rapier's game defaults (30 Hz, 60 Hz against fixed
        // bodies), which let a part sink g/ω² ≈ 0.3 mm: millimetre parts
        // need contacts an order of magnitude firmer.
        world
            .integration_parameters
            .contact_softness
            .natural_frequency = config.contact_frequency as f32;
        world
            .integration_parameters
            .static_contact_softness
            .natural_frequency = 2.0 * config.contact_frequency as f32;

        let table = world.insert_collider(
            ColliderBuilder::cuboid(1.0, 1.0, TABLE_HALF_THICKNESS)
                .translation(Vector::new(0.0, 0.0, -TABLE_HALF_THICKNESS))
                .friction(config.table_friction as f32),
            None,
        );
        let mut handles = Vec::with_capacity(parts.len());
        for (spec, pose) in parts.iter().zip(poses) {
            spec.validate()?;
            let shape = spec.geometry.collider()?;
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose_to_rapier(pose))
                    .angular_damping(0.5)
                    .linear_damping(0.1),
            );
            let collider = world.insert_collider(
                ColliderBuilder::new(shape)
                    .density(spec.density as f32)
                    .friction(spec.friction as f32),
                Some(body),
            );
            handles.push((body, collider));
        }
        let park = Isometry3::translation(0.0, 0.0, 1.0);
        let fingers = fingers.map(|model| {
            let body = world.insert_body(
                RigidBodyBuilder::kinematic_position_based()
                    .pose(pose_to_rapier(&(park * model.at(0.0)))),
            );
            let [hx, hy, hz] = model.half_extents.map(|v| v as f32);
            // The hook flag only keeps rapier from recycling the finger's
            // contacts (see the module docs): no hook is ever installed.
            let collider = world.insert_collider(
                ColliderBuilder::cuboid(hx, hy, hz)
                    .friction(config.finger_friction as f32)
                    .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS),
                Some(body),
            );
            Finger {
                model,
                body,
                collider,
            }
        });
        let mut scene = Scene {
            world,
            dt: config.dt,
            table,
            parts: handles,
            fingers,
            tool: park,
            travel: [0.0; 2],
            time: 0.0,
            before_step: vec![Vector3::zeros(); parts.len()],
            loads: std::collections::VecDeque::with_capacity(LOAD_WINDOW),
        };
        scene.run(config.settle_time);
        Ok(scene)
    }

    /// Number of parts.
    pub fn part_count(&self) -> usize {
        self.parts.len()
    }

    /// World pose of part `i`, or `None` when out of range.
    pub fn part_pose(&self, i: usize) -> Option<Isometry3<f64>> {
        let (body, _) = self.parts.get(i)?;
        Some(pose_from_rapier(self.world.bodies[*body].position()))
    }

    /// Mass of part `i` as rapier computed it from its collider and
    /// density, kilograms; `None` when out of range.
    pub fn part_mass(&self, i: usize) -> Option<f64> {
        let (body, _) = self.parts.get(i)?;
        Some(f64::from(self.world.bodies[*body].mass()))
    }

    /// The tool pose the fingers follow.
    pub fn tool_pose(&self) -> Isometry3<f64> {
        self.tool
    }

    /// Travel of each finger, metres from the centre line.
    pub fn finger_travel(&self) -> [f64; 2] {
        self.travel
    }

    /// World pose of each finger box centre.
    pub fn finger_poses(&self) -> [Isometry3<f64>; 2] {
        std::array::from_fn(|k| self.tool * self.fingers[k].model.at(self.travel[k]))
    }

    /// Simulated time so far, seconds.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Teleports the gripper (no sweep through the parts) to `tool` with
    /// both fingers at `travel`.
    pub fn place_gripper(&mut self, tool: &Isometry3<f64>, travel: f64) {
        self.tool = *tool;
        self.travel = [travel; 2];
        for (k, f) in self.fingers.iter().enumerate() {
            let pose = pose_to_rapier(&(self.tool * f.model.at(self.travel[k])));
            self.world.bodies[f.body].set_position(pose, false);
            // Through the island manager: waking only the body leaves it
            // awake in a sleeping island (rapier asserts on that).
            self.world.wake_up(f.body, true);
        }
    }

    /// Moves the gripper to `tool` along a straight line (linear in
    /// position, spherical in rotation) over `duration` seconds, fingers
    /// keeping their travel, physics running.
    pub fn move_gripper(&mut self, tool: &Isometry3<f64>, duration: f64) {
        let steps = (duration / self.dt).ceil().max(1.0) as usize;
        let start = self.tool;
        for s in 1..=steps {
            let t = s as f64 / steps as f64;
            let pose = start.lerp_slerp(tool, t);
            self.step_with_tool(pose);
        }
    }

    /// Advances the simulation by `seconds` with the gripper still.
    pub fn run(&mut self, seconds: f64) {
        let steps = (seconds / self.dt).round() as usize;
        for _ in 0..steps {
            self.step_with_tool(self.tool);
        }
    }

    fn step_with_tool(&mut self, tool: Isometry3<f64>) {
        self.tool = tool;
        for (k, f) in self.fingers.iter().enumerate() {
            let pose = pose_to_rapier(&(self.tool * f.model.at(self.travel[k])));
            self.world.bodies[f.body].set_next_kinematic_position(pose);
            self.world.wake_up(f.body, true);
        }
        for (v, (body, _)) in self.before_step.iter_mut().zip(&self.parts) {
            *v = vec_from_rapier(self.world.bodies[*body].linvel());
        }
        self.world.step();
        self.time += self.dt;
        let load = self.step_load();
        if self.loads.len() == LOAD_WINDOW {
            self.loads.pop_front();
        }
        self.loads.push_back(load);
    }

    /// The load the parts put on the fingers in the last step: force and
    /// torque about the tool point, world frame (see
    /// [`gripper_load`](Self::gripper_load)).
    fn step_load(&self) -> (Vector3<f64>, Vector3<f64>) {
        let gravity = vec_from_rapier(self.world.gravity);
        let fingers = self.fingers.map(|f| f.collider);
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for ((body, collider), v0) in self.parts.iter().zip(&self.before_step) {
            let touches = |c: ColliderHandle| {
                self.world
                    .narrow_phase
                    .contact_pair(c, *collider)
                    .is_some_and(|p| p.has_any_active_contact())
            };
            if !fingers.iter().any(|f| touches(*f)) {
                continue;
            }
            let b = &self.world.bodies[*body];
            let m = f64::from(b.mass());
            // Everything but the fingers that pushes on the part: the
            // table and other parts (normal impulses; their friction is
            // left out, small for a part pressed or lifted straight).
            let mut others = Vector3::zeros();
            for pair in self.world.narrow_phase.contact_pairs_with(*collider) {
                let other = if pair.collider1 == *collider {
                    pair.collider2
                } else {
                    pair.collider1
                };
                if fingers.contains(&other) {
                    continue;
                }
                // `total_impulse` is what the pair applied to collider 1
                // along the normal from 1 to 2, pushing 1 away from 2.
                let j = -vec_from_rapier(pair.total_impulse());
                others += if pair.collider1 == *collider { j } else { -j };
            }
            let v1 = vec_from_rapier(b.linvel());
            // Newton for the part: m Δv = (F_fingers + m g) dt + J_others.
            let from_fingers = m * (v1 - v0) / self.dt - m * gravity - others / self.dt;
            let lever = vec_from_rapier(b.center_of_mass()) - self.tool.translation.vector;
            force -= from_fingers;
            torque -= lever.cross(&from_fingers);
        }
        (force, torque)
    }

    /// The load on the gripper from what it holds, as a wrist sensor
    /// between flange and fingers reads it when tared with the gripper
    /// empty: the force and torque (about the tool point, world frame,
    /// newtons and newton-metres) that the parts touching a finger put on
    /// the fingers, averaged over the last [`LOAD_WINDOW`] steps.
    ///
    /// Read from rapier by Newton's law for each such part: what the
    /// fingers push on it is its momentum change less gravity and less the
    /// contact impulses of the table and the other parts. A part held
    /// still reads its weight; a part pressed onto the table, less.
    pub fn gripper_load(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.loads.len().max(1) as f64;
        let (f, t) = self
            .loads
            .iter()
            .fold((Vector3::zeros(), Vector3::zeros()), |(f, t), (df, dt)| {
                (f + df, t + dt)
            });
        (f / n, t / n)
    }

    /// Takes part `i` out of the cell into a bin far beyond the table,
    /// where it stays fixed; the fingers open to `travel`. An index out of
    /// range changes nothing.
    pub fn bin_part(&mut self, i: usize, travel: f64) {
        if let Some((body, _)) = self.parts.get(i) {
            let bin = Isometry3::translation(5.0 + 0.1 * i as f64, 5.0, 0.0);
            let b = &mut self.world.bodies[*body];
            b.set_body_type(RigidBodyType::Fixed, true);
            b.set_position(pose_to_rapier(&bin), true);
        }
        let tool = self.tool;
        self.place_gripper(&tool, travel);
        self.run(self.dt);
    }

    /// Whether a finger box intersects a part or the table now.
    pub fn fingers_collide(&self) -> bool {
        self.fingers.iter().zip(self.travel).any(|(f, travel)| {
            let fc = &self.world.colliders[f.collider];
            let fpose = pose_to_rapier(&(self.tool * f.model.at(travel)));
            self.parts
                .iter()
                .map(|(_, c)| *c)
                .chain(std::iter::once(self.table))
                .any(|c| {
                    let other = &self.world.colliders[c];
                    query::intersection_test(&fpose, fc.shape(), other.position(), other.shape())
                        .map(|i| i.intersecting)
                        .unwrap_or(false)
                })
        })
    }

    /// How deep finger `k` is in the part it presses most now, metres (0
    /// when it touches within [`TOUCH_DISTANCE`]), or `None` when it touches
    /// no part. From the current poses, not from the narrow phase's
    /// contacts, which are a step old (see the module docs).
    fn finger_depth(&self, k: usize) -> Option<f64> {
        let finger = &self.fingers[k];
        let fc = &self.world.colliders[finger.collider];
        let fpose = pose_to_rapier(&(self.tool * finger.model.at(self.travel[k])));
        self.parts
            .iter()
            .filter_map(|(_, pc)| {
                let part = &self.world.colliders[*pc];
                let contact = query::contact(
                    &fpose,
                    fc.shape(),
                    part.position(),
                    part.shape(),
                    TOUCH_DISTANCE,
                );
                contact.ok().flatten().map(|c| f64::from(-c.dist).max(0.0))
            })
            .reduce(f64::max)
    }

    /// Closes the fingers on whatever lies between them, as a grasp does
    /// (steps 1 and 2 of the module docs), and holds them there: no lift.
    /// Errors: the open fingers already collide
    /// ([`GraspFailure::FingersCollide`]) or a finger closed without
    /// touching a part ([`GraspFailure::Missed`]).
    pub fn close(&mut self, config: &GraspConfig) -> Result<(), GraspFailure> {
        if self.fingers_collide() {
            return Err(GraspFailure::FingersCollide);
        }

        // Close: each finger in until it presses `squeeze` deep, then hold
        // that depth until both do.
        let step = config.close_speed.max(1e-3) * self.dt;
        let squeeze = config.squeeze.max(0.0);
        let open = self.travel.iter().fold(0.0f64, |m, t| m.max(*t));
        let max_steps =
            (open / step).ceil() as usize + (SQUEEZE_SETTLE_TIME / self.dt).ceil() as usize;
        let mut touched = [false; 2];
        for _ in 0..max_steps {
            let mut holding = [false; 2];
            for (k, hold) in holding.iter_mut().enumerate() {
                let inward = match self.finger_depth(k) {
                    Some(depth) => {
                        touched[k] = true;
                        *hold = (depth - squeeze).abs() <= SQUEEZE_TOLERANCE * squeeze;
                        (squeeze - depth).clamp(-step, step)
                    }
                    None => step,
                };
                // A finger that gives way never opens beyond where it started.
                self.travel[k] = (self.travel[k] - inward).clamp(0.0, open);
            }
            self.step_with_tool(self.tool);
            let closed_empty = self
                .travel
                .iter()
                .zip(touched)
                .any(|(t, touched)| *t <= 0.0 && !touched);
            if holding == [true; 2] || closed_empty {
                break;
            }
        }
        if touched.contains(&false) {
            return Err(GraspFailure::Missed);
        }
        Ok(())
    }

    /// Closes the fingers on part `target`, lifts and holds (see the module
    /// docs). An index out of range is a failed grasp of nothing.
    pub fn grasp(&mut self, target: usize, config: &GraspConfig) -> GraspReport {
        let start_time = self.time;
        let report =
            |scene: &Scene, failure: Option<GraspFailure>, rise: f64, slip: f64| GraspReport {
                success: failure.is_none(),
                failure,
                rise,
                slip,
                duration: scene.time - start_time,
            };
        let Some(start_pose) = self.part_pose(target) else {
            return report(self, Some(GraspFailure::Missed), 0.0, 0.0);
        };
        if let Err(failure) = self.close(config) {
            return report(self, Some(failure), 0.0, 0.0);
        }

        // Lift and hold.
        let lifted = Translation3::new(0.0, 0.0, config.lift) * self.tool;
        self.move_gripper(&lifted, config.lift / config.lift_speed.max(1e-3));
        let held = |scene: &Scene| {
            scene
                .part_pose(target)
                .map(|p| scene.tool.inverse() * p)
                .unwrap_or_else(Isometry3::identity)
        };
        let rel0 = held(self);
        let mut slip = 0.0f64;
        let steps = (config.hold_time / self.dt).round() as usize;
        for _ in 0..steps {
            self.step_with_tool(self.tool);
            let d = (held(self).translation.vector - rel0.translation.vector).norm();
            slip = slip.max(d);
        }
        let end = self.part_pose(target).unwrap_or(start_pose);
        let rise = end.translation.z - start_pose.translation.z;
        let failure = if rise < config.min_rise {
            Some(GraspFailure::NotLifted)
        } else if slip > config.max_slip {
            Some(GraspFailure::Slipped)
        } else {
            None
        };
        report(self, failure, rise, slip)
    }
}
