//! The image front end, whole chain and each step, at 320×240 and 640×480,
//! on seeded hand-camera-like images (`SyntheticScene::hand_camera`).
//!
//! The images are written to `out/bench/hand-WxH.png` with the silhouette
//! the fixed-threshold chain gives (`out/bench/mask-WxH.png`), so that the
//! OpenCV side, `benches/opencv_vision.py`, times the same chain on the same
//! pixels and checks that it finds the same mask. The chain benched against
//! OpenCV ("chain/fixed") is the one OpenCV can express: 3×3 mean filter,
//! MaxDiff, fixed threshold, 3×3 erosion, moments; "chain/otsu" and
//! "chain/default" add Otsu's threshold and the largest component.
//!
//! Real photographs are timed as well where the OpenCV side has put them
//! in `out/bench/photo-NAME-WxH.png` (four of scikit-image's sample
//! photographs, CC0 or public domain, cropped to 4:3 and resized; it
//! writes them before it runs this bench): "chain/fixed-photo-NAME", with
//! the mask beside each for the OpenCV side to check.
//!
//! "chain/learned-table" is the default chain on the same scene tinted to a
//! beige table, with that table learned (`Preprocessor::learn_table`, one
//! chromaticity); "chain/learned-table-4" the same with four
//! chromaticities, the most a learned table holds.
//!
//! `cargo bench --no-default-features --bench vision` (single-threaded:
//! nothing here spawns threads).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeinhand::image::RgbImage;
use eyeinhand::vision::{
    Background, Moments, Preprocessor, SyntheticScene, TableColours, Threshold, binarize,
    histogram, max_diff_image, mean_filter, otsu_threshold,
};
use std::hint::black_box;
use std::path::Path;

/// The fixed threshold of the chain compared with OpenCV; the Python side
/// reads it from the file name of the mask it checks against.
const FIXED: u8 = 40;
const SIZES: [(u32, u32); 2] = [(320, 240), (640, 480)];

fn image(w: u32, h: u32) -> RgbImage {
    SyntheticScene::hand_camera(w, h, 7).render()
}

/// The bench scene under a beige tint: table and parts alike.
fn beige(w: u32, h: u32) -> RgbImage {
    let mut img = image(w, h);
    for p in img.pixels_mut() {
        for (c, f) in p.0.iter_mut().zip([1.25, 1.0, 0.7]) {
            *c = (f64::from(*c) * f).min(255.0) as u8;
        }
    }
    img
}

fn fixed_chain() -> Preprocessor {
    Preprocessor::builder()
        .threshold(Threshold::Fixed(FIXED))
        .largest_component(false)
        .build()
        .expect("valid configuration")
}

fn write_inputs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("out/bench");
    std::fs::create_dir_all(&dir).expect("creating out/bench");
    for (w, h) in SIZES {
        let img = image(w, h);
        img.save(dir.join(format!("hand-{w}x{h}.png")))
            .expect("writing the bench image");
        let mask = fixed_chain().silhouette(&img).expect("valid image");
        mask.to_luma()
            .save(dir.join(format!("mask-{w}x{h}-t{FIXED}.png")))
            .expect("writing the bench mask");
    }
}

/// The photographs in `out/bench` at one size, by name, with their masks
/// written beside them.
fn photos(w: u32, h: u32) -> Vec<(String, RgbImage)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("out/bench");
    let suffix = format!("-{w}x{h}.png");
    let mut found: Vec<(String, RgbImage)> = std::fs::read_dir(&dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|entry| {
            let file = entry.file_name().into_string().ok()?;
            let name = file
                .strip_prefix("photo-")?
                .strip_suffix(&suffix)?
                .to_owned();
            let img = eyeinhand::image::open(entry.path()).ok()?.to_rgb8();
            Some((name, img))
        })
        .collect();
    found.sort_by(|a, b| a.0.cmp(&b.0));
    for (name, img) in &found {
        let mask = fixed_chain().silhouette(img).expect("valid image");
        mask.to_luma()
            .save(dir.join(format!("mask-photo-{name}-{w}x{h}-t{FIXED}.png")))
            .expect("writing the photo's mask");
    }
    found
}

