//! The correction mapping of a simulated 3-DOF fine-positioning problem
//! (paper §7.2): image features of an object seen by a hand camera whose
//! mount the controller never sees → the tool motion (t_x, t_y, r_z) back
//! to the grasp pose.
//!
//! The synthetic camera: mounted 20 mm / −10 mm off the tool axis, rotated
//! 0.3 rad about its optical axis and tilted so that image angles are
//! foreshortened (cos 0.35), looking 150 mm down at the object, with a
//! focal length of 500 px and radial lens distortion κ = −0.8. Training
//! samples come from a systematic 7 × 7 × 7 grid of perturbations of
//! ±8 mm and ±20° from the goal, as the arm would make them; the error is
//! measured on 1,000 random perturbations in the same range.

use eyeinhand::fuzzy::{
    BSplineBasis, FuzzyController, GradientDescentConfig, LeastSquaresConfig, TrainingSet,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const REACH: f64 = 0.008;
const TURN: f64 = 20.0 * std::f64::consts::PI / 180.0;

fn rot(a: f64, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Features (u, v in pixels, image angle in radians) after the tool moved
/// by `d` and turned by `theta` away from the goal.
fn features(d: [f64; 2], theta: f64) -> [f64; 3] {
    let (mount, psi, tilt, depth, focal, kappa) = ([0.02, -0.01], 0.3, 0.35f64, 0.15, 500.0, -0.8);
    // The object in the perturbed tool frame, then in the camera frame.
    let p = rot(-theta, [-d[0], -d[1]]);
    let c = rot(-psi, [p[0] - mount[0], p[1] - mount[1]]);
    let (xn, yn) = (c[0] / depth, c[1] / depth);
    let r2 = xn * xn + yn * yn;
    let k = 1.0 + kappa * r2;
    let a = -theta - psi;
    [
        focal * xn * k,
        focal * yn * k,
        (a.sin() * tilt.cos()).atan2(a.cos()),
    ]
}

/// The motion back to the goal, in the current tool frame: (t_x, t_y, r_z).
fn correction(d: [f64; 2], theta: f64) -> [f64; 3] {
    let t = rot(-theta, [-d[0], -d[1]]);
    [t[0], t[1], -theta]
}

fn training_set() -> TrainingSet {
    let mut set = TrainingSet::new(3, 3).unwrap();
    let steps = 7;
    let at = |i: usize| -1.0 + 2.0 * i as f64 / (steps - 1) as f64;
    for i in 0..steps {
        for j in 0..steps {
            for l in 0..steps {
                let (d, th) = ([REACH * at(i), REACH * at(j)], TURN * at(l));
                set.push(&features(d, th), &correction(d, th)).unwrap();
            }
        }
    }
    set
}

fn test_set() -> TrainingSet {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut set = TrainingSet::new(3, 3).unwrap();
    for _ in 0..1000 {
        let d = [
            rng.random_range(-REACH..REACH),
            rng.random_range(-REACH..REACH),
        ];
        let th = rng.random_range(-TURN..TURN);
        set.push(&features(d, th), &correction(d, th)).unwrap();
    }
    set
}

/// Five terms per feature over the range the training data span.
fn controller(set: &TrainingSet) -> FuzzyController {
    let bases = (0..3).map(|j| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (x, _) in set.iter() {
            lo = lo.min(x[j]);
            hi = hi.max(x[j]);
        }
        BSplineBasis::new(lo, hi, 5).unwrap()
    });
    FuzzyController::builder(3).inputs(bases).build().unwrap()
}

/// Held-out RMS error: translation in mm (over t_x, t_y), rotation in degrees.
fn held_out(c: &FuzzyController) -> (f64, f64) {
    let rms = c.rms_per_output(&test_set()).unwrap();
    let t = ((rms[0] * rms[0] + rms[1] * rms[1]) / 2.0).sqrt();
    (t * 1e3, rms[2].to_degrees())
}

#[test]
fn least_squares_learns_the_3dof_correction() {
    let set = training_set();
    let mut c = controller(&set);
    c.fit_least_squares(&set, &LeastSquaresConfig::default())
        .unwrap();
    let (mm, deg) = held_out(&c);
    println!("least squares: held-out RMS {mm:.4} mm, {deg:.4} deg");
    // Measured 0.0006 mm and 0.0008° against perturbations of ±8 mm and
    // ±20°: the mapping is smooth enough for 125 rules to capture it.
    assert!(mm < 0.005, "translation RMS {mm} mm");
    assert!(deg < 0.005, "rotation RMS {deg} deg");
}

#[test]
fn gradient_descent_learns_the_3dof_correction() {
    let set = training_set();
    let mut c = controller(&set);
    let report = c
        .train_gradient_descent(&set, &GradientDescentConfig::default())
        .unwrap();
    let (mm, deg) = held_out(&c);
    println!(
        "gradient descent: held-out RMS {mm:.4} mm, {deg:.4} deg, training RMS per epoch first {:.3e} last {:.3e}",
        report.epoch_rms[0],
        report.final_rms()
    );
    // Measured 0.10 mm and 0.12° with the default 200 epochs (0.035 mm and
    // 0.06° after 1,000): rules at the corners of the feature box see few
    // samples and converge slowly. Still well inside the 0.5 mm / 0.5° goal
    // of one correction step.
    assert!(mm < 0.15, "translation RMS {mm} mm");
    assert!(deg < 0.2, "rotation RMS {deg} deg");
    assert!(report.final_rms() < 0.2 * report.epoch_rms[0]);
}
