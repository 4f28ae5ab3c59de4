//! How the table top looks: the paper's grey, a colour, or an image tiled
//! over it, each with the granular grain on top (see [`TableLook`]), and
//! three procedural images to try ([`wood_texture`], [`woven_texture`],
//! [`printed_texture`]).

use super::error::SimError;
use super::render::{MAX_TEXTURE_SIDE, MAX_TILE, MIN_TILE};
use image::{Rgb, RgbImage};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::sync::Arc;

/// The look of the table top beneath its granular grain, lit like the rest
/// of the cell.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum TableLook {
    /// The grey of [`Scenario::table_grey`](super::Scenario::table_grey).
    #[default]
    Grey,
    /// A uniform diffuse colour (albedo), linear RGB in [0, 1].
    Colour([f32; 3]),
    /// An image tiled over the table.
    Texture(TableTexture),
}

/// An image tiled over the table: `tile` metres per repeat along both
/// axes, turned by `rotation` about the vertical; its sRGB pixels are the
/// table's albedo. Built checked: at most [`MAX_TEXTURE_SIDE`] pixels on a
/// side, a tile in [`MIN_TILE`]`..=`[`MAX_TILE`] metres, a finite rotation.
#[derive(Clone, PartialEq)]
pub struct TableTexture {
    image: Arc<RgbImage>,
    tile: f32,
    rotation: f32,
}

impl std::fmt::Debug for TableTexture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableTexture")
            .field("dimensions", &self.image.dimensions())
            .field("tile", &self.tile)
            .field("rotation", &self.rotation)
            .finish()
    }
}

impl TableTexture {
    /// The texture of `image`, one copy every `tile` metres, turned by
    /// `rotation` radians; a typed error for an empty or oversized image,
    /// a tile out of range or a non-finite rotation.
    pub fn new(image: RgbImage, tile: f32, rotation: f32) -> Result<Self, SimError> {
        let bad = |what: String| Err(SimError::InvalidInput { what });
        let (w, h) = image.dimensions();
        if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
            return bad(format!(
                "table texture of {w} x {h} pixels: each side must be in 1..={MAX_TEXTURE_SIDE}"
            ));
        }
        if !(MIN_TILE..=MAX_TILE).contains(&tile) {
            return bad(format!(
                "table texture tile {tile} m not in [{MIN_TILE}, {MAX_TILE}]"
            ));
        }
        if !rotation.is_finite() {
            return bad(format!("table texture rotation {rotation} is not finite"));
        }
        Ok(Self {
            image: Arc::new(image),
            tile,
            rotation,
        })
    }

    /// The texture of the PNG (or other format the `image` crate reads
    /// here) at `path`, as [`TableTexture::new`]; the decoder refuses an
    /// image larger than [`MAX_TEXTURE_SIDE`] before allocating it.
    pub fn from_png(path: impl AsRef<Path>, tile: f32, rotation: f32) -> Result<Self, SimError> {
        let path = path.as_ref();
        let failed = |e: image::ImageError| SimError::InvalidInput {
            what: format!("table texture {}: {e}", path.display()),
        };
        let mut reader = image::ImageReader::open(path)
            .map_err(|e| failed(e.into()))?
            .with_guessed_format()
            .map_err(|e| failed(e.into()))?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(MAX_TEXTURE_SIDE);
        reader.limits(limits);
        let image = reader.decode().map_err(failed)?.to_rgb8();
        Self::new(image, tile, rotation)
    }

    /// The image.
    pub fn image(&self) -> &Arc<RgbImage> {
        &self.image
    }

    /// Metres per repeat.
    pub fn tile(&self) -> f32 {
        self.tile
    }

    /// Turn about the vertical, radians.
    pub fn rotation(&self) -> f32 {
        self.rotation
    }
}

/// Side of the procedural textures, pixels.
pub const PATTERN_SIDE: u32 = 256;

/// A seeded beech-like wood, 256 × 256 and seamless: light brown with
/// darker growth rings running along the columns, wavy by a seeded phase.
pub fn wood_texture(seed: u64) -> RgbImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let waves: Vec<(f32, f32, f32)> = (0..4)
        .map(|k| {
            let cycles = (k + 1) as f32;
            (
                cycles,
                rng.random::<f32>() * std::f32::consts::TAU,
                0.6 / cycles,
            )
        })
        .collect();
    let rings = 9.0;
    let tau = std::f32::consts::TAU;
    RgbImage::from_fn(PATTERN_SIDE, PATTERN_SIDE, |x, y| {
        let (u, v) = (
            x as f32 / PATTERN_SIDE as f32,
            y as f32 / PATTERN_SIDE as f32,
        );
        // Whole cycles per tile keep the tiling seamless.
        let bend: f32 = waves
            .iter()
            .map(|(c, phase, a)| a * (tau * c * v + phase).sin())
            .sum();
        let ring = 0.5 + 0.5 * (tau * (rings * u + bend)).sin();
        let dark = ring.powi(6);
        let mix = |light: f32, deep: f32| (light + (deep - light) * dark).round() as u8;
        Rgb([mix(196.0, 140.0), mix(150.0, 96.0), mix(104.0, 60.0)])
    })
}

