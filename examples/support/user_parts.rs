//! User parts built through `PartSpec`/`Shape`, shared by the catalogue
//! example and the seeded appearance test.

use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::sim::SimError;
use eyeinhand::sim::mesh;
use eyeinhand::sim::parts::{Geometry, PartSpec, Shape};
use std::f64::consts::PI;

/// An L-bracket: 44 × 12 mm and 32 × 12 mm arms, 4 mm thick, two Ø 5 mm
/// holes; asymmetric and non-convex, grasped across its long arm 8 mm from
/// its middle, 13 mm from its centre of mass, with the fingers clear of the
/// short arm. Its collider is two boxes, one per arm (see
/// `eyeinhand::sim::parts`), so that off-centre grasp holds.
pub fn l_bracket() -> Result<PartSpec, SimError> {
    let outline = vec![
        [-0.022, -0.006],
        [0.022, -0.006],
        [0.022, 0.006],
        [-0.010, 0.006],
        [-0.010, 0.026],
        [-0.022, 0.026],
    ];
    let holes = vec![
        mesh::circle([0.012, 0.0], 0.0025, 16),
        mesh::circle([-0.016, 0.016], 0.0025, 16),
    ];
    let geometry = Geometry::single(
        Isometry3::translation(0.0, 0.0, 0.002),
        Shape::Extrusion {
            outline,
            holes,
            half_height: 0.002,
        },
    );
    let grasp = Isometry3::from_parts(
        Translation3::new(0.008, 0.0, 0.002),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    );
    PartSpec::new("l-bracket-green", geometry, [0.1, 0.55, 0.15], grasp, 0.012)
}

/// A nearly round part (issue 37): a Ø 30 mm disc, 4 mm thick, with one
/// 6 mm wide, 5 mm deep notch in its rim; 1-fold, its turn read from the
/// notch alone. Grasped at its centre, across the notch's direction.
pub fn notched_disc() -> Result<PartSpec, SimError> {
    let (r, half_notch, depth) = (0.015f64, 0.003f64, 0.005);
    // The rim from the notch's upper edge round to its lower, then the
    // notch's floor.
    let start = (half_notch / r).asin();
    let segments = 48;
    let mut outline: Vec<[f64; 2]> = (0..=segments)
        .map(|k| {
            let a = start + (2.0 * PI - 2.0 * start) * f64::from(k) / f64::from(segments);
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    outline.push([r - depth, -half_notch]);
    outline.push([r - depth, half_notch]);
    let geometry = Geometry::single(
        Isometry3::translation(0.0, 0.0, 0.002),
        Shape::Extrusion {
            outline,
            holes: Vec::new(),
            half_height: 0.002,
        },
    );
    let grasp = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.002),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    );
    PartSpec::new(
        "disc-notched-red",
        geometry,
        [0.7, 0.15, 0.1],
        grasp,
        2.0 * r,
    )
}
