//! Bad input to the front end: typed errors or `None`, never a panic or NaN.

use eyeinhand::image::{GrayImage, Rgb, RgbImage};
use eyeinhand::vision::{
    MAX_MEAN_RADIUS, Mask, Moments, Preprocessor, PreprocessorConfig, Threshold, VisionError,
    binarize, histogram, max_diff_image, mean_filter,
};

fn every_config() -> Vec<Preprocessor> {
    let mut out = Vec::new();
    for threshold in [
        Threshold::Fixed(0),
        Threshold::Fixed(255),
        Threshold::Otsu { min: 0 },
    ] {
        for cleanup in [false, true] {
            for largest_component in [false, true] {
                out.push(
                    Preprocessor::new(PreprocessorConfig {
                        threshold,
                        cleanup,
                        largest_component,
                        ..PreprocessorConfig::default()
                    })
                    .unwrap(),
                );
            }
        }
    }
    out
}

#[test]
fn zero_sized_images_are_typed_errors() {
    for (w, h) in [(0, 0), (0, 7), (7, 0)] {
        let rgb = RgbImage::new(w, h);
        let grey = GrayImage::new(w, h);
        let empty = VisionError::EmptyImage {
            width: w,
            height: h,
        };
        assert_eq!(mean_filter(&rgb, 1), Err(empty.clone()));
        assert_eq!(max_diff_image(&rgb), Err(empty.clone()));
        assert_eq!(histogram(&grey), Err(empty.clone()));
        assert_eq!(binarize(&grey, 10), Err(empty.clone()));
        assert_eq!(Mask::new(w, h), Err(empty.clone()));
        for pre in every_config() {
            assert_eq!(pre.silhouette(&rgb), Err(empty.clone()));
            assert_eq!(pre.stages(&rgb), Err(empty.clone()));
        }
    }
}

#[test]
fn buffers_of_the_wrong_length_are_typed_errors() {
    // `from_raw` accepts a longer container than the size needs.
    let rgb = RgbImage::from_raw(4, 3, vec![50; 4 * 3 * 3 + 2]).unwrap();
    let grey = GrayImage::from_raw(4, 3, vec![50; 13]).unwrap();
    let wrong = |expected, actual| VisionError::BufferSize {
        width: 4,
        height: 3,
        expected,
        actual,
    };
    assert_eq!(mean_filter(&rgb, 1), Err(wrong(36, 38)));
    assert_eq!(max_diff_image(&rgb), Err(wrong(36, 38)));
    assert_eq!(histogram(&grey), Err(wrong(12, 13)));
    assert_eq!(binarize(&grey, 3), Err(wrong(12, 13)));
    assert_eq!(Mask::from_vec(4, 3, vec![1; 11]), Err(wrong(12, 11)));
    for pre in every_config() {
        assert_eq!(pre.silhouette(&rgb), Err(wrong(36, 38)));
    }
}

#[test]
fn all_background_images_give_empty_masks_and_no_features() {
    for (w, h) in [(1, 1), (2, 3), (64, 48)] {
        let grey = RgbImage::from_pixel(w, h, Rgb([90, 90, 90]));
        for pre in every_config() {
            let mask = pre.silhouette(&grey).unwrap();
            // Fixed(0) keeps colourful pixels only; grey has none.
            assert_eq!(mask.count(), 0, "{:?}", pre.config());
            assert_eq!(pre.features(&mask), None);
            let m = Moments::of(&mask);
            assert_eq!(
                (m.centroid(), m.orientation(0.0), m.elongation()),
                (None, None, None)
            );
        }
    }
}

#[test]
fn one_pixel_images_never_give_nan() {
    for colour in [[255, 0, 0], [0, 0, 0], [255, 255, 255]] {
        let image = RgbImage::from_pixel(1, 1, Rgb(colour));
        for pre in every_config() {
            let mask = pre.silhouette(&image).unwrap();
            if let Some(f) = pre.features(&mask) {
                assert!(f.area.is_finite() && f.centroid.x.is_finite() && f.elongation.is_finite());
            }
        }
    }
}

#[test]
fn invalid_configurations_are_typed_errors() {
    let bad_radius = Preprocessor::builder().radius(MAX_MEAN_RADIUS + 1).build();
    assert!(matches!(
        bad_radius,
        Err(VisionError::InvalidParameter { name: "radius", .. })
    ));
    for tolerance in [f64::NAN, -0.5, 1.0, f64::INFINITY] {
        let bad = Preprocessor::builder().round_tolerance(tolerance).build();
        assert!(matches!(
            bad,
            Err(VisionError::InvalidParameter {
                name: "round_tolerance",
                ..
            })
        ));
    }
    assert!(
        Preprocessor::builder()
            .radius(MAX_MEAN_RADIUS)
            .build()
            .is_ok()
    );
}

#[test]
fn largest_radius_on_a_tiny_image_works() {
    let image = RgbImage::from_fn(3, 2, |x, _| Rgb([200, 10 * x as u8, 10]));
    let pre = Preprocessor::builder()
        .radius(MAX_MEAN_RADIUS)
        .threshold(Threshold::Fixed(100))
        .cleanup(false)
        .build()
        .unwrap();
    let mask = pre.silhouette(&image).unwrap();
    assert_eq!(mask, pre.stages(&image).unwrap().silhouette);
    assert_eq!(mask.count(), 6);
}
