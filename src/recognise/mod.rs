//! The overview camera's recogniser (paper §8, Fig. 15): find every part on
//! the table, name it from a catalogue the user taught, and say where it
//! lies and how sure the name is.
//!
//! The paper's recogniser (fuzzy invariant indexing, its ref. \[6\]) indexes
//! invariant features of contour pieces. This one keeps its spirit — only
//! features that do not change with position and rotation, learned from
//! views of each part, no per-part code — with region features that a
//! top view at about 1.5 mm a pixel measures reliably:
//!
//! 1. **Silhouette.** The front end of §4.1 ([`Preprocessor`], every
//!    component kept): MaxDiff colourfulness separates the parts from the
//!    grey table.
//! 2. **Colour split.** Every silhouette pixel is given the nearest colour
//!    the catalogue learned (hue, [`ColourKey`]), or none; regions
//!    are the 8-connected components of each colour. Touching or
//!    overlapping parts of different colours come apart here.
//! 3. **Shape.** Each region is described by invariants of its silhouette
//!    ([`Shape`]): its extents along and across the moment axis, how much
//!    of that box it fills, and the share of holes. Each catalogue entry
//!    holds their mean and spread over its taught views; a region's
//!    distance to an entry is the root-mean-square of the feature
//!    differences in units of that spread (with floors, so three views
//!    suffice).
//! 4. **Occlusion.** A region that touches a region of another colour may
//!    be partly hidden (the 7-hole slat under the 3-hole slat of Fig. 15),
//!    so only its extents count, and pieces of one colour that another
//!    colour's region separates are joined when together they match an
//!    entry better than apart.
//! 5. **Shape split.** A region that matches no entry — two same-coloured
//!    parts touching side by side or end to end — is cut by straight lines
//!    along and across its axis; a cut whose two sides both match entries
//!    whole is taken.
//! 6. **Lift.** A region still unexplained — a slat lying across a slat of
//!    its colour (Fig. 15 in one colour) — is explained as a band as wide
//!    and as long as a taught elongated entry (the part on top, whole) and
//!    the rest (the part under it, its pieces on both sides of the band,
//!    matched by their extents): the top one's [`Detection::hidden`] is 0,
//!    the other's at least 0.2.
//! 7. **Honest names.** The confidence of a name is its share of the
//!    evidence `exp(−d²/2)` among the entries of that colour and an
//!    "unknown" alternative at the acceptance distance. A region no entry
//!    explains is [`Label::Unknown`]; one that two entries explain nearly
//!    equally well is [`Label::Ambiguous`] — never silently guessed.
//!
//! The centre of a detection is the centre of its extent box (for a partly
//! hidden part better than the centroid of what is visible), its
//! orientation the moment axis (image angle from +x towards +y, in
//! (−π/2, π/2]), `None` for round regions.
//!
//! ```
//! use eyeinhand::recognise::{Label, Recogniser, RecogniserConfig};
//! use eyeinhand::image::{Rgb, RgbImage};
//!
//! // A top view: bars of given colour and size at (x, y) on grey.
//! let view = |bars: &[([u8; 3], i32, i32, i32, i32)]| {
//!     RgbImage::from_fn(160, 120, |x, y| {
//!         let (x, y) = (x as i32, y as i32);
//!         for &(c, bx, by, len, wid) in bars {
//!             if (bx..bx + len).contains(&x) && (by..by + wid).contains(&y) {
//!                 return Rgb(c);
//!             }
//!         }
//!         Rgb([110, 110, 110])
//!     })
//! };
//! let (red, blue) = ([190, 25, 20], [25, 40, 180]);
//! let mut rec = Recogniser::new(RecogniserConfig::default())?;
//! rec.teach("long red", &[view(&[(red, 20, 20, 60, 10)]), view(&[(red, 50, 70, 60, 10)])])?;
//! rec.teach("short red", &[view(&[(red, 20, 20, 30, 10)]), view(&[(red, 90, 30, 30, 10)])])?;
//! rec.teach("blue", &[view(&[(blue, 20, 20, 20, 20)]), view(&[(blue, 60, 60, 20, 20)])])?;
//!
//! // A blue square touching a short red bar, a long red bar apart.
//! let scene = view(&[(blue, 10, 10, 20, 20), (red, 30, 15, 30, 10), (red, 40, 80, 60, 10)]);
//! let found = rec.recognise(&scene)?;
//! let names: Vec<_> = found.iter().map(|d| rec.label_name(&d.label)).collect();
//! assert_eq!(found.len(), 3, "{names:?}");
//! for name in ["long red", "short red", "blue"] {
//!     assert!(names.contains(&name.to_string()), "{names:?}");
//! }
//! assert!(found.iter().all(|d| matches!(d.label, Label::Part(_)) && d.confidence > 0.5));
//! # Ok::<(), eyeinhand::recognise::RecogniseError>(())
//! ```

mod region;

pub use region::Shape;

use crate::persist::{self, Persist, PersistError};
use crate::vision::{ColourKey, Preprocessor, VisionError, hue_difference};
use image::RgbImage;
use nalgebra::Point2;
use region::Region;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;
use thiserror::Error;

