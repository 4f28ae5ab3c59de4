use super::*;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector6};
use std::f64::consts::FRAC_PI_2;

/// A 3-D planar object (an L of two rectangles, no symmetry) sampled
/// on a fine grid and projected by a camera at `camera` (pose in the
/// object's frame, the object in its z = 0 plane): dense moments by
/// the midpoint rule, each sample weighted by its image area.
fn projected(camera: &Isometry3<f64>) -> ImageMoments {
    let inv = camera.inverse();
    let (n, h) = (240, 0.06 / 240.0);
    let mut pts = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (-0.03 + (i as f64 + 0.5) * h, -0.03 + (j as f64 + 0.5) * h);
            let inside = (x < -0.01 && y.abs() < 0.03) || (y < -0.015 && x.abs() < 0.03);
            if !inside {
                continue;
            }
            let p = inv * Point3::new(x, y, 0.0);
            // Image area of a plane element: dA·(n·P)/Z³.
            let normal = inv.rotation * Vector3::z();
            let w = h * h * normal.dot(&p.coords).abs() / p.z.powi(3);
            pts.push((p.x / p.z, p.y / p.z, w));
        }
    }
    ImageMoments::from_weighted_points(&pts).unwrap()
}

/// Camera looking down at the object plane from `z`, tilted.
fn camera_pose(z: f64, tilt: Vector3<f64>) -> Isometry3<f64> {
    // Camera z along −object z: looking down at the plane.
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    Isometry3::from_parts(Translation3::new(0.005, -0.003, z), down) * Isometry3::rotation(tilt)
}

fn plane_of(camera: &Isometry3<f64>) -> Plane {
    let inv = camera.inverse();
    let normal = inv.rotation * Vector3::z();
    let d = normal.dot(&inv.translation.vector);
    // n·X = d with n pointing away from the camera.
    let (normal, d) = if d < 0.0 { (-normal, -d) } else { (normal, d) };
    Plane::from_normal(&normal, d)
}

#[test]
fn interaction_matches_finite_differences_on_a_tilted_plane() {
    for tilt in [
        Vector3::zeros(),
        Vector3::new(0.3, -0.2, 0.4),
        Vector3::new(-0.5, 0.1, -1.0),
    ] {
        let cam = camera_pose(0.12, tilt);
        let m = projected(&cam);
        let norm = Normalisation {
            goal_area: m.area * 0.9,
            goal_depth: 0.11,
        };
        let l = interaction(&m, &norm, &plane_of(&cam));
        let h = 1e-6;
        for k in 0..6 {
            let mut v = Vector6::zeros();
            v[k] = h;
            let step = |s: f64| {
                let motion = Isometry3::new(
                    Vector3::new(v[0], v[1], v[2]) * s,
                    Vector3::new(v[3], v[4], v[5]) * s,
                );
                MomentFeatures::of(&projected(&(cam * motion)), &norm).to_vector()
            };
            let numeric = (step(1.0) - step(-1.0)) / (2.0 * h);
            for r in 0..4 {
                let scale = l.row(r).amax().max(1e-3);
                assert!(
                    (numeric[r] - l[(r, k)]).abs() < 1e-5 * scale,
                    "tilt {tilt:?} row {r} col {k}: {} vs {}",
                    numeric[r],
                    l[(r, k)]
                );
            }
        }
    }
}

#[test]
fn polygon_moments_are_exact_for_a_rectangle() {
    // A 0.2 × 0.1 rectangle centred at (0.3, −0.1), clockwise.
    let v =
        [(0.2, -0.15), (0.2, -0.05), (0.4, -0.05), (0.4, -0.15)].map(|(x, y)| Point2::new(x, y));
    let m = ImageMoments::from_polygon(&v).unwrap();
    let (w, h) = (0.2f64, 0.1f64);
    assert!((m.area - w * h).abs() < 1e-15);
    assert!((m.xg - 0.3).abs() < 1e-14 && (m.yg + 0.1).abs() < 1e-14);
    assert!((m.mu(2, 0) - w * h * w * w / 12.0).abs() < 1e-15);
    assert!((m.mu(0, 2) - w * h * h * h / 12.0).abs() < 1e-15);
    for (p, q) in [(1, 1), (3, 0), (2, 1), (1, 2), (0, 3)] {
        assert!(m.mu(p, q).abs() < 1e-15, "mu{p}{q} = {}", m.mu(p, q));
    }
    assert!(ImageMoments::from_polygon(&v[..2]).is_none());
}

