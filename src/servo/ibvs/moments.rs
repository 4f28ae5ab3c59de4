//! The image moments of a silhouette in normalised image coordinates.

use super::*;

/// Moments of a dense silhouette in normalised image coordinates, up to
/// order three: area, centre of gravity and central moments.
///
/// The moments are ViSP's point samples (see the [module docs](super)): a
/// pixel with centre (u, v) contributes x<sup>p</sup>y<sup>q</sup>/(f<sub>x</sub>f<sub>y</sub>) with
/// x = (u − c<sub>x</sub>)/f<sub>x</sub>, y = (v − c<sub>y</sub>)/f<sub>y</sub>.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageMoments {
    /// a = m₀₀.
    pub area: f64,
    /// x<sub>g</sub> = m₁₀/m₀₀.
    pub xg: f64,
    /// y<sub>g</sub> = m₀₁/m₀₀.
    pub yg: f64,
    /// Central moments [μ₂₀, μ₁₁, μ₀₂, μ₃₀, μ₂₁, μ₁₂, μ₀₃].
    pub central: [f64; 7],
}

impl ImageMoments {
    /// The normalised moments of a silhouette's pixel moments; `None` when
    /// it is empty.
    pub fn from_moments(m: &Moments, k: &CameraIntrinsics) -> Option<Self> {
        let n = m.area();
        if n <= 0.0 {
            return None;
        }
        let raw = |p, q| m.raw(p, q).unwrap_or(0.0);
        // Point samples: take the pixel squares' terms back out.
        let (s10, s01) = (raw(1, 0), raw(0, 1));
        let s20 = raw(2, 0) - n / 12.0;
        let s11 = raw(1, 1);
        let s02 = raw(0, 2) - n / 12.0;
        let s30 = raw(3, 0) - s10 * 0.25;
        let s21 = raw(2, 1) - s01 / 12.0;
        let s12 = raw(1, 2) - s10 / 12.0;
        let s03 = raw(0, 3) - s01 * 0.25;
        let (ug, vg) = (s10 / n, s01 / n);
        // Central moments in pixels (per sample), then scaled.
        let m20 = s20 / n - ug * ug;
        let m11 = s11 / n - ug * vg;
        let m02 = s02 / n - vg * vg;
        let m30 = s30 / n - 3.0 * ug * (s20 / n) + 2.0 * ug.powi(3);
        let m21 = s21 / n - 2.0 * ug * (s11 / n) - vg * (s20 / n) + 2.0 * ug * ug * vg;
        let m12 = s12 / n - 2.0 * vg * (s11 / n) - ug * (s02 / n) + 2.0 * ug * vg * vg;
        let m03 = s03 / n - 3.0 * vg * (s02 / n) + 2.0 * vg.powi(3);
        let (fx, fy) = (k.fx, k.fy);
        let area = n / (fx * fy);
        let central = [
            area * m20 / (fx * fx),
            area * m11 / (fx * fy),
            area * m02 / (fy * fy),
            area * m30 / fx.powi(3),
            area * m21 / (fx * fx * fy),
            area * m12 / (fx * fy * fy),
            area * m03 / fy.powi(3),
        ];
        Some(Self {
            area,
            xg: (ug - k.cx) / fx,
            yg: (vg - k.cy) / fy,
            central,
        })
    }

    /// The moments of weighted point samples (x, y, w) in normalised
    /// coordinates: m<sub>pq</sub> = Σ w x<sup>p</sup>y<sup>q</sup>. `None` when the total weight is not
    /// positive.
    pub fn from_weighted_points(points: &[(f64, f64, f64)]) -> Option<Self> {
        let area: f64 = points.iter().map(|p| p.2).sum();
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        let xg = points.iter().map(|p| p.2 * p.0).sum::<f64>() / area;
        let yg = points.iter().map(|p| p.2 * p.1).sum::<f64>() / area;
        let mut central = [0.0; 7];
        for &(x, y, w) in points {
            let (dx, dy) = (x - xg, y - yg);
            let terms = [
                dx * dx,
                dx * dy,
                dy * dy,
                dx * dx * dx,
                dx * dx * dy,
                dx * dy * dy,
                dy * dy * dy,
            ];
            for (c, t) in central.iter_mut().zip(terms) {
                *c += w * t;
            }
        }
        Some(Self {
            area,
            xg,
            yg,
            central,
        })
    }

    /// The exact moments of a simple polygon (vertices in normalised
    /// coordinates, either orientation; ViSP's `DENSE_POLYGON`), by Green's
    /// theorem: m<sub>pq</sub> = 1/(p+1)·∮ x<sup>p+1</sup>y<sup>q</sup> dy, each edge integrated exactly
    /// by three-point Gauss–Legendre. `None` for fewer than three vertices
    /// or a degenerate (zero-area) polygon.
    pub fn from_polygon(vertices: &[Point2<f64>]) -> Option<Self> {
        if vertices.len() < 3 {
            return None;
        }
        // Gauss–Legendre nodes and weights on [0, 1].
        let r = (0.6f64).sqrt() / 2.0;
        let nodes = [
            (0.5 - r, 5.0 / 18.0),
            (0.5, 8.0 / 18.0),
            (0.5 + r, 5.0 / 18.0),
        ];
        // Raw moments [m00, m10, m01, m20, m11, m02, m30, m21, m12, m03].
        const PQ: [(i32, i32); 10] = [
            (0, 0),
            (1, 0),
            (0, 1),
            (2, 0),
            (1, 1),
            (0, 2),
            (3, 0),
            (2, 1),
            (1, 2),
            (0, 3),
        ];
        let mut m = [0.0; 10];
        for (k, a) in vertices.iter().enumerate() {
            let b = vertices[(k + 1) % vertices.len()];
            let dy = b.y - a.y;
            for &(t, w) in &nodes {
                let (x, y) = (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
                for (v, &(p, q)) in m.iter_mut().zip(&PQ) {
                    *v += w * dy * x.powi(p + 1) * y.powi(q) / f64::from(p + 1);
                }
            }
        }
        if !(m[0].abs() > 0.0 && m[0].is_finite()) {
            return None;
        }
        let sign = m[0].signum();
        let [m00, m10, m01, m20, m11, m02, m30, m21, m12, m03] = m.map(|v| v * sign);
        let (xg, yg) = (m10 / m00, m01 / m00);
        let central = [
            m20 - m10 * xg,
            m11 - m10 * yg,
            m02 - m01 * yg,
            m30 - 3.0 * xg * m20 + 2.0 * m00 * xg.powi(3),
            m21 - 2.0 * xg * m11 - yg * m20 + 2.0 * m00 * xg * xg * yg,
            m12 - 2.0 * yg * m11 - xg * m02 + 2.0 * m00 * xg * yg * yg,
            m03 - 3.0 * yg * m02 + 2.0 * m00 * yg.powi(3),
        ];
        Some(Self {
            area: m00,
            xg,
            yg,
            central,
        })
    }

    /// The central moment μ<sub>pq</sub> for p + q ≤ 3 (μ₀₀ = a, μ₁₀ = μ₀₁ = 0);
    /// 0 beyond.
    pub fn mu(&self, p: u32, q: u32) -> f64 {
        let c = &self.central;
        match (p, q) {
            (0, 0) => self.area,
            (2, 0) => c[0],
            (1, 1) => c[1],
            (0, 2) => c[2],
            (3, 0) => c[3],
            (2, 1) => c[4],
            (1, 2) => c[5],
            (0, 3) => c[6],
            _ => 0.0,
        }
    }
}
