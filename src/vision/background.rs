//! The table the front end works on, learned at teaching: a generalisation
//! of the paper's MaxDiff (§4.1, eq. 1) from a grey table to any table.
//!
//! MaxDiff(c) is how far a colour lies from the grey axis: the colourfulness
//! of c against a grey background of any brightness, since
//! MaxDiff(c − k·(1, 1, 1)) = MaxDiff(c) for every k. A table of albedo
//! colour β (its **chromaticity**, scaled to mean 1; grey is (1, 1, 1)) is
//! seen, by the dichromatic reflection model, as a·β + k·(1, 1, 1): its
//! diffuse colour at some brightness a, plus a white highlight or sheen
//! k ≥ 0. MaxDiff ignores the k, so the learned score of a pixel is
//!
//! ```text
//! score(c) = min_j  min_{0 ≤ a ≤ min_k c_k/β_jk}  MaxDiff(c − a·β_j)
//! ```
//!
//! over the table's few chromaticities β_j (a wood's light and dark grain,
//! the two threads of a mat, the inks of a print on white paper, whose
//! mixtures with the paper are inks under a white "sheen"). The bound on a
//! is the highlight's k ≥ 0: without it every colour of the table's hue,
//! an orange part on a beige table, would score 0. With the one
//! chromaticity (1, 1, 1) the score is eq. 1 exactly.
//!
//! **Why a handful of chromaticities**, not a per-pixel model or a texture
//! model: the camera rides on the hand, so the table moves through the image
//! from one view to the next and a per-pixel background learned at the goal
//! is wrong everywhere else; a texture model needs a window larger than the
//! part's edges to tell grain from outline. Chromaticity is what a table
//! keeps wherever the camera looks and however bright the light or the
//! shadow of the arm is, and its score is the paper's in form, threshold
//! and Otsu histogram unchanged. What it cannot do is tell a part from a
//! table of the part's own hue: teaching then refuses with
//! [`VisionError::Indistinguishable`] rather than servo on noise.
//!
//! The score is computed as a per-pixel transform before the front end's
//! unchanged pass ([`Background::neutralise`]): each pixel is moved to
//! c − a·β_j for its nearest chromaticity and best a, which puts the table
//! on the grey axis and keeps the score as the new pixel's MaxDiff; the
//! mean filter, threshold (fixed or Otsu's), cleanup and selection then
//! run as on the grey table. The state encoder's sub-pixel outline
//! ([`subpixel_area`](mod@super::subpixel_area)) reads the same moved
//! image: it grows the silhouette into every neighbour colourful by
//! eq. 1 and reads the eigenspace crop's coverage by it, so on the raw
//! image of a colourful table it would take the table for part. The
//! transform runs on vectors of pixels, one per lane (AVX-512, AVX2 or
//! portable blocks, chosen at run time), bit for bit the per-pixel
//! reference (property-tested).
//!
//! [`Background::Learn`], the default, behaves as the grey table until
//! teaching learns the table ([`Preprocessor::learn_table`](super::Preprocessor::learn_table)):
//! a table the grey front end already separates is kept as
//! [`Background::Grey`], so on the paper's grey table every silhouette is
//! bit-identical to the front end's before there was a choice.
//!
//! ```
//! use eyeinhand::image::{Rgb, RgbImage};
//! use eyeinhand::vision::{Background, Preprocessor};
//!
//! let in_disc = |x: u32, y: u32| (x as f64 - 60.0).hypot(y as f64 - 45.0) < 15.0;
//! // A blue disc on an orange-brown table, its grain light and dark.
//! let image = RgbImage::from_fn(120, 90, |x, y| {
//!     if in_disc(x, y) {
//!         Rgb([40, 70, 170])
//!     } else if (x / 4 + y / 7) % 2 == 0 {
//!         Rgb([220, 140, 60])
//!     } else {
//!         Rgb([180, 112, 50])
//!     }
//! });
//! // The paper's front end finds the disc on a grey table ...
//! let grey = Preprocessor::default();
//! let on_grey = RgbImage::from_fn(120, 90, |x, y| {
//!     if in_disc(x, y) { Rgb([40, 70, 170]) } else { Rgb([128, 128, 128]) }
//! });
//! let reference = grey.silhouette(&on_grey)?.count() as i64;
//! // ... but not on the brown one, more colourful than the disc ...
//! let lost = grey.silhouette(&image)?.count() as i64;
//! assert!((lost - reference).abs() > reference / 2, "{lost} vs {reference}");
//! // ... where the learned table gives the disc back.
//! let learned = grey.learn_table(&image)?;
//! assert!(matches!(learned.config().background, Background::Table(_)));
//! let disc = learned.silhouette(&image)?.count() as i64;
//! assert!((disc - reference).abs() <= reference / 10, "{disc} vs {reference}");
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::{Mask, Preprocessor, PreprocessorConfig, Target, VisionError, max_diff, mean_filter};
use image::RgbImage;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

