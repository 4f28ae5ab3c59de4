use super::*;

#[test]
fn the_design_fills_the_six_dimensional_box_and_is_seeded() {
    let d = design(100, 3);
    assert_eq!(d, design(100, 3));
    assert_ne!(d, design(100, 4));
    for k in 0..6 {
        let neg = d.iter().filter(|p| p[k] < 0.0).count();
        assert!((38..=62).contains(&neg), "axis {k}: {neg}");
        assert!(d.iter().all(|p| p[k].abs() <= 1.0));
    }
}

#[test]
fn the_tilt_is_undone_first_by_the_motion_back() {
    let p = [0.004, -0.003, 0.01, 0.2, 0.1, -0.12];
    let back = perturbation(&p).inverse();
    // Undoing the tilt first leaves the tool axis parallel to the goal's.
    let after = perturbation(&p) * tilt([-p[4], -p[5]]).to_isometry();
    let axis = after.rotation * Vector3::z();
    assert!((axis - Vector3::z()).norm() < 1e-12, "{axis:?}");
    assert!((perturbation(&p) * back).translation.vector.norm() < 1e-15);
}

#[test]
fn features_of_an_empty_or_mismatched_view_are_none() {
    let image = RgbImage::from_pixel(40, 30, image::Rgb([120, 120, 120]));
    let empty = Mask::new(40, 30).unwrap();
    assert!(PerspectiveFeatures::of(&image, &empty).is_none());
    let small = Mask::from_fn(20, 30, |x, y| x > 5 && y > 5 && x < 10 && y < 10).unwrap();
    assert!(PerspectiveFeatures::of(&image, &small).is_none());
}

#[test]
fn the_texture_gradient_reads_a_finer_grain_as_more_gradient() {
    // Stripes of period 8 on the left half, 4 on the right.
    let image = RgbImage::from_fn(80, 60, |x, _| {
        let period = if x < 40 { 8 } else { 4 };
        let v = if (x / (period / 2)) % 2 == 0 {
            100
        } else {
            160
        };
        image::Rgb([v, v, v])
    });
    let blob = Mask::from_fn(80, 60, |x, y| {
        (38..42).contains(&x) && (28..32).contains(&y)
    })
    .unwrap();
    let f = PerspectiveFeatures::of(&image, &blob).unwrap();
    let grid = &f.values[10..];
    assert!(grid[3] > grid[0], "{grid:?}");
    assert!(grid.iter().sum::<f64>().abs() < 1e-9);
}

#[test]
fn bad_configs_are_refused() {
    assert!(CascadeConfig::default().validate().is_ok());
    let nan = CascadeConfig {
        teach_tilt: f64::NAN,
        ..CascadeConfig::default()
    };
    assert!(nan.validate().is_err());
    let few = CascadeConfig {
        teach_samples: 3,
        ..CascadeConfig::default()
    };
    assert!(few.validate().is_err());
    let limits = CascadeLimits {
        max_images: 1,
        ..CascadeLimits::default()
    };
    assert!(limits.validate().is_err());
}