fn chain(c: &mut Criterion) {
    write_inputs();
    let mut group = c.benchmark_group("chain");
    for (w, h) in SIZES {
        let pre = fixed_chain();
        for (name, img) in photos(w, h) {
            let id = BenchmarkId::new(format!("fixed-photo-{name}"), format!("{w}x{h}"));
            group.bench_with_input(id, &img, |b, img| {
                b.iter(|| {
                    let mask = pre.silhouette(black_box(img)).expect("valid image");
                    black_box(pre.features(&mask))
                })
            });
        }
    }
    for (w, h) in SIZES {
        let img = image(w, h);
        let size = format!("{w}x{h}");
        let chains = [
            ("fixed", fixed_chain()),
            (
                "otsu",
                Preprocessor::builder()
                    .largest_component(false)
                    .build()
                    .expect("valid configuration"),
            ),
            ("default", Preprocessor::default()),
        ];
        for (name, pre) in chains {
            group.bench_with_input(BenchmarkId::new(name, &size), &img, |b, img| {
                b.iter(|| {
                    let mask = pre.silhouette(black_box(img)).expect("valid image");
                    black_box(pre.features(&mask))
                })
            });
        }
        let tinted = beige(w, h);
        let learned = Preprocessor::default()
            .learn_table(&tinted)
            .expect("the parts stand out from the beige table");
        let four = TableColours::new(&[
            [1.25, 1.0, 0.7],
            [1.3, 1.0, 0.6],
            [1.0, 1.0, 1.0],
            [0.8, 1.2, 1.0],
        ])
        .expect("valid chromaticities");
        let learned_four = learned
            .with_background(Background::Table(four))
            .expect("valid configuration");
        for (name, pre) in [
            ("learned-table", learned),
            ("learned-table-4", learned_four),
        ] {
            group.bench_with_input(BenchmarkId::new(name, &size), &tinted, |b, img| {
                b.iter(|| {
                    let mask = pre.silhouette(black_box(img)).expect("valid image");
                    black_box(pre.features(&mask))
                })
            });
        }
        let pre = fixed_chain();
        group.bench_with_input(BenchmarkId::new("fixed-stepwise", &size), &img, |b, img| {
            b.iter(|| {
                let stages = pre.stages(black_box(img)).expect("valid image");
                black_box(pre.features(&stages.silhouette))
            })
        });
    }
    group.finish();
}

fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    for (w, h) in SIZES {
        let img = image(w, h);
        let size = format!("{w}x{h}");
        let filtered = mean_filter(&img, 1).expect("valid image");
        let max_diff = max_diff_image(&filtered).expect("valid image");
        let binary = binarize(&max_diff, FIXED).expect("valid image");
        let cleaned = binary.eight_neighbour_cleanup();
        group.bench_function(BenchmarkId::new("mean_filter", &size), |b| {
            b.iter(|| mean_filter(black_box(&img), 1))
        });
        group.bench_function(BenchmarkId::new("max_diff", &size), |b| {
            b.iter(|| max_diff_image(black_box(&filtered)))
        });
        group.bench_function(BenchmarkId::new("otsu", &size), |b| {
            b.iter(|| otsu_threshold(&histogram(black_box(&max_diff)).expect("valid image")))
        });
        group.bench_function(BenchmarkId::new("binarize", &size), |b| {
            b.iter(|| binarize(black_box(&max_diff), FIXED))
        });
        group.bench_function(BenchmarkId::new("cleanup", &size), |b| {
            b.iter(|| black_box(&binary).eight_neighbour_cleanup())
        });
        group.bench_function(BenchmarkId::new("largest_component", &size), |b| {
            b.iter(|| black_box(&cleaned).largest_component())
        });
        group.bench_function(BenchmarkId::new("moments", &size), |b| {
            b.iter(|| Moments::of(black_box(&cleaned)).features())
        });
    }
    group.finish();
}

criterion_group!(benches, chain, steps);
criterion_main!(benches);
