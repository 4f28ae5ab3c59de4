//! The parts on the table: Baufix-like cubes, slats, bolts and nuts (the
//! paper's Fig. 1 and Fig. 14, "some 20 different objects", §2).
//!
//! A part is data, a [`PartSpec`]: one [`Geometry`] (solids built from a
//! box, a cylinder, a hex prism or an extruded 2-D outline with holes) that
//! gives both the render mesh ([`Geometry::mesh`]) and the physics collider,
//! a colour, the grasp pose of the tool relative to the part, the width the
//! fingers close across, and the rotational symmetry order about the
//! vertical axis (which makes grasp poses 360°/n apart equivalent).
//!
//! Conventions: the part frame has z up and rests on the table at z = 0
//! (so a part placed with an identity rotation lies as it would fall). The
//! grasp pose is the tool frame at the grasp: origin between the fingertips,
//! z pointing down (the approach), the fingers closing along its y axis.
//!
//! Sizes are the project's approximations of Baufix parts
//! (`reference/puma260.md`): cube 25 mm with a Ø 7 mm hole, slats 20 mm wide
//! and 4 mm thick with 3/5/7 holes at 20 mm pitch and rounded ends, bolts
//! with a 14 mm hex head and a Ø 7 mm shaft of 20/30/50 mm, nuts 14 mm across
//! flats and 8 mm thick. A bolt lies on a flat of its head with its shaft
//! tip on the table, so its frame has that tilt built in (tan φ = 3.5 mm /
//! shaft length) and it rests level in its own frame.
//!
//! Choices where the reference is silent (documented estimates): density
//! 700 kg/m³ (beech), friction 0.8, fingertips 1 mm above the part's bottom
//! at the grasp (2 mm for the cube), and colliders that ignore the holes (a
//! finger never enters one): an extrusion's collider is the convex hull of
//! its outline, reduced to its 6 most significant corners (Visvalingam),
//! when that is convex, else one convex prism per piece of the outline cut
//! at its reflex corners along the edges ending there (an L into two
//! rectangles, a cross into rectangles); a rectangular outline or piece is
//! a box. A convex outline with parallel sides is first cut across their
//! ends: the band between them is a box, the pieces beyond (a slat's
//! rounded ends) are reduced. The reduction cuts only those ends, by
//! under 1 mm.
//!
//! ## Why rectangles are boxes
//!
//! A finger box against a box gets its contacts from a separating-axis
//! test, which is exact. Against a convex polyhedron, rapier's narrow phase
//! runs GJK (and EPA once they overlap) warm-started from the pair's last
//! contact normal, and a finger that had just touched a face and then
//! pressed a fraction of a millimetre into it, away from the prism's
//! centre, got a contact through the far side: normal reversed, 17.9 mm
//! deep (the 12 mm arm plus the 6 mm finger), where a fresh query at the
//! same poses (no warm start) gave the true 0.05 mm. The solver then pulls
//! the part into that finger, the other finger loses it and the grasp
//! fails `NotLifted` with rise 0.
//! An L-bracket grasped 8 mm off its middle missed 18 grasps in 200 (a
//! plain 44 × 12 mm plate, as a 5-corner outline, 32 in 200) that way; as
//! boxes, none. Non-rectangular prisms (hexagons, the slats' reduced ends,
//! other user outlines) still go through the polyhedral path: the catalogue
//! grasps them at their centre, where this was not seen in 200 grasps each.
//!
//! ```
//! use eyeinhand::sim::parts::{catalogue, Geometry, PartColour, PartSpec, Shape, Solid};
//! use eyeinhand::sim::mesh;
//! use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion};
//! use std::f64::consts::PI;
//!
//! let parts = catalogue();
//! assert_eq!(parts.len(), 20);
//! assert!(parts.iter().any(|p| p.name == "slat5-blue"));
//!
//! // A user-defined part: an L-shaped 5 mm plate with one hole, purple.
//! let outline = vec![[0.0, 0.0], [0.04, 0.0], [0.04, 0.015], [0.015, 0.015], [0.015, 0.04], [0.0, 0.04]];
//! let hole = mesh::circle([0.0075, 0.0075], 0.003, 12);
//! let plate = Geometry::single(
//!     Isometry3::translation(0.0, 0.0, 0.0025),
//!     Shape::Extrusion { outline, holes: vec![hole], half_height: 0.0025 },
//! );
//! let grasp = Isometry3::from_parts(
//!     Translation3::new(0.0275, 0.0075, 0.001),
//!     UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
//! );
//! let part = PartSpec::new("ell-purple", plate, [0.5, 0.1, 0.6], grasp, 0.015)?;
//! assert_eq!(part.symmetry, 1);
//! assert!(part.geometry.mesh()?.triangle_count() > 20);
//! # Ok::<(), eyeinhand::sim::SimError>(())
//! ```

