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
//! // A silhouette cut once (no hysteresis) has lost a ring to the
//! // front end's cleanup; the area does not depend on it.
//! let once = Preprocessor::builder().hysteresis(false).build()?.silhouette(&image)?;
//! assert!((once.count() as f64) < disc - 100.0);
//! let from_once = subpixel_area(&image, &once, 1)?;
//! assert!((from_once - disc).abs() < 0.01 * disc, "{from_once} vs {disc}");
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::input::rgb_bytes;
use super::planar::Route;
use super::{Mask, Threshold, VisionError};
use image::RgbImage;
use std::sync::OnceLock;

#[cfg(test)]
mod reference;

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
/// [`MAX_MEAN_RADIUS`](super::MAX_MEAN_RADIUS), which the front
/// end refuses too.
pub fn subpixel_area(image: &RgbImage, silhouette: &Mask, radius: u32) -> Result<f64, VisionError> {
    Ok(subpixel_outline(image, silhouette, radius)?.0)
}

/// [`subpixel_area()`] and [`subpixel_coverage`] of the same silhouette
/// from one pass over its window.
pub fn subpixel_area_and_coverage(
    image: &RgbImage,
    silhouette: &Mask,
    radius: u32,
    threshold: &Threshold,
) -> Result<(f64, Coverage), VisionError> {
    let (area, _, coverage) = subpixel_outline_and_coverage(image, silhouette, radius, threshold)?;
    Ok((area, coverage))
}

/// [`subpixel_area()`], and whether the outline it is measured at reaches
/// the image's outermost ring. The outline lies beyond the silhouette
/// (step 1 of the module docs takes back the ring the cleanup removed and
/// the flanks below the threshold), so a part whose colour goes on up to
/// the edge has an outline cut by the border, and a short area, even
/// where its thresholded silhouette stops short of
/// [`PreprocessorConfig::border_margin`](super::PreprocessorConfig::border_margin).
pub(crate) fn subpixel_outline(
    image: &RgbImage,
    silhouette: &Mask,
    radius: u32,
) -> Result<(f64, bool), VisionError> {
    let (outline, _) = read(Route::detect(), image, silhouette, radius, Want::Area)?;
    Ok(outline.unwrap_or((0.0, false)))
}

/// [`subpixel_outline`] and [`subpixel_coverage`] of the same silhouette
/// from one pass over its window: what the state encoder reads per frame.
pub(crate) fn subpixel_outline_and_coverage(
    image: &RgbImage,
    silhouette: &Mask,
    radius: u32,
    threshold: &Threshold,
) -> Result<(f64, bool, Coverage), VisionError> {
    let want = Want::Both(*threshold);
    let (outline, coverage) = read(Route::detect(), image, silhouette, radius, want)?;
    let (area, cut) = outline.unwrap_or((0.0, false));
    Ok((area, cut, coverage.unwrap_or_else(Coverage::empty)))
}

/// What a reading gives: the area with whether its outline reaches the
/// image's edge, and the coverage; each `None` where it was not asked for
/// or the silhouette is empty.
type Reading = (Option<(f64, bool)>, Option<Coverage>);

/// What a reading measures.
#[derive(Debug, Clone, Copy)]
enum Want {
    Area,
    Coverage(Threshold),
    Both(Threshold),
}

impl Want {
    fn area(self) -> bool {
        !matches!(self, Want::Coverage(_))
    }

    fn threshold(self) -> Option<Threshold> {
        match self {
            Want::Area => None,
            Want::Coverage(t) | Want::Both(t) => Some(t),
        }
    }
}

/// The area (with whether its outline reaches the image's edge) and the
/// coverage that `want` asks for, of `silhouette` in `image`, compiled for
/// `route` (the portable one where this CPU lacks its instructions);
/// `None` for an empty silhouette.
fn read(
    route: Route,
    image: &RgbImage,
    silhouette: &Mask,
    radius: u32,
    want: Want,
) -> Result<Reading, VisionError> {
    let src = rgb_bytes(image)?;
    check_size(image, silhouette)?;
    super::filter::check_radius(radius)?;
    let size = (image.width() as usize, image.height() as usize);
    let radius = radius as usize;
    let route = if route.runs_here() {
        route
    } else {
        Route::Portable
    };
    Ok(match route {
        Route::Portable => read_window(src, size, silhouette, radius, want),
        // SAFETY: `runs_here` found AVX2 on this CPU.
        #[cfg(target_arch = "x86_64")]
        Route::Avx2 => unsafe { x86::read_avx2(src, size, silhouette, radius, want) },
        // SAFETY: `runs_here` found AVX-512F and BW on this CPU.
        #[cfg(target_arch = "x86_64")]
        Route::Avx512 => unsafe { x86::read_avx512(src, size, silhouette, radius, want) },
    })
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Mask, Reading, Want, read_window};

    /// [`read_window`] compiled for AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) fn read_avx2(
        src: &[u8],
        size: (usize, usize),
        silhouette: &Mask,
        radius: usize,
        want: Want,
    ) -> Reading {
        read_window(src, size, silhouette, radius, want)
    }

    /// [`read_window`] compiled for AVX-512.
    #[target_feature(enable = "avx512f,avx512bw")]
    pub(super) fn read_avx512(
        src: &[u8],
        size: (usize, usize),
        silhouette: &Mask,
        radius: usize,
        want: Want,
    ) -> Reading {
        read_window(src, size, silhouette, radius, want)
    }
}