mod neutralise;
pub(crate) use neutralise::with_neutral;

/// The most chromaticities a [`TableColours`] holds.
pub const MAX_TABLE_COLOURS: usize = 4;

/// A table whose filtered MaxDiff stays at or below this at the 95th
/// percentile is grey to the paper's front end, which then stays as it is.
pub const GREY_TABLE_MAX_DIFF: u8 = 20;

/// The least median score a part's silhouette must reach on a learned
/// table for teaching to go on (against the default threshold floor of
/// 30: a part this far from the table keeps its outline under the
/// threshold's changes from view to view).
pub const MIN_CONTRAST: u8 = 45;

/// Pixels darker than this mean brightness (of 255) carry no
/// chromaticity worth learning: noise and shadow dominate their hue.
const MIN_BRIGHTNESS: u32 = 24;

/// The least share of the table's samples a chromaticity must explain to
/// be kept: fewer are a part's sliver or a highlight, not the table.
const MIN_SHARE: f64 = 0.03;

/// A chromaticity's channel below this is taken as 0 (see [`TableColours::new`]).
const MIN_CHANNEL: f32 = 1e-6;

/// Pixels per block of the portable fast path ([`neutralise_blocks`]).
const BLOCK: usize = 32;

/// At most this many samples go into the clustering.
const MAX_SAMPLES: usize = 8192;

/// How far from a silhouette, in pixels, the table's samples begin: its
/// anti-aliased edge and its shadow belong to neither.
const MARGIN: usize = 4;

/// What the front end takes the table to look like.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Background {
    /// Not yet learned: the grey table of the paper until teaching learns
    /// the table it sees ([`Preprocessor::learn_table`]).
    #[default]
    Learn,
    /// The paper's grey table: eq. 1 as it stands.
    Grey,
    /// A learned table of one or more chromaticities.
    Table(TableColours),
}

/// A table's chromaticities β_j: the colours its surface takes at unit
/// mean brightness (each three finite numbers in [0, 3] with mean 1),
/// between 1 and [`MAX_TABLE_COLOURS`] of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TableColoursData", into = "TableColoursData")]
pub struct TableColours {
    chroma: [[f32; 3]; MAX_TABLE_COLOURS],
    count: usize,
}

#[derive(Serialize, Deserialize)]
struct TableColoursData {
    chroma: Vec<[f32; 3]>,
}

impl TryFrom<TableColoursData> for TableColours {
    type Error = VisionError;
    fn try_from(d: TableColoursData) -> Result<Self, VisionError> {
        TableColours::new(&d.chroma)
    }
}

impl From<TableColours> for TableColoursData {
    fn from(t: TableColours) -> Self {
        Self {
            chroma: t.chroma().to_vec(),
        }
    }
}

impl TableColours {
    /// The table of these chromaticities; each is scaled to mean 1. Errors:
    /// none or more than [`MAX_TABLE_COLOURS`], or one with a negative or
    /// non-finite channel or a mean of zero.
    pub fn new(chroma: &[[f32; 3]]) -> Result<Self, VisionError> {
        let invalid = |value: String, expected| VisionError::InvalidParameter {
            name: "table chromaticities",
            value,
            expected,
        };
        if chroma.is_empty() || chroma.len() > MAX_TABLE_COLOURS {
            return Err(invalid(
                format!("{} colours", chroma.len()),
                "1 to MAX_TABLE_COLOURS colours",
            ));
        }
        let mut out = [[1.0f32; 3]; MAX_TABLE_COLOURS];
        for (j, c) in chroma.iter().enumerate() {
            let mean = (c[0] + c[1] + c[2]) / 3.0;
            if !c.iter().all(|v| v.is_finite() && *v >= 0.0) || mean <= 0.0 || !mean.is_finite() {
                return Err(invalid(
                    format!("{c:?}"),
                    "finite, non-negative channels with a positive mean",
                ));
            }
            // A channel this small bounds the highlight by nothing the
            // pixels' bytes can resolve; as 0 its reciprocal stays finite.
            out[j] = c.map(|v| {
                let b = v / mean;
                if b < MIN_CHANNEL { 0.0 } else { b }
            });
        }
        Ok(Self {
            chroma: out,
            count: chroma.len(),
        })
    }

    /// The chromaticities, each with mean 1.
    pub fn chroma(&self) -> &[[f32; 3]] {
        &self.chroma[..self.count]
    }