use super::SimError;
use super::mesh::{self, TriMesh};
use super::polygon;
use super::rapier_math::{pose_to_rapier, vec_to_rapier};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::SharedShape;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// One solid primitive, in its own frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A box centred on the origin.
    Cuboid {
        /// Half extents along x, y, z, metres.
        half_extents: [f64; 3],
    },
    /// A cylinder about the z axis, centred on the origin.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Half of its length, metres.
        half_height: f64,
    },
    /// A regular hexagonal prism about the z axis, centred on the origin,
    /// flats facing ±y.
    HexPrism {
        /// Distance between opposite flats, metres.
        across_flats: f64,
        /// Half of its height, metres.
        half_height: f64,
    },
    /// A 2-D outline (x, y, metres) with holes, extruded along z from
    /// −`half_height` to +`half_height`.
    Extrusion {
        /// The outline's corners, either winding.
        outline: Vec<[f64; 2]>,
        /// Holes through it, each a list of corners.
        holes: Vec<Vec<[f64; 2]>>,
        /// Half of the thickness, metres.
        half_height: f64,
    },
}

/// Corners kept of a convex outline for its collider.
const MAX_HULL_CORNERS: usize = 6;

/// Facets around a round edge (holes, shafts) in meshes.
const ROUND_SEGMENTS: usize = 16;

