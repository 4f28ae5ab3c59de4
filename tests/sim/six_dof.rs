//! The six-DOF cascade of Fig. 10 on the simulated cell (paper §6.2): the
//! 3-hole slat from starts off in all six degrees of freedom (±5 mm x/y,
//! ±15 mm height, ±12° θ, ±8° tilt about the tool's x and y axes), taught
//! with at most 200 images, positioned within 0.5 mm, 0.5° and 0.5° of
//! tilt, and grasped. `Truth` only places the goal for teaching, places the
//! starts and scores.

use crate::six_dof_starts::{approach, start, within};
use eyeinhand::nalgebra::Isometry3;
use eyeinhand::persist::PersistError;
use eyeinhand::prelude::*;
use eyeinhand::servo::Dof;
use eyeinhand::servo::cascade::{CascadeConfig, CascadeServo, PerspectiveFeatures, Stage};
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::{DEFAULT_APPROACH, random_camera_mount};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn cell() -> Cell {
    cell_with(None)
}

/// The cell, with the camera mount changed where given.
fn cell_with(mount: Option<Isometry3<f64>>) -> Cell {
    let mut builder = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(100);
    if let Some(m) = mount {
        builder = builder.camera_mount(m);
    }
    let scenario = builder.build().unwrap();
    Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    )
}

fn teach(cell: &mut Cell) -> CascadeServo {
    Truth::place_tool(cell.testbed_mut(), &approach([0.0; 6])).unwrap();
    let servo =
        CascadeServo::teach(cell, Preprocessor::default(), &CascadeConfig::default()).unwrap();
    assert!(
        servo.teaching_images() <= 200,
        "{}",
        servo.teaching_images()
    );
    servo
}

#[test]
fn the_tilt_features_read_tilt_monotonically_over_the_taught_range() {
    // At the goal's x, y, θ and height, sweep the tilt about each tool axis
    // and read the perspective stage: the reading must fall strictly with
    // the tilt (it is the correction back) and stay near −tilt.
    // Measured (default mount): see the module docs of servo::cascade.
    let mut cell = cell();
    let servo = teach(&mut cell);
    let pre = servo.planar().encoder().front_end().clone();
    for axis in [4, 5] {
        let mut last = f64::INFINITY;
        for deg in [
            -8.0, -6.0, -4.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 4.0, 6.0, 8.0,
        ] {
            let mut p = [0.0; 6];
            p[axis] = f64::to_radians(deg);
            Truth::place_tool(cell.testbed_mut(), &approach(p)).unwrap();
            let image = cell.grab().unwrap();
            let mask = pre.silhouette(&image).unwrap();
            assert!(PerspectiveFeatures::of(&image, &mask).is_some());
            let t = servo.tilt(&image, &mask).unwrap().expect("in range");
            let read = t[axis - 4];
            eprintln!(
                "axis {axis} tilt {deg:+.0}°: reads {:+.2}°",
                read.to_degrees()
            );
            assert!(read < last, "axis {axis} at {deg}°: {read} after {last}");
            // Within a quarter of the tilt (plus 0.3°): the coarse reading
            // needs only to hand over to the fine one near the goal.
            let bound = 0.25 * p[axis].abs() + 0.3f64.to_radians();
            assert!((read + p[axis]).abs() <= bound, "{deg}°: reads {read}");
            last = read;
        }
    }
}

#[test]
fn the_slat_is_positioned_in_six_dofs_and_grasped() {
    positioned_and_grasped(cell(), 7);
}

#[test]
fn after_a_camera_mount_change_the_retaught_cascade_positions_and_grasps() {
    // 10 mm and about 6° off the nominal mount; no calibration, only the
    // same automatic teaching.
    positioned_and_grasped(cell_with(Some(random_camera_mount(5, 0.01, 0.1))), 8);
}

/// Teaches, then runs 8 seeded starts off in all six DOFs; asserts that
/// at least 7 end within 0.5 mm / 0.5° / 0.5° of tilt and are grasped,
/// with a median of at most 12 images.
fn positioned_and_grasped(mut cell: Cell, seed: u64) {
    let servo = teach(&mut cell);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let trials = 8;
    let (mut ok, mut grasped, mut images) = (0, 0, Vec::new());
    for _ in 0..trials {
        let p = start(&mut rng);
        Truth::place_tool(cell.testbed_mut(), &approach(p)).unwrap();
        let report = servo.run(&mut cell).unwrap();
        let e = Truth::error(cell.testbed());
        eprintln!(
            "{} in {} images (perspective {}, x/y {}, θ {}, height {}): \
             {:.2} mm, z {:.2} mm, θ {:.2}°, tilt {:.2}°",
            report.servo.outcome,
            report.servo.images,
            report.images_in(Stage::Perspective),
            report.images_in(Stage::Translation),
            report.images_in(Stage::Rotation),
            report.images_in(Stage::Height),
            e.translation.xy().norm() * 1e3,
            (e.translation.z + DEFAULT_APPROACH) * 1e3,
            e.yaw.to_degrees(),
            e.tilt.to_degrees()
        );
        assert!(report.servo.images <= servo.limits().max_images);
        assert!(report.servo.largest_rotation <= 16f64.to_radians());
        // Converged is judged from the images; the truth must agree.
        if report.converged() {
            assert!(within(&e, 1.2), "converged with error {e:?}");
        }
        ok += usize::from(within(&e, 1.0));
        images.push(report.servo.images);
        // Descend along the tool axis and grasp (a descent the table stops
        // is a failed grasp).
        if cell.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).is_ok() {
            grasped += usize::from(cell.testbed_mut().grasp().success);
        }
        cell.testbed_mut().reset().unwrap();
    }
    images.sort_unstable();
    eprintln!("{ok}/{trials} positioned, {grasped}/{trials} grasped, images {images:?}");
    assert!(ok >= trials - 1, "{ok}/{trials} positioned");
    assert!(grasped >= trials - 1, "{grasped}/{trials} grasped");
    assert!(images[trials / 2] <= 12, "images {images:?}");
}

#[test]
fn a_taught_cascade_saves_and_loads_back_and_refuses_corrupt_data() {
    let mut cell = cell();
    let servo = teach(&mut cell);
    let mut json = Vec::new();
    servo.save(&mut json).unwrap();
    let back = CascadeServo::load(json.as_slice()).unwrap();
    assert_eq!(back, servo);
    assert!(matches!(
        CascadeServo::load(&json[..json.len() / 2]),
        Err(PersistError::Malformed(_))
    ));
    let text = String::from_utf8(json).unwrap();
    let bad = text.replacen("\"scale\":[", "\"scale\":[-1.0,", 1);
    assert!(matches!(
        CascadeServo::load(bad.as_bytes()),
        Err(PersistError::Invalid { .. })
    ));
}
