//! The area of a silhouette with its outline placed to a fraction of a
//! pixel: the height cue (§4.2, "Height Perception") made blind to focus
//! and light.
//!
//! A thresholded silhouette ends where the colourfulness falls below the
//! threshold, and where that is depends on more than the part: a defocused
//! camera spreads every edge, so a threshold above half an edge's contrast
//! cuts the silhouette inwards (by about a pixel at a blur of 2 px, which
//! reads as 2 mm of height at the 70 mm approach); a dimmer light lowers a
//! shaded flank towards the threshold, so a small part's flanks come and
//! go. Both move the area M₀₀ that codes height, and with it the pose the
//! servo settles at.
//!
//! [`subpixel_area()`] measures the area where the outline physically is:
//! 1. **The whole colourful region.** The silhouette grows by up to
//!    [`GROW`] pixels into every neighbour whose MaxDiff (of the
//!    mean-filtered image, as the front end sees it) lies above
//!    [`LOW_THRESHOLD`] but not above the front end's own threshold: dark
//!    flanks and the spread of a blurred edge join it, while a pixel above
//!    the threshold outside the silhouette belongs to another part and
//!    stays out.
//! 2. **Each outline pixel's edge at half its contrast, in linear light.**
//!    Across each outline pixel, along the outward normal of the grown
//!    silhouette, the mean-filtered linear-light colour is read from
//!    [`PROFILE`] pixels inside to [`PROFILE`] pixels outside, and the
//!    profile is the colourfulness of its difference from the outside
//!    colour: MaxDiff (eq. 1) of c − c_out. Blur and a change of light
//!    intensity act linearly on linear-light colours, and a pixel that an
//!    edge splits between part colour A and background colour B has
//!    colour αA + (1 − α)B, whose difference from B is α(A − B): its
//!    MaxDiff is α·MaxDiff(A − B), whatever the two colours. (MaxDiff of
//!    the colour itself is linear in α only against a grey background; a
//!    shadow tinted by a white-balanced coloured light is not grey.) Like
//!    eq. 1 it ignores brightness, so a part's darker flank still counts as
//!    part. So the profile is the part's own edge, blurred and scaled, and
//!    its crossing of half the contrast between the ends does not move
//!    with either. The crossing nearest the pixel's outer edge moves that
//!    pixel's stretch of outline in or out.
//!
//! The area is the grown silhouette's pixel count plus, for every outline
//! pixel, its edge offset times its length of outline (1 / (|nₓ| + |n_y|)
//! for a 4-connected outline with unit normal n).
//!
//! Measured on the simulated cell at the goal pose, 70 mm above the part
//! (the appearances of `tests/sim/appearance.rs`; the cube, the 3-hole
//! slat and the nut, white-balanced as the state encoder does): the
//! height this area codes moves by at most 0.24 mm under defocus of
//! 1–2 px, intensity ×0.5 and ×1.5, a warm or low light and sensor noise,
//! where the thresholded area's moved by up to 3.9 mm.
//!
//! [`subpixel_coverage`] gives the same silhouette as an image for the
//! appearance-based orientation code: each pixel's share of the region
//! above the front end's threshold, its boundary anti-aliased between
//! pixels, so that the code follows a turn of a fraction of a pixel at the
//! part's rim.
//!
//! The sRGB transfer is assumed for the camera's 8-bit values (as for
//! nearly every colour camera's output); only the edge placement uses it.
//!
//! ```
//! use eyeinhand::image::{Rgb, RgbImage};
//! use eyeinhand::vision::{Preprocessor, subpixel_area};
//!
//! // A red disc of radius 20 px on a grey table.
//! let image = RgbImage::from_fn(80, 80, |x, y| {
//!     let r = ((x as f64 - 40.0).powi(2) + (y as f64 - 40.0).powi(2)).sqrt();
//!     if r < 20.0 { Rgb([200, 40, 40]) } else { Rgb([120, 120, 120]) }
//! });
//! let mask = Preprocessor::default().silhouette(&image)?;
//! let area = subpixel_area(&image, &mask, 1)?;
//! let disc = std::f64::consts::PI * 20.0 * 20.0;
//! assert!((area - disc).abs() < 0.01 * disc, "{area} vs {disc}");
//! // The front end's cleanup has taken a ring off the silhouette.
//! assert!((mask.count() as f64) < disc - 100.0);
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::input::rgb_bytes;
use super::{Mask, Threshold, VisionError};
use image::RgbImage;
use std::sync::OnceLock;

