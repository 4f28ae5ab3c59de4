//! Eigenspace training and projection (paper §5.2).
//!
//! Data: rotation sequences of the L part (tests/common/shapes.rs), k views
//! over one turn, as binary masks and as grey coverage crops, m = 64² and
//! 128², k = 50, 100, 200, l = 8 components; and, at 128² and k = 100,
//! data that is not mostly zero, seeded: random binary masks
//! (`mask_random`), the same as grey values (`grey_binary`), uniform random
//! grey (`grey_random`) and a rendered grey rotation sequence
//! (`grey_rendered`: the L part's coverage on a granular table under a
//! light gradient, with sensor noise). Each data set is also written to
//! `target/eigen-bench-data/` (raw little-endian f64, k×m row-major, with
//! the trained eigenspace as JSON beside it) for the numpy and
//! scikit-learn peer:
//!
//! ```text
//! cargo bench --bench eigen && python3 benches/sklearn_pca.py
//! ```
//!
//! Training is timed in the thread's CPU time (Linux
//! `CLOCK_THREAD_CPUTIME_ID`, elsewhere the wall clock), as the peer times
//! its one-thread runs, so that the other work of a shared machine does not
//! count; it still shares the caches with it.

#[path = "../tests/common/shapes.rs"]
mod shapes;

use criterion::{BenchmarkGroup, BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeinhand::eigen::{Eigenspace, EigenspaceConfig, Sample};
use eyeinhand::vision::Mask;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shapes::{Camera, Shape};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

const COMPONENTS: usize = 8;

/// The CPU time this thread has run.
#[cfg(target_os = "linux")]
fn thread_time() -> Duration {
    #[repr(C)]
    struct Timespec {
        seconds: i64,
        nanoseconds: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, time: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        seconds: 0,
        nanoseconds: 0,
    };
    // SAFETY: `t` is a writable timespec; the clock exists on Linux.
    let status = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(status, 0, "clock_gettime");
    Duration::new(t.seconds as u64, t.nanoseconds as u32)
}

/// The wall clock since the first call, where no thread clock is read.
#[cfg(not(target_os = "linux"))]
fn thread_time() -> Duration {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed()
}

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/eigen-bench-data")
}

fn write_set(name: &str, rows: &[Vec<f64>], space: &Eigenspace) {
    let dir = data_dir();
    std::fs::create_dir_all(&dir).expect("bench data folder");
    let bytes: Vec<u8> = rows
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    std::fs::write(dir.join(format!("{name}.f64")), bytes).expect("bench data");
    std::fs::write(
        dir.join(format!("{name}.json")),
        space.to_json().expect("json"),
    )
    .expect("bench eigenspace");
}

/// Trains on `samples` once to write the set for the peer, then times it.
fn bench_set<S: Sample>(
    group: &mut BenchmarkGroup<'_, criterion::measurement::WallTime>,
    config: &EigenspaceConfig,
    (name, size, k): (&str, u32, usize),
    samples: &[S],
    rows: &[Vec<f64>],
) {
    write_set(
        &format!("{name}_{size}_{k}"),
        rows,
        &Eigenspace::train(samples, config).expect("train"),
    );
    let id = format!("{size}x{size}/k{k}");
    group.bench_with_input(BenchmarkId::new(name, &id), samples, |b, s| {
        b.iter_custom(|iters| {
            let start = thread_time();
            for _ in 0..iters {
                black_box(Eigenspace::train(black_box(s), config).expect("train"));
            }
            thread_time() - start
        })
    });
}

/// The rendered grey sequence: the L part (grey 0.8) turned over a table
/// of grey 0.45 with a granular texture (±0.1, fixed in the crop), lit
/// with a gradient across the crop, and sensor noise (±0.03, uniform) on
/// every pixel of every view.
fn rendered(camera: &Camera, angles: &[f64], rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let size = camera.size as usize;
    let texture: Vec<f64> = (0..size * size)
        .map(|_| rng.random_range(-0.1..0.1))
        .collect();
    angles
        .iter()
        .map(|&a| {
            let cover = camera.grey(Shape::L, a);
            cover
                .iter()
                .zip(&texture)
                .enumerate()
                .map(|(p, (&c, &t))| {
                    let light = 0.8 + 0.4 * (p % size) as f64 / size as f64;
                    let surface = 0.8 * c + (0.45 + t) * (1.0 - c);
                    light * surface + rng.random_range(-0.03..0.03)
                })
                .collect()
        })
        .collect()
}

fn as_rows(masks: &[Mask]) -> Vec<Vec<f64>> {
    masks
        .iter()
        .map(|m| m.as_slice().iter().map(|&v| f64::from(v)).collect())
        .collect()
}

fn training(c: &mut Criterion) {
    let config = EigenspaceConfig {
        components: COMPONENTS,
        ..Default::default()
    };
    let mut group = c.benchmark_group("eigen_train");
    group.sample_size(10);
    for size in [64u32, 128] {
        let camera = Camera::new(size);
        for k in [50usize, 100, 200] {
            let angles = shapes::turn(k);
            let masks: Vec<Mask> = angles.iter().map(|&a| camera.mask(Shape::L, a)).collect();
            let grey: Vec<Vec<f64>> = angles.iter().map(|&a| camera.grey(Shape::L, a)).collect();
            let mask_rows = as_rows(&masks);
            bench_set(&mut group, &config, ("mask", size, k), &masks, &mask_rows);
            bench_set(&mut group, &config, ("grey", size, k), &grey, &grey);
        }
    }
    // Data that is not mostly zero, where every pixel varies.
    let (size, k) = (128u32, 100usize);
    let m = (size * size) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let masks: Vec<Mask> = (0..k)
        .map(|_| Mask::from_fn(size, size, |_, _| rng.random_bool(0.5)).expect("mask"))
        .collect();
    let binary = as_rows(&masks);
    let random: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..m).map(|_| rng.random_range(0.0..1.0)).collect())
        .collect();
    let sequence = rendered(&Camera::new(size), &shapes::turn(k), &mut rng);
    let set = |name| (name, size, k);
    bench_set(&mut group, &config, set("mask_random"), &masks, &binary);
    bench_set(&mut group, &config, set("grey_binary"), &binary, &binary);
    bench_set(&mut group, &config, set("grey_random"), &random, &random);
    bench_set(
        &mut group,
        &config,
        set("grey_rendered"),
        &sequence,
        &sequence,
    );
    group.finish();
}

fn projection(c: &mut Criterion) {
    let config = EigenspaceConfig {
        components: COMPONENTS,
        ..Default::default()
    };
    let mut group = c.benchmark_group("eigen_project");
    for size in [64u32, 128] {
        let camera = Camera::new(size);
        let angles = shapes::turn(100);
        let masks: Vec<Mask> = angles.iter().map(|&a| camera.mask(Shape::L, a)).collect();
        let space = Eigenspace::train(&masks, &config).expect("train");
        let query_mask = camera.mask(Shape::L, 0.123);
        let query_grey = camera.grey(Shape::L, 0.123);
        let id = format!("{size}x{size}");
        group.bench_function(BenchmarkId::new("mask", &id), |b| {
            b.iter(|| space.project(black_box(&query_mask)).expect("project"))
        });
        group.bench_function(BenchmarkId::new("grey", &id), |b| {
            b.iter(|| space.project(black_box(&query_grey)).expect("project"))
        });
    }
    group.finish();
}

criterion_group!(benches, training, projection);
criterion_main!(benches);
