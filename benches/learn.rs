//! Per-step costs of the Q-learners: action selection (Boltzmann, eq. 13,
//! and greedy) and the learning update (one Q-learning backup, and one real
//! step with 8 replayed experiences), on the 21 × 21-cell, 4-action
//! translation table of the positioning tests.
//!
//! Run with `cargo bench --bench learn --no-default-features`.

use criterion::{Criterion, criterion_group, criterion_main};
use eyeinhand::learn::{
    Axis, Boltzmann, Discretiser, QLearner, QLearnerEr, QTable, QTableConfig, Selection, Transition,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn table() -> QTable {
    let disc = Discretiser::new(vec![Axis::new(-1.0, 1.0, 21).unwrap(); 2]).unwrap();
    let mut t = QTable::new(disc, 4, QTableConfig::default()).unwrap();
    // Non-trivial values, so that selection sees distinct Q.
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    for _ in 0..20_000 {
        let s = vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let n = vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let r = rng.random_range(-0.1..0.1);
        t.experience(Transition::new(s, rng.random_range(0..4), r, n, false))
            .unwrap();
    }
    t
}

fn selection(c: &mut Criterion) {
    let t = table();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let explore = Selection::explore(0.1).unwrap();
    c.bench_function("choose/boltzmann", |b| {
        b.iter(|| {
            t.choose(black_box(&[0.31, -0.42]), explore, &mut rng)
                .unwrap()
        })
    });
    c.bench_function("choose/greedy", |b| {
        b.iter(|| {
            t.choose(black_box(&[0.31, -0.42]), Selection::Greedy, &mut rng)
                .unwrap()
        })
    });
    let q = [0.1, -0.3, 0.25, 0.0, 0.7, -1.0];
    let mut p = [0.0; 6];
    let boltzmann = Boltzmann::new(0.1).unwrap();
    c.bench_function("boltzmann/probabilities_6", |b| {
        b.iter(|| boltzmann.probabilities(black_box(&q), &mut p).unwrap())
    });
}

fn update(c: &mut Criterion) {
    let mut t = table();
    let tr = Transition::new(vec![0.31, -0.42], 2, 0.05, vec![0.2, -0.4], false);
    c.bench_function("learn/backup", |b| {
        b.iter(|| t.learn(black_box(&tr)).unwrap())
    });
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    c.bench_function("learn/step_with_8_replays", |b| {
        b.iter(|| {
            t.experience(tr.clone()).unwrap();
            t.replay(8, &mut rng).unwrap()
        })
    });
}

criterion_group!(benches, selection, update);
criterion_main!(benches);
