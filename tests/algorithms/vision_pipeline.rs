//! Every fast step of the front end against a naive reference, and the
//! fused pipeline against the step-by-step chain, on random images.

use eyeinhand::image::{GrayImage, Rgb, RgbImage};
use eyeinhand::vision::{
    Mask, Moments, Preprocessor, PreprocessorConfig, Threshold, binarize, histogram,
    max_diff_image, mean_filter, otsu_threshold,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed),
        failure_persistence: None,
        ..Config::default()
    }
}

/// A random image: either uniform noise, or coloured blobs (rectangles and
/// ellipses) on a noisy grey ground, so that thresholds, cleanup and
/// components all have structure to work on.
fn random_image(width: u32, height: u32, seed: u64) -> RgbImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    if rng.random_bool(0.25) {
        return RgbImage::from_fn(width, height, |_, _| Rgb(rng.random()));
    }
    let blobs: Vec<(f64, f64, f64, f64, bool, [u8; 3])> = (0..rng.random_range(0..5))
        .map(|_| {
            (
                rng.random_range(0.0..f64::from(width)),
                rng.random_range(0.0..f64::from(height)),
                rng.random_range(0.5..f64::from(width).max(2.0) / 2.0),
                rng.random_range(0.5..f64::from(height).max(2.0) / 2.0),
                rng.random_bool(0.5),
                rng.random(),
            )
        })
        .collect();
    let noise = rng.random_range(0..40u8);
    RgbImage::from_fn(width, height, |x, y| {
        let (fx, fy) = (f64::from(x), f64::from(y));
        let mut px = [120u8; 3];
        for &(cx, cy, rx, ry, ellipse, colour) in &blobs {
            let (u, v) = ((fx - cx) / rx, (fy - cy) / ry);
            let inside = if ellipse {
                u * u + v * v <= 1.0
            } else {
                u.abs() <= 1.0 && v.abs() <= 1.0
            };
            if inside {
                px = colour;
            }
        }
        Rgb(px.map(|c| c.saturating_add(rng.random_range(0..=noise))))
    })
}

fn naive_mean_filter(image: &RgbImage, radius: u32) -> RgbImage {
    let (w, h, r) = (image.width() as i64, image.height() as i64, radius as i64);
    let n = ((2 * r + 1) * (2 * r + 1)) as u32;
    RgbImage::from_fn(image.width(), image.height(), |x, y| {
        let mut sum = [0u32; 3];
        for dy in -r..=r {
            for dx in -r..=r {
                let sx = (x as i64 + dx).clamp(0, w - 1) as u32;
                let sy = (y as i64 + dy).clamp(0, h - 1) as u32;
                for (s, &v) in sum.iter_mut().zip(&image.get_pixel(sx, sy).0) {
                    *s += u32::from(v);
                }
            }
        }
        Rgb(sum.map(|s| ((s + n / 2) / n) as u8))
    })
}

fn naive_max_diff(image: &RgbImage) -> GrayImage {
    GrayImage::from_fn(image.width(), image.height(), |x, y| {
        let [r, g, b] = image.get_pixel(x, y).0.map(i32::from);
        let d = (r - g).abs().max((g - b).abs()).max((r - b).abs());
        eyeinhand::image::Luma([d as u8])
    })
}

fn naive_cleanup(mask: &Mask) -> Mask {
    Mask::from_fn(mask.width(), mask.height(), |x, y| {
        (-1i64..=1).all(|dy| {
            (-1i64..=1).all(|dx| {
                let (sx, sy) = (x as i64 + dx, y as i64 + dy);
                sx >= 0 && sy >= 0 && mask.get(sx as u32, sy as u32)
            })
        })
    })
    .unwrap()
}

/// The pixels of `weak` 8-connected through `weak` to a pixel of
/// `strong`: `strong` dilated within `weak` until it stops growing.
fn naive_hysteresis(weak: &Mask, strong: &Mask) -> Mask {
    let mut grown = strong.clone();
    loop {
        let next = Mask::from_fn(weak.width(), weak.height(), |x, y| {
            weak.get(x, y)
                && (-1i64..=1).any(|dy| {
                    (-1i64..=1).any(|dx| {
                        let (sx, sy) = (x as i64 + dx, y as i64 + dy);
                        sx >= 0 && sy >= 0 && grown.get(sx as u32, sy as u32)
                    })
                })
        })
        .unwrap();
        if next == grown {
            return grown;
        }
        grown = next;
    }
}

