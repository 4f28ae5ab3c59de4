//! The mount check: the gripper's fingers in the hand camera's view tell
//! whether the camera's mount moved since teaching.
//!
//! The fingers are fixed to the flange; the camera is fixed to it too, but
//! by a mount that can be knocked. Where the fingers are in the image is
//! therefore a direct, model-free measurement of the camera's mount: as
//! long as it holds, their image stays where the goal view had it, however
//! the tool moves, and nothing in the part's image can tell a shifted
//! camera from a shifted part (paper §2: the method's calibration-free
//! claim holds only for the mount it was taught with).
//!
//! A [`MountCheck`] is taught from the goal view and the images of the
//! teaching sweep. In a strip along the image's left edge
//! ([`MountCheckConfig::strip`], where the default mount shows the fingers)
//! it keeps the mean over those images of the edge field: the smoothed
//! image gradient as a doubled-angle vector (magnitude |∇I|, angle 2·atan2),
//! so that an edge counts the same whichever side is darker. The fingers'
//! edges stand still in every teaching image and stay in the mean; the
//! table and the parts move under the camera and average out. Each image
//! is then registered against that template by normalised correlation,
//! coarse to fine, separately for the strip's upper and lower half — one
//! finger each. The two fingers open and close symmetrically along the
//! line between them (image y), so their mean displacement is the image's
//! shift and the turn of the line between them is the image's turn. Each
//! finger's x is read from its fingertip's end face alone, row by row (the
//! median of the rows), which an opening moves only along itself; its y
//! from the whole finger, where an opening cancels in the mean to first
//! order. Normalised correlation of edge orientations
//! does not see the light's colour, angle or intensity, and the smoothing
//! and the two-level search leave sensor noise, defocus and soiling with
//! little to move.
//!
//! A reading whose shift exceeds [`MountCheckConfig::max_shift`] or whose
//! turn exceeds [`MountCheckConfig::max_turn`], or in which a finger is no
//! longer found ([`MountCheckConfig::min_score`]), is a changed mount:
//! every servo ends its run with [`Outcome::MountChanged`] before any
//! motion.
//!
//! ```
//! use eyeinhand::servo::{MountCheck, MountCheckConfig};
//! use image::{Rgb, RgbImage};
//!
//! // Two dark fingers at the left edge of a light, speckled view.
//! let view = |dx: u32| {
//!     RgbImage::from_fn(160, 120, |x, y| {
//!         let finger = x < 30 + dx && x >= dx && (y < 30 || y > 90);
//!         let speck = ((x * 7 + y * 13) % 11) as u8 * 4;
//!         if finger { Rgb([60, 60, 64]) } else { Rgb([190 + speck, 190 + speck, 190 + speck]) }
//!     })
//! };
//! let check = MountCheck::teach(&view(0), &[], MountCheckConfig::default())?;
//! assert!(!check.measure(&view(0))?.changed);
//! let moved = check.measure(&view(4))?;
//! assert!(moved.changed && (moved.shift[0] - 4.0).abs() < 1.0, "{moved:?}");
//! # Ok::<(), eyeinhand::servo::ServoError>(())
//! ```

use super::{Guard, GuardInput, Outcome, ServoError};
use image::RgbImage;
use serde::{Deserialize, Serialize};

/// How the [`MountCheck`] finds the fingers and when it calls a mount
/// changed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MountCheckConfig {
    /// Width of the strip along the image's left edge where the fingers
    /// show, as a fraction of the image width, in (0, 1]. Default 0.35
    /// (the default mount shows the fingertips up to 0.29 of the width).
    pub strip: f64,
    /// Largest image shift of the fingers that still counts as the taught
    /// mount, pixels, finite and > 0; in y, where the fingers open and
    /// close, twice that. Default 2.0: about 0.35 mm or 0.25° of the
    /// default mount; defocus of 2 pixels reads up to 1.6.
    pub max_shift: f64,
    /// Largest turn of the line between the fingers that still counts as
    /// the taught mount, radians, finite and > 0. Default 0.4°.
    pub max_turn: f64,
    /// Lowest correlation of a finger's edges with the taught ones at
    /// which it is still found, in [0, 1). Default 0.2.
    pub min_score: f64,
    /// How far the search for the fingers reaches, pixels, in 4..=256.
    /// Default 160: a turn of about 20° of the default mount, and a finger
    /// moved from fully open to closed (25 mm, about 160 pixels).
    pub search: u32,
}

