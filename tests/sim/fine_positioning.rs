//! The supervised x/y/θ/height servo on the simulated cell: teach by
//! perturbation at the approach pose, servo from seeded coarse starts with
//! the hand camera alone, score by `Truth` — for a long part (moment axis),
//! a 4-fold symmetric cube and a 6-fold nut (eigenspace coding, chosen by
//! the encoder), a user-defined asymmetric L-bracket with holes, and
//! honestly after a camera-mount change without re-teaching.

use crate::coarse_start::approach;
use crate::user_parts::l_bracket_outline;
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::nalgebra::{Translation3, UnitQuaternion};
use eyeinhand::persist::PersistError;
use eyeinhand::prelude::*;
use eyeinhand::servo::{
    Observer, OrientationSource, Outcome, ServoError, SupervisedConfig, SupervisedServo, TeachEvent,
};
use eyeinhand::sim::mesh;
use eyeinhand::sim::parts::{Geometry, PartSpec, Shape, catalogue};
use eyeinhand::sim::render::RenderError;
use eyeinhand::sim::{DEFAULT_APPROACH, SimError, random_camera_mount};
use rand::{Rng, SeedableRng};

fn cell(part: PartSpec, mount: Option<Isometry3<f64>>) -> Cell {
    let mut builder = Scenario::builder().parts(vec![part]).seed(100);
    if let Some(m) = mount {
        builder = builder.camera_mount(m);
    }
    let testbed = Testbed::new(builder.build().unwrap()).unwrap();
    Cell::new(testbed, Renderer::new(RenderConfig::default()).unwrap())
}

/// The teaching events a servo reports.
#[derive(Default)]
struct Progress(Vec<TeachEvent>);

impl Observer for Progress {
    fn teaching(&mut self, event: &TeachEvent) {
        self.0.push(*event);
    }
}

fn teach(cell: &mut Cell) -> SupervisedServo {
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let mut progress = Progress::default();
    let servo = SupervisedServo::teach_observed(
        cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
        &mut progress,
    )
    .unwrap();
    // One event per image, counting up to what was planned.
    let n = servo.teaching_images();
    assert_eq!(progress.0.len(), n);
    assert!(progress.0.iter().enumerate().all(|(i, e)| e.image == i + 1));
    assert!(
        progress.0[1..].iter().all(|e| e.planned == n),
        "{:?}",
        &progress.0[..2]
    );
    assert!(
        servo.teaching_images() <= 100,
        "{}",
        servo.teaching_images()
    );
    servo
}

/// Runs `trials` seeded starts (±5 mm, ±12°, ±15 mm height); returns how
/// many ended within 0.5 mm (x, y, z) and 0.5°, and the images each took.
fn positioned(cell: &mut Cell, servo: &SupervisedServo, trials: usize) -> (usize, Vec<usize>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut ok, mut images) = (0, Vec::new());
    for _ in 0..trials {
        let start = approach(
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-15e-3..15e-3),
            rng.random_range(-12f64..12.0).to_radians(),
        );
        Truth::place_tool(cell.testbed_mut(), &start).unwrap();
        let report = servo.run(cell).unwrap();
        let e = Truth::error(cell.testbed());
        let good = e.translation.xy().norm() <= 0.5e-3
            && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
            && e.yaw.abs() <= 0.5f64.to_radians();
        eprintln!("{:?} {} images, error {e:?}", report.outcome, report.images);
        // Converged is judged from the image; the truth agrees within the
        // tolerance's slack.
        if report.converged() {
            assert!(
                e.translation.xy().norm() <= 0.6e-3
                    && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.6e-3
                    && e.yaw.abs() <= 0.6f64.to_radians(),
                "converged with error {e:?}"
            );
        }
        ok += usize::from(good);
        images.push(report.images);
    }
    images.sort_unstable();
    (ok, images)
}

#[test]
fn a_long_slat_is_reached_in_four_dofs_by_its_moment_axis() {
    let mut cell = cell(catalogue()[6].clone(), None);
    let servo = teach(&mut cell);
    assert_eq!(servo.encoder().source(), OrientationSource::Axis);
    let (ok, images) = positioned(&mut cell, &servo, 8);
    assert_eq!(ok, 8, "{ok}/8 positioned");
    assert!(images[images.len() / 2] <= 6, "images {images:?}");
}

#[test]
fn a_cube_is_reached_by_its_eigenspace_coding_modulo_a_quarter_turn() {
    let mut cell = cell(catalogue()[0].clone(), None);
    let servo = teach(&mut cell);
    assert!(
        matches!(
            servo.encoder().source(),
            OrientationSource::Eigen { symmetry: 4, .. }
        ),
        "{}",
        servo.encoder().source()
    );
    let (ok, images) = positioned(&mut cell, &servo, 8);
    assert_eq!(ok, 8, "{ok}/8 positioned");
    assert!(images[images.len() / 2] <= 8, "images {images:?}");
}