impl Shape {
    fn mesh(&self) -> Result<TriMesh, SimError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        match self {
            Shape::Cuboid { half_extents } => {
                if !half_extents.iter().all(|&v| positive(v)) {
                    return Err(geom_err("cuboid half extents must be positive"));
                }
                Ok(TriMesh::cuboid(half_extents.map(|v| v as f32)))
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                if !(positive(*radius) && positive(*half_height)) {
                    return Err(geom_err("cylinder radius and half height must be positive"));
                }
                Ok(TriMesh::cylinder(
                    *radius as f32,
                    *half_height as f32,
                    ROUND_SEGMENTS as u32,
                ))
            }
            Shape::HexPrism {
                across_flats,
                half_height,
            } => TriMesh::hex_prism(*across_flats, *half_height),
            Shape::Extrusion {
                outline,
                holes,
                half_height,
            } => TriMesh::extrusion(outline, holes, *half_height),
        }
    }

    fn collider(&self) -> Result<SharedShape, SimError> {
        let hull = |pts: Vec<[f64; 2]>, h: f64| {
            let points: Vec<_> = [-h, h]
                .iter()
                .flat_map(|&z| pts.iter().map(move |p| Vector3::new(p[0], p[1], z)))
                .map(|v| vec_to_rapier(&v))
                .collect();
            SharedShape::convex_hull(&points).ok_or_else(|| geom_err("degenerate convex hull"))
        };
        // A rectangular prism is a box: box-box contacts are exact (a
        // separating-axis test), while a finger box pressed into a convex
        // polyhedron away from its centre can get a contact through the far
        // side (see the module docs).
        let prism = |pts: Vec<[f64; 2]>, h: f64| match polygon::rectangle(&pts) {
            Some((c, half, angle)) => {
                let pose = Isometry3::new(Vector3::new(c[0], c[1], 0.0), Vector3::z() * angle);
                let cuboid = SharedShape::cuboid(half[0] as f32, half[1] as f32, h as f32);
                Ok((pose_to_rapier(&pose), cuboid))
            }
            None => hull(pts, h).map(|s| (pose_to_rapier(&Isometry3::identity()), s)),
        };
        // Validate through the mesh constructors: one check for both uses.
        self.mesh()?;
        match self {
            Shape::Cuboid { half_extents: h } => {
                Ok(SharedShape::cuboid(h[0] as f32, h[1] as f32, h[2] as f32))
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                // Rapier's cylinder runs along y; ours along z.
                let turn = Isometry3::rotation(Vector3::x() * FRAC_PI_2);
                Ok(SharedShape::compound(vec![(
                    pose_to_rapier(&turn),
                    SharedShape::cylinder(*half_height as f32, *radius as f32),
                )]))
            }
            Shape::HexPrism {
                across_flats,
                half_height,
            } => hull(mesh::hexagon(*across_flats), *half_height),
            Shape::Extrusion {
                outline,
                half_height,
                ..
            } => {
                let outer = polygon::oriented(outline, true)?;
                let prisms = if polygon::is_convex(&outer) {
                    // The band between the longest parallel sides, where
                    // the fingers close on a slat, is a box (a slat as one
                    // hexagonal hull lost 2 of 8 grasps 0.5 mm high and
                    // 3.6° off, as a box none). Parry's polyhedral contacts
                    // lose thin hulls with many near-coplanar facets (a
                    // 4 mm slat fell through another), so each piece
                    // beyond keeps its 6 most significant corners; the
                    // band is cut first, as decimating the whole outline
                    // dropped a corner of the 3-hole slat's sides.
                    polygon::parallel_band(&outer)
                        .into_iter()
                        .map(|piece| {
                            prism(polygon::decimated(&piece, MAX_HULL_CORNERS), *half_height)
                        })
                        .collect::<Result<Vec<_>, _>>()?
                } else {
                    polygon::convex_pieces(&outer)?
                        .into_iter()
                        .map(|corners| prism(corners, *half_height))
                        .collect::<Result<Vec<_>, _>>()?
                };
                Ok(SharedShape::compound(prisms))
            }
        }
    }
}

/// A [`Shape`] placed in the part frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solid {
    /// Pose of the shape's frame in the part frame.
    pub pose: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// The geometry of a part: one or more solids, the single source of both
/// its render mesh and its collider.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// The solids, in the part frame.
    pub solids: Vec<Solid>,
}

impl Geometry {
    /// A geometry of one solid.
    pub fn single(pose: Isometry3<f64>, shape: Shape) -> Self {
        Geometry {
            solids: vec![Solid { pose, shape }],
        }
    }

    /// The render mesh: all solids in the part frame, with normals.
    pub fn mesh(&self) -> Result<TriMesh, SimError> {
        if self.solids.is_empty() {
            return Err(geom_err("a geometry needs at least one solid"));
        }
        let mut out = TriMesh::default();
        for s in &self.solids {
            if !finite_pose(&s.pose) {
                return Err(geom_err("solid pose not finite"));
            }
            out.append(&s.shape.mesh()?.transformed(&s.pose));
        }
        Ok(out)
    }

    /// The rapier collider shape: a compound of one convex shape per solid
    /// (several for a non-convex extrusion).
    pub(crate) fn collider(&self) -> Result<SharedShape, SimError> {
        self.mesh()?;
        let shapes = self
            .solids
            .iter()
            .map(|s| Ok((pose_to_rapier(&s.pose), s.shape.collider()?)))
            .collect::<Result<Vec<_>, SimError>>()?;
        // Flatten one level: parry compounds may not nest.
        let mut flat = Vec::new();
        for (pose, shape) in shapes {
            match shape.as_compound() {
                Some(c) => flat.extend(c.shapes().iter().map(|(p, s)| (pose * *p, s.clone()))),
                None => flat.push((pose, shape)),
            }
        }
        Ok(SharedShape::compound(flat))
    }
}