/// Why the recogniser failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecogniseError {
    /// The image front end rejected the image.
    #[error(transparent)]
    Vision(#[from] VisionError),
    /// A taught view held no part.
    #[error("view {view} of {name:?} shows no part")]
    EmptyView {
        /// The entry being taught.
        name: String,
        /// Index of the view.
        view: usize,
    },
    /// Teaching without views, or with a name already taught.
    #[error("cannot teach {name:?}: {why}")]
    BadTeaching {
        /// The entry.
        name: String,
        /// Why.
        why: &'static str,
    },
    /// A configuration value out of range.
    #[error("{name} = {value} is out of range (expected {expected})")]
    InvalidConfig {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
    /// A saved recogniser that does not load.
    #[error("corrupt recogniser: {0}")]
    Corrupt(String),
}

/// How a [`Recogniser`] finds regions and judges names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecogniserConfig {
    /// Smallest region kept, pixels. Default 8.
    pub min_area: usize,
    /// Largest distance (in feature spreads) at which an entry can explain
    /// a region. Default 3.
    pub accept: f64,
    /// Least confidence of a name; below it, with a second entry within
    /// reach, the detection is [`Label::Ambiguous`]. Default 0.6.
    pub min_confidence: f64,
    /// Floor of the spread of length and width, pixels, and as a share of
    /// the mean. Defaults 1.5 px and 0.06.
    pub extent_floor: (f64, f64),
    /// Floor of the spread of fill and holes. Default 0.08.
    pub ratio_floor: f64,
    /// Largest gap between pieces of one colour that may be one hidden
    /// part, pixels: about the width of a part lying across it. Default
    /// 16.
    pub join_gap: f64,
}

impl Default for RecogniserConfig {
    fn default() -> Self {
        Self {
            min_area: 8,
            accept: 3.0,
            min_confidence: 0.6,
            extent_floor: (1.5, 0.06),
            ratio_floor: 0.08,
            join_gap: 16.0,
        }
    }
}

impl RecogniserConfig {
    fn validate(&self) -> Result<(), RecogniseError> {
        let check = |name, v: f64, ok: bool, expected| {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(RecogniseError::InvalidConfig {
                    name,
                    value: v,
                    expected,
                })
            }
        };
        check("accept", self.accept, self.accept > 0.0, "> 0")?;
        check(
            "min_confidence",
            self.min_confidence,
            (0.0..1.0).contains(&self.min_confidence),
            "in [0, 1)",
        )?;
        check(
            "extent_floor.0",
            self.extent_floor.0,
            self.extent_floor.0 > 0.0,
            "> 0",
        )?;
        check(
            "extent_floor.1",
            self.extent_floor.1,
            self.extent_floor.1 >= 0.0,
            ">= 0",
        )?;
        check(
            "ratio_floor",
            self.ratio_floor,
            self.ratio_floor > 0.0,
            "> 0",
        )?;
        check("join_gap", self.join_gap, self.join_gap >= 0.0, ">= 0")
    }
}

/// One taught catalogue entry: its colour and the spread of its shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The name the user gave.
    pub name: String,
    /// Its colour, learned from the views.
    pub colour: ColourKey,
    /// Mean of the shape features over the views.
    pub mean: Shape,
    /// Their standard deviation over the views (before the floors).
    pub spread: Shape,
    /// Views taught.
    pub views: usize,
}

/// What a detection is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Label {
    /// The catalogue entry of this index.
    Part(usize),
    /// One of these entries (best first), which the views cannot tell
    /// apart.
    Ambiguous(Vec<usize>),
    /// A colourful region that no entry explains.
    Unknown,
}

/// One part found on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// What it is.
    pub label: Label,
    /// Centre of the part's extent box in the image, pixels.
    pub centre: Point2<f64>,
    /// Moment axis in the image, radians in (−π/2, π/2]; `None` when the
    /// region is round.
    pub orientation: Option<f64>,
    /// The name's share of the evidence, in [0, 1].
    pub confidence: f64,
    /// Its shape features.
    pub shape: Shape,
    /// Pixels of the region (visible part only).
    pub area: usize,
    /// Whether it touches another part — of another colour, or of its own
    /// that its region was split from — and so may be partly hidden, or
    /// lie on or under it.
    pub touching: bool,
    /// The share of the named entry's taught area (holes filled) that is
    /// not seen, in [0, 1]: about 0 for a part in full view (or on top of
    /// another), more for one partly under another; 0 when unnamed.
    #[serde(default)]
    pub hidden: f64,
}

/// Most entries a [`Recogniser`] holds: 256, ten times the simulated
/// cell's catalogue. It bounds the work of one
/// [`recognise`](Recogniser::recognise) (which compares every region and
/// every cut of one with every entry of its colour) and of loading.
pub const MAX_ENTRIES: usize = 256;

/// The overview recogniser: a taught catalogue and the method of the
/// [module docs](self).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RecogniserData", into = "RecogniserData")]
pub struct Recogniser {
    config: RecogniserConfig,
    front_end: Preprocessor,
    entries: Vec<Entry>,
}

#[derive(Serialize, Deserialize)]
struct RecogniserData {
    config: RecogniserConfig,
    entries: Vec<Entry>,
}

impl From<Recogniser> for RecogniserData {
    fn from(r: Recogniser) -> Self {
        RecogniserData {
            config: r.config,
            entries: r.entries,
        }
    }
}

impl TryFrom<RecogniserData> for Recogniser {
    type Error = RecogniseError;

    /// Checks what [`Recogniser::new`] and [`Recogniser::teach`] check.
    fn try_from(d: RecogniserData) -> Result<Self, RecogniseError> {
        d.config
            .validate()
            .map_err(|e| RecogniseError::Corrupt(e.to_string()))?;
        if d.entries.len() > MAX_ENTRIES {
            return Err(RecogniseError::Corrupt(format!(
                "{} entries, more than {MAX_ENTRIES}",
                d.entries.len()
            )));
        }
        for (i, e) in d.entries.iter().enumerate() {
            let features_ok = e
                .mean
                .to_array()
                .iter()
                .chain(e.spread.to_array().iter())
                .all(|v| v.is_finite() && *v >= 0.0);
            if !features_ok || e.views == 0 {
                return Err(RecogniseError::Corrupt(format!(
                    "entry {i} has no views or features out of range"
                )));
            }
            if d.entries[..i].iter().any(|f| f.name == e.name) {
                return Err(RecogniseError::Corrupt(format!(
                    "entry {:?} is taught twice",
                    e.name
                )));
            }
        }
        let mut r = Recogniser::new(d.config)?;
        r.entries = d.entries;
        Ok(r)
    }
}