#[test]
fn a_nut_is_reached_by_its_eigenspace_coding_modulo_a_sixth_turn() {
    let mut cell = cell(catalogue()[19].clone(), None);
    let servo = teach(&mut cell);
    assert!(
        matches!(
            servo.encoder().source(),
            OrientationSource::Eigen { symmetry: 6, .. }
        ),
        "{}",
        servo.encoder().source()
    );
    let (ok, images) = positioned(&mut cell, &servo, 8);
    assert_eq!(ok, 8, "{ok}/8 positioned");
    assert!(images[images.len() / 2] <= 8, "images {images:?}");
}

/// A user part through the public API: an L-bracket (44 × 12 mm and
/// 32 × 12 mm arms, 4 mm thick, two Ø 5 mm holes), asymmetric and
/// non-convex, grasped across its long arm near its end (nearer the corner
/// a finger can catch on the seams of the collider's convex prisms).
fn l_bracket() -> PartSpec {
    let outline = l_bracket_outline();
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
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let grasp = Isometry3::from_parts(Translation3::new(0.008, 0.0, 0.002), down);
    PartSpec::new("l-bracket-green", geometry, [0.1, 0.55, 0.15], grasp, 0.012).unwrap()
}

#[test]
fn a_user_defined_l_bracket_is_reached_and_grasped() {
    let mut cell = cell(l_bracket(), None);
    let servo = teach(&mut cell);
    let (ok, images) = positioned(&mut cell, &servo, 6);
    assert_eq!(ok, 6, "{ok}/6 positioned");
    assert!(images[images.len() / 2] <= 8, "images {images:?}");
    // From the end pose of the last run, straight down and grasp.
    cell.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).unwrap();
    let grasp = cell.testbed_mut().grasp();
    assert!(grasp.success, "{grasp:?}");
}

/// The cell as an arm that remembers every motion it was commanded.
struct Logged<'a> {
    cell: &'a mut Cell,
    motions: Vec<ToolMotion>,
}

impl Arm for Logged<'_> {
    type Error = SimError;
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), SimError> {
        self.motions.push(*motion);
        self.cell.move_tool(motion)
    }
}

impl HandCamera for Logged<'_> {
    type Error = RenderError;
    fn grab(&mut self) -> Result<eyeinhand::image::RgbImage, RenderError> {
        self.cell.grab()
    }
}

#[test]
fn after_a_camera_bump_the_servo_never_claims_the_goal_falsely_nor_oversteps() {
    let mut taught = cell(catalogue()[6].clone(), None);
    let servo = teach(&mut taught);
    let mut renderer = Some(taught.into_parts().1);
    let limits = *servo.limits();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for seed in [5, 6, 7] {
        let scenario = Scenario::builder()
            .parts(vec![catalogue()[6].clone()])
            .seed(100)
            .camera_mount(random_camera_mount(seed, 0.01, 0.1))
            .build()
            .unwrap();
        let mut bumped = Cell::new(Testbed::new(scenario).unwrap(), renderer.take().unwrap());
        for _ in 0..3 {
            let start = approach(
                rng.random_range(-5e-3..5e-3),
                rng.random_range(-5e-3..5e-3),
                0.0,
                rng.random_range(-12f64..12.0).to_radians(),
            );
            Truth::place_tool(bumped.testbed_mut(), &start).unwrap();
            let mut arm = Logged {
                cell: &mut bumped,
                motions: Vec::new(),
            };
            let report = match servo.run(&mut arm) {
                Ok(r) => r,
                // A refused motion is an honest failure, not a false success.
                Err(ServoError::Arm(_)) => continue,
                Err(e) => panic!("{e}"),
            };
            for m in &arm.motions {
                let (t, r) = (m.translation, m.rotation);
                assert!(t.x.abs() <= limits.max_step.translation + 1e-12, "{m:?}");
                assert!(t.y.abs() <= limits.max_step.translation + 1e-12, "{m:?}");
                assert!(t.z.abs() <= limits.max_step.height + 1e-12, "{m:?}");
                assert!(r.z.abs() <= limits.max_step.rotation + 1e-12, "{m:?}");
            }
            if report.converged() {
                // Converged means the image now shows the goal view.
                let state = servo.encoder().encode(&bumped.grab().unwrap()).unwrap();
                assert!(servo.at_goal(&state), "{state:?}");
            } else {
                assert_ne!(report.outcome, Outcome::Converged);
            }
        }
        renderer = Some(bumped.into_parts().1);
    }
}

#[test]
fn a_taught_servo_saves_and_loads_back_unchanged() {
    let mut cell = cell(catalogue()[0].clone(), None);
    let servo = teach(&mut cell);
    let mut json = Vec::new();
    servo.save(&mut json).unwrap();
    let back = SupervisedServo::load(json.as_slice()).unwrap();
    assert_eq!(back, servo);
    let truncated = &json[..json.len() / 2];
    assert!(matches!(
        SupervisedServo::load(truncated),
        Err(PersistError::Malformed(_))
    ));
}

#[test]
fn a_part_out_of_view_is_a_typed_error() {
    let mut cell = cell(catalogue()[6].clone(), None);
    // 15 cm to the side: the slat leaves the image.
    Truth::place_tool(cell.testbed_mut(), &approach(0.15, 0.0, 0.0, 0.0)).unwrap();
    let err = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap_err();
    assert!(matches!(err, ServoError::OutOfView), "{err}");
}
