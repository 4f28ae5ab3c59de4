//! `servo::ibvs` against ViSP 3.5: moments, features and interaction
//! matrices of seeded masks, cameras and planes, from the committed fixture
//! `tests/fixtures/visp_moments.json` (written by
//! `tests/fixtures/visp/run.sh`; CI needs no ViSP).

use eyeinhand::nalgebra::RowVector6;
use eyeinhand::servo::ibvs::{
    CameraIntrinsics, ImageMoments, MomentFeatures, Normalisation, Plane, interaction,
};
use eyeinhand::vision::{Mask, Moments};
use serde::Deserialize;
use std::collections::HashMap;
use std::f64::consts::PI;

#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(non_snake_case)]
struct Case {
    shape: String,
    width: u32,
    height: u32,
    runs: Vec<[u32; 3]>,
    object_type: i32,
    px: f64,
    py: f64,
    u0: f64,
    v0: f64,
    A: f64,
    B: f64,
    C: f64,
    a_star: f64,
    z_star: f64,
    m: HashMap<String, f64>,
    mu: HashMap<String, f64>,
    xg: f64,
    yg: f64,
    xn: f64,
    yn: f64,
    an: f64,
    alpha: f64,
    L_xn: [f64; 6],
    L_yn: [f64; 6],
    L_an: [f64; 6],
    L_alpha: [f64; 6],
}

#[derive(Deserialize)]
struct Fixture {
    cases: Vec<Case>,
}

const TOL: f64 = 1e-9;

fn fixture() -> Fixture {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/visp_moments.json"
    ))
    .expect("fixture");
    serde_json::from_str(&text).expect("fixture parses")
}

struct Ours {
    moments: ImageMoments,
    features: MomentFeatures,
    rows: [RowVector6<f64>; 4],
}

fn ours(c: &Case) -> Ours {
    let mut mask = Mask::new(c.width, c.height).unwrap();
    for &[y, x0, x1] in &c.runs {
        for x in x0..x1 {
            mask.set(x, y, true);
        }
    }
    let k = CameraIntrinsics {
        fx: c.px,
        fy: c.py,
        cx: c.u0,
        cy: c.v0,
    };
    let moments = ImageMoments::from_moments(&Moments::of(&mask), &k).expect("not empty");
    let norm = Normalisation {
        goal_area: c.a_star,
        goal_depth: c.z_star,
    };
    let features = MomentFeatures::of(&moments, &norm);
    let plane = Plane {
        a: c.A,
        b: c.B,
        c: c.C,
    };
    let l = interaction(&moments, &norm, &plane);
    Ours {
        moments,
        features,
        rows: [
            l.fixed_rows::<1>(0).into_owned(),
            l.fixed_rows::<1>(1).into_owned(),
            l.fixed_rows::<1>(2).into_owned(),
            l.fixed_rows::<1>(3).into_owned(),
        ],
    }
}

