//! The sub-pixel outline as first written: every step a separate pass over
//! the window, each window sum taken pixel by pixel. The reference that the
//! property tests of the fast passes in the parent module are checked
//! against, bit for bit.

use super::super::input::rgb_bytes;
use super::{
    BAND, Coverage, GROW, LOW_THRESHOLD, PROFILE, PROFILE_STEP, Threshold, check_size, linear_table,
};
use crate::vision::{Mask, VisionError};
use image::RgbImage;

/// [`super::subpixel_area_and_coverage`], the reference way.
pub(super) fn area_and_coverage(
    image: &RgbImage,
    silhouette: &Mask,
    radius: u32,
    threshold: &Threshold,
) -> Result<(f64, Coverage), VisionError> {
    Ok(match Read::of(image, silhouette, radius)? {
        Some(r) => (r.area(silhouette), r.coverage(silhouette, threshold)),
        None => (0.0, Coverage::empty()),
    })
}

/// The window around a silhouette, mean-filtered once for both readings.
struct Read {
    win: Window,
    levels: Levels,
}

impl Read {
    /// `None` for an empty silhouette; errors as for [`subpixel_area()`].
    fn of(image: &RgbImage, silhouette: &Mask, radius: u32) -> Result<Option<Read>, VisionError> {
        let src = rgb_bytes(image)?;
        let (w, h) = (image.width() as usize, image.height() as usize);
        check_size(image, silhouette)?;
        Ok(Window::around(silhouette, w, h).map(|win| Read {
            levels: Levels::of(src, w, h, &win, radius as usize),
            win,
        }))
    }

    fn area(&self, silhouette: &Mask) -> f64 {
        let grown = grow(silhouette, &self.win, &self.levels);
        outline_area(&grown, &self.win, &self.levels)
    }

    fn coverage(&self, silhouette: &Mask, threshold: &Threshold) -> Coverage {
        let (win, levels) = (&self.win, &self.levels);
        let inside = window_of(silhouette, win);
        let mut histogram = [0u64; 256];
        for &v in &levels.srgb {
            histogram[v.round().clamp(0.0, 255.0) as usize] += 1;
        }
        let level = f32::from(threshold.resolve(&histogram));
        let near = dilate(&inside, win, BAND);
        let core = erode(&inside, win, BAND);
        let m = &levels.srgb;
        let mut values = vec![0.0f32; win.w * win.h];
        for wy in 1..win.h.saturating_sub(1) {
            for wx in 1..win.w.saturating_sub(1) {
                let i = wy * win.w + wx;
                values[i] = if core[i] != 0 {
                    1.0
                } else if near[i] == 0 {
                    0.0
                } else {
                    let gx = 0.5 * (m[i + 1] - m[i - 1]);
                    let gy = 0.5 * (m[i + win.w] - m[i - win.w]);
                    // A flat MaxDiff puts the crossing at infinity: the
                    // pixel is wholly on its side.
                    let g = gx.hypot(gy).max(1e-3);
                    (0.5 + (m[i] - level) / g).clamp(0.0, 1.0)
                };
            }
        }
        Coverage {
            x0: win.x0,
            y0: win.y0,
            width: win.w,
            height: win.h,
            values,
        }
    }
}

/// The window's part of `mask`: 1 for foreground.
fn window_of(mask: &Mask, win: &Window) -> Vec<u8> {
    let mw = mask.width() as usize;
    let data = mask.as_slice();
    let mut inside = vec![0u8; win.w * win.h];
    for wy in 0..win.h {
        let row = &data[(win.y0 + wy) * mw + win.x0..][..win.w];
        for (o, &v) in inside[wy * win.w..][..win.w].iter_mut().zip(row) {
            *o = u8::from(v != 0);
        }
    }
    inside
}

/// `mask` (window-sized, 1 for foreground) eroded by `by` pixels in the
/// Chebyshev metric.
fn erode(mask: &[u8], win: &Window, by: usize) -> Vec<u8> {
    let inverse: Vec<u8> = mask.iter().map(|&v| 1 - v).collect();
    dilate(&inverse, win, by).iter().map(|&v| 1 - v).collect()
}

/// The part of the image the measurement reads: the silhouette's bounding
/// box padded for the growth and the profiles, clipped to the image.
struct Window {
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
}

impl Window {
    fn around(mask: &Mask, w: usize, h: usize) -> Option<Window> {
        let data = mask.as_slice();
        let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
        for (y, row) in data.chunks_exact(w).enumerate() {
            if let (Some(a), Some(b)) = (
                row.iter().position(|&v| v != 0),
                row.iter().rposition(|&v| v != 0),
            ) {
                (x0, x1, y0, y1) = (x0.min(a), x1.max(b), y0.min(y), y);
            }
        }
        if x0 == usize::MAX {
            return None;
        }
        let pad = GROW + PROFILE.ceil() as usize + 2;
        let (x0, y0) = (x0.saturating_sub(pad), y0.saturating_sub(pad));
        let (x1, y1) = ((x1 + pad).min(w - 1), (y1 + pad).min(h - 1));
        Some(Window {
            x0,
            y0,
            w: x1 - x0 + 1,
            h: y1 - y0 + 1,
        })
    }
}

