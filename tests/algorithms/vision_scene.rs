//! The front end on seeded hand-camera-like scenes: the silhouette of the
//! part in focus gives back its known centre and axis, under varying light.

use eyeinhand::vision::{PartShape, Preprocessor, SyntheticScene, Threshold};
use std::f64::consts::PI;

fn axis_error(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(PI);
    d.min(PI - d)
}

#[test]
fn slat_pose_is_recovered_over_seeded_scenes() {
    let pre = Preprocessor::default();
    let (mut worst_centre, mut worst_axis) = (0f64, 0f64);
    for seed in 0..24 {
        let mut scene = SyntheticScene::hand_camera(320, 240, seed);
        // Lighting from dim to bright: Otsu's threshold follows it.
        scene.brightness = 0.6 + 0.03 * seed as f64;
        let image = scene.render();
        let mask = pre.silhouette(&image).unwrap();
        let f = pre.features(&mask).expect("the slat is in view");
        let slat = &scene.parts[0];
        worst_centre = worst_centre.max((f.centroid - slat.centre).norm());
        worst_axis = worst_axis.max(axis_error(
            f.orientation.expect("the slat is long"),
            slat.angle,
        ));
        // The cube is not part of the silhouette.
        let cube = &scene.parts[1];
        assert!(
            !mask.get(cube.centre.x.round() as u32, cube.centre.y.round() as u32),
            "seed {seed}"
        );
    }
    assert!(worst_centre < 1.0, "centroid off by {worst_centre} px");
    assert!(
        worst_axis < 1f64.to_radians(),
        "axis off by {}°",
        worst_axis.to_degrees()
    );
}

#[test]
fn table_alone_gives_no_silhouette() {
    for seed in 0..6 {
        let mut scene = SyntheticScene::hand_camera(320, 240, seed);
        scene.parts.clear();
        let image = scene.render();
        for pre in [
            Preprocessor::default(),
            Preprocessor::builder()
                .threshold(Threshold::Fixed(30))
                .build()
                .unwrap(),
        ] {
            let mask = pre.silhouette(&image).unwrap();
            assert_eq!(mask.count(), 0, "seed {seed}");
            assert_eq!(pre.features(&mask), None);
        }
    }
}

#[test]
fn without_largest_component_both_parts_remain() {
    let scene = SyntheticScene::hand_camera(320, 240, 5);
    let image = scene.render();
    let pre = Preprocessor::builder()
        .largest_component(false)
        .build()
        .unwrap();
    let mask = pre.silhouette(&image).unwrap();
    // The slat's centre is a hole: look between two holes instead.
    let slat = &scene.parts[0];
    let PartShape::Slat { length, width, .. } = slat.shape else {
        panic!("parts[0] is the slat")
    };
    let along = 0.25 * (length - width);
    let (s, c) = slat.angle.sin_cos();
    let on_slat = (slat.centre.x + along * c, slat.centre.y + along * s);
    assert!(slat.contains(on_slat.0, on_slat.1));
    assert!(mask.get(on_slat.0.round() as u32, on_slat.1.round() as u32));
    let cube = &scene.parts[1];
    assert!(mask.get(cube.centre.x.round() as u32, cube.centre.y.round() as u32));
    let focused = Preprocessor::default().silhouette(&image).unwrap();
    assert!(focused.count() < mask.count());
}