/// A woven mat, 256 × 256 and seamless: dark green warp and lighter
/// weft threads, 16 of each per tile, over and under in turn.
pub fn woven_texture() -> RgbImage {
    let threads = 16;
    let pitch = PATTERN_SIDE / threads;
    RgbImage::from_fn(PATTERN_SIDE, PATTERN_SIDE, |x, y| {
        let (i, j) = (x / pitch, y / pitch);
        let warp_on_top = (i + j) % 2 == 0;
        // Across a thread its brightness falls off to the edges.
        let across = if warp_on_top { x % pitch } else { y % pitch };
        let t = (across as f32 + 0.5) / pitch as f32 - 0.5;
        let shade = 1.0 - 1.2 * t * t;
        let base: [f32; 3] = if warp_on_top {
            [40.0, 96.0, 56.0]
        } else {
            [92.0, 140.0, 84.0]
        };
        Rgb(base.map(|c| (c * shade).round() as u8))
    })
}

/// A printed surface, 256 × 256 and seamless: a seeded scatter of
/// coloured dots (red, blue, ochre) on off-white paper.
pub fn printed_texture(seed: u64) -> RgbImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let inks = [[200u8, 60, 50], [50, 80, 170], [200, 160, 60]];
    let side = PATTERN_SIDE as f32;
    let dots: Vec<(f32, f32, f32, [u8; 3])> = (0..40)
        .map(|_| {
            (
                rng.random::<f32>() * side,
                rng.random::<f32>() * side,
                4.0 + 10.0 * rng.random::<f32>(),
                inks[rng.random_range(0..inks.len())],
            )
        })
        .collect();
    RgbImage::from_fn(PATTERN_SIDE, PATTERN_SIDE, |x, y| {
        let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
        // The nearest copy of each dot on the torus keeps the tiling seamless.
        let wrap = |d: f32| (d + 0.5 * side).rem_euclid(side) - 0.5 * side;
        dots.iter()
            .find(|(cx, cy, r, _)| wrap(px - cx).hypot(wrap(py - cy)) < *r)
            .map_or(Rgb([236, 232, 220]), |(_, _, _, ink)| Rgb(*ink))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_out_of_range_are_typed_errors() {
        let ok = || RgbImage::new(4, 4);
        assert!(TableTexture::new(ok(), 0.05, 0.3).is_ok());
        assert!(TableTexture::new(ok(), MIN_TILE, 0.0).is_ok());
        assert!(TableTexture::new(ok(), MAX_TILE, 0.0).is_ok());
        let side = MAX_TEXTURE_SIDE;
        assert!(TableTexture::new(RgbImage::new(side, 1), 0.05, 0.0).is_ok());
        let cases = [
            TableTexture::new(RgbImage::new(0, 4), 0.05, 0.0),
            TableTexture::new(RgbImage::new(side + 1, 1), 0.05, 0.0),
            TableTexture::new(ok(), 0.0, 0.0),
            TableTexture::new(ok(), MIN_TILE * 0.99, 0.0),
            TableTexture::new(ok(), MAX_TILE * 1.01, 0.0),
            TableTexture::new(ok(), f32::NAN, 0.0),
            TableTexture::new(ok(), 0.05, f32::INFINITY),
            TableTexture::from_png("/nonexistent/table.png", 0.05, 0.0),
        ];
        for case in cases {
            assert!(
                matches!(case, Err(SimError::InvalidInput { .. })),
                "{case:?}"
            );
        }
    }

    #[test]
    fn a_png_round_trips_and_an_oversized_one_is_refused() {
        let dir = std::env::temp_dir();
        let path = dir.join(format!("eyeinhand_table_{}.png", std::process::id()));
        let wood = wood_texture(3);
        wood.save(&path).unwrap();
        let texture = TableTexture::from_png(&path, 0.1, 0.5).unwrap();
        assert_eq!(**texture.image(), wood);
        assert_eq!((texture.tile(), texture.rotation()), (0.1, 0.5));
        RgbImage::new(MAX_TEXTURE_SIDE + 1, 2).save(&path).unwrap();
        let refused = TableTexture::from_png(&path, 0.1, 0.0);
        assert!(
            matches!(refused, Err(SimError::InvalidInput { .. })),
            "{refused:?}"
        );
        std::fs::remove_file(&path).unwrap();
    }

    /// Each pattern tiles without a seam: the step from its last column
    /// to its first, and from its last row to its first, is no larger than
    /// the largest step between neighbouring columns or rows inside it.
    #[test]
    fn patterns_are_seamless_and_seeded() {
        let side = PATTERN_SIDE;
        let step = |img: &RgbImage, a: u32, b: u32, columns: bool| -> f32 {
            (0..side)
                .map(|k| {
                    let (p, q) = if columns {
                        (img.get_pixel(a, k).0, img.get_pixel(b, k).0)
                    } else {
                        (img.get_pixel(k, a).0, img.get_pixel(k, b).0)
                    };
                    (0..3).map(|c| f32::from(p[c].abs_diff(q[c]))).sum::<f32>()
                })
                .sum()
        };
        for img in [wood_texture(1), woven_texture(), printed_texture(1)] {
            for columns in [true, false] {
                let inside = (0..side - 1)
                    .map(|k| step(&img, k, k + 1, columns))
                    .fold(0.0, f32::max);
                let seam = step(&img, side - 1, 0, columns);
                assert!(seam <= inside + 1.0, "seam {seam}, inside at most {inside}");
            }
        }
        assert_eq!(wood_texture(4), wood_texture(4));
        assert_ne!(wood_texture(4), wood_texture(5));
        assert_ne!(printed_texture(4), printed_texture(5));
    }
}
