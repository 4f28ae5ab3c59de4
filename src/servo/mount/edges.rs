//! The edge field the [mount check](super) registers: the smoothed
//! colour gradient (the channels' structure tensor) at half resolution as
//! a doubled-angle vector, and the
//! normalised correlation of a template with it.

use image::RgbImage;

/// The Sobel magnitude (the root of the channels' mean squared Sobel
/// gradient, 8-bit, at half resolution) at which an edge counts half: about a 10-level step, far below a finger's edge
/// against the table and near the table's own texture.
const CONTRAST: f32 = 40.0;

/// The edge field of an image at half resolution: two values a pixel
/// (the doubled-angle colour gradient, its length the contrast saturated
/// by [`CONTRAST`]), row by row.
pub(super) struct EdgeField {
    pub(super) w: usize,
    pub(super) h: usize,
    pub(super) v: Vec<f32>,
}

impl EdgeField {
    /// The field of `image`, its columns up to `columns` (half resolution)
    /// only.
    pub(super) fn of(image: &RgbImage, columns: usize) -> Self {
        let (w, h) = ((image.width() / 2) as usize, (image.height() / 2) as usize);
        let w = w.min(columns);
        // Half resolution by 2 × 2 means of each channel: the sensor's
        // noise averages, and the search is four times cheaper.
        let mut rgb = vec![[0f32; 3]; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = [0f32; 3];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = image.get_pixel((2 * x + dx) as u32, (2 * y + dy) as u32).0;
                    for (s, v) in s.iter_mut().zip(p) {
                        *s += f32::from(v);
                    }
                }
                rgb[y * w + x] = s.map(|v| v / 4.0);
            }
        }
        let mut raw = vec![0f32; 2 * w * h];
        let at = |x: usize, y: usize, c: usize| rgb[y * w + x][c];
        for y in 1..h.saturating_sub(1) {
            for x in 1..w.saturating_sub(1) {
                // The colour structure tensor: each channel's Sobel
                // gradient's outer product, averaged over the channels. A
                // grey finger in the arm's shadow on a beige or brown table
                // has nearly the table's luminance but not its colour: in
                // luminance alone its fingertip's edge fades there and the
                // shadow's edge takes the fit (on beige a turn of 0.49° read
                // with the mount unchanged). On a grey image, where the
                // channels agree, this is the luminance's tensor.
                let (mut jxx, mut jyy, mut jxy) = (0f32, 0f32, 0f32);
                for c in 0..3 {
                    let gx = (at(x + 1, y - 1, c) + 2.0 * at(x + 1, y, c) + at(x + 1, y + 1, c))
                        - (at(x - 1, y - 1, c) + 2.0 * at(x - 1, y, c) + at(x - 1, y + 1, c));
                    let gy = (at(x - 1, y + 1, c) + 2.0 * at(x, y + 1, c) + at(x + 1, y + 1, c))
                        - (at(x - 1, y - 1, c) + 2.0 * at(x, y - 1, c) + at(x + 1, y - 1, c));
                    jxx += gx * gx;
                    jyy += gy * gy;
                    jxy += gx * gy;
                }
                let m2 = (jxx + jyy) / 3.0;
                if m2 > 0.0 {
                    // The edge's orientation, weighted by a contrast that
                    // saturates: a finger edge counts whether the light or
                    // a shadow behind it makes it strong or weak.
                    let m = m2.sqrt();
                    let weight = m / (m + CONTRAST) / m2;
                    raw[2 * (y * w + x)] = (jxx - jyy) / 3.0 * weight;
                    raw[2 * (y * w + x) + 1] = 2.0 * jxy / 3.0 * weight;
                }
            }
        }
        // A 3 × 3 mean of the doubled-angle field (a structure tensor):
        // the table's texture has every orientation and averages out, the
        // fingers' straight edges keep theirs.
        let mut v = vec![0f32; 2 * w * h];
        for y in 1..h.saturating_sub(1) {
            for x in 1..w.saturating_sub(1) {
                for c in 0..2 {
                    let mut s = 0.0;
                    for yy in y - 1..=y + 1 {
                        for xx in x - 1..=x + 1 {
                            s += raw[2 * (yy * w + xx) + c];
                        }
                    }
                    v[2 * (y * w + x) + c] = s / 9.0;
                }
            }
        }
        Self { w, h, v }
    }

    /// The magnitude of the field at each pixel.
    pub(super) fn magnitudes(&self) -> impl Iterator<Item = f32> + '_ {
        self.v.chunks_exact(2).map(|p| p[0].hypot(p[1]))
    }

    /// The field at half this resolution (means of 2 × 2).
    pub(super) fn halved(&self) -> Self {
        let (v, w, h) = halve(&self.v, self.w, self.h);
        Self { w, h, v }
    }

    pub(super) fn get(&self, x: isize, y: isize) -> [f32; 2] {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            return [0.0; 2];
        }
        let i = 2 * (y as usize * self.w + x as usize);
        [self.v[i], self.v[i + 1]]
    }
}

