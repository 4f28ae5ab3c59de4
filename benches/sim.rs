//! Speed of the simulated cell: one tool move (IK + motion + settle), one
//! full grasp attempt (close, lift, hold), and building a scene (placement +
//! settling), each on a three-part scenario.
//!
//! Run: `cargo bench --bench sim -- --warm-up-time 1 --measurement-time 3`.
//!
//! Measured 2026-12-13 on the 2-core machine, otherwise idle, release
//! profile, criterion medians: ik_tool 3.2 µs, tool_move_2mm 67 µs,
//! grasp_attempt 4.5 ms (target: well under 100 ms; the fingers query their
//! depth in the part every step), scene_build 4.3 ms.

use criterion::{Criterion, criterion_group, criterion_main};
use eyeinhand::nalgebra::Isometry3;
use eyeinhand::servo::{Arm, Dof};
use eyeinhand::sim::puma::Puma;
use eyeinhand::sim::{Scenario, Testbed, Truth};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let scenario = Scenario::default();

    c.bench_function("ik_tool", |b| {
        let puma = Puma::puma260().unwrap();
        let goal = puma.tool_pose(&Puma::HOME) * Isometry3::translation(0.01, 0.0, 0.0);
        b.iter(|| puma.ik_tool(black_box(&goal), &Puma::HOME).unwrap())
    });

    c.bench_function("tool_move_2mm", |b| {
        let mut tb = Testbed::new(scenario.clone()).unwrap();
        let mut sign = 1.0;
        b.iter(|| {
            sign = -sign;
            tb.move_tool(&Dof::Tx.motion(sign * 0.002)).unwrap();
        })
    });

    c.bench_function("grasp_attempt", |b| {
        b.iter_batched(
            || {
                let mut tb = Testbed::new(scenario.clone()).unwrap();
                Truth::place_tool(&mut tb, &Isometry3::identity()).unwrap();
                tb
            },
            |mut tb| {
                let r = tb.grasp();
                assert!(r.success);
                r
            },
            criterion::BatchSize::LargeInput,
        )
    });

    c.bench_function("scene_build", |b| {
        b.iter(|| Testbed::new(black_box(scenario.clone())).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
