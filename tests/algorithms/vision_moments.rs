//! Moments against a naive reference (1e-9 relative) and against the
//! analytic area, centroid and axis of rasterised shapes.

use eyeinhand::vision::{DEFAULT_ROUND_TOLERANCE, Mask, Moments};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::f64::consts::{FRAC_PI_2, PI};

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x6d6f6d),
        failure_persistence: None,
        ..Config::default()
    }
}

/// ∫ over [i − ½, i + ½] of xᵖ dx.
fn square_integral(i: f64, p: i32) -> f64 {
    ((i + 0.5).powi(p + 1) - (i - 0.5).powi(p + 1)) / f64::from(p + 1)
}

/// One raw moment: (p, q), its value, and its scale Σ (|x| + 1)ᵖ (|y| + 1)ᑫ
/// for relative errors.
type RawMoment = ((u32, u32), f64, f64);

/// Raw moments and central second moments (a, b, c), pixel by pixel.
fn naive(mask: &Mask) -> (Vec<RawMoment>, (f64, f64, f64)) {
    let mut raw = Vec::new();
    let pixels: Vec<(f64, f64)> = (0..mask.height())
        .flat_map(|y| (0..mask.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| mask.get(x, y))
        .map(|(x, y)| (f64::from(x), f64::from(y)))
        .collect();
    for p in 0..=3u32 {
        for q in 0..=3 - p {
            let value = pixels
                .iter()
                .map(|&(x, y)| square_integral(x, p as i32) * square_integral(y, q as i32))
                .sum();
            let scale = pixels
                .iter()
                .map(|&(x, y)| (x + 1.0).powi(p as i32) * (y + 1.0).powi(q as i32))
                .sum();
            raw.push(((p, q), value, scale));
        }
    }
    let n = pixels.len() as f64;
    let (mx, my) = pixels
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for &(x, y) in &pixels {
        a += (x - mx).powi(2) + 1.0 / 12.0;
        b += 2.0 * (x - mx) * (y - my);
        c += (y - my).powi(2) + 1.0 / 12.0;
    }
    (raw, (a, b, c))
}

/// The pixels whose centres lie inside `inside(u, v)`, where (u, v) are
/// coordinates along and across an axis at `angle` through (cx, cy).
fn rasterise(
    w: u32,
    h: u32,
    cx: f64,
    cy: f64,
    angle: f64,
    inside: impl Fn(f64, f64) -> bool,
) -> Mask {
    let (s, c) = angle.sin_cos();
    Mask::from_fn(w, h, |x, y| {
        let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
        inside(c * dx + s * dy, -s * dx + c * dy)
    })
    .unwrap()
}

/// The difference of two axis angles, modulo π, in [0, π/2].
fn axis_error(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(PI);
    d.min(PI - d)
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn moments_equal_naive_sums(w in 1u32..60, h in 1u32..60, seed in any::<u64>(), density in 0.0f64..1.0) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mask = Mask::from_fn(w, h, |_, _| rng.random_bool(density)).unwrap();
        let m = Moments::of(&mask);
        let (raw, (a, b, c)) = naive(&mask);
        for ((p, q), value, scale) in raw {
            let got = m.raw(p, q).unwrap();
            prop_assert!((got - value).abs() <= 1e-9 * scale.max(1.0), "M{p}{q}: {got} vs {value}");
        }
        if mask.count() > 0 {
            let (ga, gb, gc) = m.central_second().unwrap();
            let scale = a + c;
            prop_assert!((ga - a).abs() <= 1e-9 * scale);
            prop_assert!((gb - b).abs() <= 1e-9 * scale);
            prop_assert!((gc - c).abs() <= 1e-9 * scale);
        }
        prop_assert_eq!(m.raw(2, 2), None);
    }

    #[test]
    fn axis_aligned_rectangles_are_exact(x0 in 0u32..30, y0 in 0u32..30, rw in 1u32..40, rh in 1u32..40) {
        let mask = Mask::from_fn(80, 80, |x, y| (x0..x0 + rw).contains(&x) && (y0..y0 + rh).contains(&y)).unwrap();
        let f = Moments::of(&mask).features().unwrap();
        prop_assert_eq!(f.area, f64::from(rw * rh));
        prop_assert_eq!(f.centroid.x, f64::from(x0) + f64::from(rw - 1) / 2.0);
        prop_assert_eq!(f.centroid.y, f64::from(y0) + f64::from(rh - 1) / 2.0);
        let (long, short) = (rw.max(rh), rw.min(rh));
        prop_assert!((f.elongation - f64::from(long) / f64::from(short)).abs() < 1e-12 * f.elongation);
        match f.orientation {
            None => prop_assert!(f.elongation < 1.11),
            Some(theta) => prop_assert_eq!(theta, if rw > rh { 0.0 } else { FRAC_PI_2 }),
        }
    }

    // Pixel-centre sampling of a long straight edge flips a whole row of
    // pixels at once, so the axis error of a rasterised bar shrinks with
    // its size and its elongation (the axis is read from the difference of
    // the second moments, small for a squat bar). Over 20,000 drawn cases
    // the worst were a 107 × 54 px bar nearly along a pixel row, 0.73° off,
    // and a 104 × 26 px one, 0.68°: the bound is 1°.
    #[test]
    fn rotated_bars_match_analytic_moments(
        length in 100.0f64..150.0,
        ratio in 2.0f64..16.0,
        angle in -PI..PI,
        (cx, cy) in lattice_centre(),
    ) {
        let width = (length / ratio).max(6.0);
        let mask = rasterise(200, 200, cx, cy, angle, |u, v| u.abs() <= length / 2.0 && v.abs() <= width / 2.0);
        let f = Moments::of(&mask).features().unwrap();
        let (area, perimeter) = (length * width, 2.0 * (length + width));
        prop_assert!((f.area - area).abs() <= 0.5 * perimeter + 1.0, "area {} vs {area}", f.area);
        // Centred on a (half-)pixel, the rasterised bar is point-symmetric
        // about its centre, so the centroid is exact.
        prop_assert!((f.centroid.x - cx).abs() < 1e-9 && (f.centroid.y - cy).abs() < 1e-9,
            "centroid {:?} vs ({cx}, {cy})", f.centroid);
        let theta = f.orientation.expect("a bar is long");
        prop_assert!(axis_error(theta, angle) < 1f64.to_radians(),
            "axis {} vs {}", theta.to_degrees(), angle.to_degrees());
        prop_assert!(theta > -FRAC_PI_2 && theta <= FRAC_PI_2);
    }

    #[test]
    fn rotated_ellipses_match_analytic_moments(
        semi_major in 30.0f64..75.0,
        ratio in 2.0f64..8.0,
        angle in -PI..PI,
        (cx, cy) in lattice_centre(),
    ) {
        let semi_minor = (semi_major / ratio).max(4.0);
        let mask = rasterise(200, 200, cx, cy, angle, |u, v| (u / semi_major).powi(2) + (v / semi_minor).powi(2) <= 1.0);
        let f = Moments::of(&mask).features().unwrap();
        let area = PI * semi_major * semi_minor;
        let perimeter = PI * (3.0 * (semi_major + semi_minor)
            - ((3.0 * semi_major + semi_minor) * (semi_major + 3.0 * semi_minor)).sqrt());
        prop_assert!((f.area - area).abs() <= 0.5 * perimeter + 1.0, "area {} vs {area}", f.area);
        prop_assert!((f.centroid.x - cx).abs() < 1e-9 && (f.centroid.y - cy).abs() < 1e-9);
        let theta = f.orientation.expect("elongation ≥ 2");
        prop_assert!(axis_error(theta, angle) < 1f64.to_radians(),
            "axis {} vs {}", theta.to_degrees(), angle.to_degrees());
        let expected = semi_major / semi_minor;
        // The minor axis is read to about half a pixel, so the elongation's
        // relative error grows as the ellipse thins (a 35 × 5.5 px one read
        // 5 % long).
        prop_assert!((f.elongation - expected).abs() < 0.6 * expected / semi_minor, "elongation {} vs {expected}", f.elongation);
    }

    #[test]
    fn off_lattice_centroids_are_sub_pixel(
        semi_major in 30.0f64..75.0,
        ratio in 1.0f64..4.0,
        angle in -PI..PI,
        cx in 95.0f64..105.0,
        cy in 95.0f64..105.0,
    ) {
        let semi_minor = semi_major / ratio;
        let mask = rasterise(200, 200, cx, cy, angle, |u, v| (u / semi_major).powi(2) + (v / semi_minor).powi(2) <= 1.0);
        let c = Moments::of(&mask).centroid().unwrap();
        // A thin ellipse's few boundary pixels do not average out: over
        // 20,000 drawn cases one of 41 × 12 px read 0.22 px off.
        prop_assert!((c.x - cx).abs() < 0.35 && (c.y - cy).abs() < 0.35, "centroid {c:?} vs ({cx}, {cy})");
    }

    #[test]
    fn discs_and_squares_are_too_round(radius in 10.0f64..40.0, angle in -PI..PI, cx in 45.0f64..55.0, cy in 45.0f64..55.0) {
        let disc = rasterise(100, 100, cx, cy, 0.0, |u, v| u.hypot(v) <= radius);
        prop_assert_eq!(Moments::of(&disc).features().unwrap().orientation, None);
        let side = 2.0 * radius;
        let square = rasterise(110, 110, cx, cy, angle, |u, v| u.abs() <= side / 2.0 && v.abs() <= side / 2.0);
        prop_assert_eq!(Moments::of(&square).features().unwrap().orientation, None);
    }

    #[test]
    fn anisotropy_is_scale_free(semi_major in 20.0f64..30.0, ratio in 1.0f64..3.0, angle in -PI..PI, scale in 2.0f64..3.0) {
        let shape = |k: f64| {
            let (a, b) = (semi_major * k, semi_major * k / ratio);
            let size = (2.2 * a) as u32 + 4;
            let c = f64::from(size) / 2.0;
            rasterise(size, size, c, c, angle, move |u, v| (u / a).powi(2) + (v / b).powi(2) <= 1.0)
        };
        let small = Moments::of(&shape(1.0)).anisotropy().unwrap();
        let large = Moments::of(&shape(scale)).anisotropy().unwrap();
        let exact = (ratio * ratio - 1.0) / (ratio * ratio + 1.0);
        prop_assert!((small - exact).abs() < 0.02, "{small} vs {exact}");
        prop_assert!((large - exact).abs() < 0.01, "{large} vs {exact}");
    }
}