/// The front end of step 1: every component kept, and a fixed MaxDiff
/// threshold of 25 (Otsu's threshold splits the table from the brightest
/// parts and loses the small ones lying in the arm's shadow).
fn overview_front_end() -> Preprocessor {
    Preprocessor::new(crate::vision::PreprocessorConfig {
        largest_component: false,
        threshold: crate::vision::Threshold::Fixed(25),
        ..crate::vision::PreprocessorConfig::default()
    })
    .unwrap_or_default()
}

/// Distance (in feature spreads) within which both sides of a cut match
/// well: 2. Cuts that match well are preferred to those only within
/// [`RecogniserConfig::accept`].
const SPLIT_WELL: f64 = 2.0;

/// Pixels of crossing that one feature spread of the worse side's match
/// is worth in a cut's score (its crossing plus this times that match): 3.
/// At the seam of two rounded ends both the crossing and the match are
/// least; a cut through a hole crosses as few pixels but leaves sides that
/// match worse, a cut off a cube's length from a pair's end too.
const SPLIT_WEIGHT: f64 = 3.0;

/// Score (pixels) more than the best cut's that a rival cut may have and
/// still make a region ambiguous: 3.
const WAIST_SLACK: f64 = 3.0;

/// Overview pixels by which two cuts may place a part differently and
/// still agree: 4.
const SPLIT_AGREE: f64 = 4.0;

/// What [`Recogniser::split`] found.
enum Split {
    /// The two sides of the cut taken.
    Cut(Region, Region),
    /// Cuts about as good put the parts at different places: these
    /// entries, the narrowest cut's first.
    Ambiguous(Vec<usize>),
}

/// Directions of the bands [`Recogniser::lift`] tries over a half turn:
/// 90, 2° apart.
const LIFT_ANGLES: u32 = 90;

/// How far beyond the ends of a band's window (pixels) the band must be
/// (almost) empty for its part to lie on top: 3.
const LIFT_ENDS: f64 = 3.0;

/// Pixels beyond the window's ends allowed: 3.
const LIFT_BEYOND: usize = 3;

/// Distances (in feature spreads) within which two explanations of a
/// crossing count as equally good: 0.5.
const LIFT_TIE: f64 = 0.5;

/// Least [`Detection::hidden`] of a part found lying under another of its
/// colour: its pieces' extents are its whole, so their area alone
/// understates what the part on top hides.
const LIFT_HIDDEN: f64 = 0.2;

/// Share of the smallest taught entry's seen area below which a region
/// touching a region of another colour is a fragment of their seam (the
/// table's or another part's colour seen through a hole, the blend of two
/// colours at an edge), not a part: 0.25.
const FRAGMENT: f64 = 0.25;

/// Anisotropy below which a region counts as round (no orientation).
const ROUND: f64 = 0.15;

impl Recogniser {
    /// An empty recogniser. Errors: a configuration out of range.
    pub fn new(config: RecogniserConfig) -> Result<Self, RecogniseError> {
        config.validate()?;
        Ok(Self {
            config,
            front_end: overview_front_end(),
            entries: Vec::new(),
        })
    }

