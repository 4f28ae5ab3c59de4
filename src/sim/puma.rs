//! The PUMA 260 arm: the URDF (`assets/puma260.urdf`), forward kinematics
//! from it, and inverse kinematics of the tool pose.
//!
//! The paper's cell (§2, Fig. 1 and 2) has two PUMA 260 arms, each with a
//! parallel-jaw gripper and a "self-viewing" hand camera. No public URDF of
//! the 260 exists, so the crate ships its own, built from the standard
//! Denavit–Hartenberg model A of `reference/puma260.md` ([`DhTable::PUMA260`]).
//!
//! * **Forward kinematics** walks the URDF's joint tree ([`Puma::flange_pose`],
//!   [`Puma::tool_pose`], [`Puma::link_poses`]). [`DhTable::forward`] is the
//!   independent textbook product of DH matrices; the two agree to 1e-9 m
//!   (tested at 1,000 seeded configurations), and [`Puma::from_urdf_str`]
//!   refuses a URDF that disagrees with its table.
//! * **Inverse kinematics** ([`Puma::ik_tool`]) is analytic, using the
//!   spherical wrist (joint axes 4, 5, 6 meet at the wrist centre): the wrist
//!   centre gives θ1 (two shoulder branches, from the 0.127 m lateral offset
//!   d2 + d3), θ2 and θ3 (two elbow branches, law of cosines), and the wrist
//!   rotation R₃⁶ gives θ4, θ5, θ6 as ZYZ Euler angles (two wrist branches).
//!   Of the up to eight solutions, each joint is wrapped by multiples of 2π
//!   into its limits (θ4 and θ6 span more than a turn) nearest to the current
//!   joint value, and the solution nearest to the current configuration
//!   (Euclidean in joint space) wins. At the wrist singularity (θ5 = 90°,
//!   axes 4 and 6 aligned) θ4 keeps its current value and θ6 takes the rest.
//!   Because the closed form covers every pose of this arm, no iterative
//!   (damped least squares) fallback is needed; a pose out of reach is
//!   [`SimError::Unreachable`] and one reachable only outside the joint
//!   limits is [`SimError::OutsideJointLimits`].
//!
//! ```
//! use eyeinhand::sim::puma::Puma;
//! use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
//!
//! let puma = Puma::puma260()?;
//! let home = Puma::HOME;
//! let tool = puma.tool_pose(&home);
//! // Move the tool 2 cm along its own x axis and rotate it 10° about its z axis.
//! let goal = tool
//!     * Isometry3::from_parts(
//!         Translation3::new(0.02, 0.0, 0.0),
//!         UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 10f64.to_radians()),
//!     );
//! let q = puma.ik_tool(&goal, &home)?;
//! let reached = puma.tool_pose(&q);
//! assert!((reached.translation.vector - goal.translation.vector).norm() < 1e-9);
//! assert!(reached.rotation.angle_to(&goal.rotation) < 1e-9);
//! # Ok::<(), eyeinhand::sim::SimError>(())
//! ```

use super::SimError;
use super::mesh::TriMesh;
use super::scene::FingerModel;
use super::snapshot::{Material, Surface};
use crate::angle::wrap_upper;
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The URDF of the PUMA 260 with gripper and hand camera shipped with the
/// crate (`assets/puma260.urdf`).
pub const PUMA260_URDF: &str = include_str!("../../assets/puma260.urdf");

/// One row of a standard Denavit–Hartenberg table:
/// `T = Rz(θ + theta_offset) · Tz(d) · Tx(a) · Rx(alpha)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Link twist α, radians.
    pub alpha: f64,
    /// Link length a, metres.
    pub a: f64,
    /// Link offset d, metres.
    pub d: f64,
    /// Constant added to the joint angle, radians.
    pub theta_offset: f64,
}

/// A six-joint standard DH table (base frame to flange frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhTable {
    /// The rows, joint 1 first.
    pub rows: [DhRow; 6],
}

const INCH: f64 = 0.0254;

