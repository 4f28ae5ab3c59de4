//! Seeded hand-camera-like test images: coloured parts on a grey, granular
//! table, with lighting fall-off, sensor noise, a soft-edged silhouette,
//! a shadow and a specular highlight.
//!
//! These are the disturbances the paper's front end is built against
//! (§4.1): the table's granular structure (the mean filter), varying
//! brightness (MaxDiff and Otsu), highlights that wash a part's colour out,
//! and neighbouring parts (the largest component). The examples, benches
//! and tests use them so that they run on a fresh clone with no camera and
//! no renderer, and because each part's true centre and angle are known.
//!
//! Angles follow [`Moments`](super::Moments): from +x towards +y (image y
//! points down).
//!
//! ```
//! use eyeinhand::vision::SyntheticScene;
//!
//! let scene = SyntheticScene::hand_camera(64, 48, 3);
//! assert_eq!(scene.render(), scene.render()); // same seed, same image
//! assert_ne!(scene.render(), SyntheticScene::hand_camera(64, 48, 4).render());
//! ```

use image::{Rgb, RgbImage};
use nalgebra::{Point2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// The outline of a synthetic part, in its own frame: the long axis along
/// u, centred on the origin; lengths in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PartShape {
    /// A `length` × `width` rectangle (a cube seen from above when equal).
    Rectangle {
        /// Extent along the axis.
        length: f64,
        /// Extent across the axis.
        width: f64,
    },
    /// An ellipse with these full axis lengths.
    Ellipse {
        /// Full length of the long axis.
        length: f64,
        /// Full length of the short axis.
        width: f64,
    },
    /// A Baufix-like slat: a rectangle with semicircular ends and `holes`
    /// evenly spaced round holes of half the width's diameter.
    Slat {
        /// End-to-end length.
        length: f64,
        /// Width (the diameter of the round ends).
        width: f64,
        /// Number of holes along the axis.
        holes: u32,
    },
}

impl PartShape {
    /// Whether the point (u, v) of the part's frame is on the part.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        match *self {
            PartShape::Rectangle { length, width } => {
                u.abs() <= 0.5 * length && v.abs() <= 0.5 * width
            }
            PartShape::Ellipse { length, width } => {
                (2.0 * u / length).powi(2) + (2.0 * v / width).powi(2) <= 1.0
            }
            PartShape::Slat {
                length,
                width,
                holes,
            } => {
                let r = 0.5 * width;
                let straight = (0.5 * length - r).max(0.0);
                let du = (u.abs() - straight).max(0.0);
                if du * du + v * v > r * r {
                    return false;
                }
                let hole_r = 0.25 * width;
                let spacing = if holes > 1 {
                    2.0 * straight / f64::from(holes - 1)
                } else {
                    0.0
                };
                !(0..holes).any(|k| {
                    let hu = (f64::from(k) - 0.5 * f64::from(holes - 1)) * spacing;
                    (u - hu).powi(2) + v * v < hole_r * hole_r
                })
            }
        }
    }

    /// Half the diagonal of the bounding box: no point of the part is
    /// farther from its centre.
    fn reach(&self) -> f64 {
        match *self {
            PartShape::Rectangle { length, width }
            | PartShape::Ellipse { length, width }
            | PartShape::Slat { length, width, .. } => 0.5 * length.hypot(width),
        }
    }
}

/// A part placed in a [`SyntheticScene`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticPart {
    /// The outline.
    pub shape: PartShape,
    /// Centre in pixels (pixel column i has its centre at x = i).
    pub centre: Point2<f64>,
    /// Angle of the long axis from +x towards +y, radians.
    pub angle: f64,
    /// Colour under full light.
    pub colour: [u8; 3],
    /// Whether a specular highlight lies on the part.
    pub highlight: bool,
}

impl SyntheticPart {
    /// Whether the image point (x, y) is on the part.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (u, v) = self.in_part_frame(x, y);
        self.shape.contains(u, v)
    }

    fn in_part_frame(&self, x: f64, y: f64) -> (f64, f64) {
        let d = Vector2::new(x - self.centre.x, y - self.centre.y);
        let (s, c) = self.angle.sin_cos();
        (c * d.x + s * d.y, -s * d.x + c * d.y)
    }
}

/// A synthetic hand-camera image: parts on a table, rendered by
/// [`render`](Self::render). Same fields, same image.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticScene {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Seed of the table texture and the noise.
    pub seed: u64,
    /// The parts, drawn in order (later ones on top).
    pub parts: Vec<SyntheticPart>,
    /// Mean grey level of the table under full light (0–255).
    pub table_grey: f64,
    /// Amplitude of the table's granular texture, grey levels.
    pub grain: f64,
    /// Amplitude of the per-channel sensor noise, grey levels.
    pub noise: f64,
    /// Brightness at the image centre; it falls off by 20 % to the corners.
    pub brightness: f64,
}

const PALETTE: [[u8; 3]; 5] = [
    [200, 35, 30],
    [225, 185, 20],
    [30, 150, 60],
    [30, 70, 190],
    [230, 110, 20],
];