/// |a − b| relative to |b|.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// The largest difference of two interaction rows relative to the row's
/// largest entry (an entry that is zero in exact arithmetic has no
/// relative error of its own).
fn row_rel(ours: &RowVector6<f64>, visp: &[f64; 6]) -> f64 {
    let scale = visp.iter().fold(0f64, |m, v| m.max(v.abs()));
    ours.iter()
        .zip(visp)
        .map(|(a, b)| (a - b).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn moments_and_features_equal_visps() {
    let f = fixture();
    assert_eq!(f.cases.len(), 12);
    let mut worst = 0f64;
    for (i, c) in f.cases.iter().enumerate() {
        // ViSP's fromImage makes a dense object (DENSE_FULL_OBJECT = 0).
        assert_eq!(c.object_type, 0, "case {i}");
        let o = ours(c);
        let m = &o.moments;
        let pairs = [
            (m.area, c.m["00"]),
            (m.xg, c.xg),
            (m.yg, c.yg),
            (m.area * m.xg, c.m["10"]),
            (m.mu(2, 0), c.mu["20"]),
            (m.mu(1, 1), c.mu["11"]),
            (m.mu(0, 2), c.mu["02"]),
            (m.mu(3, 0), c.mu["30"]),
            (m.mu(2, 1), c.mu["21"]),
            (m.mu(1, 2), c.mu["12"]),
            (m.mu(0, 3), c.mu["03"]),
            (o.features.xn, c.xn),
            (o.features.yn, c.yn),
            (o.features.an, c.an),
            (o.features.alpha, c.alpha),
        ];
        // Third-order central moments vanish for a symmetric shape: compare
        // them relative to their natural scale a·σ³, σ² = (μ20 + μ02)/a.
        let third = m.area * ((m.mu(2, 0) + m.mu(0, 2)) / m.area).powf(1.5);
        for (k, (a, b)) in pairs.into_iter().enumerate() {
            let e = if (7..=10).contains(&k) {
                (a - b).abs() / third
            } else {
                rel(a, b)
            };
            worst = worst.max(e);
            assert!(e < TOL, "case {i} ({}) quantity {k}: {a} vs {b}", c.shape);
        }
    }
    eprintln!("moments and features: max relative error {worst:.2e}");
}

#[test]
fn interaction_matrices_equal_visps_for_a_plane_parallel_to_the_image() {
    let f = fixture();
    let mut worst = 0f64;
    let mut n = 0;
    for (i, c) in f
        .cases
        .iter()
        .filter(|c| c.A == 0.0 && c.B == 0.0)
        .enumerate()
    {
        let o = ours(c);
        for (r, visp) in [&c.L_xn, &c.L_yn, &c.L_an, &c.L_alpha]
            .into_iter()
            .enumerate()
        {
            let e = row_rel(&o.rows[r], visp);
            worst = worst.max(e);
            assert!(e < TOL, "case {i} row {r}: {:?} vs {visp:?}", o.rows[r]);
        }
        n += 1;
    }
    assert_eq!(n, 6);
    eprintln!("parallel plane, {n} cases: max relative error {worst:.2e}");
}

/// For a tilted plane, y_n, a_n and alpha equal ViSP's; x_n differs by the
/// one term the module docs name: ViSP's ∂x_n/∂v_x has −A·x_n where the
/// derivative (checked against finite differences in the unit tests) has
/// −½A·x_n; every other entry agrees.
#[test]
fn on_a_tilted_plane_only_visps_x_n_row_differs_by_its_known_term() {
    let f = fixture();
    let mut worst = 0f64;
    let mut n = 0;
    for (i, c) in f
        .cases
        .iter()
        .filter(|c| c.A != 0.0 || c.B != 0.0)
        .enumerate()
    {
        let o = ours(c);
        for (r, visp) in [(1, &c.L_yn), (2, &c.L_an), (3, &c.L_alpha)] {
            let e = row_rel(&o.rows[r], visp);
            worst = worst.max(e);
            assert!(e < TOL, "case {i} row {r}: {:?} vs {visp:?}", o.rows[r]);
        }
        // ViSP's x_n row, rebuilt from ours with its −A·x_n term.
        let mut visp_like = o.rows[0];
        visp_like[0] -= 0.5 * c.A * o.features.xn;
        let e = row_rel(&visp_like, &c.L_xn);
        worst = worst.max(e);
        assert!(e < TOL, "case {i} x_n: {:?} vs {:?}", o.rows[0], c.L_xn);
        // And the term is not negligible: the rows differ visibly.
        assert!(row_rel(&o.rows[0], &c.L_xn) > 1e3 * TOL, "case {i}");
        n += 1;
    }
    assert_eq!(n, 6);
    eprintln!("tilted plane, {n} cases: max relative error {worst:.2e}");
}

#[derive(Deserialize)]
struct ServoRun {
    start: usize,
    alpha_mod_pi: bool,
    dx: f64,
    dy: f64,
    dtheta: f64,
    images: usize,
    converged: bool,
    final_xy: f64,
    final_yaw: f64,
}

#[derive(Deserialize)]
struct ServoFixture {
    height: f64,
    gain: f64,
    goal_depth: f64,
    outline: Vec<[f64; 2]>,
    runs: Vec<ServoRun>,
}

/// ViSP's `vpServo` + `vpSimulatorCamera` and this crate's servo in ideal
/// conditions (exact polygon moments of the slat's outline, no rendering),
/// the same starts, gain, step bound and tolerances, the cell's camera
/// mount: with α's error wrapped modulo π both converge on every start in
/// the same number of images (±1: ViSP moves the camera by the exponential
/// of its velocity, `ToolMotion` translates then turns) to within 0.1 mm.
/// Stock ViSP, which wraps α's error into [−π, π], fails where α* = ±π/2
/// (the slat lies along the image's v axis) and the start turns α across
/// the cut.
#[test]
fn the_ideal_servo_runs_like_visps_vpservo() {
    use eyeinhand::nalgebra::{Isometry3, Point2, Point3, Quaternion, UnitQuaternion, Vector3};
    use eyeinhand::servo::ibvs::{Calibration, IbvsConfig, IbvsServo};
    use eyeinhand::vision::Preprocessor;

    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/visp_servo.json"
    ))
    .expect("fixture");
    let f: ServoFixture = serde_json::from_str(&text).expect("fixture parses");
    assert_eq!(f.gain, IbvsConfig::default().gain);
    // sim::default_camera_mount in the tool frame, as servo.cpp has it.
    let hand_eye = Isometry3::from_parts(
        Vector3::new(-0.055, 0.0, -0.05).into(),
        UnitQuaternion::from_quaternion(Quaternion::new(
            0.6590057170087262,
            -0.25634247589858117,
            0.25634247589858117,
            -0.6590057170087262,
        )),
    );
    let goal = Isometry3::new(Vector3::new(0.0, 0.0, f.height), Vector3::new(PI, 0.0, 0.0));
    let outline: Vec<Point3<f64>> = f
        .outline
        .iter()
        .map(|&[x, y]| Point3::new(x, y, 0.0))
        .collect();
    let moments = |tool: &Isometry3<f64>| {
        let camera = (tool * hand_eye).inverse();
        let image: Vec<Point2<f64>> = outline
            .iter()
            .map(|p| {
                let c = camera * p;
                Point2::new(c.x / c.z, c.y / c.z)
            })
            .collect();
        ImageMoments::from_polygon(&image).expect("in view")
    };
    let calibration = Calibration {
        intrinsics: CameraIntrinsics {
            fx: 1.0,
            fy: 1.0,
            cx: 0.0,
            cy: 0.0,
        },
        hand_eye,
        goal_depth: f.goal_depth,
    };
    let config = IbvsConfig::default();
    let servo = IbvsServo::from_goal_moments(
        Preprocessor::default(),
        calibration,
        config,
        &moments(&goal),
    )
    .unwrap();
    let (mut stock_failed, mut n) = (0, 0);
    for run in &f.runs {
        if !run.alpha_mod_pi {
            stock_failed += usize::from(!run.converged);
            continue;
        }
        let mut tool =
            goal * Isometry3::new(Vector3::new(run.dx, run.dy, 0.0), Vector3::z() * run.dtheta);
        let mut images = 0;
        let mut converged = false;
        while images < config.max_images {
            images += 1;
            match servo.correction_for(&moments(&tool)).unwrap() {
                None => {
                    converged = true;
                    break;
                }
                Some(m) if images < config.max_images => tool *= m.to_isometry(),
                Some(_) => {}
            }
        }
        let rel = goal.inverse() * tool;
        let xy = rel.translation.vector.xy().norm();
        let yaw = rel.rotation.euler_angles().2;
        eprintln!(
            "start {}: ours {images} images, {:.4} mm, {:.4}°; ViSP {} images, {:.4} mm, {:.4}°",
            run.start,
            xy * 1e3,
            yaw.to_degrees(),
            run.images,
            run.final_xy * 1e3,
            run.final_yaw.to_degrees()
        );
        assert!(converged && run.converged, "start {}", run.start);
        assert!(images.abs_diff(run.images) <= 1, "start {}", run.start);
        assert!(xy < 1e-4 && run.final_xy < 1e-4, "start {}", run.start);
        assert!(yaw.abs() < 0.15f64.to_radians(), "start {}", run.start);
        n += 1;
    }
    assert_eq!(n, 12);
    eprintln!("stock ViSP (alpha error in [-pi, pi]) failed on {stock_failed}/12 starts");
    assert!(stock_failed > 0, "the branch cut of alpha did not show");
}
