//! The encoder's tests: teaching, coding and saving on synthetic
//! silhouettes.

use super::*;
use std::f64::consts::FRAC_PI_2;

fn blob(w: u32, h: u32, f: impl Fn(f64, f64) -> bool) -> Mask {
    Mask::from_fn(w, h, |x, y| f(x as f64, y as f64)).unwrap()
}

/// A notched square (no long axis, no symmetry) turned by `a` about
/// (50, 40), shifted by `dx`.
fn notched(a: f64, dx: f64) -> Mask {
    blob(100, 80, |x, y| {
        let (u, v) = (x - 50.0 - dx, y - 40.0);
        let p = a.cos() * u + a.sin() * v;
        let q = -a.sin() * u + a.cos() * v;
        p.abs() < 14.0 && q.abs() < 14.0 && !(p > 4.0 && q > 4.0)
    })
}

#[test]
fn a_notched_square_gets_an_eigen_coding_that_reads_its_turn() {
    let config = EncoderConfig::default();
    let sweep: Vec<(Mask, f64)> = (0..36)
        .map(|i| {
            let a = -PI + TAU * i as f64 / 36.0;
            // Turning the tool by a turns the view by −a.
            (notched(-a, 0.0), a)
        })
        .collect();
    let enc =
        StateEncoder::from_goal_views(Preprocessor::default(), &notched(0.0, 0.0), &sweep, &config)
            .unwrap();
    assert!(matches!(
        enc.source(),
        OrientationSource::Eigen { symmetry: 1, .. }
    ));
    for a in [-0.2, -0.05, 0.0, 0.07, 0.21] {
        let s = enc.encode_mask(&notched(-a, 2.0)).unwrap();
        assert!((s.orientation - a).abs() < 0.02, "{a}: {}", s.orientation);
    }
    let json = serde_json::to_string(&enc).unwrap();
    let back: StateEncoder = serde_json::from_str(&json).unwrap();
    assert_eq!(back, enc);
}

#[test]
fn a_goal_view_at_the_border_is_refused() {
    let edge = blob(60, 40, |x, y| x < 30.0 && (y - 20.0).abs() < 3.0);
    let err = StateEncoder::from_goal_views(
        Preprocessor::default(),
        &edge,
        &[],
        &EncoderConfig::default(),
    )
    .unwrap_err();
    assert!(matches!(err, ServoError::GoalAtBorder), "{err}");
}

/// Regression: the border check looked at the outermost pixel ring,
/// which the front end's cleanup always empties, so a part cut by the
/// border was coded as if whole.
#[test]
fn a_part_cut_by_the_border_is_at_the_border_for_either_outline() {
    use image::{Rgb, RgbImage};
    // A red bar, 40 × 8 px, centred at (cx, 30) on a grey table.
    let bar = |cx: f64| {
        RgbImage::from_fn(80, 60, |x, y| {
            let on = (x as f64 + 0.5 - cx).abs() < 20.0 && (y as f64 - 29.5).abs() < 4.0;
            Rgb(if on { [200, 40, 40] } else { [120, 120, 120] })
        })
    };
    let front_end = Preprocessor::default();
    // Cut by the left edge by 8 px; whole, 2 px from it; centred.
    let (cut, whole, centred) = (bar(12.0), bar(22.0), bar(40.0));
    let cut_mask = front_end.silhouette(&cut).unwrap();
    assert!(!cut_mask.touches_border(0), "the cleanup empties the edge");
    for outline in [Outline::Thresholded, Outline::Subpixel] {
        let config = EncoderConfig {
            outline,
            ..EncoderConfig::default()
        };
        let teach = |image: &RgbImage| {
            let mask = front_end.silhouette(image).unwrap();
            StateEncoder::from_views(front_end.clone(), (&mask, Some(image)), &[], &config)
        };
        assert!(
            matches!(teach(&cut), Err(ServoError::GoalAtBorder)),
            "{outline:?}"
        );
        let encoder = teach(&centred).unwrap();
        assert!(encoder.encode(&cut).unwrap().touches_border, "{outline:?}");
        assert!(
            !encoder.encode(&whole).unwrap().touches_border,
            "{outline:?}"
        );
        assert!(
            !encoder.encode(&centred).unwrap().touches_border,
            "{outline:?}"
        );
    }
}