impl SyntheticScene {
    /// The standard view: a three-hole slat near the centre at a random
    /// angle in [−1.2, 1.2] rad with a highlight (`parts[0]`), and a
    /// smaller cube near a random corner (`parts[1]`), in two different
    /// colours, on a grey granular table; all drawn from `seed`. Sizes scale
    /// with the image (at 640×480 the slat is 300 × 64 pixels).
    pub fn hand_camera(width: u32, height: u32, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (w, h) = (f64::from(width), f64::from(height));
        let s = (w / 640.0).min(h / 480.0);
        let slat_colour = rng.random_range(0..PALETTE.len());
        let cube_colour = (slat_colour + rng.random_range(1..PALETTE.len())) % PALETTE.len();
        let slat = SyntheticPart {
            shape: PartShape::Slat {
                length: 300.0 * s,
                width: 64.0 * s,
                holes: 3,
            },
            centre: Point2::new(
                w * (0.5 + rng.random_range(-0.06..0.06)),
                h * (0.5 + rng.random_range(-0.06..0.06)),
            ),
            angle: rng.random_range(-1.2..1.2),
            colour: PALETTE[slat_colour],
            highlight: true,
        };
        let (cx, cy) = (
            if rng.random_bool(0.5) { 0.14 } else { 0.86 },
            if rng.random_bool(0.5) { 0.18 } else { 0.82 },
        );
        let cube = SyntheticPart {
            shape: PartShape::Rectangle {
                length: 60.0 * s,
                width: 60.0 * s,
            },
            centre: Point2::new(
                w * (cx + rng.random_range(-0.02..0.02)),
                h * (cy + rng.random_range(-0.02..0.02)),
            ),
            angle: rng.random_range(-PI / 4.0..PI / 4.0),
            colour: PALETTE[cube_colour],
            highlight: false,
        };
        Self {
            width,
            height,
            seed,
            parts: vec![slat, cube],
            table_grey: 125.0,
            grain: 22.0,
            noise: 3.0,
            brightness: 1.0,
        }
    }

    /// The image. A zero width or height gives an empty image.
    pub fn render(&self) -> RgbImage {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0x7461_626c_6500_0000);
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let corner = (0.25 * (w * w + h * h)).max(1.0);
        let light = |x: f64, y: f64| {
            let r2 = (x - 0.5 * w).powi(2) + (y - 0.5 * h).powi(2);
            self.brightness * (1.0 - 0.2 * r2 / corner)
        };
        // Shadows fall down and to the right of each part.
        let shadow = Vector2::new(0.012 * w, 0.016 * w);
        let mut image = RgbImage::new(self.width, self.height);
        for (x, y, px) in image.enumerate_pixels_mut() {
            let (fx, fy) = (f64::from(x), f64::from(y));
            // Two uniforms make a triangular grain, denser near the mean.
            let grain = self.grain * (rng.random::<f64>() + rng.random::<f64>() - 1.0);
            let shaded = if self
                .parts
                .iter()
                .any(|p| p.contains(fx - shadow.x, fy - shadow.y))
            {
                0.7
            } else {
                1.0
            };
            let grey = (self.table_grey + grain) * shaded * light(fx, fy);
            let mut rgb = [grey + 3.0, grey, grey - 3.0];
            for part in &self.parts {
                let coverage = coverage(part, fx, fy);
                if coverage > 0.0 {
                    let colour = part_colour(part, fx, fy, light(fx, fy));
                    for (c, p) in rgb.iter_mut().zip(colour) {
                        *c = *c * (1.0 - coverage) + p * coverage;
                    }
                }
            }
            let mut out = [0u8; 3];
            for (o, c) in out.iter_mut().zip(rgb) {
                let noisy = c + self.noise * (2.0 * rng.random::<f64>() - 1.0);
                *o = noisy.round().clamp(0.0, 255.0) as u8;
            }
            *px = Rgb(out);
        }
        image
    }
}

/// The fraction of the pixel (x, y) covered by the part, from 4×4 samples.
fn coverage(part: &SyntheticPart, x: f64, y: f64) -> f64 {
    let d = (x - part.centre.x).hypot(y - part.centre.y);
    if d > part.shape.reach() + 1.0 {
        return 0.0;
    }
    let mut inside = 0u32;
    for j in 0..4 {
        for i in 0..4 {
            let sx = x - 0.375 + 0.25 * f64::from(i);
            let sy = y - 0.375 + 0.25 * f64::from(j);
            inside += u32::from(part.contains(sx, sy));
        }
    }
    f64::from(inside) / 16.0
}

/// The part's colour at (x, y): its base colour under the light, darkening
/// a little along its axis, washed towards white in the highlight.
fn part_colour(part: &SyntheticPart, x: f64, y: f64, light: f64) -> [f64; 3] {
    let (u, v) = part.in_part_frame(x, y);
    let (length, width) = match part.shape {
        PartShape::Rectangle { length, width }
        | PartShape::Ellipse { length, width }
        | PartShape::Slat { length, width, .. } => (length, width),
    };
    let shade = light * (0.95 - 0.08 * u / length.max(1.0));
    let specular = if part.highlight {
        let sigma = 0.18 * width;
        let (hu, hv) = (0.0, -0.2 * width);
        0.85 * (-((u - hu).powi(2) + (v - hv).powi(2)) / (2.0 * sigma * sigma)).exp()
    } else {
        0.0
    };
    part.colour
        .map(|c| f64::from(c) * shade * (1.0 - specular) + 250.0 * specular)
}