impl Default for MountCheckConfig {
    fn default() -> Self {
        Self {
            strip: 0.35,
            max_shift: 2.0,
            max_turn: 0.4f64.to_radians(),
            min_score: 0.2,
            search: 160,
        }
    }
}

impl MountCheckConfig {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), ServoError> {
        let bad = |name, value: f64, expected| {
            Err(ServoError::InvalidConfig {
                name,
                value,
                expected,
            })
        };
        if !(self.strip.is_finite() && self.strip > 0.0 && self.strip <= 1.0) {
            return bad("mount strip", self.strip, "in (0, 1]");
        }
        if !(self.max_shift.is_finite() && self.max_shift > 0.0) {
            return bad("mount max_shift", self.max_shift, "finite and > 0");
        }
        if !(self.max_turn.is_finite() && self.max_turn > 0.0) {
            return bad("mount max_turn", self.max_turn, "finite and > 0");
        }
        if !(self.min_score.is_finite() && (0.0..1.0).contains(&self.min_score)) {
            return bad("mount min_score", self.min_score, "in [0, 1)");
        }
        if !(4..=256).contains(&self.search) {
            return bad("mount search", f64::from(self.search), "in 4..=256");
        }
        Ok(())
    }
}

/// What one image says about the camera's mount, against the taught view
/// of the fingers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MountReading {
    /// Shift of the fingers in the image (x right, y down), pixels.
    pub shift: [f64; 2],
    /// Turn of the line between the fingers, radians (positive turns image
    /// x towards image y).
    pub turn: f64,
    /// The lower of the two fingers' correlations with the taught edges,
    /// in [−1, 1].
    pub score: f64,
    /// Whether the reading says the mount changed.
    pub changed: bool,
}

/// The taught edges of one finger: a rectangle of the half-resolution
/// edge field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct FingerTemplate {
    /// Top-left corner and size, half-resolution pixels.
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    /// The mean edge field, two values a pixel, row by row.
    field: Vec<f32>,
}

/// The mount check of a servo: see the [module](self).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MountData", into = "MountData")]
pub struct MountCheck {
    config: MountCheckConfig,
    /// The image size it was taught at, pixels.
    size: (u32, u32),
    fingers: [FingerTemplate; 2],
    /// The reading that counts as the taught mount: zero when taught, the
    /// reading of the new goal view after [`MountCheck::rebase`].
    reference: MountReference,
}

/// The fingers' shift and turn that a [`MountCheck`] reads as its mount.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct MountReference {
    /// Full-resolution pixels.
    shift: [f64; 2],
    /// Radians.
    turn: f64,
}

/// The saved form of a [`MountCheck`], checked when loaded.
#[derive(Serialize, Deserialize)]
struct MountData {
    config: MountCheckConfig,
    size: (u32, u32),
    fingers: [FingerTemplate; 2],
    /// Absent in files saved before [`MountCheck::rebase`]: the taught
    /// mount.
    #[serde(default)]
    reference: MountReference,
}

impl From<MountCheck> for MountData {
    fn from(m: MountCheck) -> Self {
        Self {
            config: m.config,
            size: m.size,
            fingers: m.fingers,
            reference: m.reference,
        }
    }
}

impl TryFrom<MountData> for MountCheck {
    type Error = ServoError;

    fn try_from(d: MountData) -> Result<Self, ServoError> {
        d.config.validate()?;
        let (w, h) = d.size;
        if !(MIN_SIDE..=MAX_SIDE).contains(&w) || !(MIN_SIDE..=MAX_SIDE).contains(&h) {
            return Err(ServoError::Corrupt(format!(
                "mount check taught at {w} x {h} pixels"
            )));
        }
        let (hw, hh) = (w as usize / 2, h as usize / 2);
        for f in &d.fingers {
            let fits = f.w > 0
                && f.h > 0
                && f.x0.checked_add(f.w).is_some_and(|r| r <= hw)
                && f.y0.checked_add(f.h).is_some_and(|b| b <= hh)
                && f.field.len() == 2 * f.w * f.h
                && f.field.iter().all(|v| v.is_finite());
            if !fits || energy(&f.field) <= 0.0 {
                return Err(ServoError::Corrupt(
                    "mount check: a finger template does not fit its image".into(),
                ));
            }
        }
        let r = d.reference;
        // A rebased reference is a reading within the search: anything
        // beyond it was never measured.
        let reach = 2.0 * f64::from(d.config.search);
        if !(r.shift.iter().all(|v| v.is_finite() && v.abs() <= reach)
            && r.turn.is_finite()
            && r.turn.abs() <= std::f64::consts::PI)
        {
            return Err(ServoError::Corrupt(
                "mount check: a reference reading out of range".into(),
            ));
        }
        Ok(Self {
            config: d.config,
            size: d.size,
            fingers: d.fingers,
            reference: r,
        })
    }
}