    /// The taught entries, in teaching order ([`Label::Part`] indexes
    /// them).
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The index of the entry called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.entries.iter().position(|e| e.name == name)
    }

    /// A printable name of a label: the entry's name, `"a|b"` for an
    /// ambiguous one, `"unknown"`.
    pub fn label_name(&self, label: &Label) -> String {
        let name = |i: &usize| self.entries.get(*i).map_or("?", |e| e.name.as_str());
        match label {
            Label::Part(i) => name(i).to_owned(),
            Label::Ambiguous(v) => v.iter().map(name).collect::<Vec<_>>().join("|"),
            Label::Unknown => "unknown".to_owned(),
        }
    }

    /// Teaches entry `name` from top views showing that part alone (its
    /// largest colourful region is taken in each): its colour and the mean
    /// and spread of its shape. Errors: no views, a name already taught,
    /// [`MAX_ENTRIES`] taught already, a view without a part, and the
    /// front end's errors.
    pub fn teach(&mut self, name: &str, views: &[RgbImage]) -> Result<(), RecogniseError> {
        let bad = |why| RecogniseError::BadTeaching {
            name: name.to_owned(),
            why,
        };
        if views.is_empty() {
            return Err(bad("no views"));
        }
        if self.entries.len() >= MAX_ENTRIES {
            return Err(bad("MAX_ENTRIES entries are taught already"));
        }
        if self.find(name).is_some() {
            return Err(bad("the name is taught already"));
        }
        let mut shapes = Vec::with_capacity(views.len());
        let mut hues = Vec::with_capacity(views.len());
        let mut tolerance: f64 = 0.0;
        for (view, image) in views.iter().enumerate() {
            // Each view's table learned (the grey one stays eq. 1).
            let mask = self
                .front_end
                .learn_table(image)?
                .silhouette(image)?
                .largest_component();
            if mask.count() < self.config.min_area {
                return Err(RecogniseError::EmptyView {
                    name: name.to_owned(),
                    view,
                });
            }
            let key = ColourKey::learn(image, &mask)?;
            hues.push(key.hue);
            tolerance = tolerance.max(key.tolerance);
            let pixels = pixels_of(mask.as_slice());
            let region = Region::new(pixels, image.width(), image.height()).ok_or(
                RecogniseError::EmptyView {
                    name: name.to_owned(),
                    view,
                },
            )?;
            shapes.push(region.shape.to_array());
        }
        let n = views.len() as f64;
        let mean: [f64; 4] = std::array::from_fn(|k| shapes.iter().map(|s| s[k]).sum::<f64>() / n);
        let spread: [f64; 4] = std::array::from_fn(|k| {
            (shapes.iter().map(|s| (s[k] - mean[k]).powi(2)).sum::<f64>() / n).sqrt()
        });
        let shape = |a: [f64; 4]| Shape {
            length: a[0],
            width: a[1],
            fill: a[2],
            holes: a[3],
        };
        self.entries.push(Entry {
            name: name.to_owned(),
            colour: ColourKey {
                hue: circular_mean(&hues),
                tolerance,
            },
            mean: shape(mean),
            spread: shape(spread),
            views: views.len(),
        });
        Ok(())
    }

    /// Distance of `shape` to entry `e` in feature spreads; with
    /// `extents_only` only length and width count.
    fn distance(&self, e: &Entry, shape: &Shape, extents_only: bool) -> f64 {
        let (m, s, x) = (e.mean.to_array(), e.spread.to_array(), shape.to_array());
        let c = &self.config;
        let k = if extents_only { 2 } else { 4 };
        let sum: f64 = (0..k)
            .map(|i| {
                let floor = if i < 2 {
                    c.extent_floor.0.max(c.extent_floor.1 * m[i])
                } else {
                    c.ratio_floor
                };
                ((x[i] - m[i]) / s[i].max(floor)).powi(2)
            })
            .sum();
        (sum / k as f64).sqrt()
    }

    /// The entries of colour group `group`, their distances to `shape`,
    /// best first.
    fn ranked(
        &self,
        group: usize,
        groups: &[usize],
        shape: &Shape,
        occluded: bool,
    ) -> Vec<(usize, f64)> {
        let mut r: Vec<(usize, f64)> = (0..self.entries.len())
            .filter(|&i| groups[i] == group)
            .map(|i| (i, self.distance(&self.entries[i], shape, occluded)))
            .collect();
        r.sort_by(|a, b| a.1.total_cmp(&b.1));
        r
    }

    /// The best distance of any entry of the group, infinite if none.
    fn best(&self, group: usize, groups: &[usize], region: &Region, occluded: bool) -> f64 {
        self.ranked(group, groups, &region.shape, occluded)
            .first()
            .map_or(f64::INFINITY, |b| b.1)
    }

    /// Finds and names every part in a top view (see the [module
    /// docs](self)); detections in no particular order. Errors: the front
    /// end's (a zero-sized image).
    pub fn recognise(&self, image: &RgbImage) -> Result<Vec<Detection>, RecogniseError> {
        let (w, h) = (image.width(), image.height());
        // The table under the parts learned from this view.
        let silhouette = self.front_end.learn_table(image)?.silhouette(image)?;
        if self.entries.is_empty() {
            return Ok(Vec::new());
        }
        // Colour groups: entries whose colours lie within each other's
        // tolerance share a group (single linkage).
        let groups = self.colour_groups();
        let group_count = groups.iter().max().map_or(0, |g| g + 1);
        let keys: Vec<ColourKey> = (0..group_count)
            .map(|g| {
                let members: Vec<&Entry> = self
                    .entries
                    .iter()
                    .zip(&groups)
                    .filter(|(_, gg)| **gg == g)
                    .map(|(e, _)| e)
                    .collect();
                let hues: Vec<f64> = members.iter().map(|e| e.colour.hue).collect();
                ColourKey {
                    hue: circular_mean(&hues),
                    tolerance: members
                        .iter()
                        .fold(0.0f64, |t, e| t.max(e.colour.tolerance)),
                }
            })
            .collect();
        // Per-pixel colour group (255: none), from a 3×3 mean colour.
        let label = colour_labels(image, silhouette.as_slice(), &keys);
        // Regions: connected components per colour group.
        let mut regions: Vec<(usize, Region)> = Vec::new();
        for g in 0..group_count {
            let mask_bytes: Vec<u8> = label.iter().map(|&l| u8::from(l as usize == g)).collect();
            let mask = crate::vision::Mask::from_vec(w, h, mask_bytes)?;
            for comp in mask.components() {
                if comp.count() < self.config.min_area {
                    continue;
                }
                if let Some(r) = Region::new(pixels_of(comp.as_slice()), w, h) {
                    regions.push((g, r));
                }
            }
        }
        let touching: Vec<bool> = regions
            .iter()
            .enumerate()
            .map(|(i, (g, r))| {
                regions
                    .iter()
                    .enumerate()
                    .any(|(j, (gj, rj))| i != j && gj != g && r.gap_below(rj, 2.0))
            })
            .collect();
        // Join pieces of one colour split by another colour's region.
        let mut items: Vec<(usize, Region, bool)> = Vec::new();
        let mut used = vec![false; regions.len()];
        for i in 0..regions.len() {
            if used[i] {
                continue;
            }
            let (g, ri) = &regions[i];
            let mut current = ri.clone();
            let mut occluded = touching[i];
            for j in i + 1..regions.len() {
                let (gj, rj) = &regions[j];
                if used[j] || gj != g || !(touching[i] && touching[j]) {
                    continue;
                }
                if !current.gap_below(rj, self.config.join_gap) {
                    continue;
                }
                let Some(joined) = current.union(rj, h) else {
                    continue;
                };
                let apart = self
                    .best(*g, &groups, &current, true)
                    .max(self.best(*g, &groups, rj, true));
                let together = self.best(*g, &groups, &joined, true);
                if together <= self.config.accept && together < apart {
                    current = joined;
                    occluded = true;
                    used[j] = true;
                }
            }
            used[i] = true;
            items.push((*g, current, occluded));
        }
        // Name each item, splitting what no entry explains.
        let smallest = self
            .entries
            .iter()
            .map(|e| e.mean.filled_area() * (1.0 - e.mean.holes))
            .fold(f64::INFINITY, f64::min);
        let mut out = Vec::new();
        for (g, region, occluded) in items {
            if occluded && (region.pixels.len() as f64) < FRAGMENT * smallest {
                continue;
            }
            let best = self.best(g, &groups, &region, occluded);
            let split = if best > self.config.accept {
                self.split(g, &groups, &region, h)
            } else {
                None
            };
            if let Some(Split::Ambiguous(entries)) = split {
                let mut d = self.detection(g, &groups, &region, occluded);
                d.label = Label::Ambiguous(entries);
                d.confidence = 0.0;
                d.touching = true;
                out.push(d);
                continue;
            }
            if let Some(Split::Cut(a, b)) = split {
                // The two sides touch each other.
                for side in [&a, &b] {
                    let mut d = self.detection(g, &groups, side, occluded);
                    d.touching = true;
                    out.push(d);
                }
                continue;
            }
            if best > self.config.accept
                && let Some((top, under)) = self.lift(g, &groups, &region, h)
            {
                let mut top = self.detection(g, &groups, &top, false);
                let mut under = self.detection(g, &groups, &under, true);
                top.touching = true;
                under.touching = true;
                // What the band holds is whole, so it lies on top.
                top.hidden = 0.0;
                under.hidden = under.hidden.max(LIFT_HIDDEN);
                out.push(top);
                out.push(under);
                continue;
            }
            out.push(self.detection(g, &groups, &region, occluded));
        }
        Ok(out)
    }

    /// The best straight cut of `region` into two sides that both match
    /// an entry, if any: of those, the one of least score — the pixels it
    /// crosses (few at the waist where two parts touch; a cut through one
    /// part crosses its whole width) plus [`SPLIT_WEIGHT`] times its worse
    /// side's match. Two slats end to end look like one longer slat, cut
    /// anywhere between holes into the right lengths, but only the cut at
    /// their seam passes their rounded ends' waist and leaves both whole.
    fn split(&self, g: usize, groups: &[usize], region: &Region, h: u32) -> Option<Split> {
        let mut cuts: Vec<((u8, f64), Region, Region)> = Vec::new();
        for (angle, extent) in [
            (region.axis, region.shape.width),
            (region.axis + FRAC_PI_2, region.shape.length),
        ] {
            for k in -16..=16 {
                let offset = f64::from(k) / 40.0 * extent;
                let (Some(a), Some(b)) = (
                    region.half(angle, offset, true, h),
                    region.half(angle, offset, false, h),
                ) else {
                    continue;
                };
                if a.pixels.len() < self.config.min_area || b.pixels.len() < self.config.min_area {
                    continue;
                }
                // Both sides whole: a side matched by its extents alone
                // (half a slat lying across another) is no part.
                let d = self
                    .best(g, groups, &a, false)
                    .max(self.best(g, groups, &b, false));
                if d > self.config.accept {
                    continue;
                }
                // Only a cut both of whose sides match is measured; tuples
                // compare the match's class (well, within SPLIT_WELL
                // spreads, or only within the acceptance), then the score:
                // a waist in a part in shadow (its dark flank lost) is no
                // seam when the sides match badly.
                let span = region.span(angle, offset);
                let key = (u8::from(d > SPLIT_WELL), span + SPLIT_WEIGHT * d);
                cuts.push((key, a, b));
            }
        }
        let best = cuts
            .iter()
            .min_by(|x, y| x.0.partial_cmp(&y.0).unwrap_or(std::cmp::Ordering::Equal))?;
        // What a cut says: each side's best entry and centre.
        let says = |a: &Region, b: &Region| -> Vec<(usize, Point2<f64>)> {
            let mut v: Vec<(usize, Point2<f64>)> = [a, b]
                .iter()
                .filter_map(|r| {
                    self.ranked(g, groups, &r.shape, false)
                        .first()
                        .map(|e| (e.0, r.centre))
                })
                .collect();
            v.sort_by_key(|e| e.0);
            v
        };
        let told = says(&best.1, &best.2);
        // Another cut about as good (a waist is no sure seam where a part
        // in shadow lost its dark flank) that puts the parts elsewhere:
        // the region is ambiguous, not guessed.
        let rival = cuts.iter().find(|c| {
            c.0.0 == best.0.0
                && c.0.1 <= best.0.1 + WAIST_SLACK
                && says(&c.1, &c.2)
                    .iter()
                    .zip(&told)
                    .any(|(x, y)| x.0 != y.0 || (x.1 - y.1).norm() > SPLIT_AGREE)
        });
        if let Some(r) = rival {
            let mut entries: Vec<usize> = Vec::new();
            for e in told.iter().chain(&says(&r.1, &r.2)) {
                if !entries.contains(&e.0) {
                    entries.push(e.0);
                }
            }
            return Some(Split::Ambiguous(entries));
        }
        Some(Split::Cut(best.1.clone(), best.2.clone()))
    }

    /// A region of one colour explained as an elongated part lying across
    /// another (a slat on a slat, Fig. 15, of one colour): the pixels of a
    /// band as wide and as long as a taught entry — the part on top, whole
    /// — and the rest — the part under it, seen in pieces on both sides,
    /// its extents only. Of the bands (2° and 1 px apart) whose both sides
    /// match an entry, the one whose worse side matches best; `None` where
    /// none does.
    fn lift(
        &self,
        g: usize,
        groups: &[usize],
        region: &Region,
        h: u32,
    ) -> Option<(Region, Region)> {
        let w = region.width as usize;
        let pts: Vec<(u32, f64, f64)> = region
            .pixels
            .iter()
            .map(|&i| (i, (i as usize % w) as f64, (i as usize / w) as f64))
            .collect();
        // The best band of each entry: (distance, its length, top, under).
        let mut found: Vec<(f64, f64, Region, Region)> = Vec::new();
        for (e, entry) in self.entries.iter().enumerate() {
            let m = &entry.mean;
            if groups[e] != g || m.length < 2.0 * m.width {
                continue;
            }
            let mut best: Option<(f64, f64, Region, Region)> = None;
            // The entry's seen area, to reject most bands by count alone.
            let area = m.filled_area() * (1.0 - m.holes);
            let (hw, hl) = (m.width / 2.0, m.length / 2.0);
            for step in 0..LIFT_ANGLES {
                let th = std::f64::consts::PI * f64::from(step) / f64::from(LIFT_ANGLES);
                let (ux, uy) = (th.cos(), th.sin());
                let across = |x: f64, y: f64| -x * uy + y * ux;
                let (q0, q1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| {
                    let q = across(p.1, p.2);
                    (a.min(q), b.max(q))
                });
                let mut off = q0 + hw;
                while off <= q1 - hw {
                    // The band's pixels along it, and the densest window
                    // of the entry's length.
                    let mut along: Vec<(f64, u32)> = pts
                        .iter()
                        .filter(|p| (across(p.1, p.2) - off).abs() <= hw)
                        .map(|p| (p.1 * ux + p.2 * uy, p.0))
                        .collect();
                    off += 1.0;
                    if (along.len() as f64) < 0.8 * area {
                        continue;
                    }
                    along.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let (mut lo, mut best_window) = (0, (0, 0));
                    for hi in 0..along.len() {
                        while along[hi].0 - along[lo].0 > 2.0 * hl {
                            lo += 1;
                        }
                        if hi + 1 - lo > best_window.1 - best_window.0 {
                            best_window = (lo, hi + 1);
                        }
                    }
                    let count = best_window.1 - best_window.0;
                    // An empty window (a saved entry of no area) explains nothing.
                    if count == 0 || !(0.8 * area..=1.25 * area).contains(&(count as f64)) {
                        continue;
                    }
                    // A part on top ends where the window ends: the band
                    // holds (almost) nothing just beyond (a window cut out
                    // of a longer part does).
                    let (s0, s1) = (along[best_window.0].0, along[best_window.1 - 1].0);
                    let beyond = along
                        .iter()
                        .filter(|a| {
                            (s0 - LIFT_ENDS..s0).contains(&a.0)
                                || (a.0 > s1 && a.0 <= s1 + LIFT_ENDS)
                        })
                        .count();
                    if beyond > LIFT_BEYOND {
                        continue;
                    }
                    let mut top: Vec<u32> = along[best_window.0..best_window.1]
                        .iter()
                        .map(|a| a.1)
                        .collect();
                    top.sort_unstable();
                    let rest: Vec<u32> = region
                        .pixels
                        .iter()
                        .copied()
                        .filter(|i| top.binary_search(i).is_err())
                        .collect();
                    if rest.len() < self.config.min_area {
                        continue;
                    }
                    let (Some(a), Some(b)) = (
                        Region::new(top, region.width, h),
                        Region::new(rest, region.width, h),
                    ) else {
                        continue;
                    };
                    let d = self
                        .distance(entry, &a.shape, false)
                        .max(self.best(g, groups, &b, true));
                    if d <= self.config.accept && best.as_ref().is_none_or(|b| d < b.0) {
                        best = Some((d, m.length, a, b));
                    }
                }
            }
            found.extend(best);
        }
        // The silhouette alone cannot tell which of two crossing parts is
        // on top (each band explains it); of matches about as good, the
        // shorter part is taken to lie on the longer, as in Fig. 15.
        let least = found.iter().map(|f| f.0).fold(f64::INFINITY, f64::min);
        found
            .into_iter()
            .filter(|f| f.0 <= least + LIFT_TIE)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(_, _, a, b)| (a, b))
    }

    fn detection(&self, g: usize, groups: &[usize], region: &Region, occluded: bool) -> Detection {
        let ranked = self.ranked(g, groups, &region.shape, occluded);
        let c = &self.config;
        let evidence = |d: f64| (-d * d / 2.0).exp();
        let unknown = evidence(c.accept);
        let total: f64 = ranked.iter().map(|r| evidence(r.1)).sum::<f64>() + unknown;
        let (label, confidence) = match ranked.first() {
            Some(&(i, d)) if d <= c.accept => {
                // A region touching another colour that is not its best
                // entry whole may be a longer part of its colour partly
                // hidden there: as wide as the region, longer. Each such
                // part explains it as well as the best entry does.
                let best = &self.entries[i];
                let whole = !occluded || self.distance(best, &region.shape, false) <= SPLIT_WELL;
                let hiding: Vec<usize> = ranked
                    .iter()
                    .map(|r| r.0)
                    .filter(|&j| {
                        let m = &self.entries[j].mean;
                        let floor = c.extent_floor.0.max(c.extent_floor.1 * m.length);
                        !whole
                            && j != i
                            && (region.shape.width - m.width).abs() <= c.extent_floor.0
                            && m.length > region.shape.length + floor
                    })
                    .collect();
                let conf = evidence(d) / (total + hiding.len() as f64 * evidence(d));
                let mut rivals: Vec<usize> = ranked
                    .iter()
                    .filter(|r| r.1 <= c.accept && evidence(r.1) >= 0.5 * evidence(d))
                    .map(|r| r.0)
                    .collect();
                for j in hiding {
                    if !rivals.contains(&j) {
                        rivals.push(j);
                    }
                }
                if conf < c.min_confidence && rivals.len() > 1 {
                    (Label::Ambiguous(rivals), conf)
                } else {
                    (Label::Part(i), conf)
                }
            }
            _ => (Label::Unknown, unknown / total),
        };
        let hidden = match &label {
            Label::Part(i) => {
                let taught = self.entries[*i].mean.filled_area();
                let seen = region.shape.filled_area();
                if taught > 0.0 {
                    (1.0 - seen / taught).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            }
            _ => 0.0,
        };
        Detection {
            hidden,
            label,
            centre: region.centre,
            orientation: (region.anisotropy >= ROUND).then_some(region.axis),
            confidence,
            shape: region.shape,
            area: region.pixels.len(),
            touching: occluded,
        }
    }

    /// Colour group of each entry: entries whose hues lie within
    /// half the smaller tolerance share one (single linkage).
    fn colour_groups(&self) -> Vec<usize> {
        let n = self.entries.len();
        let mut group: Vec<usize> = (0..n).collect();
        for i in 0..n {
            for j in 0..i {
                let (a, b) = (&self.entries[i].colour, &self.entries[j].colour);
                if hue_difference(a.hue, b.hue) <= 0.5 * a.tolerance.min(b.tolerance) {
                    let (gi, gj) = (group[i], group[j]);
                    for g in group.iter_mut() {
                        if *g == gi {
                            *g = gj;
                        }
                    }
                }
            }
        }
        // Renumber 0..k in order of first appearance.
        let mut ids: Vec<usize> = Vec::new();
        group
            .iter()
            .map(|g| match ids.iter().position(|x| x == g) {
                Some(p) => p,
                None => {
                    ids.push(*g);
                    ids.len() - 1
                }
            })
            .collect()
    }
}