/// The colours of the cell's parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PartColour {
    /// Red.
    Red,
    /// Yellow.
    Yellow,
    /// Blue.
    Blue,
    /// Green.
    Green,
    /// Orange.
    Orange,
}

impl PartColour {
    /// All five.
    pub const ALL: [PartColour; 5] = [
        PartColour::Red,
        PartColour::Yellow,
        PartColour::Blue,
        PartColour::Green,
        PartColour::Orange,
    ];

    /// Linear RGB in [0, 1], saturated (the MaxDiff front end needs colour).
    pub fn rgb(self) -> [f32; 3] {
        match self {
            PartColour::Red => [0.80, 0.05, 0.04],
            PartColour::Yellow => [0.90, 0.75, 0.05],
            PartColour::Blue => [0.05, 0.15, 0.75],
            PartColour::Green => [0.06, 0.55, 0.12],
            PartColour::Orange => [0.92, 0.35, 0.03],
        }
    }

    /// Lower-case English name.
    pub fn name(self) -> &'static str {
        match self {
            PartColour::Red => "red",
            PartColour::Yellow => "yellow",
            PartColour::Blue => "blue",
            PartColour::Green => "green",
            PartColour::Orange => "orange",
        }
    }
}

/// A part: geometry, look, grasp and symmetry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartSpec {
    /// Name, unique within a catalogue (e.g. `"slat5-blue"`).
    pub name: String,
    /// Shape, in the part frame (z up, resting on z = 0).
    pub geometry: Geometry,
    /// Diffuse colour, linear RGB in [0, 1].
    #[serde(alias = "color")]
    pub colour: [f32; 3],
    /// The tool pose at the grasp, in the part frame (z down, fingers
    /// closing along y).
    pub grasp: Isometry3<f64>,
    /// Width of the part between the faces the fingers close on, metres.
    pub grasp_width: f64,
    /// Rotational symmetry order about the vertical axis through the grasp
    /// point (1 = none, 2 = slats, 4 = cube, 6 = nut). Default 1.
    pub symmetry: u32,
    /// Density, kg/m³. Default 700 (beech).
    pub density: f64,
    /// Coulomb friction coefficient. Default 0.8.
    pub friction: f64,
}

fn geom_err(what: &str) -> SimError {
    SimError::Geometry { what: what.into() }
}

fn finite_pose(p: &Isometry3<f64>) -> bool {
    p.translation.vector.iter().all(|v| v.is_finite())
        && p.rotation.coords.iter().all(|v| v.is_finite())
}

/// The grasp rotation: tool z down, tool x along the part's x.
fn down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
}

impl PartSpec {
    /// A part with symmetry 1, density 700 kg/m³ and friction 0.8; checked
    /// with [`PartSpec::validate`].
    pub fn new(
        name: impl Into<String>,
        geometry: Geometry,
        colour: [f32; 3],
        grasp: Isometry3<f64>,
        grasp_width: f64,
    ) -> Result<Self, SimError> {
        let spec = PartSpec {
            name: name.into(),
            geometry,
            colour,
            grasp,
            grasp_width,
            symmetry: 1,
            density: 700.0,
            friction: 0.8,
        };
        spec.validate()?;
        Ok(spec)
    }

    /// The same part with rotational symmetry order `n`.
    pub fn with_symmetry(mut self, n: u32) -> Result<Self, SimError> {
        self.symmetry = n;
        self.validate()?;
        Ok(self)
    }