/// A centre on a pixel centre or halfway between two, where a centrally
/// symmetric shape rasterises to a point-symmetric pixel set.
fn lattice_centre() -> impl Strategy<Value = (f64, f64)> {
    (190u32..210, 190u32..210).prop_map(|(x, y)| (f64::from(x) / 2.0, f64::from(y) / 2.0))
}

#[test]
fn round_tolerance_is_the_documented_default() {
    assert_eq!(DEFAULT_ROUND_TOLERANCE, 0.1);
    // A 10×8 rectangle: ρ = (100 − 64)/(100 + 64) ≈ 0.22, above it; an
    // 11×10 one: ρ = 21/221 ≈ 0.095, below it.
    let rect = |w: u32, h: u32| {
        Mask::from_fn(w + 2, h + 2, |x, y| x >= 1 && y >= 1 && x <= w && y <= h).unwrap()
    };
    assert_eq!(
        Moments::of(&rect(10, 8)).orientation(DEFAULT_ROUND_TOLERANCE),
        Some(0.0)
    );
    let m = Moments::of(&rect(11, 10));
    assert!((m.anisotropy().unwrap() - 21.0 / 221.0).abs() < 1e-12);
    assert_eq!(m.orientation(DEFAULT_ROUND_TOLERANCE), None);
    assert_eq!(m.orientation(0.09), Some(0.0));
}

#[test]
fn far_from_origin_loses_no_precision() {
    // A 3×2 block at the far corner of a wide mask: the central moments are
    // exact even though x̄² is about 4·10⁸ times the variance.
    let mask = Mask::from_fn(40_000, 3, |x, y| (39_990..39_993).contains(&x) && y < 2).unwrap();
    let (a, b, c) = Moments::of(&mask).central_second().unwrap();
    // Six unit squares: Σ(x − x̄)² = 4, plus 6/12 each axis.
    assert_eq!((a, b, c), (4.5, 0.0, 6.0 * 0.25 + 0.5));
}