    /// The pixel moved onto the grey axis by its nearest chromaticity: c −
    /// a·β_j with the best `a` of [`score`], whose MaxDiff is the score. The
    /// naive reference of [`neutralise_into`](Self::neutralise_into).
    #[inline(always)]
    fn neutral(&self, hoisted: &[Hoisted<f32>], p: [u8; 3]) -> [u8; 3] {
        let c = p.map(f32::from);
        let mut best = (f32::INFINITY, 0.0f32, 0usize);
        for (j, h) in hoisted.iter().enumerate() {
            let (score, a) = score(c, h);
            if score < best.0 {
                best = (score, a, j);
            }
        }
        let beta = &hoisted[best.2].beta;
        [0, 1, 2].map(|k| (c[k] - best.1 * beta[k]).round().clamp(0.0, 255.0) as u8)
    }

    /// The constants of [`score`] for each chromaticity.
    fn hoisted(&self) -> Vec<Hoisted<f32>> {
        self.chroma().iter().map(Hoisted::new).collect()
    }
}

/// The whole blocks of [`BLOCK`] pixels of `bytes` moved onto the grey axis:
/// [`TableColours::neutral`]'s arithmetic, one pixel per lane, in the same
/// order (no contraction, the same selections), so bit for bit its result.
#[inline(always)]
fn neutralise_blocks(hoisted: &[Hoisted<f32>], bytes: &mut [u8]) {
    for px in bytes.chunks_exact_mut(3 * BLOCK) {
        let mut c = [[0.0f32; BLOCK]; 3];
        for (l, p) in px.chunks_exact(3).enumerate() {
            for k in 0..3 {
                c[k][l] = f32::from(p[k]);
            }
        }
        let mut best = [f32::INFINITY; BLOCK];
        let mut best_a = [0.0f32; BLOCK];
        let mut best_beta = [[0.0f32; BLOCK]; 3];
        for h in hoisted {
            for l in 0..BLOCK {
                let (s, a) = score([c[0][l], c[1][l], c[2][l]], h);
                let better = s < best[l];
                best[l] = if better { s } else { best[l] };
                best_a[l] = if better { a } else { best_a[l] };
                for (row, &b) in best_beta.iter_mut().zip(&h.beta) {
                    row[l] = if better { b } else { row[l] };
                }
            }
        }
        let mut out = [[0u8; BLOCK]; 3];
        for k in 0..3 {
            for l in 0..BLOCK {
                out[k][l] = (c[k][l] - best_a[l] * best_beta[k][l])
                    .round()
                    .clamp(0.0, 255.0) as u8;
            }
        }
        for (l, p) in px.chunks_exact_mut(3).enumerate() {
            for k in 0..3 {
                p[k] = out[k][l];
            }
        }
    }
}

/// The constants of [`score`] for one chromaticity β, out of the pixel
/// loop: no division and no branch per pixel.
#[derive(Debug, Clone, Copy)]
struct Hoisted<T> {
    /// β itself.
    beta: [T; 3],
    /// 1/β_k where β_k > 0, else 0: the highlight's bound c_k/β_k on a.
    inv: [T; 3],
    /// 0 where β_k > 0, else ∞: a channel of no table colour bounds a by
    /// nothing.
    unbounded: [T; 3],
    /// β_i − β_j of the channel pairs (0, 1), (0, 2), (1, 2).
    slope: [T; 3],
    /// 1/(β_i − β_j), or 0 where the two are equal (no crossing: the
    /// candidate is then a = 0, which is admissible).
    inv_slope: [T; 3],
}

impl<T: Real> Hoisted<T> {
    fn new(beta: &[T; 3]) -> Self {
        let pairs = [(0, 1), (0, 2), (1, 2)];
        let slope = pairs.map(|(i, j)| beta[i] - beta[j]);
        Self {
            beta: *beta,
            inv: beta.map(|b| if b > T::ZERO { T::ONE / b } else { T::ZERO }),
            unbounded: beta.map(|b| if b > T::ZERO { T::ZERO } else { T::INFINITY }),
            slope,
            inv_slope: slope.map(|s| {
                if s.abs() > T::EPSILON {
                    T::ONE / s
                } else {
                    T::ZERO
                }
            }),
        }
    }
}