fn naive_largest_component(mask: &Mask) -> Mask {
    let (w, h) = (mask.width() as i64, mask.height() as i64);
    let mut label = vec![usize::MAX; (w * h) as usize];
    let mut best: Option<(usize, usize)> = None; // (label, size)
    let mut next = 0;
    for start in 0..(w * h) {
        if !mask.get((start % w) as u32, (start / w) as u32) || label[start as usize] != usize::MAX
        {
            continue;
        }
        let mut size = 0;
        let mut queue = VecDeque::from([start]);
        label[start as usize] = next;
        while let Some(p) = queue.pop_front() {
            size += 1;
            let (px, py) = (p % w, p / w);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (qx, qy) = (px + dx, py + dy);
                    if qx < 0 || qy < 0 || qx >= w || qy >= h {
                        continue;
                    }
                    let q = (qy * w + qx) as usize;
                    if mask.get(qx as u32, qy as u32) && label[q] == usize::MAX {
                        label[q] = next;
                        queue.push_back(q as i64);
                    }
                }
            }
        }
        if best.is_none_or(|(_, s)| size > s) {
            best = Some((next, size));
        }
        next += 1;
    }
    Mask::from_fn(mask.width(), mask.height(), |x, y| {
        best.is_some_and(|(l, _)| label[(y as i64 * w + x as i64) as usize] == l)
    })
    .unwrap()
}

/// Otsu's between-class variance from its definition.
fn between_class_variance(histogram: &[u64; 256], t: usize) -> f64 {
    let (lo, hi) = histogram.split_at(t + 1);
    let count = |h: &[u64]| h.iter().sum::<u64>() as f64;
    let mean = |h: &[u64], offset: usize| {
        h.iter()
            .enumerate()
            .map(|(v, &c)| (v + offset) as f64 * c as f64)
            .sum::<f64>()
            / count(h)
    };
    if count(lo) == 0.0 || count(hi) == 0.0 {
        return 0.0;
    }
    count(lo) * count(hi) * (mean(hi, t + 1) - mean(lo, 0)).powi(2)
}

