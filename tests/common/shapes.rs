//! Synthetic 2-D part outlines seen from above, rasterised at any rotation
//! and cropped around their centroid as the paper's Fig. 9 does.
//!
//! Shared by the eigen tests (`tests/algorithms/`), the orientation-coding
//! example and the eigen bench (`#[path = "../tests/common/shapes.rs"]
//! mod shapes;`).
#![allow(dead_code)]

use eyeinhand::vision::Mask;
use std::f64::consts::TAU;

/// A part outline in its own frame, of radius below 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A square plate with a round hole in the middle: 4-fold symmetric.
    SquareWithHole,
    /// A slat with three holes in a row: 2-fold symmetric.
    ThreeHoleSlat,
    /// An L of two equal arms: no rotational symmetry.
    L,
    /// A hexagonal bolt head seen from above: 6-fold symmetric.
    Bolt,
}

impl Shape {
    /// All shapes.
    pub const ALL: [Shape; 4] = [
        Shape::SquareWithHole,
        Shape::ThreeHoleSlat,
        Shape::L,
        Shape::Bolt,
    ];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Shape::SquareWithHole => "square with hole",
            Shape::ThreeHoleSlat => "3-hole slat",
            Shape::L => "L",
            Shape::Bolt => "bolt from above",
        }
    }

    /// Order of rotational symmetry.
    pub fn symmetry(self) -> u32 {
        match self {
            Shape::SquareWithHole => 4,
            Shape::ThreeHoleSlat => 2,
            Shape::L => 1,
            Shape::Bolt => 6,
        }
    }

    /// Whether (u, v) in the part's frame (centroid at the origin) is on
    /// the part.
    pub fn contains(self, u: f64, v: f64) -> bool {
        match self {
            Shape::SquareWithHole => u.abs() <= 0.62 && v.abs() <= 0.62 && u * u + v * v >= 0.0625,
            Shape::ThreeHoleSlat => {
                let hole = |c: f64| (u - c) * (u - c) + v * v < 0.13 * 0.13;
                u.abs() <= 0.9 && v.abs() <= 0.25 && !hole(-0.58) && !hole(0.0) && !hole(0.58)
            }
            Shape::L => {
                // The arms' union has its centroid at (−0.16, −0.16).
                let (x, y) = (u - 0.16, v - 0.16);
                let foot = (-0.6..=0.6).contains(&x) && (-0.6..=-0.2).contains(&y);
                let leg = (-0.6..=-0.2).contains(&x) && (-0.2..=0.6).contains(&y);
                foot || leg
            }
            Shape::Bolt => {
                let apothem = 0.7 * (TAU / 12.0).cos();
                (0..3).all(|i| {
                    let a = TAU / 6.0 * f64::from(i);
                    (u * a.cos() + v * a.sin()).abs() <= apothem
                })
            }
        }
    }
}

/// How a view is rasterised.
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    /// Crop side in pixels.
    pub size: u32,
    /// Where, relative to the canvas centre, the part's centroid lies (px),
    /// so that the crop has to find it.
    pub offset: (f64, f64),
}

impl Camera {
    /// A camera with crops of `size` pixels and a sub-pixel part offset.
    pub fn new(size: u32) -> Self {
        Self {
            size,
            offset: (0.0, 0.0),
        }
    }

    fn canvas(&self) -> u32 {
        self.size + 16
    }

    /// Pixels per unit of the part frame: the part fills 90 % of the crop.
    fn scale(&self) -> f64 {
        0.45 * f64::from(self.size)
    }

    fn centre(&self) -> (f64, f64) {
        let c = f64::from(self.canvas()) / 2.0;
        (c + self.offset.0, c + self.offset.1)
    }

    /// Whether canvas point (x, y) shows the part turned by `angle`.
    fn hit(&self, shape: Shape, angle: f64, x: f64, y: f64) -> bool {
        let (cx, cy) = self.centre();
        let s = self.scale();
        let (dx, dy) = ((x - cx) / s, (y - cy) / s);
        let (sin, cos) = angle.sin_cos();
        shape.contains(cos * dx + sin * dy, -sin * dx + cos * dy)
    }

    /// The silhouette of the part turned by `angle` (radians), cropped
    /// around its centroid.
    pub fn mask(&self, shape: Shape, angle: f64) -> Mask {
        let n = self.canvas();
        let full = Mask::from_fn(n, n, |x, y| {
            self.hit(shape, angle, f64::from(x), f64::from(y))
        })
        .expect("canvas is not empty");
        let (cx, cy) = centroid(full.as_slice().iter().map(|&v| f64::from(v)), n);
        full.crop_centred(cx, cy, self.size, self.size)
            .expect("crop is not empty")
    }

    /// The grey coverage image (0..1, 4×4 supersampled) of the part turned
    /// by `angle`, cropped around its centroid.
    pub fn grey(&self, shape: Shape, angle: f64) -> Vec<f64> {
        let n = self.canvas();
        let sub = 4;
        let mut full = vec![0.0; (n * n) as usize];
        for y in 0..n {
            for x in 0..n {
                let mut hits = 0;
                for sy in 0..sub {
                    for sx in 0..sub {
                        let px = f64::from(x) - 0.5 + (f64::from(sx) + 0.5) / f64::from(sub);
                        let py = f64::from(y) - 0.5 + (f64::from(sy) + 0.5) / f64::from(sub);
                        hits += u32::from(self.hit(shape, angle, px, py));
                    }
                }
                full[(y * n + x) as usize] = f64::from(hits) / f64::from(sub * sub);
            }
        }
        let (cx, cy) = centroid(full.iter().copied(), n);
        crop(&full, n, cx, cy, self.size)
    }
}

/// Centroid (x̄, ȳ) of a square n×n image of weights.
fn centroid(pixels: impl Iterator<Item = f64>, n: u32) -> (f64, f64) {
    let (mut w, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (i, v) in pixels.enumerate() {
        let (x, y) = ((i as u32 % n) as f64, (i as u32 / n) as f64);
        w += v;
        sx += v * x;
        sy += v * y;
    }
    (sx / w, sy / w)
}

/// The same window as `Mask::crop_centred`, for grey images.
fn crop(full: &[f64], n: u32, cx: f64, cy: f64, size: u32) -> Vec<f64> {
    let x0 = cx.round() as i64 - i64::from(size / 2);
    let y0 = cy.round() as i64 - i64::from(size / 2);
    let mut out = vec![0.0; (size * size) as usize];
    for oy in 0..size {
        for ox in 0..size {
            let (sx, sy) = (x0 + i64::from(ox), y0 + i64::from(oy));
            if (0..i64::from(n)).contains(&sx) && (0..i64::from(n)).contains(&sy) {
                out[(oy * size + ox) as usize] = full[(sy * i64::from(n) + sx) as usize];
            }
        }
    }
    out
}

/// `views` angles over a full turn, `2πi/views`.
pub fn turn(views: usize) -> Vec<f64> {
    (0..views).map(|i| TAU * i as f64 / views as f64).collect()
}