/// The score of colour `c` against chromaticity β (hoisted in `h`) and the
/// amount `a` of the table's colour that attains it: the least MaxDiff(c −
/// a·β) over a in [0, min_k c_k/β_k], the dichromatic model's diffuse table
/// colour a·β under a white highlight or sheen c − a·β ≥ 0 (see the [module
/// docs](self)). MaxDiff(d) = max over channel pairs of |d_i − d_j|, and
/// d_i − d_j = (c_i − c_j) − a·(β_i − β_j): convex in a and piecewise
/// linear, its kinks where two channels cross, so its least value on the
/// interval is at a crossing or an end. Branch-free, so that a block of
/// pixels runs it one per vector lane.
#[inline(always)]
fn score<T: Real>(c: [T; 3], h: &Hoisted<T>) -> (T, T) {
    let u = [c[0] - c[1], c[0] - c[2], c[1] - c[2]];
    let mut top = T::INFINITY;
    for ((&c, &inv), &unbounded) in c.iter().zip(&h.inv).zip(&h.unbounded) {
        let bound = c * inv + unbounded;
        top = if bound < top { bound } else { top };
    }
    // Every chromaticity has a channel of at least 1 (mean 1), so `top` is
    // finite; the select keeps it so for any β.
    top = if top < T::INFINITY { top } else { T::ZERO };
    let f = |a: T| {
        let mut worst = T::ZERO;
        for (&u, &slope) in u.iter().zip(&h.slope) {
            let d = (u - a * slope).abs();
            worst = if d > worst { d } else { worst };
        }
        worst
    };
    let mut best = (f(top), top);
    for (&u, &inv_slope) in u.iter().zip(&h.inv_slope) {
        let a = u * inv_slope;
        let a = if a > T::ZERO { a } else { T::ZERO };
        let a = if a < top { a } else { top };
        let v = f(a);
        let better = v < best.0;
        best = (
            if better { v } else { best.0 },
            if better { a } else { best.1 },
        );
    }
    best
}

/// The arithmetic [`score`] needs, for the pixels' `f32` and the learning's
/// `f64`.
trait Real:
    Copy
    + PartialOrd
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
{
    const ZERO: Self;
    const ONE: Self;
    const INFINITY: Self;
    const EPSILON: Self;
    fn abs(self) -> Self;
}

macro_rules! real {
    ($t:ty) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const INFINITY: Self = <$t>::INFINITY;
            const EPSILON: Self = 1e-6;
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
        }
    };
}
real!(f32);
real!(f64);

impl Background {
    /// The image as the front end's MaxDiff pass sees it on this table:
    /// unchanged for the grey table (and before learning), else every
    /// pixel moved onto the grey axis by its nearest chromaticity (see the
    /// [module docs](self)).
    pub fn neutralise<'i>(&self, image: &'i RgbImage) -> Cow<'i, RgbImage> {
        match self {
            Background::Learn | Background::Grey => Cow::Borrowed(image),
            Background::Table(t) => {
                let mut out = RgbImage::new(image.width(), image.height());
                t.neutralise_into(image.as_raw(), &mut out);
                Cow::Owned(out)
            }
        }
    }
}

impl Preprocessor {
    /// This front end with the table of `view` learned (see the [module
    /// docs](self)); `view` is the goal view at teaching, or a view of the
    /// empty table. A front end whose background is not
    /// [`Background::Learn`] is returned as it is. The table is sampled
    /// away from every silhouette (or, where silhouettes cover most of the
    /// view, from its border), its chromaticities clustered, and sampled
    /// once more away from the silhouettes the learned table gives.
    ///
    /// Errors: the errors of [`silhouette`](Self::silhouette), and
    /// [`VisionError::Indistinguishable`] on a learned table where the
    /// view's part is missing, reaches less than [`MIN_CONTRAST`], or
    /// covers more than half the view (the table not told apart).
    pub fn learn_table(&self, view: &RgbImage) -> Result<Preprocessor, VisionError> {
        if self.config().background != Background::Learn {
            return Ok(self.clone());
        }
        let grey = self.with_background(Background::Grey)?;
        let (w, h) = (view.width() as usize, view.height() as usize);
        let filtered = mean_filter(view, self.config().radius)?;
        let pixels = filtered.as_raw();
        let away = away_from(&grey.all_parts()?.silhouette(view)?, w, h);
        let share = away.iter().filter(|&&a| a).count() as f64 / (w * h) as f64;
        if share >= 0.25 {
            let mut values: Vec<u8> = pixels
                .chunks_exact(3)
                .zip(&away)
                .filter(|(_, a)| **a)
                .map(|(p, _)| max_diff(p[0], p[1], p[2]))
                .collect();
            let at = values.len() * 95 / 100;
            if *values.select_nth_unstable(at).1 <= GREY_TABLE_MAX_DIFF {
                return Ok(grey);
            }
        }
        let first = match cluster(&samples(pixels, &border_band(w, h))) {
            Some(t) => t,
            None => return Ok(grey),
        };
        let first = self.with_background(Background::Table(first))?;
        let away = away_from(&first.all_parts()?.silhouette(view)?, w, h);
        let share = away.iter().filter(|&&a| a).count() as f64 / (w * h) as f64;
        let sampled = if share >= 0.25 {
            away
        } else {
            border_band(w, h)
        };
        let table = match cluster(&samples(pixels, &sampled)) {
            Some(t) => t,
            None => return Ok(grey),
        };
        let learned = self.with_background(Background::Table(table))?;
        learned.check_contrast(view)?;
        Ok(learned)
    }