/// The Sobel magnitude (of 8-bit luminance at half resolution) at which
/// an edge counts half: about a 10-level step, far below a finger's edge
/// against the table and near the table's own texture.
const CONTRAST: f32 = 40.0;

/// The consistency of an edge over the teaching images (the length of its
/// mean over its mean length) below which it is not the fingers'.
const CONSISTENT: f32 = 0.6;

/// The template magnitude of a clear edge (a strong edge has about 0.3 to
/// 0.6 after the 3 × 3 mean).
const CLEAR_EDGE: f32 = 0.25;

/// The least share of a finger's template that must be clear edges: 0.5 %,
/// a few hundred pixels' worth of the fingers' outline in the default view;
/// a view without fingers, whose edges all moved in the sweep, has none.
const MIN_EDGE_SHARE: f64 = 0.005;

/// Smallest and largest image side the check takes, pixels.
const MIN_SIDE: u32 = 32;
const MAX_SIDE: u32 = 8192;

/// The edge field of an image at half resolution: two values a pixel
/// (doubled-angle gradient, magnitude |∇I|), row by row.
struct EdgeField {
    w: usize,
    h: usize,
    v: Vec<f32>,
}

impl EdgeField {
    /// The field of `image`, its columns up to `columns` (half resolution)
    /// only.
    fn of(image: &RgbImage, columns: usize) -> Self {
        let (w, h) = ((image.width() / 2) as usize, (image.height() / 2) as usize);
        let w = w.min(columns);
        // Half resolution by 2 × 2 means of the luminance: the sensor's
        // noise averages, and the search is four times cheaper.
        let mut lum = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = 0.0;
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = image.get_pixel((2 * x + dx) as u32, (2 * y + dy) as u32).0;
                    s +=
                        0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2]);
                }
                lum[y * w + x] = s / 4.0;
            }
        }
        let mut raw = vec![0f32; 2 * w * h];
        let at = |x: usize, y: usize| lum[y * w + x];
        for y in 1..h.saturating_sub(1) {
            for x in 1..w.saturating_sub(1) {
                // Sobel: a derivative smoothed across it.
                let gx = (at(x + 1, y - 1) + 2.0 * at(x + 1, y) + at(x + 1, y + 1))
                    - (at(x - 1, y - 1) + 2.0 * at(x - 1, y) + at(x - 1, y + 1));
                let gy = (at(x - 1, y + 1) + 2.0 * at(x, y + 1) + at(x + 1, y + 1))
                    - (at(x - 1, y - 1) + 2.0 * at(x, y - 1) + at(x + 1, y - 1));
                let m2 = gx * gx + gy * gy;
                if m2 > 0.0 {
                    // The edge's orientation, weighted by a contrast that
                    // saturates: a finger edge counts whether the light or
                    // a shadow behind it makes it strong or weak.
                    let m = m2.sqrt();
                    let weight = m / (m + CONTRAST) / m2;
                    raw[2 * (y * w + x)] = (gx * gx - gy * gy) * weight;
                    raw[2 * (y * w + x) + 1] = 2.0 * gx * gy * weight;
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
    fn magnitudes(&self) -> impl Iterator<Item = f32> + '_ {
        self.v.chunks_exact(2).map(|p| p[0].hypot(p[1]))
    }

    /// The field at half this resolution (means of 2 × 2).
    fn halved(&self) -> Self {
        let (v, w, h) = halve(&self.v, self.w, self.h);
        Self { w, h, v }
    }

    fn get(&self, x: isize, y: isize) -> [f32; 2] {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            return [0.0; 2];
        }
        let i = 2 * (y as usize * self.w + x as usize);
        [self.v[i], self.v[i + 1]]
    }
}

/// Sum of squares of a field.
fn energy(field: &[f32]) -> f64 {
    field.iter().map(|&v| f64::from(v) * f64::from(v)).sum()
}