/// MaxDiff (8-bit, of the mean-filtered image) above which a pixel next to
/// the silhouette is still part-coloured: 30, the front end's default
/// Otsu floor — above the grey table's texture and sensor noise after the
/// mean filter and above the tint a white balance leaves in a shadow lit
/// only by the ambient light (at 20 the growth crept into the shadows of
/// a warm light and the height moved by 0.6 mm), below the shaded flanks
/// of the catalogue's parts.
pub const LOW_THRESHOLD: u8 = 30;

/// How far, in pixels, the silhouette grows into part-coloured neighbours:
/// 4, the spread of a 2 px defocus blur.
pub const GROW: usize = 4;

/// How far inside and outside each outline pixel the edge profile is read,
/// pixels: 6, beyond the grown outline and the spread of a blurred edge.
pub const PROFILE: f64 = 6.0;

/// The profile is read every this many pixels.
const PROFILE_STEP: f64 = 0.5;

/// The area, in pixels, of `silhouette` (a silhouette of `image` that the
/// front end cut after a mean filter of `radius`; holes filled or not)
/// inside its outline placed at sub-pixel precision; see the module docs.
/// An empty silhouette has area 0.
///
/// The front end's threshold is read off the silhouette itself: the
/// weakest MaxDiff on its outline, which passed it.
///
/// Errors: a zero-sized image or a buffer of the wrong length, a
/// silhouette of another size than the image, or a radius above
/// [`MAX_MEAN_RADIUS`](super::MAX_MEAN_RADIUS).
pub fn subpixel_area(image: &RgbImage, silhouette: &Mask, radius: u32) -> Result<f64, VisionError> {
    Ok(match Read::of(image, silhouette, radius)? {
        Some(r) => r.area(silhouette),
        None => 0.0,
    })
}

/// [`subpixel_area()`] and [`subpixel_coverage`] of the same silhouette
/// from one pass over its window: what the state encoder reads per frame.
pub fn subpixel_area_and_coverage(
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
        super::filter::check_radius(radius)?;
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

/// How far, in pixels, from the silhouette's outline [`subpixel_coverage`]
/// looks for the threshold's crossing: 2, the outer ring the front end's
/// cleanup removes and one more.
const BAND: usize = 2;

/// A silhouette as coverage: each pixel's share, in [0, 1], of the region
/// inside the front end's threshold, with the boundary placed between
/// pixels; read over a window of the image (0 outside it). See
/// [`subpixel_coverage`].
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    x0: usize,
    y0: usize,
    width: usize,
    height: usize,
    values: Vec<f32>,
}

impl Coverage {
    fn empty() -> Coverage {
        Coverage {
            x0: 0,
            y0: 0,
            width: 0,
            height: 0,
            values: Vec::new(),
        }
    }

    /// The coverage of image pixel (x, y); 0 outside the window.
    pub fn at(&self, x: i64, y: i64) -> f32 {
        let (Ok(x), Ok(y)) = (usize::try_from(x), usize::try_from(y)) else {
            return 0.0;
        };
        match (x.checked_sub(self.x0), y.checked_sub(self.y0)) {
            (Some(u), Some(v)) if u < self.width && v < self.height => {
                self.values[v * self.width + u]
            }
            _ => 0.0,
        }
    }

    /// The sum of the coverage, in pixels.
    pub fn area(&self) -> f64 {
        self.values.iter().map(|&v| f64::from(v)).sum()
    }

