//! Frames per second of the hand-camera view of the cell (table and ten
//! parts, readback included), at 320×240 and 640×480, on whatever adapter
//! the renderer picks: the default look (4 samples per pixel, soft shadows
//! from a fitted map), hard shadows (one lookup), no shadows, 1 sample
//! per pixel with soft shadows (the former default), soiling (stains on the parts, dust on the
//! table), and the default look on a table with a tiled image instead of
//! the grey (`table_texture`; a table colour costs nothing, being only the
//! grey's albedo changed).
//!
//! `cargo bench --bench render`; force an adapter with `WGPU_BACKEND=gl`
//! or `WGPU_BACKEND=vulkan`. Criterion's throughput line reads in frames
//! per second ("elem/s"). The `empty` cases draw nothing: their time is
//! the floor of clearing and reading back the image.

#[path = "../tests/render_scene/mod.rs"]
mod render_scene;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use eyeinhand::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use eyeinhand::sim::render::{Intrinsics, RenderConfig, Renderer, Shadows, Soiling, hand_camera};
use eyeinhand::sim::{SceneSnapshot, Surface, TextureId, woven_texture};
use render_scene::{cell, tool_pose_over};
use std::hint::black_box;

fn mount() -> Isometry3<f64> {
    Isometry3::from_parts(
        Vector3::new(0.0, -0.04, 0.0).into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -0.2),
    )
}

fn frames(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    group.throughput(Throughput::Elements(1));
    let configs = [
        ("default", RenderConfig::default()),
        (
            "hard_shadows",
            RenderConfig::builder()
                .shadows(Some(Shadows::hard()))
                .build()
                .unwrap(),
        ),
        (
            "no_shadows",
            RenderConfig::builder().shadows(None).build().unwrap(),
        ),
        (
            "samples_1",
            RenderConfig::builder().samples(1).build().unwrap(),
        ),
        (
            "soiling",
            RenderConfig::builder()
                .soiling(Some(Soiling::default()))
                .build()
                .unwrap(),
        ),
    ];
    for (label, config) in configs {
        let mut renderer = Renderer::new(config).expect("an adapter");
        eprintln!("adapter: {}", renderer.adapter());
        let mount = mount();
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
            // The floor: clear and readback of an empty scene.
            let mut empty = scene.clone();
            empty.instances.clear();
            group.bench_function(format!("{label}/empty/{w}x{h}"), |b| {
                b.iter(|| black_box(renderer.render(black_box(&empty)).unwrap()))
            });
        }
    }
    let mut renderer = Renderer::new(RenderConfig::default()).expect("an adapter");
    for (w, h) in [(320, 240), (640, 480)] {
        let intrinsics = Intrinsics::from_fov(w, h, 60f64.to_radians());
        let scene = textured(cell(
            7,
            hand_camera(&tool_pose_over(0.0, 0.04, 0.2, 0.2), &mount(), &intrinsics),
        ));
        renderer.render(&scene).unwrap();
        group.bench_function(format!("table_texture/{w}x{h}"), |b| {
            b.iter(|| black_box(renderer.render(black_box(&scene)).unwrap()))
        });
    }
    group.finish();
}

/// The cell's table with the woven mat tiled every 5 cm under its grain.
fn textured(mut scene: SceneSnapshot) -> SceneSnapshot {
    let table = &mut scene.instances[0].material;
    if let Surface::Granular {
        seed,
        grain,
        contrast,
    } = table.surface
    {
        table.colour = [1.0; 3];
        table.surface = Surface::Image {
            texture: TextureId(0),
            tile: 0.05,
            rotation: 0.3,
            seed,
            grain,
            contrast,
        };
    }
    scene
        .textures
        .insert(TextureId(0), std::sync::Arc::new(woven_texture()));
    scene
}

criterion_group!(benches, frames);
criterion_main!(benches);
