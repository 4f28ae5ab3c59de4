//! Eigenspace training and projection (paper §5.2).
//!
//! Data: rotation sequences of the L part (tests/common/shapes.rs), k views
//! over one turn, as binary masks and as grey coverage crops, m = 64² and
//! 128², k = 50, 100, 200, l = 8 components. Each data set is also written
//! to `target/eigen-bench-data/` (raw little-endian f64, k×m row-major,
//! with the trained eigenspace as JSON beside it) for the scikit-learn peer:
//!
//! ```text
//! cargo bench --bench eigen && python3 benches/sklearn_pca.py
//! ```

#[path = "../tests/common/shapes.rs"]
mod shapes;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeinhand::eigen::{Eigenspace, EigenspaceConfig};
use eyeinhand::vision::Mask;
use shapes::{Camera, Shape};
use std::hint::black_box;
use std::path::PathBuf;

const COMPONENTS: usize = 8;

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
            let mask_rows: Vec<Vec<f64>> = masks
                .iter()
                .map(|m| m.as_slice().iter().map(|&v| f64::from(v)).collect())
                .collect();
            let id = format!("{size}x{size}/k{k}");
            write_set(
                &format!("mask_{size}_{k}"),
                &mask_rows,
                &Eigenspace::train(&masks, &config).expect("train masks"),
            );
            write_set(
                &format!("grey_{size}_{k}"),
                &grey,
                &Eigenspace::train(&grey, &config).expect("train grey"),
            );
            group.bench_with_input(BenchmarkId::new("mask", &id), &masks, |b, s| {
                b.iter(|| Eigenspace::train(black_box(s), &config).expect("train"))
            });
            group.bench_with_input(BenchmarkId::new("grey", &id), &grey, |b, s| {
                b.iter(|| Eigenspace::train(black_box(s), &config).expect("train"))
            });
        }
    }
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
