//! Gradient descent and least squares on smooth 2-D and 3-D functions:
//! the same fit, and a smaller error with more knots.

use eyeinhand::fuzzy::{
    BSplineBasis, FuzzyController, GradientDescentConfig, LeastSquaresConfig, TrainingSet,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn f2(x: &[f64]) -> Vec<f64> {
    vec![(1.5 * x[0]).sin() * (0.8 * x[1]).cos() + 0.3 * x[0] * x[1]]
}

fn f3(x: &[f64]) -> Vec<f64> {
    let r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    vec![
        (-r2).exp() + 0.2 * (2.0 * x[0]).sin() * x[2],
        0.5 * x[1] - 0.25 * (x[0] * x[2]).cos(),
    ]
}

fn samples(dims: usize, n: usize, seed: u64, f: fn(&[f64]) -> Vec<f64>) -> TrainingSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let outputs = f(&vec![0.0; dims]).len();
    let mut set = TrainingSet::new(dims, outputs).unwrap();
    for _ in 0..n {
        let x: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect();
        set.push(&x, &f(&x)).unwrap();
    }
    set
}

fn controller(dims: usize, outputs: usize, terms: usize) -> FuzzyController {
    let b = BSplineBasis::new(-1.0, 1.0, terms).unwrap();
    FuzzyController::new(vec![b; dims], outputs).unwrap()
}

fn gd_matches_ls(dims: usize, n: usize, f: fn(&[f64]) -> Vec<f64>) {
    let set = samples(dims, n, 7, f);
    let test = samples(dims, 500, 8, f);
    let mut gd = controller(dims, set.output_count(), 5);
    let mut ls = gd.clone();
    let report = gd
        .train_gradient_descent(&set, &GradientDescentConfig::default())
        .unwrap();
    let exact = ls
        .fit_least_squares(&set, &LeastSquaresConfig::default())
        .unwrap()
        .final_rms();
    let online = report.final_rms();
    assert!(
        exact > 0.0 && exact < 0.05,
        "{dims}-D least squares RMS {exact}"
    );
    // Least squares is the optimum of the training error, so the online
    // fit can only approach it from above.
    assert!(
        online >= exact * (1.0 - 1e-9),
        "{dims}-D: gd {online} below ls {exact}"
    );
    assert!(
        online <= exact * 1.01,
        "{dims}-D: gd {online} vs ls {exact}"
    );
    // The training error falls over the epochs.
    assert!(report.epoch_rms[0] > 2.0 * online);
    let ups = report.epoch_rms.windows(2).filter(|w| w[1] > w[0]).count();
    let tenth = report.epoch_rms[report.epoch_rms.len() / 10];
    println!(
        "{dims}-D: gd {online:.6e}, ls {exact:.6e}, ratio {:.5}, epochs {}, first {:.4e}, rises {ups}",
        online / exact,
        report.epoch_rms.len(),
        report.epoch_rms[0]
    );
    assert!(tenth > online && tenth < report.epoch_rms[0]);
    // Held out, the two differ a little more: rules that few samples
    // excite converge slowest under gradient descent, and they matter most
    // between the samples (measured: 0.1 % in 2-D, 3 % in 3-D).
    let (tg, tl) = (gd.rms_error(&test).unwrap(), ls.rms_error(&test).unwrap());
    println!("{dims}-D held-out: gd {tg:.6e}, ls {tl:.6e}");
    assert!(
        (tg - tl).abs() <= 0.05 * tl,
        "{dims}-D held-out: gd {tg} vs ls {tl}"
    );
}

#[test]
fn gradient_descent_reaches_the_least_squares_fit_2d() {
    gd_matches_ls(2, 400, f2);
}

#[test]
fn gradient_descent_reaches_the_least_squares_fit_3d() {
    gd_matches_ls(3, 1500, f3);
}

fn error_falls_with_terms(dims: usize, n: usize, f: fn(&[f64]) -> Vec<f64>) {
    let set = samples(dims, n, 11, f);
    let test = samples(dims, 500, 12, f);
    let mut last = f64::INFINITY;
    for terms in [3, 4, 5, 6, 8] {
        let mut c = controller(dims, set.output_count(), terms);
        c.fit_least_squares(&set, &LeastSquaresConfig::default())
            .unwrap();
        let rms = c.rms_error(&test).unwrap();
        assert!(
            rms < 0.9 * last,
            "{dims}-D, {terms} terms: held-out RMS {rms} not below {last}"
        );
        last = rms;
    }
}

#[test]
fn error_falls_as_knots_are_added_2d() {
    error_falls_with_terms(2, 2000, f2);
}

#[test]
fn error_falls_as_knots_are_added_3d() {
    error_falls_with_terms(3, 4000, f3);
}
