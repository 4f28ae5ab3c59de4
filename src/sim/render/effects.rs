//! Optical and sensor disturbances applied to a rendered frame: defocus
//! blur and sensor noise, for the robustness claims of the paper's §9
//! ("robust even when the camera focus is not correctly adjusted").
//!
//! Both run on the CPU after readback, so that they are bit-identical on
//! every adapter. Defocus is a Gaussian point-spread function applied in
//! linear light (separably: a row pass, then a column pass; edges clamp);
//! noise is additive Gaussian on the 8-bit values, drawn from a ChaCha8
//! stream fixed by the seed and the frame number.

use super::config::{Defocus, SensorNoise};
use image::RgbImage;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;

/// Linear value of each 8-bit sRGB code.
fn srgb_to_linear_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)))
}

/// The sRGB transfer function, encoded value in [0, 1] to linear.
pub(crate) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Its inverse, linear in [0, 1] to the nearest 8-bit code.
pub(crate) fn linear_to_srgb8(l: f32) -> u8 {
    let l = l.clamp(0.0, 1.0);
    let c = if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0).round() as u8
}

/// Normalised Gaussian taps for offsets −r..=r, r = ⌈3σ⌉.
fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let r = (3.0 * sigma).ceil() as i32;
    let taps: Vec<f32> = (-r..=r)
        .map(|d| (-(d * d) as f32 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f32 = taps.iter().sum();
    taps.into_iter().map(|t| t / sum).collect()
}

/// Blurs `image` in place with the Gaussian point-spread function of
/// `defocus`.
pub fn apply_defocus(image: &mut RgbImage, defocus: &Defocus) {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return;
    }
    let kernel = gaussian_kernel(defocus.sigma);
    let r = (kernel.len() / 2) as isize;
    let lut = srgb_to_linear_table();
    let linear: Vec<f32> = image.as_raw().iter().map(|&b| lut[b as usize]).collect();
    let clamp = |i: isize, n: usize| i.clamp(0, n as isize - 1) as usize;
    let mut rows = vec![0.0f32; linear.len()];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                rows[(y * w + x) * 3 + c] = kernel
                    .iter()
                    .enumerate()
                    .map(|(k, t)| {
                        t * linear[(y * w + clamp(x as isize + k as isize - r, w)) * 3 + c]
                    })
                    .sum();
            }
        }
    }
    let out = image.as_mut();
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let v: f32 = kernel
                    .iter()
                    .enumerate()
                    .map(|(k, t)| t * rows[(clamp(y as isize + k as isize - r, h) * w + x) * 3 + c])
                    .sum();
                out[(y * w + x) * 3 + c] = linear_to_srgb8(v);
            }
        }
    }
}

/// Adds the Gaussian sensor noise of frame `frame` to `image` in place.
pub fn apply_noise(image: &mut RgbImage, noise: &SensorNoise, frame: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(noise.seed);
    rng.set_stream(frame);
    let sigma = noise.sigma * 255.0;
    let mut spare: Option<f32> = None;
    for b in image.as_mut() {
        // Box–Muller gives two normal deviates per pair of uniforms.
        let z = spare.take().unwrap_or_else(|| {
            let u1: f32 = 1.0 - rng.random::<f32>();
            let u2: f32 = rng.random::<f32>();
            let radius = (-2.0 * u1.ln()).sqrt();
            let angle = std::f32::consts::TAU * u2;
            spare = Some(radius * angle.sin());
            radius * angle.cos()
        });
        *b = (f32::from(*b) + sigma * z).round().clamp(0.0, 255.0) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Direct 2-D convolution with the outer-product kernel, in f64.
    fn naive_defocus(image: &RgbImage, sigma: f32) -> RgbImage {
        let (w, h) = (image.width() as i64, image.height() as i64);
        let kernel = gaussian_kernel(sigma);
        let r = (kernel.len() / 2) as i64;
        let mut out = image.clone();
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    let mut acc = 0.0f64;
                    for dy in -r..=r {
                        for dx in -r..=r {
                            let sx = (x + dx).clamp(0, w - 1) as u32;
                            let sy = (y + dy).clamp(0, h - 1) as u32;
                            let t = f64::from(kernel[(dx + r) as usize])
                                * f64::from(kernel[(dy + r) as usize]);
                            let v = image.get_pixel(sx, sy)[c];
                            acc += t * f64::from(srgb_to_linear(f32::from(v) / 255.0));
                        }
                    }
                    out.get_pixel_mut(x as u32, y as u32)[c] = linear_to_srgb8(acc as f32);
                }
            }
        }
        out
    }

    fn image_strategy() -> impl Strategy<Value = RgbImage> {
        (1u32..12, 1u32..12).prop_flat_map(|(w, h)| {
            proptest::collection::vec(any::<u8>(), (w * h * 3) as usize)
                .prop_map(move |data| RgbImage::from_raw(w, h, data).unwrap())
        })
    }

    proptest! {
        /// The separable blur equals the direct 2-D convolution within one
        /// 8-bit level (the two round at different points).
        #[test]
        fn separable_defocus_matches_direct_convolution(
            image in image_strategy(), sigma in 0.3f32..3.0,
        ) {
            let mut fast = image.clone();
            apply_defocus(&mut fast, &Defocus { sigma });
            let slow = naive_defocus(&image, sigma);
            for (a, b) in fast.as_raw().iter().zip(slow.as_raw()) {
                prop_assert!(a.abs_diff(*b) <= 1, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn srgb_round_trips_every_code() {
        for i in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb_to_linear(f32::from(i) / 255.0)), i);
        }
    }

    #[test]
    fn defocus_keeps_a_flat_image_flat() {
        let mut img = RgbImage::from_pixel(9, 7, image::Rgb([10, 128, 250]));
        apply_defocus(&mut img, &Defocus { sigma: 2.0 });
        assert!(img.pixels().all(|p| p.0 == [10, 128, 250]));
    }

    #[test]
    fn noise_is_seeded_per_frame_and_has_its_spread() {
        let base = RgbImage::from_pixel(64, 64, image::Rgb([128, 128, 128]));
        let noise = SensorNoise {
            sigma: 0.02,
            seed: 11,
        };
        let frame = |k| {
            let mut img = base.clone();
            apply_noise(&mut img, &noise, k);
            img
        };
        assert_eq!(frame(3), frame(3));
        assert_ne!(frame(3), frame(4));
        let img = frame(0);
        let n = img.as_raw().len() as f64;
        let mean = img.as_raw().iter().map(|&b| f64::from(b)).sum::<f64>() / n;
        let var = img
            .as_raw()
            .iter()
            .map(|&b| (f64::from(b) - mean).powi(2))
            .sum::<f64>()
            / n;
        let expected = 0.02 * 255.0;
        assert!((mean - 128.0).abs() < 0.2, "mean {mean}");
        // Rounding to integers adds 1/12 of a level squared.
        assert!(
            (var.sqrt() - expected).abs() / expected < 0.05,
            "sd {}",
            var.sqrt()
        );
    }
}