fn sizes() -> impl Strategy<Value = (u32, u32, u64)> {
    (1u32..48, 1u32..40, any::<u64>())
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn mean_filter_equals_naive((w, h, seed) in sizes(), radius in 0u32..5) {
        let image = random_image(w, h, seed);
        prop_assert_eq!(mean_filter(&image, radius).unwrap(), naive_mean_filter(&image, radius));
    }

    #[test]
    fn max_diff_equals_naive((w, h, seed) in sizes()) {
        let image = random_image(w, h, seed);
        prop_assert_eq!(max_diff_image(&image).unwrap(), naive_max_diff(&image));
    }

    #[test]
    fn histogram_and_binarize_equal_naive((w, h, seed) in sizes(), t in any::<u8>()) {
        let grey = naive_max_diff(&random_image(w, h, seed));
        let mut expected = [0u64; 256];
        for p in grey.pixels() {
            expected[p.0[0] as usize] += 1;
        }
        prop_assert_eq!(histogram(&grey).unwrap(), expected);
        let mask = binarize(&grey, t).unwrap();
        let naive = Mask::from_fn(w, h, |x, y| grey.get_pixel(x, y).0[0] > t).unwrap();
        prop_assert_eq!(mask, naive);
    }

    #[test]
    fn otsu_maximises_between_class_variance((w, h, seed) in sizes()) {
        let grey = naive_max_diff(&random_image(w, h, seed));
        let hist = histogram(&grey).unwrap();
        let t = otsu_threshold(&hist).unwrap() as usize;
        let best = (0..256).map(|s| between_class_variance(&hist, s)).fold(0.0, f64::max);
        let got = between_class_variance(&hist, t);
        prop_assert!(got >= best * (1.0 - 1e-12), "t = {t}: {got} < {best}");
        // Of (numerically) equal maxima the smallest threshold is chosen.
        for s in 0..t {
            prop_assert!(between_class_variance(&hist, s) <= got * (1.0 + 1e-12));
        }
    }

    #[test]
    fn cleanup_equals_naive((w, h, seed) in sizes()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let density = rng.random_range(0.3..1.0);
        let mask = Mask::from_fn(w, h, |_, _| rng.random_bool(density)).unwrap();
        prop_assert_eq!(mask.eight_neighbour_cleanup(), naive_cleanup(&mask));
    }

    #[test]
    fn largest_component_equals_flood_fill((w, h, seed) in sizes()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let density = rng.random_range(0.05..0.7);
        let mask = Mask::from_fn(w, h, |_, _| rng.random_bool(density)).unwrap();
        prop_assert_eq!(mask.largest_component(), naive_largest_component(&mask));
    }

    #[test]
    fn fused_silhouette_is_bit_exact_with_the_steps(
        (w, h, seed) in sizes(),
        radius in 0u32..4,
        otsu in any::<bool>(),
        t in any::<u8>(),
        cleanup in any::<bool>(),
        largest in any::<bool>(),
        hysteresis in any::<bool>(),
    ) {
        let image = random_image(w, h, seed);
        let threshold = if otsu { Threshold::Otsu { min: t / 4 } } else { Threshold::Fixed(t / 2) };
        let pre = Preprocessor::new(PreprocessorConfig {
            radius,
            threshold,
            cleanup,
            largest_component: largest,
            hysteresis,
            ..PreprocessorConfig::default()
        }).unwrap();
        let (fused, used) = pre.silhouette_and_threshold(&image).unwrap();
        // The reference: the naive steps, composed by hand.
        let max_diff = naive_max_diff(&naive_mean_filter(&image, radius));
        let mut hist = [0u64; 256];
        for p in max_diff.pixels() {
            hist[p.0[0] as usize] += 1;
        }
        let t_ref = threshold.resolve(&hist);
        let cut = |t: u8| {
            let m = Mask::from_fn(w, h, |x, y| max_diff.get_pixel(x, y).0[0] > t).unwrap();
            if cleanup { naive_cleanup(&m) } else { m }
        };
        let mut reference = cut(t_ref);
        if hysteresis && otsu {
            // Halfway from the mean MaxDiff at or below the threshold to
            // it, at least 30, at most the threshold.
            let below: u64 = hist[..=t_ref as usize].iter().sum();
            let total: u64 = (0..=t_ref as usize).map(|v| v as u64 * hist[v]).sum();
            if let Some(mean) = total.checked_div(below) {
                let low = (((mean + t_ref as u64) / 2) as u8).max(30).min(t_ref);
                reference = naive_hysteresis(&cut(low), &reference);
            }
        }
        if largest {
            reference = naive_largest_component(&reference);
        }
        prop_assert_eq!(used, t_ref);
        prop_assert_eq!(&fused, &reference);
        let stages = pre.stages(&image).unwrap();
        prop_assert_eq!(&stages.silhouette, &fused);
        prop_assert_eq!(stages.threshold, used);
        prop_assert_eq!(Moments::of(&fused), Moments::of(&stages.silhouette));
    }
}

#[test]
fn fused_silhouette_is_bit_exact_on_hand_camera_scenes() {
    for (seed, (w, h)) in [(1u64, (320u32, 240u32)), (2, (640, 480)), (3, (97, 61))] {
        let image = eyeinhand::vision::SyntheticScene::hand_camera(w, h, seed).render();
        for threshold in [Threshold::Fixed(40), Threshold::default()] {
            for largest in [false, true] {
                let pre = Preprocessor::builder()
                    .threshold(threshold)
                    .largest_component(largest)
                    .build()
                    .unwrap();
                let stages = pre.stages(&image).unwrap();
                assert_eq!(pre.silhouette(&image).unwrap(), stages.silhouette);
                assert!(stages.silhouette.count() > 0);
            }
        }
    }
}
