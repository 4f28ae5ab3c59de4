//! One closed-loop cycle of the supervised servo on the simulated cell,
//! split into its parts: grab (render and read back), front end
//! (silhouette), state encoding (moments, crop, eigenspace projection and
//! decoding, with the default outline, `Outline::Subpixel`;
//! `state_encoding_thresholded` with `Outline::Thresholded`) and
//! controller (the bounded correction), for a cube (the
//! eigenspace coding) and a slat (the moment axis), at 320×240 and 640×480.
//!
//! `cargo bench --bench cycle`. The `full` case is what a servo waits for
//! per image: move the tool, grab, code, correct.

use criterion::{Criterion, criterion_group, criterion_main};
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::servo::{EncoderConfig, Outline, StateEncoder, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::render::Intrinsics;
use eyeinhand::sim::{DEFAULT_APPROACH, parts::catalogue};
use std::hint::black_box;

fn cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("cycle");
    for (part, label) in [(0usize, "cube"), (6, "slat")] {
        for (w, h) in [(320u32, 240u32), (640, 480)] {
            let scenario = Scenario::builder()
                .parts(vec![catalogue()[part].clone()])
                .camera(Intrinsics::from_fov(w, h, 70f64.to_radians()))
                .seed(100)
                .build()
                .expect("scenario");
            let mut cell = Cell::new(
                Testbed::new(scenario).expect("testbed"),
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
            // The thresholded outline's encoder, taught at the same goal.
            let thresholded = StateEncoder::teach(
                &mut cell,
                Preprocessor::default(),
                &EncoderConfig {
                    outline: Outline::Thresholded,
                    ..EncoderConfig::default()
                },
            )
            .expect("taught");
            let offset = Isometry3::new(Vector3::new(0.002, -0.001, 0.004), Vector3::z() * 0.05);
            Truth::place_tool(cell.testbed_mut(), &(goal * offset)).expect("start");
            let image = cell.grab().expect("image");
            let front_end = servo.encoder().front_end().clone();
            let mask = front_end.silhouette(&image).expect("mask");
            let state = servo.encoder().encode_view(&image, &mask).expect("state");
            let id = format!("{label}_{w}x{h}");
            group.bench_function(format!("{id}/grab"), |b| {
                b.iter(|| black_box(cell.grab().expect("image")))
            });
            group.bench_function(format!("{id}/front_end"), |b| {
                b.iter(|| black_box(front_end.silhouette(&image).expect("mask")))
            });
            group.bench_function(format!("{id}/state_encoding"), |b| {
                b.iter(|| black_box(servo.encoder().encode_view(&image, &mask).expect("state")))
            });
            group.bench_function(format!("{id}/state_encoding_thresholded"), |b| {
                b.iter(|| black_box(thresholded.encode_view(&image, &mask).expect("state")))
            });
            group.bench_function(format!("{id}/controller"), |b| {
                b.iter(|| black_box(servo.correction(&state).expect("correction")))
            });
            let step = Dof::Tx.motion(1e-4);
            let back = Dof::Tx.motion(-1e-4);
            let mut forward = true;
            group.bench_function(format!("{id}/full"), |b| {
                b.iter(|| {
                    cell.move_tool(if forward { &step } else { &back })
                        .expect("move");
                    forward = !forward;
                    let image = cell.grab().expect("image");
                    let state = servo.encoder().encode(&image).expect("state");
                    black_box(servo.correction(&state).expect("correction"))
                })
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = cycle
}
criterion_main!(benches);
