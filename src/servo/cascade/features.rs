//! The perspective features of a view: what the cascade's perspective
//! stage reads the tilt from ([`PerspectiveFeatures`]).

use super::*;

/// Columns and rows of the texture grid.
pub(super) const GRID: (usize, usize) = (4, 3);

/// Pixels around the silhouette left out of the texture measure.
pub(super) const TEXTURE_MARGIN: usize = 4;

/// Number of perspective features: centroid (2), √area, seven normalised
/// central moments, and the texture grid.
pub(super) const FEATURES: usize = 10 + GRID.0 * GRID.1;

/// The perspective features of one image (see the [module docs](super)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerspectiveFeatures {
    /// Centroid x, y and √area of the silhouette (pixels), its normalised
    /// central moments η₂₀, η₁₁, η₀₂, η₃₀, η₂₁, η₁₂, η₀₃, then the
    /// log mean grey-level gradient of the table in each cell of a 4 × 3
    /// grid (row-major), relative to the mean over the cells.
    pub values: Vec<f64>,
}

impl PerspectiveFeatures {
    /// The features of `image` with the part's silhouette `mask`; `None`
    /// without a part, or when the images differ in size.
    pub fn of(image: &RgbImage, mask: &Mask) -> Option<Self> {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        if image.width() as usize != w || image.height() as usize != h || w < 3 || h < 3 {
            return None;
        }
        let m = Moments::of(mask);
        let c = m.centroid()?;
        let area = m.area();
        let data = mask.as_slice();
        // Central moments up to the third order.
        let mut mu = [[0.0f64; 4]; 4];
        for (i, _) in data.iter().enumerate().filter(|(_, v)| **v != 0) {
            let x = (i % w) as f64 - c.x;
            let y = (i / w) as f64 - c.y;
            let (x2, y2) = (x * x, y * y);
            mu[2][0] += x2;
            mu[1][1] += x * y;
            mu[0][2] += y2;
            mu[3][0] += x2 * x;
            mu[2][1] += x2 * y;
            mu[1][2] += x * y2;
            mu[0][3] += y2 * y;
        }
        let mut values = Vec::with_capacity(FEATURES);
        values.extend([c.x, c.y, area.sqrt()]);
        for (p, q) in [(2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3)] {
            values.push(mu[p][q] / area.powf(1.0 + (p + q) as f64 / 2.0));
        }
        values.extend(texture(image, mask)?);
        values
            .iter()
            .all(|v| v.is_finite())
            .then_some(Self { values })
    }
}

/// The silhouette grown by [`TEXTURE_MARGIN`] pixels (separable max).
pub(super) fn grown(mask: &Mask) -> Vec<bool> {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let d = mask.as_slice();
    let r = TEXTURE_MARGIN;
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let (lo, hi) = (x.saturating_sub(r), (x + r).min(w - 1));
            rows[y * w + x] = (lo..=hi).any(|u| d[y * w + u] != 0);
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h {
        let (lo, hi) = (y.saturating_sub(r), (y + r).min(h - 1));
        for x in 0..w {
            out[y * w + x] = (lo..=hi).any(|v| rows[v * w + x]);
        }
    }
    out
}

/// Log mean gradient magnitude over mean grey level per grid cell, away
/// from the silhouette, relative to the mean over the cells; `None` when a
/// cell has no table left in it.
pub(super) fn texture(image: &RgbImage, mask: &Mask) -> Option<Vec<f64>> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let grey: Vec<f64> = image
        .pixels()
        .map(|p| p.0.iter().map(|&v| f64::from(v)).sum())
        .collect();
    let part = grown(mask);
    let cells = GRID.0 * GRID.1;
    let (mut gradient, mut level) = (vec![0.0; cells], vec![0.0; cells]);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            if part[i] {
                continue;
            }
            let gx = grey[i + 1] - grey[i - 1];
            let gy = grey[i + w] - grey[i - w];
            let k = (y * GRID.1 / h) * GRID.0 + x * GRID.0 / w;
            gradient[k] += (gx * gx + gy * gy).sqrt();
            level[k] += grey[i];
        }
    }
    let logs = gradient
        .iter()
        .zip(&level)
        .map(|(g, l)| (*g > 0.0 && *l > 0.0).then(|| (g / l).ln()))
        .collect::<Option<Vec<f64>>>()?;
    let mean = logs.iter().sum::<f64>() / cells as f64;
    Some(logs.into_iter().map(|v| v - mean).collect())
}
