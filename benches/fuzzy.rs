//! Criterion benches of the B-spline fuzzy controller: evaluation and one
//! online training step for d = 2, 3, 4 inputs with 5 quadratic terms each
//! and 6 outputs (the paper's t_x … r_z), and a batch least-squares fit of
//! 1,000 samples.
//!
//! Run with `cargo bench --no-default-features --bench fuzzy`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeinhand::fuzzy::{BSplineBasis, FuzzyController, LeastSquaresConfig, TrainingSet};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const OUTPUTS: usize = 6;

fn controller(dims: usize) -> FuzzyController {
    let b = BSplineBasis::new(-1.0, 1.0, 5).unwrap();
    FuzzyController::new(vec![b; dims], OUTPUTS).unwrap()
}

fn samples(dims: usize, n: usize) -> TrainingSet {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut set = TrainingSet::new(dims, OUTPUTS).unwrap();
    for _ in 0..n {
        let x: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect();
        let s: f64 = x.iter().map(|v| v.sin()).sum();
        let y: Vec<f64> = (0..OUTPUTS).map(|o| (s * (o + 1) as f64).cos()).collect();
        set.push(&x, &y).unwrap();
    }
    set
}

fn benches(c: &mut Criterion) {
    for dims in [2, 3, 4] {
        let set = samples(dims, 1000);
        let mut trained = controller(dims);
        trained
            .fit_least_squares(&set, &LeastSquaresConfig::default())
            .unwrap();
        let x = set.input(17).unwrap().to_vec();
        let y = set.target(17).unwrap().to_vec();

        let mut out = vec![0.0; OUTPUTS];
        c.bench_with_input(BenchmarkId::new("evaluate", dims), &x, |b, x| {
            b.iter(|| trained.evaluate_into(black_box(x), &mut out).unwrap())
        });

        let mut online = trained.clone();
        c.bench_with_input(BenchmarkId::new("train_step", dims), &x, |b, x| {
            b.iter(|| {
                online
                    .train_step(black_box(x), black_box(&y), 0.01)
                    .unwrap()
            })
        });

        let mut batch = controller(dims);
        c.bench_with_input(
            BenchmarkId::new("fit_least_squares_1000", dims),
            &set,
            |b, set| {
                b.iter(|| {
                    batch
                        .fit_least_squares(black_box(set), &LeastSquaresConfig::default())
                        .unwrap()
                })
            },
        );
    }
}

criterion_group!(fuzzy, benches);
criterion_main!(fuzzy);