impl DhTable {
    /// Model A of `reference/puma260.md` (UPenn MEAM 520 course model),
    /// converted from inches: shoulder height 13.0, upper arm 8.0, shoulder
    /// offsets −2.5 and −2.5, forearm 8.0, flange 2.5, with θ5 offset +π/2.
    pub const PUMA260: DhTable = DhTable {
        rows: [
            DhRow {
                alpha: FRAC_PI_2,
                a: 0.0,
                d: 13.0 * INCH,
                theta_offset: 0.0,
            },
            DhRow {
                alpha: 0.0,
                a: 8.0 * INCH,
                d: -2.5 * INCH,
                theta_offset: 0.0,
            },
            DhRow {
                alpha: -FRAC_PI_2,
                a: 0.0,
                d: -2.5 * INCH,
                theta_offset: 0.0,
            },
            DhRow {
                alpha: FRAC_PI_2,
                a: 0.0,
                d: 8.0 * INCH,
                theta_offset: 0.0,
            },
            DhRow {
                alpha: FRAC_PI_2,
                a: 0.0,
                d: 0.0,
                theta_offset: FRAC_PI_2,
            },
            DhRow {
                alpha: 0.0,
                a: 0.0,
                d: 2.5 * INCH,
                theta_offset: 0.0,
            },
        ],
    };

    /// The flange pose in the base frame: the plain product of the six DH
    /// matrices (the textbook reference the URDF is tested against).
    pub fn forward(&self, q: &[f64; 6]) -> Isometry3<f64> {
        let mut t = Matrix4::<f64>::identity();
        for (row, &qi) in self.rows.iter().zip(q) {
            let (st, ct) = (qi + row.theta_offset).sin_cos();
            let (sa, ca) = row.alpha.sin_cos();
            #[rustfmt::skip]
            let a = Matrix4::new(
                ct, -st * ca,  st * sa, row.a * ct,
                st,  ct * ca, -ct * sa, row.a * st,
                0.0,      sa,       ca,      row.d,
                0.0,     0.0,      0.0,        1.0,
            );
            t *= a;
        }
        let r = Rotation3::from_matrix_unchecked(t.fixed_view::<3, 3>(0, 0).into_owned());
        Isometry3::from_parts(
            Translation3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    /// Whether the table has the PUMA structure the closed-form inverse
    /// kinematics assumes: twists (π/2, 0, −π/2, π/2, π/2, 0), a1 = a3 = a4 =
    /// a5 = a6 = 0 and d5 = 0 (a spherical wrist).
    fn has_puma_structure(&self) -> bool {
        let alphas = [FRAC_PI_2, 0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 0.0];
        let close = |x: f64, y: f64| (x - y).abs() < 1e-12;
        self.rows
            .iter()
            .zip(alphas)
            .all(|(r, al)| close(r.alpha, al))
            && [0, 2, 3, 4, 5].iter().all(|&i| close(self.rows[i].a, 0.0))
            && close(self.rows[4].d, 0.0)
    }
}

/// Lower and upper limit of one joint, radians (or metres for the fingers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// Lowest allowed value.
    pub lower: f64,
    /// Highest allowed value.
    pub upper: f64,
}

impl JointLimit {
    fn contains(&self, q: f64) -> bool {
        q >= self.lower - 1e-12 && q <= self.upper + 1e-12
    }
}

/// What a URDF joint does to its child link.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    Fixed,
    /// Index into the arm's six joints.
    Arm(usize),
    /// A finger, moved by the gripper opening.
    Finger,
}

#[derive(Debug, Clone)]
struct TreeJoint {
    parent: usize,
    child: usize,
    origin: Isometry3<f64>,
    axis: Vector3<f64>,
    motion: Motion,
}

/// One visual solid of a link, for the renderer.
#[derive(Debug, Clone)]
pub struct LinkVisual {
    /// Index of the link in [`Puma::link_names`].
    pub link: usize,
    /// Pose of the solid in the link frame.
    pub origin: Isometry3<f64>,
    /// The solid, in its own frame.
    pub mesh: TriMesh,
    /// Its look.
    pub material: Material,
}

/// The arm, gripper and camera link loaded from a URDF, with its DH table.
#[derive(Debug, Clone)]
pub struct Puma {
    dh: DhTable,
    link_names: Vec<String>,
    /// Joints in topological order (a parent's joint before its child's).
    joints: Vec<TreeJoint>,
    limits: [JointLimit; 6],
    finger_limit: JointLimit,
    /// Link indices of the flange and the tool point.
    flange: usize,
    tool: usize,
    /// Fixed pose of the tool frame in the flange frame.
    flange_to_tool: Isometry3<f64>,
    finger_links: Vec<usize>,
    fingers: [FingerModel; 2],
    visuals: Vec<LinkVisual>,
}