    /// The coverage's centre of gravity in image pixels; `None` when it is
    /// empty.
    pub fn centroid(&self) -> Option<nalgebra::Point2<f64>> {
        let (mut m, mut mx, mut my) = (0.0, 0.0, 0.0);
        for (v, row) in self.values.chunks_exact(self.width.max(1)).enumerate() {
            for (u, &c) in row.iter().enumerate() {
                let c = f64::from(c);
                m += c;
                mx += c * (self.x0 + u) as f64;
                my += c * (self.y0 + v) as f64;
            }
        }
        (m > 0.0).then(|| nalgebra::Point2::new(mx / m, my / m))
    }
}

/// The coverage of `silhouette`, a silhouette of `image` that the front
/// end cut after a mean filter of `radius` at `threshold`: the region
/// where the mean-filtered MaxDiff (eq. 1) lies above the threshold, with
/// its boundary anti-aliased. Each pixel within two pixels of the
/// silhouette's outline is covered by clamp(½ + (m − t) / |∇m|, 0, 1):
/// its signed distance to the threshold's crossing, from the MaxDiff m,
/// the threshold t and the MaxDiff's gradient there. Pixels deeper inside
/// count 1, farther outside 0, and another part beyond the band stays out.
///
/// The threshold is resolved as the front end does (Otsu's over the
/// MaxDiff histogram for [`Threshold::Otsu`]), but over the window the
/// silhouette and its surroundings fill, not the whole image.
///
/// Why: a thresholded silhouette moves in whole pixels, so a small part's
/// appearance-based orientation code (§5) jumps by tenths of a degree as
/// its edges cross pixel centres. The coverage moves continuously, and so
/// does a code read from it, as far as the image's own pixels integrate
/// the light over their area (a camera's do; a renderer's need
/// multisampling).
///
/// An empty silhouette gives an empty coverage. Errors as for
/// [`subpixel_area()`].
pub fn subpixel_coverage(
    image: &RgbImage,
    silhouette: &Mask,
    radius: u32,
    threshold: &Threshold,
) -> Result<Coverage, VisionError> {
    Ok(match Read::of(image, silhouette, radius)? {
        Some(r) => r.coverage(silhouette, threshold),
        None => Coverage::empty(),
    })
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

/// The silhouette must be the image's size.
fn check_size(image: &RgbImage, silhouette: &Mask) -> Result<(), VisionError> {
    if (silhouette.width(), silhouette.height()) != (image.width(), image.height()) {
        return Err(VisionError::InvalidParameter {
            name: "silhouette size",
            value: format!("{}×{}", silhouette.width(), silhouette.height()),
            expected: "the image's size",
        });
    }
    Ok(())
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

/// Linear light of each 8-bit sRGB value, scaled to [0, 255].
fn linear_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let c = i as f64 / 255.0;
            let l = if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            };
            (255.0 * l) as f32
        })
    })
}

/// Radius up to which each window pixel's mean is summed tap by tap, in
/// the order every taught model was read with; above it (to
/// [`MAX_MEAN_RADIUS`](super::MAX_MEAN_RADIUS)) running sums make the work
/// two passes over the window whatever the radius, instead of (2r + 1)²
/// taps a pixel.
const TAPS_UP_TO: usize = 4;

impl Levels {
    fn of(src: &[u8], w: usize, h: usize, win: &Window, radius: usize) -> Levels {
        let lut = linear_table();
        let sums = if radius <= TAPS_UP_TO {
            tap_sums(src, w, h, win, radius, lut)
        } else {
            running_sums(src, w, h, win, radius, lut)
        };
        let count = ((2 * radius + 1) * (2 * radius + 1)) as f32;
        let spread = |v: [f32; 3]| v[0].max(v[1]).max(v[2]) - v[0].min(v[1]).min(v[2]);
        let (srgb, linear) = sums
            .into_iter()
            .map(|(s, l)| (spread(s) / count, l.map(|v| v / count)))
            .unzip();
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

/// Per window pixel, the sums of the sRGB values and of their linear light
/// over the (2r + 1)² box around it (edges clamped), tap by tap.
fn tap_sums(
    src: &[u8],
    w: usize,
    h: usize,
    win: &Window,
    radius: usize,
    lut: &[f32; 256],
) -> Vec<([f32; 3], [f32; 3])> {
    let r = radius as isize;
    let clamp = |v: isize, n: usize| v.clamp(0, n as isize - 1) as usize;
    let mut out = Vec::with_capacity(win.w * win.h);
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
            out.push((s, l));
        }
    }
    out
}