/// The template `t` (at `x0`, `y0`, `w` × `h` of the field's grid) against
/// `field` displaced by (`dx`, `dy`) and sheared along y by `shear` (y
/// pixels per x pixel from the template's middle column): normalised
/// correlation over the template's edges.
#[allow(clippy::too_many_arguments)]
fn score(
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

/// The shears of image y along x the fine search tries, y pixels per x
/// pixel: a finger opened or closed moves along y more at its near end
/// than at its far end (perspective); without them that reads as a shift
/// in x along the fingers' slanted edges.
const SHEARS: [f64; 9] = [-0.12, -0.09, -0.06, -0.03, 0.0, 0.03, 0.06, 0.09, 0.12];

/// The doubled-angle cosine above which an edge counts as near-vertical
/// (its gradient within about 23° of image x): the fingertips' end faces.
const VERTICAL: f32 = 0.7;

/// The fewest rows of a fingertip's end face [`FingerTemplate::tip_x`]
/// reads x from (half-resolution rows; the default view's tips have
/// about 50 each).
const MIN_TIP_ROWS: usize = 8;

/// How far the fingertips' search for x reaches around the whole finger's
/// fit, half-resolution pixels: the fit of a finger opened to 30 mm was
/// off by up to 2.7.
const TIP_REACH: isize = 4;

/// The vertex of the parabola through (−1, a), (0, b), (1, c), in [−0.5, 0.5].
fn vertex(a: f64, b: f64, c: f64) -> f64 {
    let den = a - 2.0 * b + c;
    if den < 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

/// A two-channel field of `w` × `h` at half the resolution: the means of
/// 2 × 2, the odd last row and column dropped. Returns it with its size.
fn halve(field: &[f32], w: usize, h: usize) -> (Vec<f32>, usize, usize) {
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

impl FingerTemplate {
    /// The template halved (means of 2 × 2), on the halved grid.
    fn halved(&self) -> (Vec<f32>, usize, usize, usize, usize) {
        let (v, w, h) = halve(&self.field, self.w, self.h);
        (v, self.x0 / 2, self.y0 / 2, w, h)
    }

    /// The centroid of the template's edges, half-resolution pixels.
    fn centre(&self) -> [f64; 2] {
        let (mut sx, mut sy, mut s) = (0.0, 0.0, 0.0);
        for y in 0..self.h {
            for x in 0..self.w {
                let i = 2 * (y * self.w + x);
                let m = f64::from(self.field[i].hypot(self.field[i + 1]));
                sx += m * (self.x0 + x) as f64;
                sy += m * (self.y0 + y) as f64;
                s += m;
            }
        }
        if s > 0.0 { [sx / s, sy / s] } else { [0.0; 2] }
    }

    /// Where the finger is in `field` (half resolution), coarse to fine:
    /// its displacement, half-resolution pixels, and its correlation.
    fn locate(&self, field: &EdgeField, coarse: &EdgeField, search: usize) -> ([f64; 2], f64) {
        let (ct, cx0, cy0, cw, ch) = self.halved();
        let r = search.div_ceil(4) as isize;
        let mut best = ((0isize, 0isize), f64::NEG_INFINITY);
        for dy in -r..=r {
            for dx in -r..=r {
                let s = score(&ct, cx0, cy0, cw, ch, coarse, (dx, dy), 0.0);
                if s > best.1 {
                    best = ((dx, dy), s);
                }
            }
        }
        let around = (2 * best.0.0, 2 * best.0.1);
        let at = |d: (isize, isize), shear: f64| {
            score(
                &self.field,
                self.x0,
                self.y0,
                self.w,
                self.h,
                field,
                d,
                shear,
            )
        };
        let mut fine = (around, 0.0, f64::NEG_INFINITY);
        for &shear in &SHEARS {
            for dy in -2..=2 {
                for dx in -2..=2 {
                    let d = (around.0 + dx, around.1 + dy);
                    let s = at(d, shear);
                    if s > fine.2 {
                        fine = (d, shear, s);
                    }
                }
            }
        }
        let (d, shear, s) = fine;
        let sub_y = vertex(at((d.0, d.1 - 1), shear), s, at((d.0, d.1 + 1), shear));
        let x = self.tip_x(field, d, shear).unwrap_or_else(|| {
            d.0 as f64 + vertex(at((d.0 - 1, d.1), shear), s, at((d.0 + 1, d.1), shear))
        });
        ([x, d.1 as f64 + sub_y], s)
    }

    /// The finger's x displacement read from its fingertip's end face
    /// alone, row by row: in each row where the template has a clear
    /// near-vertical edge, the vertical-edge ridge's crest in the image
    /// (within [`TIP_REACH`] of the whole finger's fit `d`) against the
    /// template's, and the median over the rows. Opening and closing move a
    /// finger along image y, which moves that face only along itself,
    /// while its slanted sides, seen more or less from the side, trade y
    /// for x in the fit of the whole finger; a part or a shadow next to the
    /// tip moves the crest in the rows it covers only. `None` where fewer
    /// than [`MIN_TIP_ROWS`] rows have a crest.
    fn tip_x(&self, field: &EdgeField, d: (isize, isize), shear: f64) -> Option<f64> {
        // The vertical-edge strength: the doubled-angle field's x part
        // where it is near-vertical.
        let vertical = |p: [f32; 2]| {
            if p[0] > VERTICAL * p[0].hypot(p[1]) {
                p[0]
            } else {
                0.0
            }
        };
        let crest = |row: &dyn Fn(isize) -> f32, from: isize, to: isize| -> Option<(f64, f32)> {
            let (best, v) = (from..=to)
                .map(|x| (x, row(x)))
                .max_by(|a, b| a.1.total_cmp(&b.1))?;
            // A crest at the window's edge may lie beyond it.
            if best == from || best == to || v <= 0.0 {
                return None;
            }
            let sub = vertex(
                f64::from(row(best - 1)),
                f64::from(v),
                f64::from(row(best + 1)),
            );
            Some((best as f64 + sub, v))
        };
        let mut shifts = Vec::with_capacity(self.h);
        for y in 0..self.h {
            let t = |x: isize| {
                if x < 0 || x as usize >= self.w {
                    return 0.0;
                }
                let i = 2 * (y * self.w + x as usize);
                vertical([self.field[i], self.field[i + 1]])
            };
            let Some((tx, tv)) = crest(&t, -1, self.w as isize) else {
                continue;
            };
            if tv < CLEAR_EDGE {
                continue;
            }
            let offset = (shear * (tx - self.w as f64 / 2.0)).round() as isize;
            let fy = (self.y0 + y) as isize + d.1 + offset;
            let centre = (self.x0 as f64 + tx).round() as isize + d.0;
            let f = |x: isize| vertical(field.get(x, fy));
            if let Some((fx, fv)) = crest(&f, centre - TIP_REACH, centre + TIP_REACH)
                && fv >= 0.5 * tv
            {
                shifts.push(fx - self.x0 as f64 - tx);
            }
        }
        if shifts.len() < MIN_TIP_ROWS {
            return None;
        }
        shifts.sort_by(f64::total_cmp);
        Some(shifts[shifts.len() / 2])
    }
}

/// A [`MountCheck`] being taught: the goal view's edges and those of the
/// teaching images added so far ([`MountCheck::teaching`]).
#[derive(Debug)]
pub struct MountTeaching {
    config: MountCheckConfig,
    size: (u32, u32),
    columns: usize,
    sum: Vec<f32>,
    /// The sum of the field's magnitudes, a value a pixel.
    magnitudes: Vec<f32>,
    w: usize,
    h: usize,
    images: usize,
}

impl MountTeaching {
    /// Adds one teaching image (of the goal view's size, else
    /// [`ServoError::ImageSize`]).
    pub fn add(&mut self, image: &RgbImage) -> Result<(), ServoError> {
        if image.dimensions() != self.size {
            return Err(ServoError::ImageSize {
                expected: self.size,
                found: image.dimensions(),
            });
        }
        let f = EdgeField::of(image, self.columns);
        self.sum.iter_mut().zip(&f.v).for_each(|(s, v)| *s += v);
        self.magnitudes
            .iter_mut()
            .zip(f.magnitudes())
            .for_each(|(s, m)| *s += m);
        self.images += 1;
        Ok(())
    }

    /// The check: the mean edges of the images taught, one template for
    /// each half of the strip. Fails with [`ServoError::Corrupt`] if no
    /// edges are in either half (no fingers in view).
    pub fn finish(self) -> Result<MountCheck, ServoError> {
        let n = self.images as f32;
        // An edge that stood still in every teaching image has a mean as
        // long as its mean magnitude (consistency 1); the table's texture
        // and the parts, moving under the camera, have about 1/√n. Edges
        // below `CONSISTENT` are dropped, above it weighted up to 1.
        let mut mean: Vec<f32> = self.sum.iter().map(|s| s / n).collect();
        if self.images > 1 {
            for (i, &m) in self.magnitudes.iter().enumerate() {
                let (a, b) = (self.sum[2 * i], self.sum[2 * i + 1]);
                let c = if m > 0.0 { a.hypot(b) / m } else { 0.0 };
                let weight = ((c - CONSISTENT) / (1.0 - CONSISTENT)).clamp(0.0, 1.0);
                mean[2 * i] *= weight;
                mean[2 * i + 1] *= weight;
            }
        }
        // One finger in each half of the strip, with an even size for the
        // coarse level.
        let half = (self.h / 2) & !1;
        let w = self.w & !1;
        let finger = |y0: usize, h: usize| {
            let mut field = Vec::with_capacity(2 * w * h);
            for y in y0..y0 + h {
                field.extend_from_slice(&mean[2 * y * self.w..2 * (y * self.w + w)]);
            }
            FingerTemplate {
                x0: 0,
                y0,
                w,
                h,
                field,
            }
        };
        let fingers = [finger(0, half), finger(self.h - half, half)];
        // A finger is a set of edges that stood still: at least
        // `MIN_EDGE_SHARE` of its half of the strip must hold a clear one.
        let edges = |f: &FingerTemplate| {
            f.field
                .chunks_exact(2)
                .filter(|p| p[0].hypot(p[1]) > CLEAR_EDGE)
                .count()
        };
        if fingers
            .iter()
            .any(|f| (edges(f) as f64) < MIN_EDGE_SHARE * (f.w * f.h) as f64)
        {
            return Err(ServoError::Corrupt(
                "mount check: no edges of the fingers in the strip".into(),
            ));
        }
        Ok(MountCheck {
            config: self.config,
            size: self.size,
            fingers,
            reference: MountReference::default(),
        })
    }
}

impl MountCheck {
    /// Starts teaching the check from the goal view `goal`; the teaching
    /// sweep's images are then [added](MountTeaching::add). Without them
    /// the table and the part around the fingers stay in the template.
    pub fn teaching(
        goal: &RgbImage,
        config: MountCheckConfig,
    ) -> Result<MountTeaching, ServoError> {
        config.validate()?;
        let size = goal.dimensions();
        if !(MIN_SIDE..=MAX_SIDE).contains(&size.0) || !(MIN_SIDE..=MAX_SIDE).contains(&size.1) {
            return Err(ServoError::InvalidConfig {
                name: "mount check image side",
                value: f64::from(size.0.min(size.1)),
                expected: "32 to 8192 pixels",
            });
        }
        let columns = ((f64::from(size.0 / 2) * config.strip).ceil() as usize).max(2);
        let f = EdgeField::of(goal, columns);
        Ok(MountTeaching {
            config,
            size,
            columns,
            magnitudes: f.magnitudes().collect(),
            sum: f.v,
            w: f.w,
            h: f.h,
            images: 1,
        })
    }

    /// The check taught from the goal view `goal` and the images of the
    /// teaching sweep `teaching` ([`teaching`](Self::teaching), every
    /// image [added](MountTeaching::add), [finished](MountTeaching::finish)).
    pub fn teach(
        goal: &RgbImage,
        teaching: &[RgbImage],
        config: MountCheckConfig,
    ) -> Result<Self, ServoError> {
        let mut t = Self::teaching(goal, config)?;
        for image in teaching {
            t.add(image)?;
        }
        t.finish()
    }

    /// Its configuration.
    pub fn config(&self) -> &MountCheckConfig {
        &self.config
    }

    /// What `image` says about the mount. Fails with
    /// [`ServoError::ImageSize`] for an image of another size than the
    /// taught ones.
    pub fn measure(&self, image: &RgbImage) -> Result<MountReading, ServoError> {
        Ok(self.against_reference(self.read(image)?))
    }

    /// A raw reading ([`read`](Self::read)) against the mount held.
    fn against_reference(&self, (shift, turn, score): ([f64; 2], f64, f64)) -> MountReading {
        let r = self.reference;
        let shift = [shift[0] - r.shift[0], shift[1] - r.shift[1]];
        let turn = turn - r.turn;
        // The fingers open and close along image y, each seen a little
        // more or less from the side: y shifts of their own that the mean
        // cancels only to first order, hence the looser bound.
        let changed = shift[0].abs() > self.config.max_shift
            || shift[1].abs() > 2.0 * self.config.max_shift
            || turn.abs() > self.config.max_turn
            || score < self.config.min_score;
        MountReading {
            shift,
            turn,
            score,
            changed,
        }
    }

    /// Takes the fingers in `image` as the mount from now on: after the
    /// camera moved and the goal was shown again (`set_goal_view` of the
    /// Q-learners), the new mount is the one to hold. Returns the reading
    /// against the mount held so far. Where the fingers are not found in
    /// `image` (its score below [`MountCheckConfig::min_score`]) the
    /// reference stays and every later image still reads as changed: the
    /// check must then be taught again.
    pub fn rebase(&mut self, image: &RgbImage) -> Result<MountReading, ServoError> {
        let raw = self.read(image)?;
        let reading = self.against_reference(raw);
        if reading.score >= self.config.min_score {
            self.reference = MountReference {
                shift: raw.0,
                turn: raw.1,
            };
        }
        Ok(reading)
    }

    /// The fingers' shift (full-resolution pixels) and turn in `image`
    /// against the taught view, and the lower of their scores.
    fn read(&self, image: &RgbImage) -> Result<([f64; 2], f64, f64), ServoError> {
        if image.dimensions() != self.size {
            return Err(ServoError::ImageSize {
                expected: self.size,
                found: image.dimensions(),
            });
        }
        let search = (self.config.search / 2) as usize;
        let columns = self.fingers[0].w + search + 2;
        let field = EdgeField::of(image, columns);
        let coarse = field.halved();
        let [(d0, s0), (d1, s1)] = [
            self.fingers[0].locate(&field, &coarse, search),
            self.fingers[1].locate(&field, &coarse, search),
        ];
        let (c0, c1) = (self.fingers[0].centre(), self.fingers[1].centre());
        let v = [c1[0] - c0[0], c1[1] - c0[1]];
        let moved = [v[0] + d1[0] - d0[0], v[1] + d1[1] - d0[1]];
        let turn = (v[0] * moved[1] - v[1] * moved[0]).atan2(v[0] * moved[0] + v[1] * moved[1]);
        // Back to full-resolution pixels.
        Ok(([d0[0] + d1[0], d0[1] + d1[1]], turn, s0.min(s1)))
    }

    /// [`Outcome::MountChanged`] if `image` says the mount changed, with
    /// the reading.
    pub fn judge(&self, image: &RgbImage) -> Result<(Option<Outcome>, MountReading), ServoError> {
        let r = self.measure(image)?;
        Ok((r.changed.then_some(Outcome::MountChanged), r))
    }
}

impl Guard for MountCheck {
    /// [`Outcome::MountChanged`] when the image's fingers say the mount
    /// moved; an image of another size is left to the encoder to refuse.
    fn before_decision(&mut self, input: &GuardInput<'_>) -> Option<Outcome> {
        self.judge(input.image).ok()?.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A 320 × 240 view: two dark fingers (tapered boxes) at the left edge,
    /// `open` pixels apart beyond the nominal, the whole image turned by
    /// `turn` about its centre and shifted by `shift`, on a speckled table
    /// moved by `table` pixels, lit by `gain`, with noise of `noise` levels.
    fn view(
        shift: [f64; 2],
        turn: f64,
        open: f64,
        table: [i64; 2],
        gain: f64,
        noise: f64,
        seed: u64,
    ) -> RgbImage {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (c, s) = (turn.cos(), turn.sin());
        RgbImage::from_fn(320, 240, |x, y| {
            // Back into the untransformed view.
            let (px, py) = (
                f64::from(x) - shift[0] - 160.0,
                f64::from(y) - shift[1] - 120.0,
            );
            let (u, v) = (c * px + s * py + 160.0, -s * px + c * py + 120.0);
            let top = v < 55.0 - open / 2.0 - 0.2 * u && v > -40.0;
            let bottom = v > 185.0 + open / 2.0 + 0.2 * u && v < 280.0;
            let finger = u < 90.0 && (top || bottom);
            let (tx, ty) = (i64::from(x) + table[0], i64::from(y) + table[1]);
            // A hash, not a grating: the table's speckle has no period that
            // a moved table could repeat.
            let mut hsh = (tx.div_euclid(2) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ (ty.div_euclid(2) as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
            hsh ^= hsh >> 29;
            hsh = hsh.wrapping_mul(0xBF58_476D_1CE4_E5B9);
            hsh ^= hsh >> 32;
            let speck = (hsh % 61) as f64;
            let base = if finger { 70.0 } else { 160.0 + speck };
            let n: f64 = rng.random_range(-noise..=noise);
            let g = (base * gain + n).clamp(0.0, 255.0) as u8;
            Rgb([g, g, g.saturating_add(4)])
        })
    }

    fn taught() -> MountCheck {
        let teaching: Vec<_> = (0..6)
            .map(|k| view([0.0; 2], 0.0, 0.0, [7 * k, -5 * k], 1.0, 0.0, k as u64))
            .collect();
        MountCheck::teach(
            &view([0.0; 2], 0.0, 0.0, [0, 0], 1.0, 0.0, 99),
            &teaching,
            MountCheckConfig::default(),
        )
        .unwrap()
    }

    #[test]
    fn the_taught_mount_holds_under_light_noise_opening_and_a_moving_table() {
        let check = taught();
        for (k, (gain, noise, open)) in [
            (1.0, 0.0, 0.0),
            (0.5, 0.0, 0.0),
            (1.4, 0.0, 0.0),
            (1.0, 12.0, 0.0),
            (1.0, 0.0, 20.0),
            (1.0, 0.0, -16.0),
        ]
        .into_iter()
        .enumerate()
        {
            let r = check
                .measure(&view(
                    [0.0; 2],
                    0.0,
                    open,
                    [13 * k as i64 + 3, 11],
                    gain,
                    noise,
                    k as u64 + 20,
                ))
                .unwrap();
            assert!(!r.changed, "gain {gain} noise {noise} open {open}: {r:?}");
        }
    }

    #[test]
    fn a_shift_and_a_turn_are_measured() {
        let check = taught();
        let r = check
            .measure(&view([3.0, -2.0], 0.0, 0.0, [5, 5], 1.0, 0.0, 1))
            .unwrap();
        assert!(r.changed, "{r:?}");
        assert!(
            (r.shift[0] - 3.0).abs() < 0.4 && (r.shift[1] + 2.0).abs() < 0.4,
            "{r:?}"
        );
        let turn = 1f64.to_radians();
        let r = check
            .measure(&view([0.0; 2], turn, 0.0, [5, 5], 1.0, 0.0, 1))
            .unwrap();
        assert!(r.changed, "{r:?}");
        // The fingers' patches turn with the image, which their shifts see
        // only in part: the turn reads within half of itself.
        assert!((r.turn - turn).abs() < 0.5 * turn, "{r:?}");
        // A large change (beyond the search) is still a change.
        let r = check
            .measure(&view([60.0, 40.0], 0.2, 0.0, [5, 5], 1.0, 0.0, 1))
            .unwrap();
        assert!(r.changed, "{r:?}");
    }

    #[test]
    fn a_rebased_check_holds_the_new_mount() {
        let mut check = taught();
        let moved = view([3.0, -2.0], 0.0, 0.0, [5, 5], 1.0, 0.0, 1);
        // The rebase reads the change against the taught mount ...
        let r = check.rebase(&moved).unwrap();
        assert!(r.changed && (r.shift[0] - 3.0).abs() < 0.4, "{r:?}");
        // ... and from then on the moved mount is the one held.
        let r = check
            .measure(&view([3.0, -2.0], 0.0, 0.0, [-9, 4], 1.0, 0.0, 2))
            .unwrap();
        assert!(!r.changed && r.shift[0].abs() < 0.4, "{r:?}");
        let r = check
            .measure(&view([0.0; 2], 0.0, 0.0, [5, 5], 1.0, 0.0, 3))
            .unwrap();
        assert!(r.changed && (r.shift[0] + 3.0).abs() < 0.4, "{r:?}");
        // A view without the fingers leaves the reference where it was.
        let before = check.clone();
        let blank = RgbImage::from_pixel(320, 240, Rgb([128, 128, 128]));
        assert!(check.rebase(&blank).unwrap().changed);
        assert_eq!(check, before);
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let check = taught();
        assert!(matches!(
            check.measure(&RgbImage::new(100, 100)),
            Err(ServoError::ImageSize { .. })
        ));
        assert!(matches!(
            MountCheck::teach(&RgbImage::new(320, 240), &[], MountCheckConfig::default()),
            Err(ServoError::Corrupt(_))
        ));
        let bad = MountCheckConfig {
            max_shift: f64::NAN,
            ..MountCheckConfig::default()
        };
        assert!(
            MountCheck::teach(&view([0.0; 2], 0.0, 0.0, [0, 0], 1.0, 0.0, 0), &[], bad).is_err()
        );
        let json = serde_json::to_string(&check).unwrap();
        let back: MountCheck = serde_json::from_str(&json).unwrap();
        assert_eq!(back, check);
        let mut data: serde_json::Value = serde_json::from_str(&json).unwrap();
        // A file saved before the rebase had no reference: the taught mount.
        let mut older = data.clone();
        older.as_object_mut().unwrap().remove("reference");
        assert_eq!(serde_json::from_value::<MountCheck>(older).unwrap(), check);
        let mut far = data.clone();
        far["reference"]["shift"][0] = serde_json::json!(1e9);
        assert!(serde_json::from_value::<MountCheck>(far).is_err());
        data["fingers"][0]["w"] = serde_json::json!(100_000);
        assert!(serde_json::from_value::<MountCheck>(data).is_err());
    }
}