/// Sum of squares of a field.
pub(super) fn energy(field: &[f32]) -> f64 {
    field.iter().map(|&v| f64::from(v) * f64::from(v)).sum()
}

/// The template `t` (at `x0`, `y0`, `w` × `h` of the field's grid) against
/// `field` displaced by (`dx`, `dy`) and sheared along y by `shear` (y
/// pixels per x pixel from the template's middle column): normalised
/// correlation over the template's edges.
#[allow(clippy::too_many_arguments)]
pub(super) fn score(
    t: &[f32],
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    field: &EdgeField,
    d: (isize, isize),
    shear: f64,
) -> f64 {
    let (mut cross, mut tt, mut ff) = (0f64, 0f64, 0f64);
    for x in 0..w {
        let sx = (x0 + x) as isize + d.0;
        let offset = shear * (x as f64 - w as f64 / 2.0);
        let (whole, frac) = (offset.floor() as isize, offset.fract() as f32);
        for y in 0..h {
            let i = 2 * (y * w + x);
            let (a, b) = (t[i], t[i + 1]);
            // Only where the template has edges: clutter and texture
            // elsewhere in the strip do not count.
            if a == 0.0 && b == 0.0 {
                continue;
            }
            let sy = (y0 + y) as isize + d.1 + whole;
            let [c0, e0] = field.get(sx, sy);
            let [c1, e1] = field.get(sx, sy + 1);
            let (c, e) = (c0 + frac * (c1 - c0), e0 + frac * (e1 - e0));
            cross += f64::from(a * c + b * e);
            tt += f64::from(a * a + b * b);
            ff += f64::from(c * c + e * e);
        }
    }
    let n = (tt * ff).sqrt();
    if n > 0.0 { cross / n } else { 0.0 }
}

/// A two-channel field of `w` × `h` at half the resolution: the means of
/// 2 × 2, the odd last row and column dropped. Returns it with its size.
pub(super) fn halve(field: &[f32], w: usize, h: usize) -> (Vec<f32>, usize, usize) {
    let (hw, hh) = (w / 2, h / 2);
    let mut v = vec![0f32; 2 * hw * hh];
    for y in 0..hh {
        for x in 0..hw {
            for c in 0..2 {
                let mut s = 0.0;
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    s += field[2 * ((2 * y + dy) * w + 2 * x + dx) + c];
                }
                v[2 * (y * hw + x) + c] = s / 4.0;
            }
        }
    }
    (v, hw, hh)
}

#[cfg(test)]
mod tests {
    use super::EdgeField;
    use crate::servo::mount::teaching::CLEAR_EDGE;
    use image::{Rgb, RgbImage};

    /// A grey finger's edge against a beige table of its luminance (within
    /// 1 of 255): in luminance alone nearly no edge, in colour a clear one.
    #[test]
    fn a_grey_edge_on_a_table_of_its_luminance_is_an_edge() {
        let (grey, beige) = (Rgb([101, 101, 101]), Rgb([146, 90, 40]));
        let half =
            |right: Rgb<u8>| RgbImage::from_fn(64, 32, |x, _| if x < 32 { grey } else { right });
        let length = |f: &EdgeField, x: isize| {
            let [a, b] = f.get(x, 8);
            a.hypot(b)
        };
        let edge = EdgeField::of(&half(beige), 32);
        assert!(length(&edge, 16) > CLEAR_EDGE, "{}", length(&edge, 16));
        // Away from the edge, and on a uniform image, nothing.
        assert_eq!(length(&edge, 24), 0.0);
        let flat = EdgeField::of(&half(grey), 32);
        assert!(flat.magnitudes().all(|m| m == 0.0));
    }
}
