//! Many cells at once: a batch of 100 seeded fine-positionings of the
//! 3-hole slat (supervised servo, taught once, 320×240 hand camera) on one
//! worker thread and on two (`sim::run_batch`, one renderer per worker, a
//! fresh testbed per trial). The results are the same for both; the time is
//! what the threads buy.
//!
//! `cargo bench --bench batch` (2-core machine, idle): through GL
//! (llvmpipe, one rasteriser per process that every renderer shares) 1.79 s
//! on one thread and 1.41 s on two (1.27×); through Vulkan (lavapipe,
//! `WGPU_BACKEND=vulkan`, a rasteriser per device) 1.98 s and 1.04 s
//! (1.90×). On a 2-core AVX2 machine, Vulkan: 2.26 s and 1.67 s by default,
//! 3.22 s and 1.55 s with `LP_NUM_THREADS=0` (each device rasterises on its
//! queue thread; `sim::batch`'s docs).

use criterion::{Criterion, criterion_group, criterion_main};
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::servo::{ServoError, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::render::Intrinsics;
use eyeinhand::sim::{DEFAULT_APPROACH, SimError, parts::catalogue, run_batch};
use rand::{Rng, SeedableRng};
use std::hint::black_box;

#[derive(Debug, thiserror::Error)]
enum TrialError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Servo(#[from] ServoError),
}

fn batch(c: &mut Criterion) {
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .camera(Intrinsics::from_fov(320, 240, 70f64.to_radians()))
        .seed(100)
        .build()
        .expect("scenario");
    let mut cell = Cell::new(
        Testbed::new(scenario.clone()).expect("testbed"),
        Renderer::new(RenderConfig::default()).expect("an adapter"),
    );
    eprintln!("adapter: {}", cell.renderer().adapter());
    let goal = Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH);
    Truth::place_tool(cell.testbed_mut(), &goal).expect("goal");
    let servo = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .expect("taught");
    let run = |threads: usize| {
        run_batch(
            100,
            threads,
            &RenderConfig::default(),
            |_| Testbed::new(scenario.clone()),
            |i, cell| -> Result<usize, TrialError> {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(i as u64);
                let start = goal
                    * Isometry3::new(
                        Vector3::new(
                            rng.random_range(-5e-3..5e-3),
                            rng.random_range(-5e-3..5e-3),
                            0.0,
                        ),
                        Vector3::z() * rng.random_range(-12f64..12.0).to_radians(),
                    );
                Truth::place_tool(cell.testbed_mut(), &start)?;
                Ok(servo.run(cell)?.images)
            },
        )
        .expect("batch")
    };
    let images: usize = run(1).iter().sum();
    assert_eq!(run(2).iter().sum::<usize>(), images);
    eprintln!("100 fine-positionings, {images} images in all");
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    for threads in [1usize, 2] {
        group.bench_function(format!("100_fine_positionings/{threads}_threads"), |b| {
            b.iter(|| black_box(run(threads)))
        });
    }
    group.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