    /// The same front end on `background` (errors as [`new`](Self::new)).
    pub fn with_background(&self, background: Background) -> Result<Self, VisionError> {
        Self::new(PreprocessorConfig {
            background,
            ..*self.config()
        })
    }

    /// This front end keeping every component, as the table's sampling
    /// needs: the table is what no part covers.
    fn all_parts(&self) -> Result<Self, VisionError> {
        Self::new(PreprocessorConfig {
            largest_component: false,
            target: Target::default(),
            ..*self.config()
        })
    }

    /// [`VisionError::Indistinguishable`] unless the part in `view` stands
    /// out from the learned table (see [`learn_table`](Self::learn_table)).
    fn check_contrast(&self, view: &RgbImage) -> Result<(), VisionError> {
        let (contrast, part) = self.contrast_and_part(view)?;
        let pixels = part.width() as usize * part.height() as usize;
        if contrast < MIN_CONTRAST || 2 * part.count() > pixels {
            return Err(VisionError::Indistinguishable {
                contrast,
                needed: MIN_CONTRAST,
            });
        }
        Ok(())
    }

    /// How far the part in `view` stands out from this front end's table:
    /// the median score (eq. 1 on the grey table) over its silhouette, 0
    /// without one; teaching on a learned table needs [`MIN_CONTRAST`].
    ///
    /// Errors: those of [`silhouette`](Self::silhouette).
    pub fn part_contrast(&self, view: &RgbImage) -> Result<u8, VisionError> {
        Ok(self.contrast_and_part(view)?.0)
    }

    fn contrast_and_part(&self, view: &RgbImage) -> Result<(u8, Mask), VisionError> {
        let c = self.config();
        let part = self.silhouette(view)?;
        let neutral = c.background.neutralise(view);
        let filtered = mean_filter(&neutral, c.radius)?;
        let mut scores: Vec<u8> = filtered
            .as_raw()
            .chunks_exact(3)
            .zip(part.as_slice())
            .filter(|(_, m)| **m == 1)
            .map(|(p, _)| max_diff(p[0], p[1], p[2]))
            .collect();
        let contrast = if scores.is_empty() {
            0
        } else {
            let at = scores.len() / 2;
            *scores.select_nth_unstable(at).1
        };
        Ok((contrast, part))
    }
}

/// Whether each pixel lies more than [`MARGIN`] pixels (in the chessboard
/// metric) from every pixel of `mask`.
fn away_from(mask: &Mask, w: usize, h: usize) -> Vec<bool> {
    let m = mask.as_slice();
    // Rows first, then columns: a separable square dilation.
    let mut rows = vec![false; w * h];
    for y in 0..h {
        let row = &m[y * w..(y + 1) * w];
        let mut last: Option<usize> = None;
        let mut next = row.iter().position(|&v| v == 1);
        for x in 0..w {
            if row[x] == 1 {
                last = Some(x);
                next = row[x + 1..].iter().position(|&v| v == 1).map(|d| x + 1 + d);
            }
            let near_last = last.is_some_and(|l| x - l <= MARGIN);
            let near_next = next.is_some_and(|n| n - x <= MARGIN);
            rows[y * w + x] = near_last || near_next;
        }
    }
    let mut away = vec![true; w * h];
    for x in 0..w {
        for y in 0..h {
            let lo = y.saturating_sub(MARGIN);
            let hi = (y + MARGIN).min(h - 1);
            if (lo..=hi).any(|yy| rows[yy * w + x]) {
                away[y * w + x] = false;
            }
        }
    }
    away
}

/// The pixels within a tenth of the smaller side of the image's border: a
/// goal view's part is away from it.
fn border_band(w: usize, h: usize) -> Vec<bool> {
    let band = (w.min(h) / 10).max(2);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            x < band || y < band || x + band >= w || y + band >= h
        })
        .collect()
}

/// The brightness and chromaticity of the chosen pixels of a filtered
/// image bright enough to have one, at most [`MAX_SAMPLES`] of them, evenly
/// strided.
fn samples(pixels: &[u8], chosen: &[bool]) -> Vec<(f64, [f64; 3])> {
    let all: Vec<(f64, [f64; 3])> = pixels
        .chunks_exact(3)
        .zip(chosen)
        .filter(|(_, c)| **c)
        .filter_map(|(p, _)| {
            let s = u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2]);
            (s >= 3 * MIN_BRIGHTNESS).then(|| {
                let m = f64::from(s) / 3.0;
                (m, [0, 1, 2].map(|k| f64::from(p[k]) / m))
            })
        })
        .collect();
    let stride = all.len().div_ceil(MAX_SAMPLES).max(1);
    all.into_iter().step_by(stride).collect()
}