/// [`tap_sums`] by running sums along the rows, then down the columns
/// (the same sums, rounded otherwise).
fn running_sums(
    src: &[u8],
    w: usize,
    h: usize,
    win: &Window,
    radius: usize,
    lut: &[f32; 256],
) -> Vec<([f32; 3], [f32; 3])> {
    let side = 2 * radius + 1;
    let clamp = |v: usize, n: usize| (v.saturating_sub(radius)).min(n - 1);
    // Row sums of the window's columns for every row the boxes reach:
    // six channels (sRGB, then linear light).
    let rows = win.h + 2 * radius;
    let mut across = vec![[0.0f64; 6]; rows * win.w];
    let mut prefix = vec![[0.0f64; 6]; win.w + 2 * radius + 1];
    for j in 0..rows {
        let row = clamp(win.y0 + j, h) * w;
        for k in 0..win.w + 2 * radius {
            let p = &src[(row + clamp(win.x0 + k, w)) * 3..][..3];
            let mut next = prefix[k];
            for c in 0..3 {
                next[c] += f64::from(p[c]);
                next[3 + c] += f64::from(lut[usize::from(p[c])]);
            }
            prefix[k + 1] = next;
        }
        for wx in 0..win.w {
            across[j * win.w + wx] = std::array::from_fn(|c| prefix[wx + side][c] - prefix[wx][c]);
        }
    }
    let mut out = vec![([0.0f32; 3], [0.0f32; 3]); win.w * win.h];
    let mut down = vec![[0.0f64; 6]; rows + 1];
    for wx in 0..win.w {
        for j in 0..rows {
            let v = across[j * win.w + wx];
            down[j + 1] = std::array::from_fn(|c| down[j][c] + v[c]);
        }
        for wy in 0..win.h {
            let sum: [f64; 6] = std::array::from_fn(|c| down[wy + side][c] - down[wy][c]);
            out[wy * win.w + wx] = (
                std::array::from_fn(|c| sum[c] as f32),
                std::array::from_fn(|c| sum[3 + c] as f32),
            );
        }
    }
    out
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
fn half_crossing(at: impl Fn(f64) -> [f64; 3]) -> Option<f64> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        #[test]
        fn running_sums_are_the_tap_sums(
            (w, h) in (1usize..24, 1usize..24),
            window in (0usize..24, 0usize..24, 1usize..24, 1usize..24),
            radius in 0usize..12,
            seed in any::<u64>(),
        ) {
            let mut state = seed | 1;
            let src: Vec<u8> = (0..w * h * 3)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    state as u8
                })
                .collect();
            let (x0, y0) = (window.0 % w, window.1 % h);
            let win = Window {
                x0,
                y0,
                w: window.2.min(w - x0),
                h: window.3.min(h - y0),
            };
            let lut = linear_table();
            let taps = tap_sums(&src, w, h, &win, radius, lut);
            let running = running_sums(&src, w, h, &win, radius, lut);
            for ((s, l), (rs, rl)) in taps.iter().zip(&running) {
                prop_assert_eq!(s, rs);
                for c in 0..3 {
                    prop_assert!((l[c] - rl[c]).abs() <= 1e-5 * l[c].max(1.0), "{l:?} {rl:?}");
                }
            }
        }
    }

    /// A coloured square of side `side` at sub-pixel offset, on grey,
    /// optionally blurred (in linear light) by a box of `blur` pixels.
    fn square(side: f64, offset: f64, blur: usize) -> RgbImage {
        let lut = linear_table();
        let cover = |x: f64, y: f64| {
            let lo = 30.0 + offset;
            let hi = lo + side;
            let f = |p: f64| (p + 1.0).min(hi) - p.max(lo);
            f(x).clamp(0.0, 1.0) * f(y).clamp(0.0, 1.0)
        };
        let part = [lut[30], lut[60], lut[200]];
        let table = lut[128];
        let lin = |x: i64, y: i64| -> [f32; 3] {
            let a = cover(x as f64, y as f64) as f32;
            part.map(|p| a * p + (1.0 - a) * table)
        };
        let to_srgb = |l: f32| -> u8 {
            (0u8..=255)
                .min_by(|&a, &b| {
                    (lut[a as usize] - l)
                        .abs()
                        .total_cmp(&(lut[b as usize] - l).abs())
                })
                .unwrap_or(0)
        };
        let b = blur as i64;
        RgbImage::from_fn(120, 120, |x, y| {
            let mut s = [0.0f32; 3];
            for dy in -b..=b {
                for dx in -b..=b {
                    let p = lin(x as i64 + dx, y as i64 + dy);
                    for c in 0..3 {
                        s[c] += p[c];
                    }
                }
            }
            let n = ((2 * b + 1) * (2 * b + 1)) as f32;
            Rgb(s.map(|v| to_srgb(v / n)))
        })
    }

    fn measure(image: &RgbImage) -> f64 {
        let mask = crate::vision::Preprocessor::default()
            .silhouette(image)
            .unwrap();
        subpixel_area(image, &mask, 1).unwrap()
    }

    #[test]
    fn a_square_measures_its_true_area_sharp_and_blurred() {
        for offset in [0.0, 0.3, 0.7] {
            for blur in [0, 1, 2] {
                let side = 40.0;
                let area = measure(&square(side, offset, blur));
                assert!(
                    (area - side * side).abs() < 0.01 * side * side,
                    "offset {offset}, blur {blur}: {area}"
                );
            }
        }
    }

    #[test]
    fn the_area_follows_the_outline_to_a_fraction_of_a_pixel() {
        let a = measure(&square(40.0, 0.0, 1));
        let b = measure(&square(40.5, 0.0, 1));
        // 40.5² − 40² = 40.25 px.
        assert!(((b - a) - 40.25).abs() < 8.0, "{}", b - a);
    }

    #[test]
    fn the_coverage_follows_a_sub_pixel_offset_and_keeps_the_area() {
        let cover = |image: &RgbImage| {
            let mask = crate::vision::Preprocessor::default()
                .silhouette(image)
                .unwrap();
            subpixel_coverage(image, &mask, 1, &Threshold::default()).unwrap()
        };
        let side = 40.0;
        for blur in [0, 1, 2] {
            let at_zero = cover(&square(side, 0.0, blur));
            let c0 = at_zero.centroid().unwrap();
            for offset in [0.3, 0.7] {
                let c = cover(&square(side, offset, blur));
                let moved = c.centroid().unwrap() - c0;
                assert!(
                    (moved.x - offset).abs() < 0.05 && (moved.y - offset).abs() < 0.05,
                    "blur {blur}, offset {offset}: moved {moved:?}"
                );
                // The threshold's crossing moves inwards under a blur (the
                // reason the height cue is `subpixel_area`), so only the
                // sharp square keeps its area.
                assert!(
                    blur > 0 || (c.area() - side * side).abs() < 0.02 * side * side,
                    "offset {offset}: {}",
                    c.area()
                );
            }
        }
    }

    #[test]
    fn empty_and_mis_sized_silhouettes() {
        let image = square(40.0, 0.0, 0);
        let empty = Mask::new(120, 120).unwrap();
        assert_eq!(subpixel_area(&image, &empty, 1), Ok(0.0));
        let none = subpixel_coverage(&image, &empty, 1, &Threshold::default()).unwrap();
        assert_eq!(
            (none.area(), none.centroid(), none.at(60, 60)),
            (0.0, None, 0.0)
        );
        assert!(
            subpixel_coverage(
                &image,
                &Mask::new(10, 10).unwrap(),
                1,
                &Threshold::default()
            )
            .is_err()
        );
        let small = Mask::new(10, 10).unwrap();
        assert!(matches!(
            subpixel_area(&image, &small, 1),
            Err(VisionError::InvalidParameter { .. })
        ));
    }
}