/// Saved with its configuration and catalogue; a file with more than
/// [`MAX_ENTRIES`] entries, a configuration out of range or entries no
/// teaching makes is [`PersistError::Invalid`]. Version 0 is the bare
/// payload written before the envelope.
impl Persist for Recogniser {
    const KIND: &'static str = "recogniser";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

/// Row-major indices of the 1-bytes.
fn pixels_of(data: &[u8]) -> Vec<u32> {
    data.iter()
        .enumerate()
        .filter(|(_, v)| **v != 0)
        .map(|(i, _)| i as u32)
        .collect()
}

/// Mean of angles on the circle.
fn circular_mean(angles: &[f64]) -> f64 {
    let (s, c) = angles
        .iter()
        .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
    s.atan2(c)
}

/// The colour group (index into `keys`) of every silhouette pixel, 255
/// where none matches or off the silhouette: the nearest key in hue of the
/// pixel's own colour, or else of its 3×3 mean.
fn colour_labels(image: &RgbImage, silhouette: &[u8], keys: &[ColourKey]) -> Vec<u8> {
    let (w, h) = (image.width() as i64, image.height() as i64);
    let raw = image.as_raw();
    let nearest = |rgb: [f64; 3]| {
        keys.iter()
            .enumerate()
            .map(|(g, k)| (g, k.distance(rgb), k.tolerance))
            .filter(|(_, d, t)| d <= t)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(g, _, _)| g.min(254) as u8)
    };
    silhouette
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if v == 0 {
                return 255;
            }
            let o = 3 * i;
            if let Some(g) = nearest([raw[o], raw[o + 1], raw[o + 2]].map(f64::from)) {
                return g;
            }
            let (x, y) = (i as i64 % w, i as i64 / w);
            let mut sum = [0.0f64; 3];
            for yy in (y - 1).max(0)..=(y + 1).min(h - 1) {
                for xx in (x - 1).max(0)..=(x + 1).min(w - 1) {
                    let o = 3 * (yy * w + xx) as usize;
                    for (c, v) in sum.iter_mut().enumerate() {
                        *v += f64::from(raw[o + c]);
                    }
                }
            }
            nearest(sum).unwrap_or(255)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    /// A top view: bars of colour `c` at (x, y), `len` × `wid` pixels.
    fn view(bars: &[([u8; 3], u32, u32, u32, u32)]) -> RgbImage {
        RgbImage::from_fn(160, 120, |x, y| {
            for &(c, bx, by, len, wid) in bars {
                if (bx..bx + len).contains(&x) && (by..by + wid).contains(&y) {
                    return Rgb(c);
                }
            }
            Rgb([110, 110, 110])
        })
    }

