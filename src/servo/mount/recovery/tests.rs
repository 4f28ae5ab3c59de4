use super::*;
use image::{Rgb, RgbImage};
use nalgebra::{Point3, Translation3, UnitQuaternion};
use std::convert::Infallible;

/// A pinhole camera in the hand of an exact arm over a red bar on a
/// grey table (the plane z = 0, the tool's axis pointing down).
struct Bench {
    tool: Isometry3<f64>,
    camera: Isometry3<f64>,
}

impl Bench {
    fn new(camera: Isometry3<f64>) -> Self {
        Self {
            tool: Translation3::new(0.0, 0.0, 0.07)
                * UnitQuaternion::from_scaled_axis(Vector3::x() * std::f64::consts::PI),
            camera,
        }
    }
}

/// The camera at (−10, 0, 0) mm in the tool frame, tilted 6° about the
/// tool's y.
fn mount() -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(-0.01, 0.0, 0.0),
        Vector3::y() * 6f64.to_radians(),
    )
}

impl Arm for Bench {
    type Error = Infallible;
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), Infallible> {
        self.tool *= motion.to_isometry();
        Ok(())
    }
}

impl HandCamera for Bench {
    type Error = Infallible;
    fn grab(&mut self) -> Result<RgbImage, Infallible> {
        let eye = self.tool * self.camera;
        let o = eye.translation.vector;
        let bar = Isometry3::new(Vector3::new(0.001, -0.0005, 0.0), Vector3::z() * 0.03);
        Ok(RgbImage::from_fn(320, 240, |u, v| {
            let d = eye.rotation
                * Vector3::new(
                    (f64::from(u) - 160.0) / 300.0,
                    (f64::from(v) - 120.0) / 300.0,
                    1.0,
                );
            let s = -o.z / d.z;
            let p = bar.inverse() * Point3::from(o + d * s);
            if p.x.abs() < 0.015 && p.y.abs() < 0.004 {
                Rgb([200, 40, 30])
            } else {
                Rgb([128, 128, 128])
            }
        }))
    }
}

fn taught(bench: &mut Bench) -> Recovery {
    Recovery::teach(bench, Preprocessor::default(), RecoveryConfig::default()).unwrap()
}

#[test]
fn the_relation_is_the_bar_in_the_tool_frame() {
    let mut bench = Bench::new(mount());
    let r = taught(&mut bench);
    let g = r.goal();
    // The bar's centre (1, −0.5) mm in the world is (1, 0.5) mm in the
    // flipped tool frame, 70 mm below it, turned −0.03 rad. Its
    // silhouette's centroid is the image of a point 4σ²k nearer the
    // camera along the bar (σ² = 75 mm² its variance along it, k ≈
    // sin 6°/70 mm the depth's slope): about 0.45 mm.
    let truth = Vector3::new(0.001, 0.0005, 0.07);
    assert!((g.position - truth).norm() < 0.7e-3, "{g:?}");
    assert!((g.position.y - truth.y).abs() < 0.2e-3, "{g:?}");
    assert!((g.heading + 0.03).abs() < 0.2f64.to_radians(), "{g:?}");
    // The arm ends where it started (each test motion undone).
    let drift = Bench::new(mount()).tool.inverse() * bench.tool;
    assert!(drift.translation.vector.norm() < 1e-12, "{drift:?}");
    assert!(drift.rotation.angle() < 1e-9, "{drift:?}");
}

#[test]
fn a_moved_camera_finds_the_taught_pose_again() {
    let mut bench = Bench::new(mount());
    let r = taught(&mut bench);
    let goal = bench.tool;
    bench.camera = mount()
        * Isometry3::new(
            Vector3::new(5e-4, -4e-4, 3e-4),
            Vector3::new(0.015, -0.01, 0.02),
        );
    bench.tool *= ToolMotion {
        translation: Vector3::new(0.003, -0.002, 0.001),
        rotation: Vector3::z() * 0.1,
    }
    .to_isometry();
    let report = r.recover(&mut bench).unwrap();
    assert_eq!(report.result, Ok(()), "{report:?}");
    let e = goal.inverse() * bench.tool;
    assert!(e.translation.vector.norm() < 0.3e-3, "{e:?} {report:?}");
    assert!(e.rotation.angle() < 0.3f64.to_radians(), "{e:?}");
    assert!(report.images <= 60, "{report:?}");
}

#[test]
fn a_bar_out_of_view_is_a_typed_refusal() {
    let mut bench = Bench::new(mount());
    let r = taught(&mut bench);
    bench.tool *= Isometry3::translation(0.06, 0.0, 0.0);
    assert_eq!(
        r.recover(&mut bench).unwrap().result,
        Err(Unrecovered::PartLost)
    );
}

#[test]
fn bad_configurations_are_refused() {
    let d = RecoveryConfig::default();
    assert!(d.validate().is_ok());
    for bad in [
        RecoveryConfig { step: 0.0, ..d },
        RecoveryConfig {
            step: f64::NAN,
            ..d
        },
        RecoveryConfig { turn: 1.0, ..d },
        RecoveryConfig { tilt: -0.1, ..d },
        RecoveryConfig {
            tolerance: f64::INFINITY,
            ..d
        },
        RecoveryConfig {
            turn_tolerance: 0.0,
            ..d
        },
        RecoveryConfig { max_rounds: 0, ..d },
        RecoveryConfig {
            max_rounds: 21,
            ..d
        },
        RecoveryConfig {
            reach: f64::NAN,
            ..d
        },
        RecoveryConfig {
            turn_reach: 0.0,
            ..d
        },
        RecoveryConfig {
            max_view_change: -1.0,
            ..d
        },
    ] {
        assert!(
            matches!(bad.validate(), Err(ServoError::InvalidConfig { .. })),
            "{bad:?}"
        );
    }
}

#[test]
fn fold_keeps_an_axis_in_the_half_turn() {
    for (a, f) in [
        (0.0, 0.0),
        (3.0, 3.0 - std::f64::consts::PI),
        (-2.0, -2.0 + std::f64::consts::PI),
        (1.0, 1.0),
    ] {
        assert!((fold(a) - f).abs() < 1e-12, "{a} -> {}", fold(a));
    }
    assert!((fold(-std::f64::consts::FRAC_PI_2) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}
