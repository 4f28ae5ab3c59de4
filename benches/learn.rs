//! Per-step costs of the Q-learners: action selection (Boltzmann, eq. 13,
//! and greedy) and the learning update (one Q-learning backup, and one real
//! step with 8 replayed experiences), on the 21 × 21-cell, 4-action
//! translation table of the positioning tests; and one whole learning step
//! of `servo::reinforce` (state coding, selection, update, replay).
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

/// One learning step of `servo::reinforce`'s translation-learner, without
/// the arm: code the state of a 320 × 240 silhouette (moments, axis), pick
/// an action by eq. 13 on the asinh-binned 16 × 16 table, its projected
/// step, learn the
/// transition and replay 4 experiences (the default). Compare with grabbing
/// one image (`cargo bench --bench render`).
fn reinforce_step(c: &mut Criterion) {
    use eyeinhand::learn::coding_distance;
    use eyeinhand::servo::{EncoderConfig, ReinforceConfig, StateEncoder};
    use eyeinhand::vision::{Mask, Preprocessor};
    let bar = |dx: f64| {
        Mask::from_fn(320, 240, |x, y| {
            let (u, v) = (x as f64 - 160.0 - dx, y as f64 - 60.0);
            u.abs() < 40.0 && v.abs() < 9.0
        })
        .unwrap()
    };
    let encoder = StateEncoder::from_goal_views(
        Preprocessor::default(),
        &bar(0.0),
        &[],
        &EncoderConfig::default(),
    )
    .unwrap();
    let config = ReinforceConfig::default();
    let mut learner = config.learner().unwrap();
    let goal = *encoder.goal();
    let (now, next) = (bar(3.0), bar(1.0));
    // Each action's effect measured once (1.6 px per mm, about the cell's),
    // so the steps are projected ones, as on the arm after a few motions.
    let mode = &mut learner.learner_mut().modes_mut()[0];
    for (action, effect) in [[1.6, 0.0], [-1.6, 0.0], [0.0, 1.6], [0.0, -1.6]]
        .iter()
        .enumerate()
    {
        mode.record_effect(action, &[0.0, 0.0], effect, 1e-3)
            .unwrap();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut group = c.benchmark_group("reinforce");
    group.bench_function("state_coding", |b| {
        b.iter(|| encoder.encode_mask(black_box(&now)).unwrap())
    });
    group.bench_function("learning_step", |b| {
        b.iter(|| {
            let code = |m: &Mask| {
                let r = encoder.encode_mask(m).unwrap().relative_to(&goal);
                vec![r[0], r[1]]
            };
            let (s, s2) = (code(black_box(&now)), code(black_box(&next)));
            let mode = &mut learner.learner_mut().modes_mut()[0];
            let a = mode
                .table()
                .choose(&s, Selection::explore(0.05).unwrap(), &mut rng)
                .unwrap();
            let (d, d2) = (
                coding_distance(&s, &[0.0, 0.0]).unwrap(),
                coding_distance(&s2, &[0.0, 0.0]).unwrap(),
            );
            let step = mode.step_for(a, &s, &[0.0, 0.0]).unwrap();
            let table = mode.table_mut();
            let r = table
                .shaping()
                .reward(d, d2, table.discount(), false, false);
            table
                .experience(Transition::new(s, a, r, s2, false))
                .unwrap();
            table.replay(table.replays_per_step(), &mut rng).unwrap();
            step
        })
    });
    group.finish();
}

criterion_group!(benches, selection, update, reinforce_step);
criterion_main!(benches);
