//! Texture images on the GPU: their bounds, and the mipmaps the trilinear
//! filter reads.

use super::effects::{linear_to_srgb8, srgb_to_linear};
use image::RgbImage;

/// The largest side, pixels, of an image of
/// [`SceneSnapshot::textures`](crate::sim::SceneSnapshot::textures).
pub const MAX_TEXTURE_SIDE: u32 = 2048;

/// The smallest tile of a [`Surface::Image`](crate::sim::Surface::Image),
/// metres.
pub const MIN_TILE: f32 = 0.001;

/// The largest tile of a [`Surface::Image`](crate::sim::Surface::Image),
/// metres.
pub const MAX_TILE: f32 = 10.0;

/// The mip chain of `image` as RGBA8 sRGB levels, full size first, each
/// next level the 2 × 2 mean in linear light of the one before (an odd
/// last row or column folded into its neighbour's mean), down to 1 × 1.
pub(crate) fn mip_chain(image: &RgbImage) -> Vec<(u32, u32, Vec<u8>)> {
    let (mut w, mut h) = image.dimensions();
    let mut linear: Vec<[f32; 3]> = image
        .pixels()
        .map(|p| p.0.map(|c| srgb_to_linear(f32::from(c) / 255.0)))
        .collect();
    let encode = |level: &[[f32; 3]]| -> Vec<u8> {
        level
            .iter()
            .flat_map(|p| {
                let [r, g, b] = p.map(linear_to_srgb8);
                [r, g, b, 255]
            })
            .collect()
    };
    let mut levels = vec![(w, h, encode(&linear))];
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = vec![[0.0f32; 3]; (nw * nh) as usize];
        for y in 0..h {
            for x in 0..w {
                let (tx, ty) = ((x / 2).min(nw - 1), (y / 2).min(nh - 1));
                let cell = &mut next[(ty * nw + tx) as usize];
                for (c, v) in cell.iter_mut().zip(linear[(y * w + x) as usize]) {
                    *c += v;
                }
            }
        }
        // Count the source pixels of each target pixel (2 to 3 per axis).
        let span = |t: u32, n: u32, size: u32| if t + 1 == n { size - 2 * t } else { 2 }.min(size);
        for ty in 0..nh {
            for tx in 0..nw {
                let count = (span(tx, nw, w) * span(ty, nh, h)) as f32;
                for c in &mut next[(ty * nw + tx) as usize] {
                    *c /= count;
                }
            }
        }
        levels.push((nw, nh, encode(&next)));
        (w, h, linear) = (nw, nh, next);
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mips_halve_down_to_one_pixel_and_keep_the_mean() {
        let img = RgbImage::from_fn(5, 3, |x, y| {
            image::Rgb([(40 * x) as u8, (60 * y) as u8, 90])
        });
        let chain = mip_chain(&img);
        let sizes: Vec<(u32, u32)> = chain.iter().map(|(w, h, _)| (*w, *h)).collect();
        assert_eq!(sizes, [(5, 3), (2, 1), (1, 1)]);
        for (w, h, data) in &chain {
            assert_eq!(data.len(), (w * h * 4) as usize);
        }
        let square = RgbImage::from_fn(4, 4, |x, y| image::Rgb([(50 * x + 9 * y) as u8, 0, 0]));
        let mean: f32 = square
            .pixels()
            .map(|p| srgb_to_linear(f32::from(p[0]) / 255.0))
            .sum::<f32>()
            / 16.0;
        let top = srgb_to_linear(f32::from(mip_chain(&square)[2].2[0]) / 255.0);
        assert!((top - mean).abs() < 0.01, "{top} vs {mean}");
        let flat = mip_chain(&RgbImage::from_pixel(4, 4, image::Rgb([10, 200, 30])));
        assert!(
            flat.iter()
                .all(|(_, _, d)| d.chunks(4).all(|p| p == [10, 200, 30, 255]))
        );
    }
}