/// The whole reading over the silhouette's window, inlined into each
/// route's entry point so that its loops are compiled with that route's
/// features. Every window sum adds its values in the order of the
/// reference (`reference.rs`), one pixel per lane, so all routes give the
/// reference's values bit for bit: the compiler never contracts a
/// multiply and an add into a fused one.
#[inline(always)]
fn read_window(
    src: &[u8],
    (w, h): (usize, usize),
    silhouette: &Mask,
    radius: usize,
    want: Want,
) -> Reading {
    let Some(win) = Window::around(silhouette, w, h) else {
        return (None, None);
    };
    let levels = Levels::of(src, w, h, &win, radius, want.area());
    let inside = window_of(silhouette, &win);
    let area = want.area().then(|| {
        let grown = grow(&inside, &win, &levels);
        (
            outline_area(&grown, &win, &levels),
            on_image_edge(&grown, &win, (w, h)),
        )
    });
    let coverage = want
        .threshold()
        .map(|t| coverage(&inside, &win, &levels, &t));
    levels.spare();
    (area, coverage)
}

/// How far, in pixels, from the silhouette's outline [`subpixel_coverage`]
/// looks for the threshold's crossing: 2, the outer ring the front end's
/// cleanup removes and one more.
const BAND: usize = 2;

/// `v.round().clamp(0.0, 255.0) as u8` for a MaxDiff level (finite,
/// not negative) without the call to `roundf` that the baseline target
/// makes of `round`: the truncation and the fraction left are exact for a
/// value below 2²⁴.
#[inline(always)]
fn round_level(v: f32) -> u8 {
    // Through i32, which the vector units convert and u32 they do not.
    let t = v as i32;
    let up = v - t as f32 >= 0.5;
    (t + i32::from(up)).min(255) as u8
}