    const RED: [u8; 3] = [190, 25, 20];
    const BLUE: [u8; 3] = [25, 40, 180];

    #[test]
    fn two_same_coloured_bars_side_by_side_are_split_by_shape() {
        let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
        rec.teach(
            "bar",
            &[
                view(&[(RED, 20, 20, 40, 10)]),
                view(&[(RED, 60, 70, 40, 10)]),
            ],
        )
        .unwrap();
        rec.teach("square", &[view(&[(BLUE, 20, 20, 20, 20)])])
            .unwrap();
        let found = rec
            .recognise(&view(&[(RED, 30, 30, 40, 10), (RED, 30, 40, 40, 10)]))
            .unwrap();
        assert_eq!(found.len(), 2, "{found:?}");
        for d in &found {
            assert_eq!(d.label, Label::Part(0), "{d:?}");
        }
        let mut ys: Vec<f64> = found.iter().map(|d| d.centre.y).collect();
        ys.sort_by(f64::total_cmp);
        assert!(
            (ys[0] - 34.5).abs() < 2.0 && (ys[1] - 44.5).abs() < 2.0,
            "{ys:?}"
        );
    }

    /// Capsules (bars with round ends, as slats have) of colour `c`: from
    /// (x, y) along +x, `len` pixels long and `wid` wide overall.
    fn capsules(caps: &[([u8; 3], f64, f64, f64, f64)]) -> RgbImage {
        RgbImage::from_fn(200, 120, |x, y| {
            let (x, y) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            for &(c, cx, cy, len, wid) in caps {
                let r = wid / 2.0;
                let along = (x - cx).clamp(r, len - r);
                if (x - cx - along).hypot(y - cy) <= r {
                    return Rgb(c);
                }
            }
            Rgb([110, 110, 110])
        })
    }