#[test]
fn axis_difference_reduces_into_a_half_open_range() {
    assert!((axis_difference(PI - 0.1) + 0.1).abs() < 1e-12);
    assert_eq!(axis_difference(FRAC_PI_2), -FRAC_PI_2);
}

#[test]
fn corrupt_saved_encoders_are_refused() {
    let enc = StateEncoder::from_goal_views(
        Preprocessor::default(),
        &blob(80, 60, |x, y| {
            (x - 40.0).abs() < 20.0 && (y - 30.0).abs() < 4.0
        }),
        &[],
        &EncoderConfig::default(),
    )
    .unwrap();
    let json = serde_json::to_string(&enc).unwrap();
    let bad = json.replace("\"touches_border\":false", "\"touches_border\":true");
    assert!(serde_json::from_str::<StateEncoder>(&bad).is_err());
    // Saved before the outline was a choice: the thresholded one.
    let old = json.replace(",\"outline\":\"Thresholded\"", "");
    assert_ne!(old, json);
    let loaded: StateEncoder = serde_json::from_str(&old).unwrap();
    assert_eq!(loaded.outline(), Outline::Thresholded);
}

#[test]
fn the_sub_pixel_outline_reads_the_image_and_says_so_without_it() {
    use image::{Rgb, RgbImage};
    // A red bar on a grey table: 39 px long, and 7.5 px wide, its long
    // edges antialiased a quarter pixel into their outer rows.
    let image = RgbImage::from_fn(80, 60, |x, y| {
        let across = (4.25 - (y as f64 - 30.0).abs()).clamp(0.0, 1.0);
        let a = if (x as f64 - 40.0).abs() < 20.0 {
            across
        } else {
            0.0
        };
        let mix = |p: f64| (a * p + (1.0 - a) * 120.0) as u8;
        Rgb([mix(200.0), mix(40.0), mix(40.0)])
    });
    let front_end = Preprocessor::default();
    let mask = front_end.silhouette(&image).unwrap();
    let encoder = StateEncoder::from_views(
        front_end,
        (&mask, Some(&image)),
        &[],
        &EncoderConfig {
            outline: Outline::Subpixel,
            ..EncoderConfig::default()
        },
    )
    .unwrap();
    assert_eq!(encoder.outline(), Outline::Subpixel);
    // 39 × 7.5 px inside the outline, where the cleaned-up silhouette
    // counts fewer.
    let goal = encoder.goal().area;
    assert!((goal - 292.5).abs() < 3.0, "{goal}");
    assert!(mask.count() as f64 <= goal - 20.0);
    let state = encoder.encode(&image).unwrap();
    assert_eq!(state.area, goal);
    assert_eq!(encoder.encode_view(&image, &mask).unwrap(), state);
    assert!(matches!(
        encoder.encode_mask(&mask),
        Err(ServoError::ImageNeeded)
    ));
}

proptest::proptest! {
    #![proptest_config(crate::proptest_cases::cases(1024))]

    /// The crop's floor is the library's, apart from the sign of a zero.
    #[test]
    fn the_crop_s_floor_is_floor(v in proptest::num::f64::ANY) {
        let (fast, naive) = (floor(v), v.floor());
        proptest::prop_assert!(fast == naive || fast.is_nan() && naive.is_nan(), "{v}: {fast} {naive}");
    }
}

#[test]
fn the_crop_s_floor_at_integers_halves_and_beyond_the_fraction_bits() {
    for v in [
        0.0,
        -0.0,
        0.5,
        -0.5,
        1.0,
        -1.0,
        -1.5,
        2.0f64.powi(52),
        -(2.0f64.powi(52)) - 0.5,
        4_503_599_627_370_495.5,
        -4_503_599_627_370_495.5,
        1e300,
        -1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
    ] {
        assert_eq!(floor(v), v.floor(), "{v}");
    }
    assert!(floor(f64::NAN).is_nan());
}
