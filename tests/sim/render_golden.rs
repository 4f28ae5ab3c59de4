//! Golden images of the cell from the hand camera and the overview camera,
//! and determinism of the renderer.
//!
//! Tolerance (per pixel, 8-bit sRGB, largest channel difference): at most
//! 0.5 % of the pixels may differ by more than 24 levels, and the mean
//! difference must stay below 1.5 levels. That absorbs the rasterisers'
//! differing sample positions and float rounding on the granular texture's
//! cell edges and shadow edges (llvmpipe through GL against lavapipe
//! through Vulkan), yet a moved part, a changed colour or a lost highlight
//! or shadow fails it.
//!
//! Regenerate the goldens after an intended change of the look with
//! `EYEINHAND_BLESS=1 cargo test --release --test sim render_golden`.

use crate::render_scene;

use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use eyeinhand::sim::render::{
    Intrinsics, RenderConfig, Renderer, SensorNoise, hand_camera, overview_camera,
};
use render_scene::{cell, tool_pose_over};
use std::path::PathBuf;

/// The camera mount of the test rig: 4 cm off the tool axis, tilted to
/// look at the tool axis 20 cm ahead, as the hand camera of Fig. 2.
fn mount() -> Isometry3<f64> {
    let tilt = (0.04f64).atan2(0.2);
    Isometry3::from_parts(
        Vector3::new(0.0, -0.04, 0.0).into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -tilt),
    )
}

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{name}.png"))
}

struct Difference {
    mean: f64,
    large_fraction: f64,
}

fn difference(a: &RgbImage, b: &RgbImage) -> Difference {
    assert_eq!(a.dimensions(), b.dimensions());
    let per_pixel: Vec<u8> = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap())
        .collect();
    let n = per_pixel.len() as f64;
    Difference {
        mean: per_pixel.iter().map(|&d| f64::from(d)).sum::<f64>() / n,
        large_fraction: per_pixel.iter().filter(|&&d| d > 24).count() as f64 / n,
    }
}

fn check_golden(name: &str, image: &RgbImage) {
    let path = golden_path(name);
    if std::env::var_os("EYEINHAND_BLESS").is_some_and(|v| v == "1") {
        image.save(&path).unwrap();
        return;
    }
    let golden = eyeinhand::image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; bless with EYEINHAND_BLESS=1", path.display()))
        .to_rgb8();
    let d = difference(image, &golden);
    if d.mean >= 1.5 || d.large_fraction >= 0.005 {
        let failed = std::env::temp_dir().join(format!("{name}.actual.png"));
        image.save(&failed).unwrap();
        panic!(
            "{name}: mean difference {:.3}, {:.3} % of pixels off by > 24; actual image at {}",
            d.mean,
            100.0 * d.large_fraction,
            failed.display()
        );
    }
    println!(
        "{name}: mean {:.3}, large {:.4} %",
        d.mean,
        100.0 * d.large_fraction
    );
}

fn hand_view() -> eyeinhand::sim::PinholeCamera {
    hand_camera(
        &tool_pose_over(0.0, 0.04, 0.2, 0.2),
        &mount(),
        &Intrinsics::default(),
    )
}

#[test]
fn hand_camera_view_matches_its_golden_image() {
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    println!("adapter: {}", renderer.adapter());
    let image = renderer.render(&cell(7, hand_view())).unwrap();
    check_golden("cell_hand", &image);
}

#[test]
fn overview_matches_its_golden_image() {
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let camera = overview_camera(&Point3::new(0.01, 0.0, 0.0), 0.45, &Intrinsics::default());
    let image = renderer.render(&cell(7, camera)).unwrap();
    check_golden("cell_overview", &image);
}

#[test]
fn golden_tolerance_catches_a_moved_part() {
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let scene = cell(7, hand_view());
    let mut moved = scene.clone();
    // The yellow cube under the camera, 5 mm along x.
    moved.instances[1].pose.translation.vector.x += 0.005;
    let a = renderer.render(&scene).unwrap();
    let b = renderer.render(&moved).unwrap();
    let d = difference(&a, &b);
    assert!(
        d.mean >= 1.5 || d.large_fraction >= 0.005,
        "{} {}",
        d.mean,
        d.large_fraction
    );
}

#[test]
fn same_scene_and_seed_render_the_same_image() {
    let scene = cell(11, hand_view());
    let mut first = Renderer::new(RenderConfig::default()).unwrap();
    let a = first.render(&scene).unwrap();
    let b = first.render(&scene).unwrap();
    let c = Renderer::new(RenderConfig::default())
        .unwrap()
        .render(&scene)
        .unwrap();
    assert!(a == b && b == c, "renders differ on {}", first.adapter());
    // Another table seed is another texture.
    let other = first.render(&cell(12, hand_view())).unwrap();
    assert!(difference(&a, &other).mean > 1.0);
}

#[test]
fn meshes_are_uploaded_once_and_reused() {
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let mut scene = cell(7, hand_view());
    renderer.render(&scene).unwrap();
    assert_eq!(renderer.uploaded_meshes(), 5);
    // Later snapshots need not carry meshes already uploaded.
    scene.meshes.clear();
    for k in 0..3 {
        scene.instances[1].pose.translation.vector.y += 0.001 * k as f64;
        renderer.render(&scene).unwrap();
    }
    assert_eq!(renderer.uploaded_meshes(), 5);
    assert_eq!(renderer.frames_drawn(), 4);
}

#[test]
fn a_renderer_handed_to_another_scene_draws_that_scene_meshes() {
    // Regression: meshes were cached by id alone, so a renderer reused for
    // a testbed with another part under the same id drew the old part.
    use eyeinhand::sim::parts::{PartColour, PartSpec};
    use eyeinhand::sim::{Cell, Scenario, Testbed};
    let view = |part: PartSpec, renderer: Renderer| {
        let scenario = Scenario::builder()
            .parts(vec![part])
            .seed(3)
            .build()
            .unwrap();
        let mut cell = Cell::new(Testbed::new(scenario).unwrap(), renderer);
        let image = eyeinhand::servo::HandCamera::grab(&mut cell).unwrap();
        (image, cell.into_parts().1)
    };
    let (_, renderer) = view(
        PartSpec::cube(PartColour::Red),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    let (reused, _) = view(PartSpec::slat(5, PartColour::Red), renderer);
    let (fresh, _) = view(
        PartSpec::slat(5, PartColour::Red),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    assert!(reused == fresh, "a reused renderer drew a stale mesh");
}

#[test]
fn sensor_noise_is_fixed_by_seed_and_frame() {
    let config = RenderConfig::builder()
        .noise(Some(SensorNoise {
            sigma: 0.02,
            seed: 5,
        }))
        .build()
        .unwrap();
    let scene = cell(7, hand_view());
    let frames = |config: &RenderConfig| {
        let mut r = Renderer::new(config.clone()).unwrap();
        [r.render(&scene).unwrap(), r.render(&scene).unwrap()]
    };
    let [a0, a1] = frames(&config);
    let [b0, b1] = frames(&config);
    assert!(a0 == b0 && a1 == b1);
    assert_ne!(a0, a1);
}