/// The window, mean-filtered: its MaxDiff in 8-bit sRGB values as the
/// front end sees it, and its linear-light colour for the edge profiles.
struct Levels {
    srgb: Vec<f32>,
    linear: Vec<[f32; 3]>,
}

impl Levels {
    fn of(src: &[u8], w: usize, h: usize, win: &Window, radius: usize) -> Levels {
        let lut = linear_table();
        let n = win.w * win.h;
        let (mut srgb, mut linear) = (vec![0.0f32; n], vec![[0.0f32; 3]; n]);
        let r = radius as isize;
        let clamp = |v: isize, n: usize| v.clamp(0, n as isize - 1) as usize;
        for wy in 0..win.h {
            for wx in 0..win.w {
                let (x, y) = ((win.x0 + wx) as isize, (win.y0 + wy) as isize);
                let (mut s, mut l) = ([0.0f32; 3], [0.0f32; 3]);
                for dy in -r..=r {
                    let row = clamp(y + dy, h) * w;
                    for dx in -r..=r {
                        let p = &src[(row + clamp(x + dx, w)) * 3..][..3];
                        for c in 0..3 {
                            s[c] += f32::from(p[c]);
                            l[c] += lut[usize::from(p[c])];
                        }
                    }
                }
                let spread = |v: [f32; 3]| v[0].max(v[1]).max(v[2]) - v[0].min(v[1]).min(v[2]);
                let count = ((2 * r + 1) * (2 * r + 1)) as f32;
                srgb[wy * win.w + wx] = spread(s) / count;
                linear[wy * win.w + wx] = l.map(|v| v / count);
            }
        }
        Levels { srgb, linear }
    }

    /// Bilinear linear-light colour at window coordinates, clamped to the
    /// window.
    fn linear_at(&self, win: &Window, x: f64, y: f64) -> [f64; 3] {
        let x = x.clamp(0.0, (win.w - 1) as f64);
        let y = y.clamp(0.0, (win.h - 1) as f64);
        let (xi, yi) = ((x as usize).min(win.w - 1), (y as usize).min(win.h - 1));
        let (x1, y1) = ((xi + 1).min(win.w - 1), (yi + 1).min(win.h - 1));
        let (fx, fy) = (x - xi as f64, y - yi as f64);
        let at = |x: usize, y: usize, c: usize| f64::from(self.linear[y * win.w + x][c]);
        std::array::from_fn(|c| {
            (at(xi, yi, c) * (1.0 - fx) + at(x1, yi, c) * fx) * (1.0 - fy)
                + (at(xi, y1, c) * (1.0 - fx) + at(x1, y1, c) * fx) * fy
        })
    }
}

/// The silhouette within the window, grown into part-coloured neighbours
/// (step 1 of the module docs): 1 for foreground.
fn grow(mask: &Mask, win: &Window, levels: &Levels) -> Vec<u8> {
    let mut inside = window_of(mask, win);
    let near = dilate(&inside, win, GROW);
    // The front end's cleanup drops the silhouette's outer ring, so a pixel
    // above the threshold next to it is still the part's own.
    let ring = dilate(&inside, win, 1);
    let low = f32::from(LOW_THRESHOLD);
    let high = outline_level(&inside, win, levels);
    for (i, o) in inside.iter_mut().enumerate() {
        let s = levels.srgb[i];
        if *o == 0 && near[i] != 0 && s > low && (s <= high || ring[i] != 0) {
            *o = 1;
        }
    }
    inside
}

/// The weakest sRGB MaxDiff on the outline of `mask` (window-sized, 1 for
/// foreground): every outline pixel passed the front end's threshold, and
/// the outline is where the weakest part pixels lie. Holes do not count:
/// a filled hole's pixels lie inside.
fn outline_level(mask: &[u8], win: &Window, levels: &Levels) -> f32 {
    let (w, h) = (win.w, win.h);
    let mut level = f32::MAX;
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let i = y * w + x;
            if mask[i] != 0
                && (mask[i - 1] == 0 || mask[i + 1] == 0 || mask[i - w] == 0 || mask[i + w] == 0)
            {
                level = level.min(levels.srgb[i]);
            }
        }
    }
    level
}