fn iso_from_urdf(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [r, p, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn urdf_err(reason: impl Into<String>) -> SimError {
    SimError::Urdf {
        reason: reason.into(),
    }
}

impl Puma {
    /// A configuration over the table in front of the arm: the tool points
    /// straight down, about 0.1 m above the table at (0.27, 0) m, elbow up.
    pub const HOME: [f64; 6] = [-0.4897, 0.5002, -3.3422, 0.0, 1.2713, -0.4897];

    /// The shipped PUMA 260 ([`PUMA260_URDF`], [`DhTable::PUMA260`]).
    pub fn puma260() -> Result<Self, SimError> {
        Self::from_urdf_str(PUMA260_URDF, DhTable::PUMA260)
    }

    /// Loads an arm from URDF text and the DH table its revolute joints
    /// follow.
    ///
    /// The URDF must have a chain of exactly six revolute joints from its
    /// root to a link named `flange`, a link `tool` fixed to the flange (the
    /// tool point between the fingertips), and any number of prismatic finger
    /// joints on the flange, all driven by the same opening. The URDF's
    /// forward kinematics must equal `dh` to 1e-9 m and 1e-9 rad at a set of
    /// test configurations, and `dh` must have the PUMA structure (spherical
    /// wrist) the closed-form inverse kinematics needs.
    pub fn from_urdf_str(urdf: &str, dh: DhTable) -> Result<Self, SimError> {
        if !dh.has_puma_structure() {
            return Err(urdf_err(
                "DH table lacks the PUMA structure (spherical wrist) of the closed-form IK",
            ));
        }
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| urdf_err(e.to_string()))?;
        let link_names: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
        let index = |name: &str| {
            link_names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| urdf_err(format!("joint names unknown link {name}")))
        };
        let mut raw = Vec::with_capacity(robot.joints.len());
        for j in &robot.joints {
            let axis = Vector3::from(j.axis.xyz.0);
            let axis = axis
                .try_normalize(1e-12)
                .ok_or_else(|| urdf_err(format!("joint {} has a zero axis", j.name)))?;
            raw.push((
                index(&j.parent.link)?,
                index(&j.child.link)?,
                iso_from_urdf(&j.origin),
                axis,
                j,
            ));
        }
        let mut has_parent = vec![false; link_names.len()];
        for r in &raw {
            if std::mem::replace(&mut has_parent[r.1], true) {
                return Err(urdf_err(format!(
                    "link {} has two parents",
                    link_names[r.1]
                )));
            }
        }
        let roots: Vec<usize> = (0..link_names.len()).filter(|&i| !has_parent[i]).collect();
        let [root] = roots[..] else {
            return Err(urdf_err("the URDF must have exactly one root link"));
        };
        let flange = index("flange")?;
        let tool = index("tool")?;

        // The arm joints are the revolute joints on the path root -> flange.
        let parent_joint = |link: usize| raw.iter().position(|r| r.1 == link);
        let mut path = Vec::new();
        let mut link = flange;
        while link != root {
            let j = parent_joint(link).ok_or_else(|| urdf_err("flange not below the root"))?;
            path.push(j);
            link = raw[j].0;
        }
        path.reverse();
        let arm: Vec<usize> = path
            .iter()
            .copied()
            .filter(|&j| raw[j].4.joint_type == urdf_rs::JointType::Revolute)
            .collect();
        if arm.len() != 6 {
            return Err(urdf_err(format!(
                "expected 6 revolute joints from root to flange, found {}",
                arm.len()
            )));
        }
        let mut limits = [JointLimit {
            lower: 0.0,
            upper: 0.0,
        }; 6];
        for (k, &j) in arm.iter().enumerate() {
            let l = &raw[j].4.limit;
            if !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
                return Err(urdf_err(format!(
                    "joint {} needs finite limits",
                    raw[j].4.name
                )));
            }
            limits[k] = JointLimit {
                lower: l.lower,
                upper: l.upper,
            };
        }

        let mut finger_limit: Option<JointLimit> = None;
        let mut finger_links = Vec::new();
        let mut motions = Vec::with_capacity(raw.len());
        for (j, r) in raw.iter().enumerate() {
            let motion = if let Some(k) = arm.iter().position(|&a| a == j) {
                Motion::Arm(k)
            } else {
                match r.4.joint_type {
                    urdf_rs::JointType::Fixed => Motion::Fixed,
                    urdf_rs::JointType::Prismatic if r.0 == flange => {
                        let l = JointLimit {
                            lower: r.4.limit.lower,
                            upper: r.4.limit.upper,
                        };
                        if !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
                            return Err(urdf_err(format!(
                                "finger joint {} needs finite limits",
                                r.4.name
                            )));
                        }
                        if finger_limit.is_some_and(|f| f != l) {
                            return Err(urdf_err("finger joints must share their limits"));
                        }
                        finger_limit = Some(l);
                        finger_links.push(r.1);
                        Motion::Finger
                    }
                    _ => {
                        return Err(urdf_err(format!(
                            "joint {} is neither an arm joint, a finger on the flange nor fixed",
                            r.4.name
                        )));
                    }
                }
            };
            motions.push(motion);
        }
        let finger_limit = finger_limit.ok_or_else(|| urdf_err("no prismatic finger joints"))?;
        if finger_links.len() != 2 {
            return Err(urdf_err("the gripper needs exactly two prismatic fingers"));
        }

        // Topological order: repeatedly take joints whose parent is placed.
        let mut placed = vec![false; link_names.len()];
        placed[root] = true;
        let mut joints = Vec::with_capacity(raw.len());
        let mut done = vec![false; raw.len()];
        while joints.len() < raw.len() {
            let before = joints.len();
            for (j, r) in raw.iter().enumerate() {
                if !done[j] && placed[r.0] {
                    done[j] = true;
                    placed[r.1] = true;
                    joints.push(TreeJoint {
                        parent: r.0,
                        child: r.1,
                        origin: r.2,
                        axis: r.3,
                        motion: motions[j],
                    });
                }
            }
            if joints.len() == before {
                return Err(urdf_err("the joint graph has a cycle"));
            }
        }
        let tool_joint = joints
            .iter()
            .find(|j| j.child == tool)
            .ok_or_else(|| urdf_err("link tool has no joint"))?;
        if tool_joint.parent != flange || tool_joint.motion != Motion::Fixed {
            return Err(urdf_err("link tool must be fixed to link flange"));
        }
        let flange_to_tool = tool_joint.origin;

        let mut visuals = Vec::new();
        for (li, l) in robot.links.iter().enumerate() {
            for v in &l.visual {
                let mesh = match &v.geometry {
                    urdf_rs::Geometry::Box { size } => TriMesh::cuboid([
                        (size.0[0] / 2.0) as f32,
                        (size.0[1] / 2.0) as f32,
                        (size.0[2] / 2.0) as f32,
                    ]),
                    urdf_rs::Geometry::Cylinder { radius, length } => {
                        TriMesh::cylinder(*radius as f32, (*length / 2.0) as f32, 24)
                    }
                    other => {
                        return Err(urdf_err(format!(
                            "link {}: unsupported visual geometry {other:?}",
                            l.name
                        )));
                    }
                };
                let rgba = v
                    .material
                    .as_ref()
                    .and_then(|m| {
                        m.color.clone().or_else(|| {
                            robot
                                .materials
                                .iter()
                                .find(|g| g.name == m.name)
                                .and_then(|g| g.color.clone())
                        })
                    })
                    .map(|c| c.rgba.0)
                    .unwrap_or([0.6, 0.6, 0.6, 1.0]);
                visuals.push(LinkVisual {
                    link: li,
                    origin: iso_from_urdf(&v.origin),
                    mesh,
                    material: Material {
                        colour: [rgba[0] as f32, rgba[1] as f32, rgba[2] as f32],
                        specular: 0.3,
                        shininess: 24.0,
                        surface: Surface::Smooth,
                        soiled: false,
                    },
                });
            }
        }

        // Each finger as the scene simulates it: its one box, in the tool frame.
        let tool_from_flange = flange_to_tool.inverse();
        let mut fingers = Vec::with_capacity(2);
        for &fl in &finger_links {
            let joint = joints
                .iter()
                .find(|j| j.child == fl)
                .ok_or_else(|| urdf_err("finger link without joint"))?;
            let boxes: Vec<_> = robot.links[fl]
                .visual
                .iter()
                .filter_map(|v| match &v.geometry {
                    urdf_rs::Geometry::Box { size } => Some((iso_from_urdf(&v.origin), size.0)),
                    _ => None,
                })
                .collect();
            let [(origin, size)] = boxes[..] else {
                return Err(urdf_err(format!(
                    "finger link {} needs exactly one box visual",
                    link_names[fl]
                )));
            };
            let mount = tool_from_flange * joint.origin;
            fingers.push(FingerModel {
                half_extents: size.map(|v| v / 2.0),
                closed: mount * origin,
                axis: mount.rotation * joint.axis,
            });
        }

        let fingers = [fingers[0], fingers[1]];
        let puma = Puma {
            fingers,
            dh,
            link_names,
            joints,
            limits,
            finger_limit,
            flange,
            tool,
            flange_to_tool,
            finger_links,
            visuals,
        };
        puma.check_against_dh()?;
        Ok(puma)
    }

    /// Refuses a URDF whose chain does not follow the DH table the inverse
    /// kinematics uses.
    fn check_against_dh(&self) -> Result<(), SimError> {
        let probes: [[f64; 6]; 4] = [
            [0.0; 6],
            Self::HOME,
            [0.3, -0.7, 0.9, -1.1, 1.3, 2.0],
            [-2.0, 1.9, -3.0, 0.5, -0.4, -1.5],
        ];
        for q in &probes {
            let a = self.flange_pose(q);
            let b = self.dh.forward(q);
            if (a.translation.vector - b.translation.vector).norm() > 1e-9
                || a.rotation.angle_to(&b.rotation) > 1e-9
            {
                return Err(urdf_err(format!(
                    "URDF chain disagrees with the DH table at q = {q:?}"
                )));
            }
        }
        Ok(())
    }

    /// The DH table the inverse kinematics uses.
    pub fn dh(&self) -> &DhTable {
        &self.dh
    }

    /// The six arm joint limits, radians.
    pub fn limits(&self) -> &[JointLimit; 6] {
        &self.limits
    }

    /// Travel of each finger from the centre line, metres (0 = closed).
    pub fn finger_limit(&self) -> JointLimit {
        self.finger_limit
    }

    /// Names of the URDF links, in file order.
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// The link tree: `(parent, child)` link indices of every joint, a
    /// parent's joint before its child's.
    pub fn joint_links(&self) -> Vec<(usize, usize)> {
        self.joints.iter().map(|j| (j.parent, j.child)).collect()
    }

    /// Link indices of the fingers.
    pub fn finger_links(&self) -> &[usize] {
        &self.finger_links
    }

    /// The fingers as boxes in the tool frame, as the scene simulates them.
    pub fn fingers(&self) -> [FingerModel; 2] {
        self.fingers
    }

    /// The visual solids of all links.
    pub fn visuals(&self) -> &[LinkVisual] {
        &self.visuals
    }

    /// Pose of the tool frame in the flange frame (fixed by the URDF).
    pub fn flange_to_tool(&self) -> Isometry3<f64> {
        self.flange_to_tool
    }

    /// Poses of every link in the base frame, indexed like
    /// [`Puma::link_names`], for arm joints `q` and finger travel `finger`
    /// (metres from the centre line).
    pub fn link_poses(&self, q: &[f64; 6], finger: f64) -> Vec<Isometry3<f64>> {
        let mut poses = vec![Isometry3::identity(); self.link_names.len()];
        for j in &self.joints {
            let local = match j.motion {
                Motion::Fixed => j.origin,
                Motion::Arm(k) => {
                    j.origin
                        * UnitQuaternion::from_axis_angle(
                            &nalgebra::Unit::new_unchecked(j.axis),
                            q[k],
                        )
                }
                Motion::Finger => j.origin * Translation3::from(j.axis * finger),
            };
            poses[j.child] = poses[j.parent] * local;
        }
        poses
    }

    /// The flange pose (DH frame 6) in the base frame, from the URDF.
    pub fn flange_pose(&self, q: &[f64; 6]) -> Isometry3<f64> {
        self.link_poses(q, 0.0)[self.flange]
    }

    /// The tool pose (between the fingertips, z along the approach) in the
    /// base frame, from the URDF.
    pub fn tool_pose(&self, q: &[f64; 6]) -> Isometry3<f64> {
        self.link_poses(q, 0.0)[self.tool]
    }

    /// Whether every joint of `q` lies within its limits.
    pub fn within_limits(&self, q: &[f64; 6]) -> bool {
        q.iter().zip(&self.limits).all(|(&v, l)| l.contains(v))
    }

    /// Joint values reaching the tool pose `target`, nearest to `current`.
    pub fn ik_tool(
        &self,
        target: &Isometry3<f64>,
        current: &[f64; 6],
    ) -> Result<[f64; 6], SimError> {
        self.ik_flange(&(target * self.flange_to_tool.inverse()), current)
    }

    /// Joint values reaching the flange pose `target`, nearest to `current`.
    pub fn ik_flange(
        &self,
        target: &Isometry3<f64>,
        current: &[f64; 6],
    ) -> Result<[f64; 6], SimError> {
        let finite = target.translation.vector.iter().all(|v| v.is_finite())
            && target.rotation.coords.iter().all(|v| v.is_finite());
        if !finite || !current.iter().all(|v| v.is_finite()) {
            return Err(SimError::InvalidInput {
                what: "IK target or current joints not finite".into(),
            });
        }
        let candidates = self.ik_solutions(target, current)?;
        let mut best: Option<([f64; 6], f64)> = None;
        let mut worst_joint = 0;
        for cand in candidates {
            let mut q = [0.0; 6];
            let mut ok = true;
            for i in 0..6 {
                match self.nearest_within_limits(i, cand[i], current[i]) {
                    Some(v) => q[i] = v,
                    None => {
                        worst_joint = worst_joint.max(i);
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                let d: f64 = q.iter().zip(current).map(|(a, b)| (a - b).powi(2)).sum();
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((q, d));
                }
            }
        }
        best.map(|(q, _)| q)
            .ok_or(SimError::OutsideJointLimits { joint: worst_joint })
    }

    /// `angle + 2πk` within joint `i`'s limits nearest to `current`.
    fn nearest_within_limits(&self, i: usize, angle: f64, current: f64) -> Option<f64> {
        let l = self.limits[i];
        let k0 = ((current - angle) / TAU).round();
        [k0, k0 - 1.0, k0 + 1.0, k0 - 2.0, k0 + 2.0]
            .into_iter()
            .map(|k| angle + k * TAU)
            .filter(|&v| l.contains(v))
            .map(|v| v.clamp(l.lower, l.upper))
            .min_by(|a, b| (a - current).abs().total_cmp(&(b - current).abs()))
            .or_else(|| {
                // The nearest wrap failed; any wrap inside the limits will do.
                let k_lo = ((l.lower - angle) / TAU).ceil();
                let v = angle + k_lo * TAU;
                l.contains(v).then_some(v)
            })
    }

    /// All closed-form solutions (up to 8, angles in (−π, π] before
    /// wrapping into limits) for the flange pose `target`.
    fn ik_solutions(
        &self,
        target: &Isometry3<f64>,
        current: &[f64; 6],
    ) -> Result<Vec<[f64; 6]>, SimError> {
        let r = &self.dh.rows;
        let (d1, a2, lateral, d4, d6) = (r[0].d, r[1].a, r[1].d + r[2].d, r[3].d, r[5].d);
        let rot = target.rotation.to_rotation_matrix();
        let z6 = rot.matrix().column(2).into_owned();
        let w = target.translation.vector - d6 * z6;

        let rho2 = w.x * w.x + w.y * w.y;
        if rho2 < lateral * lateral {
            return Err(SimError::Unreachable {
                reason: format!(
                    "wrist centre {:.4} m from the base axis, inside the {:.4} m shoulder offset",
                    rho2.sqrt(),
                    lateral.abs()
                ),
            });
        }
        let u_abs = (rho2 - lateral * lateral).sqrt();
        let v = w.z - d1;
        let mut out = Vec::with_capacity(8);
        for u in [u_abs, -u_abs] {
            // (w.x, w.y) = Rz(t1) · (u, −lateral).
            let t1 = w.y.atan2(w.x) - (-lateral).atan2(u);
            // u = a2 cos t2 − d4 sin(t2 + t3), v = a2 sin t2 + d4 cos(t2 + t3):
            // a two-link arm with link angles t2 and t2 + t3 + π/2.
            let c = (u * u + v * v - a2 * a2 - d4 * d4) / (2.0 * a2 * d4);
            if c.abs() > 1.0 + 1e-12 {
                return Err(SimError::Unreachable {
                    reason: format!(
                        "wrist centre {:.4} m from the shoulder, beyond the arm's reach {:.4}..{:.4} m",
                        (u * u + v * v).sqrt(),
                        (a2 - d4).abs(),
                        a2 + d4
                    ),
                });
            }
            let c = c.clamp(-1.0, 1.0);
            for elbow in [c.acos(), -c.acos()] {
                let t2 = v.atan2(u) - (d4 * elbow.sin()).atan2(a2 + d4 * elbow.cos());
                let t3 = elbow - FRAC_PI_2;
                let q123 = [
                    t1 - r[0].theta_offset,
                    t2 - r[1].theta_offset,
                    t3 - r[2].theta_offset,
                ];
                for wrist in self.wrist_solutions(&q123, &rot, current) {
                    out.push([q123[0], q123[1], q123[2], wrist[0], wrist[1], wrist[2]]);
                }
            }
        }
        Ok(out
            .into_iter()
            .map(|q| q.map(|a| wrap_upper(a, TAU)))
            .collect())
    }

    /// θ4, θ5, θ6 for the given θ1..θ3 and flange rotation.
    ///
    /// With the PUMA twists the wrist is Rz(t4) Rx(π/2) Rz(t5) Rx(π/2) Rz(t6)
    /// = Rz(t4) Ry(−t5) Rz(−t6) Rx(π), so N = R₃⁶ Rx(π) has ZYZ Euler angles
    /// (t4, −t5, −t6).
    fn wrist_solutions(
        &self,
        q123: &[f64; 3],
        rot: &Rotation3<f64>,
        current: &[f64; 6],
    ) -> Vec<[f64; 3]> {
        let r = &self.dh.rows;
        let mut r03 = Matrix3::identity();
        for i in 0..3 {
            let (st, ct) = (q123[i] + r[i].theta_offset).sin_cos();
            let (sa, ca) = r[i].alpha.sin_cos();
            #[rustfmt::skip]
            let ri = Matrix3::new(
                ct, -st * ca,  st * sa,
                st,  ct * ca, -ct * sa,
                0.0,      sa,       ca,
            );
            r03 *= ri;
        }
        let rx_pi = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        let n = r03.transpose() * rot.matrix() * rx_pi;
        let (o4, o5, o6) = (r[3].theta_offset, r[4].theta_offset, r[5].theta_offset);
        let sb = (n[(0, 2)].powi(2) + n[(1, 2)].powi(2)).sqrt();
        let cb = n[(2, 2)];
        if sb < 1e-10 {
            // Axes 4 and 6 aligned: keep θ4, give the rest to θ6.
            let t4 = current[3] + o4;
            if cb > 0.0 {
                // N = Rz(t4 + γ), γ = −t6.
                let sum = n[(1, 0)].atan2(n[(0, 0)]);
                let t6 = -(sum - t4);
                vec![[t4 - o4, -o5, t6 - o6]]
            } else {
                // N = Rz(t4) Ry(π) Rz(γ) = Rz(t4 − γ) Ry(π).
                let m = n * Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
                let diff = m[(1, 0)].atan2(m[(0, 0)]);
                let t6 = -(t4 - diff);
                vec![[t4 - o4, PI - o5, t6 - o6]]
            }
        } else {
            let mut v = Vec::with_capacity(2);
            for s in [1.0, -1.0] {
                let beta = (s * sb).atan2(cb);
                let alpha = (s * n[(1, 2)]).atan2(s * n[(0, 2)]);
                let gamma = (s * n[(2, 1)]).atan2(-s * n[(2, 0)]);
                v.push([alpha - o4, -beta - o5, -gamma - o6]);
            }
            v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_points_the_tool_down_over_the_table() {
        let puma = Puma::puma260().unwrap();
        assert!(puma.within_limits(&Puma::HOME));
        let tool = puma.tool_pose(&Puma::HOME);
        let z = tool.rotation * Vector3::z();
        assert!(z.z < -0.99, "tool z {z:?}");
        assert!(
            tool.translation.z > 0.05 && tool.translation.z < 0.2,
            "{tool:?}"
        );
    }

    #[test]
    fn a_urdf_that_disagrees_with_its_table_is_refused() {
        let mut dh = DhTable::PUMA260;
        dh.rows[1].a += 0.001;
        assert!(matches!(
            Puma::from_urdf_str(PUMA260_URDF, dh),
            Err(SimError::Urdf { .. })
        ));
        assert!(matches!(
            Puma::from_urdf_str("<robot", DhTable::PUMA260),
            Err(SimError::Urdf { .. })
        ));
    }
}