    /// Checks every field: a typed error for empty names, colours outside
    /// [0, 1], non-finite or non-positive sizes, symmetry 0, bad geometry.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str| {
            Err(SimError::InvalidInput {
                what: format!("part {:?}: {what}", self.name),
            })
        };
        if self.name.is_empty() {
            return bad("empty name");
        }
        if !self.colour.iter().all(|c| (0.0..=1.0).contains(c)) {
            return bad("colour outside [0, 1]");
        }
        if !finite_pose(&self.grasp) {
            return bad("grasp pose not finite");
        }
        if !(self.grasp_width.is_finite() && self.grasp_width > 0.0) {
            return bad("grasp width must be positive");
        }
        if self.symmetry == 0 {
            return bad("symmetry order must be at least 1");
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad("density must be positive");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction must be non-negative");
        }
        self.geometry.mesh().map(|_| ())
    }

    /// Whether the part is long (symmetry 2 or less): the grasp angle
    /// matters for it.
    pub fn is_elongated(&self) -> bool {
        self.symmetry <= 2
    }

    /// A Baufix-like cube: 25 mm, a Ø 7 mm hole through it along z.
    pub fn cube(colour: PartColour) -> Self {
        let e = 0.025;
        let square = vec![
            [-e / 2.0, -e / 2.0],
            [e / 2.0, -e / 2.0],
            [e / 2.0, e / 2.0],
            [-e / 2.0, e / 2.0],
        ];
        let geometry = Geometry::single(
            Isometry3::translation(0.0, 0.0, e / 2.0),
            Shape::Extrusion {
                outline: square,
                holes: vec![mesh::circle([0.0, 0.0], 0.0035, ROUND_SEGMENTS)],
                half_height: e / 2.0,
            },
        );
        Self::catalogue_part(
            format!("cube-{}", colour.name()),
            geometry,
            colour,
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.002), down()),
            e,
            4,
        )
    }

    /// A slat with `holes` holes (3, 5 or 7 in the catalogue; at least 1):
    /// 20 mm wide, 4 mm thick, hole pitch 20 mm, holes Ø 7 mm, rounded ends.
    pub fn slat(holes: usize, colour: PartColour) -> Self {
        let n = holes.max(1);
        let (pitch, width, half_t) = (0.02, 0.02, 0.002);
        let length = pitch * (n as f64 - 1.0) + width;
        let hole_list = (0..n)
            .map(|i| {
                let x = pitch * (i as f64 - (n as f64 - 1.0) / 2.0);
                mesh::circle([x, 0.0], 0.0035, ROUND_SEGMENTS)
            })
            .collect();
        let geometry = Geometry::single(
            Isometry3::translation(0.0, 0.0, half_t),
            Shape::Extrusion {
                outline: mesh::stadium(length, width, 8),
                holes: hole_list,
                half_height: half_t,
            },
        );
        Self::catalogue_part(
            format!("slat{n}-{}", colour.name()),
            geometry,
            colour,
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.001), down()),
            width,
            2,
        )
    }

    /// A bolt: hex head 14 mm across flats and 6 mm thick, Ø 7 mm shaft of
    /// `length` metres (20, 30, 50 mm in the catalogue), lying on the table
    /// on a head flat and the shaft tip. Grasped across the shaft, 13 mm from
    /// the head or at the centre of mass if that is further out.
    pub fn bolt(length: f64, colour: PartColour) -> Self {
        let (af, k, r) = (0.014, 0.006, 0.0035);
        let l = length.max(0.01);
        // In the bolt's own frame B (axis x, head face at x = 0) the head
        // flat is at z = −af/2 and the shaft bottom at z = −r; tilting about
        // the head's bottom edge until the tip touches: tan φ = (af/2 − r)/l.
        let phi = ((af / 2.0 - r) / l).atan();
        let part_from_b =
            Isometry3::rotation(Vector3::y() * phi) * Isometry3::translation(0.0, 0.0, af / 2.0);
        let head_rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
        let head = Solid {
            pose: part_from_b
                * Isometry3::from_parts(Translation3::new(-k / 2.0, 0.0, 0.0), head_rot),
            shape: Shape::HexPrism {
                across_flats: af,
                half_height: k / 2.0,
            },
        };
        let shaft = Solid {
            pose: part_from_b
                * Isometry3::from_parts(
                    Translation3::new(l / 2.0, 0.0, 0.0),
                    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
                ),
            shape: Shape::Cylinder {
                radius: r,
                half_height: l / 2.0,
            },
        };
        let head_vol = 3f64.sqrt() / 2.0 * af * af * k;
        let shaft_vol = PI * r * r * l;
        let com = (head_vol * (-k / 2.0) + shaft_vol * l / 2.0) / (head_vol + shaft_vol);
        let g = com.max(0.013).min(l);
        let on_axis = part_from_b * Point3::new(g, 0.0, 0.0);
        let grasp = Isometry3::from_parts(Translation3::new(on_axis.x, 0.0, 0.001), down());
        let mm = (l * 1000.0).round() as u32;
        Self::catalogue_part(
            format!("bolt{mm}-{}", colour.name()),
            Geometry {
                solids: vec![head, shaft],
            },
            colour,
            grasp,
            2.0 * r,
            1,
        )
    }

    /// A nut: hex 14 mm across flats, 8 mm thick, Ø 7 mm hole, lying flat.
    pub fn nut(colour: PartColour) -> Self {
        let (af, half_t) = (0.014, 0.004);
        let geometry = Geometry::single(
            Isometry3::translation(0.0, 0.0, half_t),
            Shape::Extrusion {
                outline: mesh::hexagon(af),
                holes: vec![mesh::circle([0.0, 0.0], 0.0035, ROUND_SEGMENTS)],
                half_height: half_t,
            },
        );
        Self::catalogue_part(
            format!("nut-{}", colour.name()),
            geometry,
            colour,
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.001), down()),
            af,
            6,
        )
    }

    fn catalogue_part(
        name: String,
        geometry: Geometry,
        colour: PartColour,
        grasp: Isometry3<f64>,
        grasp_width: f64,
        symmetry: u32,
    ) -> Self {
        PartSpec {
            name,
            geometry,
            colour: colour.rgb(),
            grasp,
            grasp_width,
            symmetry,
            density: 700.0,
            friction: 0.8,
        }
    }
}

