//! Frames per second of the hand-camera view of the cell (table and ten
//! parts, shadows and 4× multisampling on, readback included), at 320×240
//! and 640×480, on whatever adapter the renderer picks.
//!
//! `cargo bench --bench render`; force an adapter with `WGPU_BACKEND=gl`
//! or `WGPU_BACKEND=vulkan`. Criterion's throughput line reads in frames
//! per second ("elem/s"). The `empty` cases draw nothing: their time is
//! the floor of clearing, resolving and reading back the image.

#[path = "../tests/render_scene/mod.rs"]
mod render_scene;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use eyeinhand::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use eyeinhand::sim::Surface;
use eyeinhand::sim::render::{Intrinsics, RenderConfig, Renderer, hand_camera};
use render_scene::{cell, tool_pose_over};
use std::hint::black_box;

fn frames(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    group.throughput(Throughput::Elements(1));
    for (label, config) in [
        ("default", RenderConfig::default()),
        (
            "no_shadows_1x",
            RenderConfig::builder()
                .samples(1)
                .shadows(None)
                .build()
                .unwrap(),
        ),
    ] {
        let mut renderer = Renderer::new(config).expect("an adapter");
        eprintln!("adapter: {}", renderer.adapter());
        let mount = Isometry3::from_parts(
            Vector3::new(0.0, -0.04, 0.0).into(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -0.2),
        );
        for (w, h) in [(320, 240), (640, 480)] {
            let intrinsics = Intrinsics::from_fov(w, h, 60f64.to_radians());
            let scene = cell(
                7,
                hand_camera(&tool_pose_over(0.0, 0.04, 0.2, 0.2), &mount, &intrinsics),
            );
            renderer.render(&scene).unwrap();
            group.bench_function(format!("{label}/{w}x{h}"), |b| {
                b.iter(|| black_box(renderer.render(black_box(&scene)).unwrap()))
            });
            // Without the granular texture, to show its share.
            let mut smooth = scene.clone();
            smooth.instances[0].material.surface = Surface::Smooth;
            group.bench_function(format!("{label}/smooth_table/{w}x{h}"), |b| {
                b.iter(|| black_box(renderer.render(black_box(&smooth)).unwrap()))
            });
            // The floor: clear and readback of an empty scene.
            let mut empty = scene.clone();
            empty.instances.clear();
            group.bench_function(format!("{label}/empty/{w}x{h}"), |b| {
                b.iter(|| black_box(renderer.render(black_box(&empty)).unwrap()))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