/// The coverage of the silhouette `inside` (window-sized, 1 for
/// foreground) at `threshold` resolved over the window.
#[inline(always)]
fn coverage(inside: &[u8], win: &Window, levels: &Levels, threshold: &Threshold) -> Coverage {
    let m = &levels.srgb;
    // The levels rounded in a pass that vectorises, then counted.
    let bins: Vec<u8> = m.iter().map(|&v| round_level(v)).collect();
    let mut histogram = [0u64; 256];
    for &b in &bins {
        histogram[usize::from(b)] += 1;
    }
    let level = f32::from(threshold.resolve(&histogram));
    let near = dilate(inside, win, BAND);
    let core = erode(inside, win, BAND);
    let mut values = vec![0.0f32; win.w * win.h];
    for wy in 1..win.h.saturating_sub(1) {
        let row = wy * win.w;
        for i in row + 1..row + win.w - 1 {
            if core[i] != 0 {
                values[i] = 1.0;
            } else if near[i] != 0 {
                let gx = 0.5 * (m[i + 1] - m[i - 1]);
                let gy = 0.5 * (m[i + win.w] - m[i - win.w]);
                // A flat MaxDiff puts the crossing at infinity: the
                // pixel is wholly on its side.
                let g = gx.hypot(gy).max(1e-3);
                values[i] = (0.5 + (m[i] - level) / g).clamp(0.0, 1.0);
            }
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

    /// [`at`](Self::at) of the four pixels a bilinear tap at (x, y)..(x + 1,
    /// y + 1) reads, row by row: straight from the window where all four
    /// lie in it (nearly every tap of a crop centred on the part).
    #[inline]
    pub(crate) fn taps(&self, x: i64, y: i64) -> [f32; 4] {
        let inside = |p: i64, origin: usize, len: usize| {
            usize::try_from(p)
                .ok()
                .and_then(|p| p.checked_sub(origin))
                .filter(|&q| q + 1 < len)
        };
        if let (Some(u), Some(v)) = (
            inside(x, self.x0, self.width),
            inside(y, self.y0, self.height),
        ) {
            let i = v * self.width + u;
            let (top, bottom) = (
                &self.values[i..i + 2],
                &self.values[i + self.width..i + self.width + 2],
            );
            return [top[0], top[1], bottom[0], bottom[1]];
        }
        [
            self.at(x, y),
            self.at(x + 1, y),
            self.at(x, y + 1),
            self.at(x + 1, y + 1),
        ]
    }

    /// The window it is read over: its first column and row, width and
    /// height, in image pixels.
    pub(crate) fn window(&self) -> (usize, usize, usize, usize) {
        (self.x0, self.y0, self.width, self.height)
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
            // An uncovered pixel adds +0 to sums that are +0 or positive.
            for (u, &c) in row.iter().enumerate().filter(|(_, c)| **c != 0.0) {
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
    let want = Want::Coverage(*threshold);
    let (_, coverage) = read(Route::detect(), image, silhouette, radius, want)?;
    Ok(coverage.unwrap_or_else(Coverage::empty))
}

/// The window's part of `mask`: 1 for foreground.
#[inline(always)]
fn window_of(mask: &Mask, win: &Window) -> Vec<u8> {
    let mw = mask.width() as usize;
    let data = mask.as_slice();
    let mut inside = vec![0u8; win.w * win.h];
    for (wy, out) in inside.chunks_exact_mut(win.w).enumerate() {
        let row = &data[(win.y0 + wy) * mw + win.x0..][..win.w];
        for (o, &v) in out.iter_mut().zip(row) {
            *o = u8::from(v != 0);
        }
    }
    inside
}

/// `mask` (window-sized, 1 for foreground) dilated by `by` pixels in the
/// Chebyshev metric: ORs of shifted rows, first along each row (with `by`
/// background pixels either side), then across rows.
#[inline(always)]
fn dilate(mask: &[u8], win: &Window, by: usize) -> Vec<u8> {
    let ww = win.w;
    let mut rows = vec![0u8; ww * win.h];
    let mut padded = vec![0u8; ww + 2 * by];
    for (o, line) in rows.chunks_exact_mut(ww).zip(mask.chunks_exact(ww)) {
        padded[by..by + ww].copy_from_slice(line);
        o.copy_from_slice(&padded[..ww]);
        for d in 1..=2 * by {
            for (a, &v) in o.iter_mut().zip(&padded[d..d + ww]) {
                *a |= v;
            }
        }
    }
    let mut out = vec![0u8; ww * win.h];
    for (y, o) in out.chunks_exact_mut(ww).enumerate() {
        let (a, b) = (y.saturating_sub(by), (y + by).min(win.h - 1));
        for line in rows[a * ww..(b + 1) * ww].chunks_exact(ww) {
            for (p, &v) in o.iter_mut().zip(line) {
                *p |= v;
            }
        }
    }
    out
}

/// `mask` (window-sized, 1 for foreground) eroded by `by` pixels in the
/// Chebyshev metric; beyond the window counts as foreground.
#[inline(always)]
fn erode(mask: &[u8], win: &Window, by: usize) -> Vec<u8> {
    let inverse: Vec<u8> = mask.iter().map(|&v| 1 - v).collect();
    let mut out = dilate(&inverse, win, by);
    for v in &mut out {
        *v = 1 - *v;
    }
    out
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
    #[inline(always)]
    fn around(mask: &Mask, w: usize, h: usize) -> Option<Window> {
        let super::bounds::Bounds { x0, x1, y0, y1 } = mask.bounds()?;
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
/// front end sees it, and (for the area) its linear-light colour for the
/// edge profiles, one plane per channel.
/// Radius up to which each window pixel's mean is summed tap by tap, in
/// the order every taught model was read with (the front end's default is
/// 1); above it, [`Levels::by_running_sums`].
const TAPS_UP_TO: usize = 4;

struct Levels {
    srgb: Vec<f32>,
    linear: Vec<[f32; 3]>,
}

/// Window pixels up to which a thread keeps its last reading's level
/// planes for the next (16 bytes a pixel: 16 MiB at most).
const SPARE_UP_TO: usize = 1 << 20;

thread_local! {
    /// The level planes of this thread's last reading, reused by the next:
    /// allocated and freed anew on every frame, they were the largest
    /// blocks of the encoding, and glibc's allocator gave their pages back
    /// to the system and faulted them in again each time (at 640 × 480 the
    /// cube's encoding spent as long in those page faults as in its work).
    static SPARE_PLANES: std::cell::Cell<Option<Planes>> = const { std::cell::Cell::new(None) };
}

/// [`Levels`]' planes: the sRGB MaxDiff and the linear-light colour.
type Planes = (Vec<f32>, Vec<[f32; 3]>);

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

impl Levels {
    /// The window's levels under a mean filter of `radius`, the image's
    /// edges replicated; the linear-light planes only with `linear`.
    #[inline(always)]
    fn of(src: &[u8], w: usize, h: usize, win: &Window, radius: usize, linear: bool) -> Levels {
        if radius > TAPS_UP_TO {
            return Self::by_running_sums(src, w, h, win, radius, linear);
        }
        let lut = linear_table();
        let side = 2 * radius + 1;
        // The window padded by the radius: a ring of its `side` latest
        // rows, each six planes (the three 8-bit values, then their linear
        // light) of `pw` values; padded row py sits in slot py mod side.
        let pw = win.w + 2 * radius;
        let planes = if linear { 6 } else { 3 };
        // Padded columns [lo, hi) lie in the image, from its column
        // `first` on; those left and right of them repeat its edge pixels.
        let lo = radius.saturating_sub(win.x0);
        let hi = (w + radius - win.x0).min(pw);
        let first = win.x0 + lo - radius;
        let mut bytes = vec![0u8; 3 * pw];
        let mut ring = vec![0.0f32; side * planes * pw];
        let mut fill = |py: usize, ring: &mut [f32]| {
            let y = (win.y0 + py).saturating_sub(radius).min(h - 1);
            let row = &src[3 * y * w..3 * (y + 1) * w];
            bytes[3 * lo..3 * hi].copy_from_slice(&row[3 * first..3 * (first + hi - lo)]);
            for p in bytes[..3 * lo].chunks_exact_mut(3) {
                p.copy_from_slice(&row[..3]);
            }
            for p in bytes[3 * hi..].chunks_exact_mut(3) {
                p.copy_from_slice(&row[3 * (w - 1)..]);
            }
            let slot = &mut ring[(py % side) * planes * pw..][..planes * pw];
            let (values, light) = slot.split_at_mut(3 * pw);
            let (vr, rest) = values.split_at_mut(pw);
            let (vg, vb) = rest.split_at_mut(pw);
            for (((p, r), g), b) in bytes.chunks_exact(3).zip(vr).zip(vg).zip(vb) {
                (*r, *g, *b) = (f32::from(p[0]), f32::from(p[1]), f32::from(p[2]));
            }
            if linear {
                let (lr, rest) = light.split_at_mut(pw);
                let (lg, lb) = rest.split_at_mut(pw);
                let l = |v: u8| lut[usize::from(v)];
                for (((p, r), g), b) in bytes.chunks_exact(3).zip(lr).zip(lg).zip(lb) {
                    (*r, *g, *b) = (l(p[0]), l(p[1]), l(p[2]));
                }
            }
        };
        for py in 0..side - 1 {
            fill(py, &mut ring);
        }
        let count = (side * side) as f32;
        let n = win.w * win.h;
        let (mut srgb, mut out) = SPARE_PLANES.take().unwrap_or_default();
        srgb.clear();
        srgb.reserve(n);
        out.clear();
        out.reserve(if linear { n } else { 0 });
        let mut sums = [
            vec![0.0f32; win.w],
            vec![0.0f32; win.w],
            vec![0.0f32; win.w],
        ];
        for wy in 0..win.h {
            fill(wy + side - 1, &mut ring);
            let rows = |plane: usize| {
                (wy..wy + side).map(move |py| (py % side) * planes * pw + plane * pw)
            };
            for (c, s) in sums.iter_mut().enumerate() {
                window_sums(&ring, rows(c), pw, side, s);
            }
            let [r, g, b] = &sums;
            srgb.extend(
                r.iter()
                    .zip(g)
                    .zip(b)
                    .map(|((&r, &g), &b)| (r.max(g).max(b) - r.min(g).min(b)) / count),
            );
            if linear {
                for (c, s) in sums.iter_mut().enumerate() {
                    window_sums(&ring, rows(3 + c), pw, side, s);
                }
                let [r, g, b] = &sums;
                out.extend(
                    r.iter()
                        .zip(g)
                        .zip(b)
                        .map(|((&r, &g), &b)| [r / count, g / count, b / count]),
                );
            }
        }
        Levels { srgb, linear: out }
    }

    /// [`of`](Self::of) for a radius above [`TAPS_UP_TO`]: each box sum by
    /// running sums along the padded rows, then down the columns, so the
    /// work is a few passes over the window whatever the radius, instead of
    /// (2r + 1)² taps a pixel (the sums, in f64, are rounded otherwise than
    /// the taps').
    fn by_running_sums(
        src: &[u8],
        w: usize,
        h: usize,
        win: &Window,
        radius: usize,
        linear: bool,
    ) -> Levels {
        let lut = linear_table();
        let side = 2 * radius + 1;
        let planes = if linear { 6 } else { 3 };
        let ph = win.h + 2 * radius;
        let clamp = |v: usize, n: usize| v.saturating_sub(radius).min(n - 1);
        // Per padded row and plane, the sums over `side` columns centred
        // on each window column.
        let mut across = vec![0.0f64; planes * ph * win.w];
        let mut line = vec![0.0f64; win.w + 2 * radius];
        for py in 0..ph {
            let y = clamp(win.y0 + py, h);
            for plane in 0..planes {
                for (px, v) in line.iter_mut().enumerate() {
                    let x = clamp(win.x0 + px, w);
                    let byte = src[3 * (y * w + x) + plane % 3];
                    *v = if plane < 3 {
                        f64::from(byte)
                    } else {
                        f64::from(lut[usize::from(byte)])
                    };
                }
                let out = &mut across[(plane * ph + py) * win.w..][..win.w];
                let mut sum: f64 = line[..side].iter().sum();
                out[0] = sum;
                for wx in 1..win.w {
                    sum += line[wx + side - 1] - line[wx - 1];
                    out[wx] = sum;
                }
            }
        }
        let count = (side * side) as f64;
        let n = win.w * win.h;
        let mut boxes = vec![0.0f64; planes * n];
        for plane in 0..planes {
            let rows = &across[plane * ph * win.w..][..ph * win.w];
            let out = &mut boxes[plane * n..][..n];
            for wx in 0..win.w {
                let mut sum: f64 = (0..side).map(|py| rows[py * win.w + wx]).sum();
                out[wx] = sum;
                for wy in 1..win.h {
                    sum += rows[(wy + side - 1) * win.w + wx] - rows[(wy - 1) * win.w + wx];
                    out[wy * win.w + wx] = sum;
                }
            }
        }
        let mean = |plane: usize, i: usize| (boxes[plane * n + i] / count) as f32;
        let srgb = (0..n)
            .map(|i| {
                let (r, g, b) = (mean(0, i), mean(1, i), mean(2, i));
                r.max(g).max(b) - r.min(g).min(b)
            })
            .collect();
        let linear = if linear {
            (0..n)
                .map(|i| [mean(3, i), mean(4, i), mean(5, i)])
                .collect()
        } else {
            Vec::new()
        };
        Levels { srgb, linear }
    }

    /// Keeps the planes for this thread's next reading, unless they are
    /// larger than [`SPARE_UP_TO`] pixels.
    #[inline(always)]
    fn spare(self) {
        if self.srgb.capacity().max(self.linear.capacity()) <= SPARE_UP_TO {
            SPARE_PLANES.set(Some((self.srgb, self.linear)));
        }
    }

    /// Bilinear linear-light colour at window coordinates, clamped to the
    /// window.
    #[inline(always)]
    fn linear_at(&self, win: &Window, x: f64, y: f64) -> [f64; 3] {
        let x = x.clamp(0.0, (win.w - 1) as f64);
        let y = y.clamp(0.0, (win.h - 1) as f64);
        // In 32-bit integers, which convert to and from f64 in one
        // instruction (a mask's side fits them); the values are those of
        // usize.
        let (xi, yi) = (x as i32, y as i32);
        let (fx, fy) = (x - f64::from(xi), y - f64::from(yi));
        let (xi, yi) = ((xi as usize).min(win.w - 1), (yi as usize).min(win.h - 1));
        let (x1, y1) = ((xi + 1).min(win.w - 1), (yi + 1).min(win.h - 1));
        let l = &self.linear;
        let (a, b) = (l[yi * win.w + xi], l[yi * win.w + x1]);
        let (c, d) = (l[y1 * win.w + xi], l[y1 * win.w + x1]);
        let (gx, gy) = (1.0 - fx, 1.0 - fy);
        let mut out = [0.0; 3];
        for k in 0..3 {
            let at = |p: [f32; 3]| f64::from(p[k]);
            out[k] = (at(a) * gx + at(b) * fx) * gy + (at(c) * gx + at(d) * fx) * fy;
        }
        out
    }
}

/// The window sums over `side` padded rows of `ring` (starting at the
/// offsets `rows`, top to bottom) of `side` values each, added row by row
/// and left to right from 0, as the reference adds each pixel's.
#[inline(always)]
fn window_sums(
    ring: &[f32],
    rows: impl Iterator<Item = usize>,
    pw: usize,
    side: usize,
    out: &mut [f32],
) {
    let n = out.len();
    if side == 3 {
        // The default radius: the nine values of each sum in registers,
        // one store.
        let mut rows = rows.map(|start| &ring[start..start + pw]);
        let (Some(a), Some(b), Some(c)) = (rows.next(), rows.next(), rows.next()) else {
            return;
        };
        let ([a0, a1, a2], [b0, b1, b2], [c0, c1, c2]) =
            (shifted(a, n), shifted(b, n), shifted(c, n));
        for (i, o) in out.iter_mut().enumerate() {
            let s = 0.0 + a0[i] + a1[i] + a2[i] + b0[i] + b1[i] + b2[i];
            *o = s + c0[i] + c1[i] + c2[i];
        }
        return;
    }
    out.fill(0.0);
    for start in rows {
        let row = &ring[start..start + pw];
        for dx in 0..side {
            for (o, &v) in out.iter_mut().zip(&row[dx..dx + n]) {
                *o += v;
            }
        }
    }
}

/// A padded row at horizontal offsets 0, 1 and 2, `n` values each.
#[inline(always)]
fn shifted(row: &[f32], n: usize) -> [&[f32]; 3] {
    [&row[..n], &row[1..n + 1], &row[2..n + 2]]
}

/// Whether `region` (window-sized, 1 for foreground) has a pixel on the
/// outermost ring of the `(w, h)` image.
fn on_image_edge(region: &[u8], win: &Window, (w, h): (usize, usize)) -> bool {
    let row = |wy: usize| region[wy * win.w..][..win.w].iter().any(|&v| v != 0);
    let column = |wx: usize| (0..win.h).any(|wy| region[wy * win.w + wx] != 0);
    (win.y0 == 0 && row(0))
        || (win.y0 + win.h == h && row(win.h - 1))
        || (win.x0 == 0 && column(0))
        || (win.x0 + win.w == w && column(win.w - 1))
}

/// The silhouette `inside` (window-sized, 1 for foreground), grown into
/// part-coloured neighbours (step 1 of the module docs).
#[inline(always)]
fn grow(inside: &[u8], win: &Window, levels: &Levels) -> Vec<u8> {
    let near = dilate(inside, win, GROW);
    // The front end's cleanup drops the silhouette's outer ring, so a pixel
    // above the threshold next to it is still the part's own.
    let ring = dilate(inside, win, 1);
    let low = f32::from(LOW_THRESHOLD);
    let high = outline_level(inside, win, levels);
    let mut grown = inside.to_vec();
    for (i, o) in grown.iter_mut().enumerate() {
        let s = levels.srgb[i];
        if *o == 0 && near[i] != 0 && s > low && (s <= high || ring[i] != 0) {
            *o = 1;
        }
    }
    grown
}

/// The weakest sRGB MaxDiff on the outline of `mask` (window-sized, 1 for
/// foreground): every outline pixel passed the front end's threshold, and
/// the outline is where the weakest part pixels lie. Holes do not count:
/// a filled hole's pixels lie inside.
#[inline(always)]
fn outline_level(mask: &[u8], win: &Window, levels: &Levels) -> f32 {
    let (w, h) = (win.w, win.h);
    // The levels are finite and not negative, so their bit patterns order
    // as they do: a minimum over integers, which vectorises.
    let mut level = u32::MAX;
    // A window fewer than three pixels wide has no pixel with four
    // neighbours inside it, so no outline pixel (as in the reference).
    let rows = if w < 3 { 0 } else { h.saturating_sub(1) };
    for y in 1..rows {
        let row = y * w;
        let range = row + 1..row + w - 1;
        let up = &mask[range.start - w..range.end - w];
        let down = &mask[range.start + w..range.end + w];
        let left = &mask[range.start - 1..range.end - 1];
        let right = &mask[range.start + 1..range.end + 1];
        let centre = &mask[range.clone()];
        let srgb = &levels.srgb[range];
        for (k, &s) in srgb.iter().enumerate() {
            let outline = centre[k] & (1 ^ (up[k] & down[k] & left[k] & right[k]));
            level = level.min(if outline != 0 { s.to_bits() } else { u32::MAX });
        }
    }
    if level == u32::MAX {
        f32::MAX
    } else {
        f32::from_bits(level)
    }
}

/// The grown silhouette's area with every 4-connected outline pixel's
/// stretch of outline moved to its half-contrast edge (step 2 of the
/// module docs); a pixel whose profile has no crossing keeps its own outer
/// side.
#[inline(always)]
fn outline_area(grown: &[u8], win: &Window, levels: &Levels) -> f64 {
    let count = grown.iter().filter(|&&v| v != 0).count() as f64;
    // The grown silhouette with two background pixels around it, so the
    // 5 × 5 neighbourhoods read no border case.
    let pw = win.w + 4;
    let mut padded = vec![0u8; pw * (win.h + 4)];
    for (o, row) in padded[2 * pw..]
        .chunks_exact_mut(pw)
        .zip(grown.chunks_exact(win.w))
    {
        o[2..2 + win.w].copy_from_slice(row);
    }
    let mut terms = Vec::new();
    let mut outline = vec![0u8; win.w];
    for y in 0..win.h {
        // The row's outline pixels, in one pass that vectorises: those
        // with a 4-neighbour in the background.
        let at = |dx: usize, dy: usize| &padded[(y + dy) * pw + dx..][..win.w];
        let (centre, left, right, up, down) = (at(2, 2), at(1, 2), at(3, 2), at(2, 1), at(2, 3));
        for (k, o) in outline.iter_mut().enumerate() {
            *o = centre[k] & (1 ^ (left[k] & right[k] & up[k] & down[k]));
        }
        for x in (0..win.w).filter(|&x| outline[x] != 0) {
            let i = (y + 2) * pw + x + 2;
            // The outward normal: towards the background of a 5 × 5
            // neighbourhood.
            let (mut nx, mut ny) = (0.0f64, 0.0f64);
            for (dy, row) in padded[i - 2 * pw - 2..].chunks(pw).take(5).enumerate() {
                for (dx, &v) in row[..5].iter().enumerate() {
                    if v == 0 {
                        nx += dx as f64 - 2.0;
                        ny += dy as f64 - 2.0;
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
            // The pixel's own outline lies half a pixel out; a 4-connected
            // outline has |nₓ| + |n_y| pixels per unit of length.
            terms.push((offset - 0.5) / (nx.abs() + ny.abs()));
        }
    }
    terms.iter().sum::<f64>() + count
}

/// The samples along a profile: from −[`PROFILE`] to +[`PROFILE`] every
/// [`PROFILE_STEP`], `PROFILE_SAMPLES` + 1 of them.
const PROFILE_SAMPLES: usize = (2.0 * PROFILE / PROFILE_STEP) as usize;
const _: () = assert!(PROFILE_SAMPLES as f64 * PROFILE_STEP == 2.0 * PROFILE);

/// The offset along a profile of colours (`at(s)`, s from −[`PROFILE`]
/// inside to +[`PROFILE`] outside) where the MaxDiff of the difference
/// from the outside colour falls through half its value inside, the crossing
/// nearest the pixel's outer edge (s = 0.5; of two as near, the inner);
/// `None` for a profile without contrast or without a crossing.
///
/// The reference scans every step from inside out; this one visits the
/// steps outwards from s = 0.5 on both sides and stops once a step lies
/// farther from it than the nearest crossing found (a crossing lies within
/// its step, whose ends are exact multiples of the step), so a sharp edge
/// costs a few samples instead of 24. Each sample and each crossing is
/// computed by the reference's expressions, so the offset is the same.
#[inline(always)]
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
    let steps = PROFILE_SAMPLES;
    let position = |k: usize| -PROFILE + k as f64 * PROFILE_STEP;
    let mut samples = [None; PROFILE_SAMPLES + 1];
    samples[0] = Some(inside);
    // The last sample is the outside colour itself, at no distance.
    samples[steps] = Some(0.0);
    let mut sample = |k: usize| *samples[k].get_or_insert_with(|| distance(at(position(k))));
    // The crossing within step k (from sample k − 1 to k), if any.
    let mut crossing = |k: usize| {
        let (prev, v) = (sample(k - 1), sample(k));
        (prev >= half && v < half).then(|| {
            let s = position(k);
            s - PROFILE_STEP + (prev - half) / (prev - v) * PROFILE_STEP
        })
    };
    // Steps 1..=m end at or before s = 0.5, steps m + 1.. after it.
    let m = ((0.5 + PROFILE) / PROFILE_STEP).floor() as usize;
    let (mut left, mut right) = (m, m + 1);
    // The nearest crossing so far: its distance from s = 0.5, its step and
    // offset.
    let mut best: Option<(f64, usize, f64)> = None;
    let nearer = |best: Option<(f64, usize, f64)>, d: f64, k: usize| {
        best.is_none_or(|(bd, bk, _)| d < bd || (d == bd && k < bk))
    };
    loop {
        let near_left = (left >= 1).then(|| (0.5 - position(left)).max(0.0));
        let near_right = (right <= steps).then(|| (position(right - 1) - 0.5).max(0.0));
        let open = |near: Option<f64>| near.is_some_and(|n| best.is_none_or(|(bd, ..)| n <= bd));
        let (go_left, go_right) = (open(near_left), open(near_right));
        if !go_left && !go_right {
            break;
        }
        for (go, k) in [(go_left, left), (go_right, right)] {
            if let Some(c) = go.then(|| crossing(k)).flatten() {
                let d = (c - 0.5).abs();
                if nearer(best, d, k) {
                    best = Some((d, k, c));
                }
            }
        }
        if go_left {
            left -= 1;
        }
        if go_right {
            right += 1;
        }
    }
    best.map(|(_, _, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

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

    /// Every route this CPU runs.
    fn routes() -> Vec<Route> {
        Route::runnable()
    }

    /// A part-coloured ellipse on a background, with uniform noise, box
    /// blurred `blur` times; `width` and `height` at least 1.
    fn scene(
        (width, height): (u32, u32),
        (part, table): ([u8; 3], [u8; 3]),
        (cx, cy, rx, ry): (f64, f64, f64, f64),
        noise: &[u8],
        blur: usize,
    ) -> RgbImage {
        let mut image = RgbImage::from_fn(width, height, |x, y| {
            let (dx, dy) = ((x as f64 - cx) / rx, (y as f64 - cy) / ry);
            let base = if dx * dx + dy * dy < 1.0 { part } else { table };
            let k = (y * width + x) as usize;
            let n = noise.get(k % noise.len().max(1)).copied().unwrap_or(0);
            Rgb(base.map(|v| v.saturating_add(n / 4).saturating_sub(n % 8)))
        });
        for _ in 0..blur {
            let src = image.clone();
            let (w, h) = (i64::from(width), i64::from(height));
            for (x, y, p) in image.enumerate_pixels_mut() {
                let mut s = [0u32; 3];
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let q = src.get_pixel(
                            (i64::from(x) + dx).clamp(0, w - 1) as u32,
                            (i64::from(y) + dy).clamp(0, h - 1) as u32,
                        );
                        for c in 0..3 {
                            s[c] += u32::from(q[c]);
                        }
                    }
                }
                *p = Rgb(s.map(|v| (v / 9) as u8));
            }
        }
        image
    }

    proptest::proptest! {
        #![proptest_config(crate::proptest_cases::cases(96))]

        /// The fast reading gives the reference's area and coverage bit for
        /// bit, on every route, for the front end's own silhouette and for
        /// arbitrary masks (holes, specks, the image border), whatever is
        /// asked for.
        #[test]
        fn every_route_reads_as_the_reference(
            size in (1u32..70, 1u32..60),
            colours in (proptest::prelude::any::<[u8; 3]>(), proptest::prelude::any::<[u8; 3]>()),
            ellipse in (-10.0f64..80.0, -10.0f64..70.0, 1.0f64..40.0, 1.0f64..40.0),
            noise in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..64),
            blur in 0usize..3,
            radius in 0u32..4,
            own_mask in proptest::prelude::any::<bool>(),
            specks in proptest::collection::vec((0u32..70, 0u32..60, 0u32..12, 0u32..12, proptest::prelude::any::<bool>()), 0..6),
            otsu in proptest::prelude::any::<bool>(),
            level in 0u8..=255,
        ) {
            let image = scene(size, colours, ellipse, &noise, blur);
            let (w, h) = size;
            let mut mask = if own_mask {
                crate::vision::Preprocessor::builder()
                    .radius(radius)
                    .build()
                    .unwrap()
                    .silhouette(&image)
                    .unwrap()
            } else {
                Mask::new(w, h).unwrap()
            };
            let mut data = mask.as_slice().to_vec();
            for (x0, y0, dx, dy, set) in specks {
                for y in y0..(y0 + dy).min(h) {
                    for x in x0..(x0 + dx).min(w) {
                        data[(y * w + x) as usize] = u8::from(set);
                    }
                }
            }
            mask = Mask::from_vec(w, h, data).unwrap();
            let threshold = if otsu {
                Threshold::Otsu { min: level }
            } else {
                Threshold::Fixed(level)
            };
            let (area, coverage) =
                reference::area_and_coverage(&image, &mask, radius, &threshold).unwrap();
            let bits = |c: &Coverage| {
                (c.x0, c.y0, c.width, c.height, c.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
            };
            let centroid = reference::centroid(&coverage).map(|c| (c.x.to_bits(), c.y.to_bits()));
            for route in routes() {
                let both = read(route, &image, &mask, radius, Want::Both(threshold)).unwrap();
                let alone = read(route, &image, &mask, radius, Want::Area).unwrap().0;
                let cover = read(route, &image, &mask, radius, Want::Coverage(threshold)).unwrap().1;
                let fast = both.1.unwrap_or_else(Coverage::empty);
                let area_of = |o: Option<(f64, bool)>| o.map_or(0.0, |(a, _)| a).to_bits();
                proptest::prop_assert_eq!(area_of(both.0), area.to_bits(), "{:?}", route);
                proptest::prop_assert_eq!(area_of(alone), area.to_bits(), "{:?}", route);
                proptest::prop_assert_eq!(both.0.map(|(_, cut)| cut), alone.map(|(_, cut)| cut));
                proptest::prop_assert_eq!(bits(&fast), bits(&coverage), "{:?}", route);
                proptest::prop_assert_eq!(bits(&cover.unwrap_or_else(Coverage::empty)), bits(&coverage), "{:?}", route);
                proptest::prop_assert_eq!(
                    fast.centroid().map(|c| (c.x.to_bits(), c.y.to_bits())),
                    centroid,
                    "{:?}", route
                );
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(crate::proptest_cases::cases(512))]

        /// The search outwards from s = 0.5 finds the reference scan's
        /// crossing bit for bit, on profiles of few levels: many crossings,
        /// crossings on the steps' ends, ties at equal distances either
        /// side, flat stretches and none at all.
        #[test]
        fn the_outward_search_finds_the_scan_s_crossing(
            levels in proptest::collection::vec(proptest::collection::vec(0u8..5, 3), PROFILE_SAMPLES + 1),
            scale in proptest::prop_oneof![proptest::strategy::Just(1.0f64), 0.1f64..100.0],
        ) {
            let at = |s: f64| {
                let k = ((s + PROFILE) / PROFILE_STEP).round() as usize;
                let c = &levels[k.min(PROFILE_SAMPLES)];
                [0, 1, 2].map(|i| f64::from(c[i]) * scale)
            };
            let fast = half_crossing(at).map(f64::to_bits);
            proptest::prop_assert_eq!(fast, reference::half_crossing(at).map(f64::to_bits));
        }
    }

    proptest::proptest! {
        #![proptest_config(crate::proptest_cases::cases(512))]

        /// A bilinear tap's four values as four reads, on windows down to
        /// 1 × 1 and empty, at points inside, on and beyond their edges.
        #[test]
        fn taps_read_as_four_pixels(
            origin in (0usize..4, 0usize..4),
            size in (0usize..5, 0usize..5),
            values in proptest::collection::vec(0.0f32..=1.0, 25),
            point in (-3i64..10, -3i64..10),
        ) {
            let (width, height) = size;
            let coverage = Coverage {
                x0: origin.0,
                y0: origin.1,
                width,
                height,
                values: values[..width * height].to_vec(),
            };
            let (x, y) = point;
            let naive = [coverage.at(x, y), coverage.at(x + 1, y), coverage.at(x, y + 1), coverage.at(x + 1, y + 1)];
            proptest::prop_assert_eq!(coverage.taps(x, y).map(f32::to_bits), naive.map(f32::to_bits));
        }
    }

    #[test]
    fn the_outward_search_on_ties_and_ends() {
        // Sample k sits at s = −6 + k/2; s = 0.5 is sample 13.
        let profile = |values: [f64; PROFILE_SAMPLES + 1]| {
            move |s: f64| {
                [
                    values[((s + PROFILE) / PROFILE_STEP).round() as usize],
                    0.0,
                    0.0,
                ]
            }
        };
        let mut cases = Vec::new();
        // Two crossings as near, at s = 0 and at s = 1, each on a step's
        // end (down to half, then below; up to half, then below).
        let mut tie = [0.0; PROFILE_SAMPLES + 1];
        tie[..12].fill(10.0);
        (tie[12], tie[14]) = (5.0, 5.0);
        cases.push(tie);
        // One crossing only, at the far inner end, and one at the outer end.
        let mut inner = [0.0; PROFILE_SAMPLES + 1];
        inner[0] = 10.0;
        cases.push(inner);
        let mut outer = [10.0; PROFILE_SAMPLES + 1];
        outer[PROFILE_SAMPLES] = 0.0;
        cases.push(outer);
        // No contrast, and a flat profile at half the contrast.
        cases.push([0.0; PROFILE_SAMPLES + 1]);
        let mut flat = [5.0; PROFILE_SAMPLES + 1];
        flat[0] = 10.0;
        cases.push(flat);
        for values in cases {
            let fast = half_crossing(profile(values)).map(f64::to_bits);
            let naive = reference::half_crossing(profile(values)).map(f64::to_bits);
            assert_eq!(fast, naive, "{values:?}");
        }
        assert_eq!(half_crossing(profile(tie)), Some(0.0));
    }

    #[test]
    fn degenerate_windows_read_as_the_reference() {
        // Images 1 px wide or high and tiny ones, with silhouettes empty,
        // of one pixel, and all set, at the default and a wide radius.
        let sizes = [
            (1, 1),
            (1, 9),
            (9, 1),
            (2, 2),
            (3, 1),
            (1, 3),
            (40, 1),
            (1, 40),
        ];
        for (w, h) in sizes {
            let image = RgbImage::from_fn(w, h, |x, y| {
                Rgb([(40 + 17 * x) as u8, (200 + 11 * y) as u8, 90])
            });
            let all = Mask::from_fn(w, h, |_, _| true).unwrap();
            let one = Mask::from_fn(w, h, |x, y| (x, y) == (w / 2, h / 2)).unwrap();
            for mask in [Mask::new(w, h).unwrap(), one, all] {
                for radius in [1, 6] {
                    let threshold = Threshold::Otsu { min: 30 };
                    let (area, coverage) =
                        reference::area_and_coverage(&image, &mask, radius, &threshold).unwrap();
                    for route in routes() {
                        let (outline, fast) =
                            read(route, &image, &mask, radius, Want::Both(threshold)).unwrap();
                        let fast = fast.unwrap_or_else(Coverage::empty);
                        let fast_area = outline.map_or(0.0, |(a, _)| a);
                        assert_eq!(fast.values.len(), coverage.values.len(), "{w}×{h}");
                        if radius == 1 {
                            assert_eq!(fast_area.to_bits(), area.to_bits(), "{w}×{h} {route:?}");
                            assert_eq!(fast, coverage, "{w}×{h} {route:?}");
                        } else {
                            // Running sums round otherwise than the taps.
                            assert!((fast_area - area).abs() <= 1e-4 * area.max(1.0), "{w}×{h}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_wide_mean_filter_reads_by_running_sums_as_the_taps_do() {
        // Above TAPS_UP_TO the sums are rounded otherwise, not otherwise
        // made: the same area and coverage as the reference's taps.
        let image = square(40.0, 0.0, 2);
        let front_end = crate::vision::Preprocessor::default();
        let mask = front_end.silhouette(&image).unwrap();
        let threshold = Threshold::Otsu { min: 30 };
        for radius in [TAPS_UP_TO as u32 + 1, 7] {
            let (area, coverage) =
                subpixel_area_and_coverage(&image, &mask, radius, &threshold).unwrap();
            let (want, reference) =
                reference::area_and_coverage(&image, &mask, radius, &threshold).unwrap();
            assert!(
                (area - want).abs() <= 1e-4 * want,
                "{radius}: {area} {want}"
            );
            assert_eq!(coverage.values.len(), reference.values.len());
            let worst = coverage
                .values
                .iter()
                .zip(&reference.values)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(worst <= 1e-3, "{radius}: {worst}");
        }
    }

    #[test]
    fn the_outline_is_cut_where_the_part_s_colour_reaches_the_edge() {
        // (the silhouette within the front end's border margin, the
        // outline on the image's edge)
        let at_border_with = |front_end: crate::vision::Preprocessor, image: &RgbImage| {
            let mask = front_end.silhouette(image).unwrap();
            let margin = front_end.config().border_margin();
            let (_, cut) = subpixel_outline(image, &mask, 1).unwrap();
            (mask.touches_border(margin), cut)
        };
        let at_border = |image: &RgbImage| at_border_with(Default::default(), image);
        let hysteresis = crate::vision::Preprocessor::builder()
            .hysteresis(true)
            .build()
            .unwrap();
        // Cut by the top and left edges by 2 px, sharp and blurred.
        for blur in [0, 2] {
            assert_eq!(
                at_border(&square(40.0, -32.0, blur)),
                (true, true),
                "{blur}"
            );
        }
        // In view: sharp 2 px from the edges, blurred well inside.
        assert_eq!(at_border(&square(40.0, -28.0, 0)), (false, false));
        assert_eq!(at_border(&square(40.0, 0.0, 2)), (false, false));
        // 1 px from the edges and blurred by 2 px: the blur goes on to the
        // edge. A front end with hysteresis follows it there; the default
        // one cuts once and stops short of it, and only the outline shows
        // the cut.
        let blurred = square(40.0, -29.0, 2);
        assert_eq!(at_border_with(hysteresis, &blurred), (true, true));
        assert_eq!(at_border(&blurred), (false, true));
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
        let mask = crate::vision::Preprocessor::default()
            .silhouette(&image)
            .unwrap();
        assert!(matches!(
            subpixel_area(&image, &mask, 128),
            Err(VisionError::InvalidParameter { name: "radius", .. })
        ));
    }
}