#[test]
fn point_samples_match_the_mask_moments() {
    let mask = Mask::from_fn(60, 40, |x, y| (x + 2 * y) % 7 < 4 && x > 5 && y > 3).unwrap();
    let k = CameraIntrinsics {
        fx: 100.0,
        fy: 110.0,
        cx: 29.0,
        cy: 21.0,
    };
    let m = ImageMoments::from_moments(&Moments::of(&mask), &k).unwrap();
    let mut pts = Vec::new();
    for y in 0..40 {
        for x in 0..60 {
            if mask.get(x, y) {
                let (u, v) = (f64::from(x), f64::from(y));
                pts.push(((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0 / (k.fx * k.fy)));
            }
        }
    }
    let r = ImageMoments::from_weighted_points(&pts).unwrap();
    assert!((m.area - r.area).abs() < 1e-12 * r.area);
    assert!((m.xg - r.xg).abs() < 1e-12 && (m.yg - r.yg).abs() < 1e-12);
    for (a, b) in m.central.iter().zip(&r.central) {
        assert!((a - b).abs() < 1e-9 * r.central[0], "{a} vs {b}");
    }
}

#[test]
fn the_law_moves_straight_back_to_the_goal_for_a_camera_on_the_axis() {
    let bar = |dx: f64, a: f64| {
        Mask::from_fn(200, 160, |x, y| {
            let (u, v) = (x as f64 - 100.0 - dx, y as f64 - 80.0);
            let along = a.cos() * u + a.sin() * v;
            let across = -a.sin() * u + a.cos() * v;
            along.abs() < 40.0 && across.abs() < 10.0
        })
        .unwrap()
    };
    let calibration = Calibration {
        intrinsics: CameraIntrinsics {
            fx: 400.0,
            fy: 400.0,
            cx: 99.5,
            cy: 79.5,
        },
        hand_eye: Isometry3::identity(),
        goal_depth: 0.1,
    };
    let config = IbvsConfig {
        gain: 1.0,
        ..IbvsConfig::default()
    };
    let servo =
        IbvsServo::from_goal_mask(Preprocessor::default(), calibration, config, &bar(0.0, 0.0))
            .unwrap();
    // 8 px at f = 400 and Z = 0.1 m is 2 mm: one step of gain 1 goes
    // (nearly) all the way.
    let step = servo.correction(&bar(8.0, 0.0)).unwrap().unwrap();
    assert!((step.translation.x - 0.002).abs() < 1e-4, "{step:?}");
    assert!(step.translation.y.abs() < 1e-9 && step.translation.z.abs() < 1e-9);
    // The part turned by +0.1 rad in the image: the camera (and the tool)
    // turns by +0.1 rad to follow (α̇ = −ω_z).
    let step = servo.correction(&bar(0.0, 0.1)).unwrap().unwrap();
    assert!((step.rotation.z - 0.1).abs() < 0.01, "{step:?}");
    // Large errors are bounded.
    let step = servo.correction(&bar(60.0, 0.0)).unwrap().unwrap();
    assert!(step.translation.norm() <= config.max_translation * (1.0 + 1e-12));
    // Empty view: a typed error.
    let empty = Mask::new(200, 160).unwrap();
    assert!(matches!(
        servo.correction(&empty),
        Err(ServoError::OutOfView)
    ));
}

#[test]
fn alpha_error_is_wrapped_to_a_half_turn() {
    let f = |alpha| MomentFeatures {
        xn: 0.0,
        yn: 0.0,
        an: 0.1,
        alpha,
    };
    let e = f(1.5).error(&f(-1.5));
    assert!((e[3] - (3.0 - PI)).abs() < 1e-12);
    assert!(f(0.2).error(&f(0.1))[3] > 0.0);
}

#[test]
fn bad_calibrations_and_configs_are_refused() {
    let mask = Mask::from_fn(40, 30, |x, y| {
        (10..30).contains(&x) && (10..15).contains(&y)
    })
    .unwrap();
    let good = Calibration {
        intrinsics: CameraIntrinsics {
            fx: 100.0,
            fy: 100.0,
            cx: 20.0,
            cy: 15.0,
        },
        hand_eye: Isometry3::identity(),
        goal_depth: 0.1,
    };
    let make = |c: Calibration, k: IbvsConfig| {
        IbvsServo::from_goal_mask(Preprocessor::default(), c, k, &mask)
    };
    assert!(make(good, IbvsConfig::default()).is_ok());
    let mut bad = good;
    bad.goal_depth = -1.0;
    assert!(matches!(
        make(bad, IbvsConfig::default()),
        Err(ServoError::InvalidConfig {
            name: "goal_depth",
            ..
        })
    ));
    let mut sideways = good;
    sideways.hand_eye = Isometry3::rotation(Vector3::new(0.0, FRAC_PI_2, 0.0));
    assert!(make(sideways, IbvsConfig::default()).is_err());
    let gain = IbvsConfig {
        gain: 0.0,
        ..IbvsConfig::default()
    };
    assert!(make(good, gain).is_err());
    // Two pixels in from the left edge: within the default margin.
    let at_border =
        Mask::from_fn(40, 30, |x, y| (2..8).contains(&x) && (10..15).contains(&y)).unwrap();
    assert!(matches!(
        IbvsServo::from_goal_mask(
            Preprocessor::default(),
            good,
            IbvsConfig::default(),
            &at_border
        ),
        Err(ServoError::GoalAtBorder)
    ));
}