/// The cell's 20 parts: cubes, 3/5/7-hole slats, 20/30/50 mm bolts and
/// nuts in five colours, several shapes in more than one colour.
pub fn catalogue() -> Vec<PartSpec> {
    use PartColour::*;
    vec![
        PartSpec::cube(Red),
        PartSpec::cube(Yellow),
        PartSpec::cube(Blue),
        PartSpec::cube(Green),
        PartSpec::cube(Orange),
        PartSpec::slat(3, Red),
        PartSpec::slat(3, Green),
        PartSpec::slat(5, Blue),
        PartSpec::slat(5, Yellow),
        PartSpec::slat(7, Orange),
        PartSpec::slat(7, Red),
        PartSpec::bolt(0.020, Orange),
        PartSpec::bolt(0.020, Yellow),
        PartSpec::bolt(0.030, Green),
        PartSpec::bolt(0.030, Red),
        PartSpec::bolt(0.050, Blue),
        PartSpec::bolt(0.050, Red),
        PartSpec::nut(Orange),
        PartSpec::nut(Yellow),
        PartSpec::nut(Blue),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangular_pieces_are_boxes_and_others_hulls() {
        use rapier3d::parry::shape::ShapeType;
        let types = |outline: Vec<[f64; 2]>| {
            let shape = Shape::Extrusion {
                outline,
                holes: vec![],
                half_height: 0.002,
            };
            let collider = shape.collider().unwrap();
            let compound = collider.as_compound().expect("a compound");
            compound
                .shapes()
                .iter()
                .map(|(_, s)| s.shape_type())
                .collect::<Vec<_>>()
        };
        let l = vec![
            [-0.022, -0.006],
            [0.022, -0.006],
            [0.022, 0.006],
            [-0.010, 0.006],
            [-0.010, 0.026],
            [-0.022, 0.026],
        ];
        assert_eq!(types(l.clone()), [ShapeType::Cuboid; 2]);
        // The boxes sit where the outline is.
        let shape = Shape::Extrusion {
            outline: l,
            holes: vec![],
            half_height: 0.002,
        };
        let aabb = shape.collider().unwrap().compute_local_aabb();
        let (lo, hi) = (aabb.mins, aabb.maxs);
        let expect = ([-0.022, -0.006, -0.002], [0.022, 0.026, 0.002]);
        for k in 0..3 {
            assert!((f64::from(lo[k]) - expect.0[k]).abs() < 1e-6, "{aabb:?}");
            assert!((f64::from(hi[k]) - expect.1[k]).abs() < 1e-6, "{aabb:?}");
        }
        // A rectangle given with a corner on one side is still a box.
        let plate = vec![
            [0.0, 0.0],
            [0.04, 0.0],
            [0.04, 0.01],
            [0.02, 0.01],
            [0.0, 0.01],
        ];
        assert_eq!(types(plate), [ShapeType::Cuboid]);
        // A convex outline with parallel sides: the band between them is a
        // box, the ends hulls; without parallel sides, one hull.
        assert_eq!(
            types(mesh::hexagon(0.014)),
            [
                ShapeType::Cuboid,
                ShapeType::ConvexPolyhedron,
                ShapeType::ConvexPolyhedron
            ]
        );
        let triangle = vec![[0.0, 0.0], [0.03, 0.0], [0.0, 0.02]];
        assert_eq!(types(triangle), [ShapeType::ConvexPolyhedron]);
    }

    #[test]
    fn catalogue_parts_are_valid_closed_and_rest_on_the_table() {
        let parts = catalogue();
        let mut names: Vec<_> = parts.iter().map(|p| p.name.clone()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), parts.len(), "names unique");
        for p in &parts {
            p.validate().unwrap();
            let m = p.geometry.mesh().unwrap();
            assert!(m.signed_volume() > 0.0, "{} winds outward", p.name);
            let (lo, _) = m.bounds().unwrap();
            assert!(lo[2].abs() < 1e-6, "{} bottom at {}", p.name, lo[2]);
            p.geometry.collider().unwrap();
        }
    }

    #[test]
    fn the_cube_has_its_volume_minus_the_hole() {
        let m = PartSpec::cube(PartColour::Red).geometry.mesh().unwrap();
        let hole = 16.0 / 2.0 * 0.0035f64.powi(2) * (std::f64::consts::TAU / 16.0).sin() * 0.025;
        let expect = 0.025f64.powi(3) - hole;
        assert!(
            (m.signed_volume() - expect).abs() < 1e-6 * expect,
            "{} vs {expect}",
            m.signed_volume()
        );
    }

    #[test]
    fn a_bolt_rests_on_its_head_flat_and_shaft_tip() {
        let m = PartSpec::bolt(0.03, PartColour::Red)
            .geometry
            .mesh()
            .unwrap();
        let low: Vec<_> = m.positions.iter().filter(|p| p[2].abs() < 2e-5).collect();
        assert!(low.iter().any(|p| p[0] > 0.025), "tip touches");
        assert!(low.iter().any(|p| p[0] < 0.002), "head touches");
        assert!(m.positions.iter().all(|p| p[2] > -2e-5));
    }

    #[test]
    fn bad_specs_are_typed_errors() {
        let mut p = PartSpec::nut(PartColour::Blue);
        p.grasp_width = f64::NAN;
        assert!(matches!(p.validate(), Err(SimError::InvalidInput { .. })));
        let g = Geometry::single(
            Isometry3::identity(),
            Shape::Cuboid {
                half_extents: [0.01, -1.0, 0.01],
            },
        );
        assert!(matches!(g.mesh(), Err(SimError::Geometry { .. })));
        assert!(PartSpec::cube(PartColour::Red).with_symmetry(0).is_err());
    }
}