/// `mask` (window-sized, 1 for foreground) dilated by `by` pixels in the
/// Chebyshev metric: a running max along rows, then along columns.
fn dilate(mask: &[u8], win: &Window, by: usize) -> Vec<u8> {
    let dilate_1d = |line: &[u8]| -> Vec<u8> {
        (0..line.len())
            .map(|i| {
                let (a, b) = (i.saturating_sub(by), (i + by).min(line.len() - 1));
                line[a..=b].iter().copied().max().unwrap_or(0)
            })
            .collect()
    };
    let mut out = vec![0u8; win.w * win.h];
    for (o, row) in out.chunks_exact_mut(win.w).zip(mask.chunks_exact(win.w)) {
        o.copy_from_slice(&dilate_1d(row));
    }
    for wx in 0..win.w {
        let column: Vec<u8> = (0..win.h).map(|wy| out[wy * win.w + wx]).collect();
        for (wy, v) in dilate_1d(&column).into_iter().enumerate() {
            out[wy * win.w + wx] = v;
        }
    }
    out
}

/// One outline pixel of the grown silhouette with its edge placed: its
/// outward unit normal, and the edge's offset along it from the pixel's
/// centre (0.5: the pixel's own outer side).
struct Edge {
    nx: f64,
    ny: f64,
    offset: f64,
}

/// Every 4-connected outline pixel of `grown` with its edge at half
/// contrast (step 2 of the module docs); a pixel whose profile has no
/// crossing keeps its own outer side.
fn edges(grown: &[u8], win: &Window, levels: &Levels) -> Vec<Edge> {
    let (w, h) = (win.w as isize, win.h as isize);
    let fg =
        |x: isize, y: isize| x >= 0 && y >= 0 && x < w && y < h && grown[(y * w + x) as usize] != 0;
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !fg(x, y) || (fg(x - 1, y) && fg(x + 1, y) && fg(x, y - 1) && fg(x, y + 1)) {
                continue;
            }
            // The outward normal: towards the background of a 5 × 5
            // neighbourhood.
            let (mut nx, mut ny) = (0.0f64, 0.0f64);
            for dy in -2..=2 {
                for dx in -2..=2 {
                    if !fg(x + dx, y + dy) {
                        nx += dx as f64;
                        ny += dy as f64;
                    }
                }
            }
            let norm = nx.hypot(ny);
            if norm == 0.0 {
                continue;
            }
            let (nx, ny) = (nx / norm, ny / norm);
            let (cx, cy) = (x as f64, y as f64);
            let at = |s: f64| levels.linear_at(win, cx + s * nx, cy + s * ny);
            let offset = half_crossing(at).unwrap_or(0.5);
            out.push(Edge { nx, ny, offset });
        }
    }
    out
}

/// The grown silhouette's area with every outline pixel's stretch of
/// outline moved to its half-contrast edge.
fn outline_area(grown: &[u8], win: &Window, levels: &Levels) -> f64 {
    let count = grown.iter().filter(|&&v| v != 0).count() as f64;
    // The pixel's own outline lies half a pixel out; a 4-connected outline
    // has |nₓ| + |n_y| pixels per unit of length.
    edges(grown, win, levels)
        .iter()
        .map(|e| (e.offset - 0.5) / (e.nx.abs() + e.ny.abs()))
        .sum::<f64>()
        + count
}

/// The offset along a profile of colours (`at(s)`, s from −[`PROFILE`]
/// inside to +[`PROFILE`] outside) where the MaxDiff of the difference
/// from the outside colour falls through half its value inside, the crossing
/// nearest the pixel's outer edge (s = 0.5); `None` for a profile without
/// contrast or without a crossing.
pub(super) fn half_crossing(at: impl Fn(f64) -> [f64; 3]) -> Option<f64> {
    let outside = at(PROFILE);
    let distance = |c: [f64; 3]| {
        let d: [f64; 3] = std::array::from_fn(|k| c[k] - outside[k]);
        d[0].max(d[1]).max(d[2]) - d[0].min(d[1]).min(d[2])
    };
    let inside = distance(at(-PROFILE));
    // Less than one 8-bit step of linear light between the ends: no edge.
    if inside < 1.0 {
        return None;
    }
    let half = 0.5 * inside;
    let steps = (2.0 * PROFILE / PROFILE_STEP).round() as usize;
    let mut best: Option<f64> = None;
    let mut prev = inside;
    for k in 1..=steps {
        let s = -PROFILE + k as f64 * PROFILE_STEP;
        let v = distance(at(s));
        if prev >= half && v < half {
            let c = s - PROFILE_STEP + (prev - half) / (prev - v) * PROFILE_STEP;
            if best.is_none_or(|b| (c - 0.5).abs() < (b - 0.5).abs()) {
                best = Some(c);
            }
        }
        prev = v;
    }
    best
}

/// [`Coverage::centroid`], every pixel added.
pub(super) fn centroid(c: &Coverage) -> Option<nalgebra::Point2<f64>> {
    let (mut m, mut mx, mut my) = (0.0, 0.0, 0.0);
    for (v, row) in c.values.chunks_exact(c.width.max(1)).enumerate() {
        for (u, &value) in row.iter().enumerate() {
            let value = f64::from(value);
            m += value;
            mx += value * (c.x0 + u) as f64;
            my += value * (c.y0 + v) as f64;
        }
    }
    (m > 0.0).then(|| nalgebra::Point2::new(mx / m, my / m))
}