/// The score of a sample against a chromaticity.
fn distance((m, b): &(f64, [f64; 3]), c: &[f64; 3]) -> f64 {
    score(b.map(|v| m * v), &Hoisted::new(c)).0
}

/// The fewest chromaticities (up to [`MAX_TABLE_COLOURS`]) that bring the
/// 95th percentile of the samples' distance to their nearest down to
/// [`GREY_TABLE_MAX_DIFF`], each explaining at least [`MIN_SHARE`] of
/// them: farthest-point seeds refined by Lloyd's iterations, deterministic.
/// `None` without samples or where grey alone does that (the grey table).
fn cluster(samples: &[(f64, [f64; 3])]) -> Option<TableColours> {
    if samples.is_empty() {
        return None;
    }
    let nearest = |centres: &[[f64; 3]], s: &(f64, [f64; 3])| -> (usize, f64) {
        centres
            .iter()
            .enumerate()
            .map(|(j, c)| (j, distance(s, c)))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
    };
    let lloyd = |centres: &mut Vec<[f64; 3]>| {
        for _ in 0..8 {
            let mut sums = vec![([0.0f64; 3], 0usize); centres.len()];
            for s in samples {
                let (j, _) = nearest(centres, s);
                for (sum, v) in sums[j].0.iter_mut().zip(s.1) {
                    *sum += v;
                }
                sums[j].1 += 1;
            }
            let min = (MIN_SHARE * samples.len() as f64).ceil() as usize;
            *centres = sums
                .iter()
                .filter(|(_, n)| *n >= min.max(1))
                .map(|(sum, n)| sum.map(|v| v / *n as f64))
                .collect();
        }
    };
    let spread = |centres: &[[f64; 3]]| -> (f64, usize) {
        let mut d: Vec<(f64, usize)> = samples
            .iter()
            .enumerate()
            .map(|(i, s)| (nearest(centres, s).1, i))
            .collect();
        let at = d.len() * 95 / 100;
        let p95 = d.select_nth_unstable_by(at, |a, b| a.0.total_cmp(&b.0)).1.0;
        let far = d
            .iter()
            .fold((0.0, 0), |a, b| if b.0 > a.0 { *b } else { a });
        (p95, far.1)
    };
    if spread(&[[1.0; 3]]).0 <= f64::from(GREY_TABLE_MAX_DIFF) {
        // The grey axis explains the table: the paper's front end stays.
        return None;
    }
    let mut centres = vec![{
        let mut mean = [0.0; 3];
        for s in samples {
            for (m, v) in mean.iter_mut().zip(s.1) {
                *m += v / samples.len() as f64;
            }
        }
        mean
    }];
    lloyd(&mut centres);
    loop {
        let (p95, far) = spread(&centres);
        if p95 <= f64::from(GREY_TABLE_MAX_DIFF) || centres.len() >= MAX_TABLE_COLOURS {
            break;
        }
        let before = centres.len();
        centres.push(samples[far].1);
        lloyd(&mut centres);
        if centres.len() <= before {
            // The farthest sample was an outlier the share test dropped.
            break;
        }
    }
    let chroma: Vec<[f32; 3]> = centres.iter().map(|c| c.map(|v| v as f32)).collect();
    TableColours::new(&chroma).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::planar::Route;
    use image::Rgb;
    use proptest::prelude::*;

    /// The naive score: the least MaxDiff(c − a·β) on a fine grid of a
    /// over the admissible interval, for the nearest chromaticity.
    fn naive_score(t: &TableColours, p: [u8; 3]) -> f64 {
        let c = p.map(f64::from);
        t.chroma()
            .iter()
            .map(|b| {
                let b = b.map(f64::from);
                let top = (0..3)
                    .filter(|&k| b[k] > 0.0)
                    .map(|k| c[k] / b[k])
                    .fold(f64::INFINITY, f64::min);
                (0..=4000)
                    .map(|i| {
                        let a = top * f64::from(i) / 4000.0;
                        let d = [0, 1, 2].map(|k| c[k] - a * b[k]);
                        d[0].max(d[1]).max(d[2]) - d[0].min(d[1]).min(d[2])
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min)
    }

    proptest! {
        /// The fast score (kinks and ends only) is the fine grid's least
        /// value within the grid's step and the rounding to bytes.
        #[test]
        fn neutralised_max_diff_is_the_score(
            chroma in prop::collection::vec(prop::array::uniform3(0.0f32..2.0), 1..=MAX_TABLE_COLOURS),
            p in prop::array::uniform3(any::<u8>()),
        ) {
            prop_assume!(chroma.iter().all(|c| c.iter().sum::<f32>() > 0.01));
            let t = TableColours::new(&chroma).unwrap();
            let q = t.neutral(&t.hoisted(), p);
            let fast = f64::from(max_diff(q[0], q[1], q[2]));
            let naive = naive_score(&t, p);
            prop_assert!(fast <= naive + 1.5 && fast >= naive - 2.0, "fast {fast}, naive {naive}");
        }
    }

    /// `bytes` moved pixel by pixel by the naive reference.
    fn naive_neutralise(t: &TableColours, bytes: &[u8]) -> Vec<u8> {
        let hoisted = t.hoisted();
        let mut out = bytes.to_vec();
        for p in out.chunks_exact_mut(3) {
            let q = t.neutral(&hoisted, [p[0], p[1], p[2]]);
            p.copy_from_slice(&q);
        }
        out
    }

    /// Every route of the fast path (AVX-512 and AVX2 where the CPU has
    /// them, the portable blocks) and the dispatched one against the
    /// naive reference.
    fn check_fast_path(t: &TableColours, bytes: &[u8]) -> Result<(), String> {
        let naive = naive_neutralise(t, bytes);
        let mut routes = vec![("dispatched".to_owned(), {
            let mut out = vec![0; bytes.len()];
            t.neutralise_into(bytes, &mut out);
            out
        })];
        for route in Route::runnable() {
            let mut out = vec![0; bytes.len()];
            t.neutralise_on(route, bytes, &mut out);
            routes.push((format!("{route:?}"), out));
        }
        for (route, got) in routes {
            if got != naive {
                let at = got.iter().zip(&naive).position(|(a, b)| a != b);
                return Err(format!(
                    "{route}: first difference at byte {at:?} of {}",
                    bytes.len()
                ));
            }
        }
        Ok(())
    }

    proptest! {
        /// The fast path moves every pixel of an image of any size (1 px
        /// wide or high, shorter than a block, a block and a pixel) as the
        /// naive per-pixel reference does, bit for bit.
        #[test]
        fn the_fast_path_is_the_naive_reference(
            chroma in prop::collection::vec(prop::array::uniform3(0.0f32..2.5), 1..=MAX_TABLE_COLOURS),
            w in 1usize..=70,
            h in 1usize..=4,
            seed in any::<u64>(),
            table in prop::array::uniform3(any::<u8>()),
            vanishing in prop::option::of(0usize..3),
        ) {
            // A channel of no table colour takes the kernel's other branch.
            let mut chroma = chroma;
            if let Some(k) = vanishing {
                chroma[0][k] = 0.0;
            }
            prop_assume!(chroma.iter().all(|c| c.iter().sum::<f32>() > 0.01));
            let t = TableColours::new(&chroma).unwrap();
            // Half the pixels near one table colour, half anything.
            let mut state = seed | 1;
            let bytes: Vec<u8> = (0..3 * w * h)
                .map(|i| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    if state % 2 == 0 {
                        table[i % 3].saturating_add((state >> 8) as u8 % 9)
                    } else {
                        (state >> 16) as u8
                    }
                })
                .collect();
            prop_assert_eq!(check_fast_path(&t, &bytes), Ok(()));
        }
    }

    #[test]
    fn the_fast_path_handles_degenerate_images() {
        let tables = [
            TableColours::new(&[[1.3, 1.0, 0.7]]).unwrap(),
            TableColours::new(&[
                [3.0, 0.0, 0.0],
                [0.0, 1.5, 1.5],
                [1.0, 1.0, 1.0],
                [1.2, 1.2, 0.6],
            ])
            .unwrap(),
        ];
        for t in &tables {
            // Around the vectors of 8 and 16 pixels and the blocks of 32.
            for pixels in [
                0,
                1,
                7,
                8,
                9,
                15,
                16,
                17,
                BLOCK - 1,
                BLOCK,
                BLOCK + 1,
                47,
                48,
                49,
                3 * BLOCK + 7,
            ] {
                for fill in [[0u8; 3], [255; 3], [255, 0, 0], [130, 100, 70]] {
                    let bytes: Vec<u8> = fill.iter().copied().cycle().take(3 * pixels).collect();
                    assert_eq!(
                        check_fast_path(t, &bytes),
                        Ok(()),
                        "{pixels} px of {fill:?}"
                    );
                }
            }
            // A trailing partial pixel is copied as it is.
            let bytes = [200u8, 40, 40, 7, 9];
            for route in Route::runnable() {
                let mut out = [0u8; 5];
                t.neutralise_on(route, &bytes, &mut out);
                assert_eq!(&out[3..], &[7, 9], "{route:?}");
            }
        }
        let empty = RgbImage::new(0, 0);
        let learned = Background::Table(tables[0]);
        assert!(learned.neutralise(&empty).is_empty());
    }

    #[test]
    fn a_vanishing_channel_is_zero() {
        let t = TableColours::new(&[[1.0, 1.0, 1e-9]]).unwrap();
        assert_eq!(t.chroma()[0][2], 0.0);
    }

    #[test]
    fn the_grey_chromaticity_is_eq_1() {
        let t = TableColours::new(&[[1.0, 1.0, 1.0]]).unwrap();
        for p in [[200u8, 40, 90], [120, 118, 121], [0, 255, 3], [7, 7, 7]] {
            let q = t.neutral(&t.hoisted(), p);
            assert_eq!(max_diff(q[0], q[1], q[2]), max_diff(p[0], p[1], p[2]));
        }
    }

    #[test]
    fn a_white_highlight_on_the_table_is_table_and_a_saturated_part_of_its_hue_is_not() {
        let beige = TableColours::new(&[[1.3, 1.0, 0.7]]).unwrap();
        let score = |p: [u8; 3]| {
            let q = beige.neutral(&beige.hoisted(), p);
            max_diff(q[0], q[1], q[2])
        };
        assert!(score([130, 100, 70]) <= 1);
        assert!(score([230, 200, 170]) <= 1, "the table under a white sheen");
        assert!(score([230, 120, 10]) > 100, "an orange part");
        assert!(score([40, 70, 170]) > 100, "a blue part");
    }

    #[test]
    fn bad_chromaticities_are_typed_errors() {
        let bad = [
            vec![],
            vec![[1.0, 1.0, 1.0]; MAX_TABLE_COLOURS + 1],
            vec![[f32::NAN, 1.0, 1.0]],
            vec![[-0.1, 1.0, 1.0]],
            vec![[0.0, 0.0, 0.0]],
            vec![[f32::INFINITY, 1.0, 1.0]],
        ];
        for chroma in bad {
            assert!(
                matches!(
                    TableColours::new(&chroma),
                    Err(VisionError::InvalidParameter { .. })
                ),
                "{chroma:?}"
            );
        }
        let json = r#"{"chroma":[[1.0,-1.0,1.0]]}"#;
        assert!(serde_json::from_str::<TableColours>(json).is_err());
        let t = TableColours::new(&[[1.3, 1.0, 0.7], [0.6, 1.5, 0.9]]).unwrap();
        let back: TableColours = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_eq!(back, t);
    }

    /// A part of `part` colour, a disc of radius 14 px, on a table of
    /// `table` colour with a ±12 % grain.
    fn scene(part: [u8; 3], table: [u8; 3]) -> RgbImage {
        RgbImage::from_fn(100, 80, |x, y| {
            let (dx, dy) = (x as f64 - 50.0, y as f64 - 40.0);
            if dx.hypot(dy) < 14.0 {
                return Rgb(part);
            }
            let grain = 1.0 + 0.12 * (((x * 7 + y * 13) % 5) as f64 - 2.0) / 2.0;
            Rgb(table.map(|c| (f64::from(c) * grain).round().min(255.0) as u8))
        })
    }

    #[test]
    fn a_grey_table_stays_the_paper_s() {
        let image = scene([200, 40, 40], [110, 110, 112]);
        let front_end = Preprocessor::default();
        let learned = front_end.learn_table(&image).unwrap();
        assert_eq!(learned.config().background, Background::Grey);
        assert_eq!(
            learned.silhouette(&image).unwrap(),
            front_end.silhouette(&image).unwrap()
        );
    }

    #[test]
    fn a_part_of_the_table_s_hue_is_refused() {
        let image = scene([40, 120, 60], [40, 110, 55]);
        let refused = Preprocessor::default().learn_table(&image);
        assert!(
            matches!(refused, Err(VisionError::Indistinguishable { .. })),
            "{refused:?}"
        );
        // Another hue on the same table is found as on the grey table.
        let image = scene([200, 60, 50], [40, 110, 55]);
        let learned = Preprocessor::default().learn_table(&image).unwrap();
        let disc = learned.silhouette(&image).unwrap().count() as f64;
        let grey = scene([200, 60, 50], [110, 110, 112]);
        let on_grey = Preprocessor::default().silhouette(&grey).unwrap().count() as f64;
        assert!(
            (disc - on_grey).abs() <= 0.03 * on_grey,
            "{disc} vs {on_grey}"
        );
    }

    #[test]
    fn an_explicit_background_is_kept() {
        let image = scene([200, 60, 50], [40, 110, 55]);
        let grey = Preprocessor::default()
            .with_background(Background::Grey)
            .unwrap();
        assert_eq!(grey.learn_table(&image).unwrap(), grey);
    }
}