    #[test]
    fn two_same_coloured_capsules_end_to_end_are_cut_at_their_waist() {
        let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
        let (short, long) = (30.0, 70.0);
        rec.teach(
            "short",
            &[
                capsules(&[(RED, 20.0, 20.0, short, 12.0)]),
                capsules(&[(RED, 90.0, 70.0, short, 12.0)]),
            ],
        )
        .unwrap();
        rec.teach(
            "long",
            &[
                capsules(&[(RED, 20.0, 20.0, long, 12.0)]),
                capsules(&[(RED, 60.0, 80.0, long, 12.0)]),
            ],
        )
        .unwrap();
        // End to end, touching at the rounded ends, the short one seen
        // 3 px longer than taught and the long one 3 px shorter (as parts
        // in light and shadow are): one red region 100 px long. Cut 3 px
        // short of the seam (or 30 px from its far end) it gives pieces of
        // exactly the taught lengths, a better match than the true pieces;
        // only the seam is a waist.
        let (seen_short, seen_long) = (short + 3.0, long - 3.0);
        let found = rec
            .recognise(&capsules(&[
                (RED, 40.0, 60.0, seen_short, 12.0),
                (RED, 40.0 + seen_short, 60.0, seen_long, 12.0),
            ]))
            .unwrap();
        let at = |name: &str| {
            let i = rec.find(name).unwrap();
            found
                .iter()
                .find(|d| d.label == Label::Part(i))
                .map(|d| d.centre.x)
        };
        let (s, l) = (at("short"), at("long"));
        assert!(
            s.is_some_and(|x| (x - (40.0 + seen_short / 2.0)).abs() < 1.0)
                && l.is_some_and(|x| (x - (40.0 + seen_short + seen_long / 2.0)).abs() < 1.0),
            "{found:?}"
        );
    }

