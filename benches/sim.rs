//! Speed of the simulated cell: one tool move (IK + motion + settle), one
//! full grasp attempt (close, lift, hold), and building a scene (placement +
//! settling), each on a three-part scenario.
//!
//! Run: `cargo bench --bench sim -- --warm-up-time 1 --measurement-time 3`.
//!
//! Measured 2026-12-13 on the shared 2-core build machine under load
//! (load average 5–9), release profile, criterion medians: ik_tool 2.7 µs,
//! tool_move_2mm 51 µs, grasp_attempt 3.0 ms (target: well under 100 ms),
//! scene_build 3.6 ms.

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