    /// A capsule's colour, centre x and y, length, width and angle.
    type Turned = ([u8; 3], f64, f64, f64, f64, f64);

    /// Capsules as [`capsules`], each centred at (x, y) and turned by its
    /// angle (radians), the later ones drawn over the earlier.
    fn turned(caps: &[Turned]) -> RgbImage {
        RgbImage::from_fn(200, 160, |x, y| {
            let (x, y) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let mut colour = Rgb([110, 110, 110]);
            for &(c, cx, cy, len, wid, angle) in caps {
                let (dx, dy) = (x - cx, y - cy);
                let (u, v) = (
                    dx * angle.cos() + dy * angle.sin(),
                    -dx * angle.sin() + dy * angle.cos(),
                );
                let r = wid / 2.0;
                let along = u.clamp(r - len / 2.0, len / 2.0 - r);
                if (u - along).hypot(v) <= r {
                    colour = Rgb(c);
                }
            }
            colour
        })
    }

    #[test]
    fn a_capsule_across_a_capsule_of_its_colour_is_lifted_off_it() {
        let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
        let (short, long, wid) = (40.0, 100.0, 12.0);
        let views = |len: f64| -> Vec<RgbImage> {
            [0.0, 0.7, 2.0]
                .iter()
                .map(|&a| turned(&[(RED, 100.0, 80.0, len, wid, a)]))
                .collect()
        };
        rec.teach("short", &views(short)).unwrap();
        rec.teach("long", &views(long)).unwrap();
        // The short one lies across the middle of the long one at 60°
        // (Fig. 15), both red: one region.
        let found = rec
            .recognise(&turned(&[
                (RED, 100.0, 80.0, long, wid, 0.1),
                (RED, 104.0, 78.0, short, wid, 0.1 + FRAC_PI_2 * 2.0 / 3.0),
            ]))
            .unwrap();
        let (si, li) = (rec.find("short").unwrap(), rec.find("long").unwrap());
        let top = found.iter().find(|d| d.label == Label::Part(si));
        let under = found.iter().find(|d| d.label == Label::Part(li));
        assert!(
            top.is_some_and(
                |d| d.hidden == 0.0 && (d.centre - Point2::new(104.0, 78.0)).norm() < 3.0
            ),
            "{found:?}"
        );
        assert!(under.is_some_and(|d| d.hidden >= LIFT_HIDDEN), "{found:?}");
        assert_eq!(found.len(), 2, "{found:?}");
    }

    #[test]
    fn parts_the_views_cannot_tell_apart_are_ambiguous_and_strangers_unknown() {
        let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
        rec.teach("a", &[view(&[(RED, 20, 20, 40, 10)])]).unwrap();
        rec.teach("b", &[view(&[(RED, 20, 20, 41, 10)])]).unwrap();
        let found = rec.recognise(&view(&[(RED, 50, 50, 40, 10)])).unwrap();
        assert_eq!(found.len(), 1);
        assert!(
            matches!(&found[0].label, Label::Ambiguous(v) if v.len() == 2),
            "{found:?}"
        );
        assert_eq!(rec.label_name(&found[0].label).len(), 3);
        // A blue blob matches no entry's colour: nothing is reported; a
        // red square matches no entry's shape: unknown.
        let found = rec
            .recognise(&view(&[(BLUE, 10, 10, 20, 20), (RED, 100, 60, 25, 25)]))
            .unwrap();
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].label, Label::Unknown);
        // Saved and loaded, it is the same recogniser.
        let mut json = Vec::new();
        rec.save(&mut json).unwrap();
        assert_eq!(Recogniser::load(json.as_slice()).unwrap(), rec);
        assert!(Recogniser::load(&b"{}"[..]).is_err());
        assert!(rec.teach("a", &[view(&[(RED, 20, 20, 40, 10)])]).is_err());
        assert!(rec.teach("c", &[]).is_err());
        assert!(rec.teach("d", &[view(&[])]).is_err());
    }
}
