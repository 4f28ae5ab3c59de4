//! Orientation coding: which principal components encode a part's rotation
//! (paper §5.3–5.5), and the angle they stand for.
//!
//! [`OrientationCoding::search`] takes the eigenspace projections of a
//! rotation sequence — views of the part in order over one full turn, with
//! their angles — and follows the strategy of §5.5:
//! 1. a PC pair (i, j) whose atan2 graph (eq. 11, `atan2(p_j, p_i)`) has a
//!    single period (Fig. 8): the code is that one value;
//! 2. else two pairs whose period counts have no common divisor (eq. 12):
//!    the code is the two atan2 values;
//! 3. else the first l PCs themselves.
//!
//! Periods are counted by [`period_count`] (Fig. 7). Where several pairs
//! qualify, the search takes the fewest distinct components, then the
//! lowest: pairs are ranked by their higher index, then their lower one;
//! two-pair codings by the number of distinct components, then the highest
//! and the lowest index used.
//!
//! Beyond the paper:
//! - **Symmetry.** An n-fold symmetric part looks the same after a turn of
//!   2π/n, so each of its atan2 graphs has a multiple of n periods over the
//!   full turn. The candidate orders are the divisors of the periods found,
//!   and the largest one is taken that the manifold itself confirms: the
//!   views shifted by 2π/n must land on the manifold points of the
//!   unshifted ones, within [`CodingConfig::symmetry_tolerance`] of the
//!   manifold's RMS radius. With
//!   order n, §5.5 is applied to periods in units of n: a pair of period n
//!   is a unique code modulo 2π/n, and so are two pairs of periods n·a and
//!   n·b with a, b coprime. [`OrientationCoding::symmetry`] reports n.
//! - **Decoding.** [`OrientationCoding::decode`] turns a code back into an
//!   angle. The training views form a closed table code → angle. A code
//!   value is matched, segment by segment of the closed table and with
//!   wrap-around, against the atan2 graph of each coded pair; linear
//!   interpolation inside a matching segment gives one candidate angle per
//!   period of the graph. One single-period pair has one candidate per
//!   2π/n. Two coprime pairs of k₁ and k₂ periods unwrap k₁θ and k₂θ
//!   jointly: of their k₁ × k₂ candidate pairs modulo 2π/n exactly one
//!   agrees, and the estimate is the circular mean of that pair. With the
//!   first-l-PCs coding, the nearest point of the closed manifold gives the
//!   angle. The estimate is in [0, 2π/n) in the frame of the training
//!   angles.
//!
//! # Example
//!
//! A synthetic manifold whose PC1–PC2 pair turns twice and PC1–PC3 pair
//! three times: no pair is single-period, but 2 and 3 are coprime.
//!
//! ```
//! use eyeinhand::eigen::{Coding, CodingConfig, OrientationCoding};
//!
//! let angles = OrientationCoding::uniform_angles(72);
//! let projections: Vec<Vec<f64>> = angles
//!     .iter()
//!     .map(|&a| vec![(2.0 * a).cos(), (2.0 * a).sin(), (3.0 * a).cos(), (3.0 * a).sin()])
//!     .collect();
//! let coding = OrientationCoding::search(&projections, &angles, &CodingConfig::default())?;
//! assert!(matches!(coding.coding(), Coding::CoprimePairs(a, b)
//!     if a.period == Some(2) && b.period == Some(3)));
//! assert_eq!(coding.symmetry(), 1);
//! // A view between the training angles decodes to its angle.
//! let truth = 1.234_f64;
//! let view = [(2.0 * truth).cos(), (2.0 * truth).sin(), (3.0 * truth).cos(), (3.0 * truth).sin()];
//! let estimate = coding.decode(&view)?;
//! assert!((estimate.angle - truth).abs() < 1e-2);
//! # Ok::<(), eyeinhand::eigen::EigenError>(())
//! ```

use super::EigenError;
use super::pca::{MAX_COMPONENTS, MAX_PROJECTION_MAGNITUDE};
use super::period::period_count;
use crate::angle::wrap_upper;
use crate::persist::{self, Persist, PersistError};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// How [`OrientationCoding::search`] works.
#[derive(Debug, Clone, PartialEq)]
pub struct CodingConfig {
    /// Number l of leading components searched (and used by the
    /// first-l-PCs coding); `None` takes all components of the
    /// projections. Default `None`.
    pub components: Option<usize>,
    /// Largest symmetry order considered. Default 12.
    pub max_symmetry: u32,
    /// How far, relative to the RMS distance of the training projections
    /// from their mean, the manifold shifted by 2π/n may lie from itself
    /// for the part to count as n-fold symmetric. Default 0.05: the
    /// rasterised symmetric parts of the tests miss by 0 (their views
    /// repeat exactly), asymmetric ones by about 1.5, and a bar whose one
    /// end has a notch of a quarter of its length by 0.1.
    pub symmetry_tolerance: f64,
}

impl Default for CodingConfig {
    fn default() -> Self {
        Self {
            components: None,
            max_symmetry: 12,
            symmetry_tolerance: 0.05,
        }
    }
}

/// The atan2 graph `atan2(p_second, p_first)` of one PC pair and its
/// period count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PairPeriod {
    /// Index of the x component (0-based).
    pub first: usize,
    /// Index of the y component (0-based), greater than `first`.
    pub second: usize,
    /// Periods over the full turn (Fig. 7); `None`: no circular structure.
    pub period: Option<u32>,
}

/// Which inputs make up the orientation code (§5.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Coding {
    /// Step 1: one pair whose graph has a single period (per symmetry
    /// turn); the code is its atan2 value.
    SinglePair(PairPeriod),
    /// Step 2: two pairs with coprime period counts (in units of the
    /// symmetry order); the code is their two atan2 values.
    CoprimePairs(PairPeriod, PairPeriod),
    /// Step 3: the first l principal components as they are.
    FirstComponents(usize),
}

/// An angle decoded from an orientation code.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AngleEstimate {
    /// The angle in radians, in `[0, modulo)`, in the frame of the
    /// training angles.
    pub angle: f64,
    /// The angle is defined modulo this: 2π/n for an n-fold symmetric part.
    pub modulo: f64,
}

/// A trained orientation coding: the chosen inputs, the symmetry order and
/// the table that decodes codes to angles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CodingData")]
pub struct OrientationCoding {
    components: usize,
    coding: Coding,
    symmetry: u32,
    pairs: Vec<PairPeriod>,
    angles: Vec<f64>,
    table: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct CodingData {
    components: usize,
    coding: Coding,
    symmetry: u32,
    pairs: Vec<PairPeriod>,
    angles: Vec<f64>,
    table: Vec<Vec<f64>>,
}

impl TryFrom<CodingData> for OrientationCoding {
    type Error = EigenError;

    fn try_from(d: CodingData) -> Result<Self, EigenError> {
        let corrupt = |why: &str| Err(EigenError::Corrupt(why.to_owned()));
        let l = d.components;
        let pair_ok = |p: &PairPeriod| p.first < p.second && p.second < l;
        let coding_ok = match &d.coding {
            Coding::SinglePair(p) => pair_ok(p),
            Coding::CoprimePairs(a, b) => pair_ok(a) && pair_ok(b),
            Coding::FirstComponents(n) => *n == l,
        };
        if l > MAX_COMPONENTS {
            return corrupt("more components than MAX_COMPONENTS");
        }
        if l < 2 || !coding_ok || !d.pairs.iter().all(pair_ok) {
            return corrupt("component indices out of range");
        }
        // The search lists every pair once, in its own order.
        if !d
            .pairs
            .iter()
            .map(|p| (p.first, p.second))
            .eq(pair_order(l))
        {
            return corrupt("pairs are not the l(l - 1)/2 pairs in search order");
        }
        if d.symmetry == 0 {
            return corrupt("symmetry order 0");
        }
        if d.angles.len() < MIN_VIEWS
            || check_angles(&d.angles).is_err()
            || d.table.len() != d.angles.len()
        {
            return corrupt("training angles invalid or not matching the table");
        }
        let width = code_len(&d.coding);
        // atan2 codes lie in [−π, π]; first-component codes are projections.
        let bound = match d.coding {
            Coding::FirstComponents(_) => MAX_PROJECTION_MAGNITUDE,
            _ => std::f64::consts::PI,
        };
        if d.table.iter().any(|row| {
            row.len() != width || row.iter().any(|v| !(v.is_finite() && v.abs() <= bound))
        }) {
            return corrupt("decoding table rows malformed");
        }
        Ok(Self {
            components: d.components,
            coding: d.coding,
            symmetry: d.symmetry,
            pairs: d.pairs,
            angles: d.angles,
            table: d.table,
        })
    }
}

impl OrientationCoding {
    /// `views` angles equally spaced over one full turn: `2πi/views`.
    pub fn uniform_angles(views: usize) -> Vec<f64> {
        (0..views).map(|i| TAU * i as f64 / views as f64).collect()
    }

    /// Searches the coding of §5.5 on the projections of a rotation
    /// sequence: views in order of their `angles` (radians, strictly
    /// increasing, spanning less than one full turn, which the sequence is
    /// taken to cover).
    pub fn search<P: AsRef<[f64]>>(
        projections: &[P],
        angles: &[f64],
        config: &CodingConfig,
    ) -> Result<Self, EigenError> {
        let k = projections.len();
        if k < MIN_VIEWS {
            return Err(EigenError::TooFewSamples {
                given: k,
                needed: MIN_VIEWS,
            });
        }
        if angles.len() != k {
            return Err(EigenError::SizeMismatch {
                index: 0,
                expected: k,
                actual: angles.len(),
            });
        }
        check_angles(angles)?;
        if !(config.symmetry_tolerance.is_finite() && config.symmetry_tolerance > 0.0) {
            return Err(EigenError::InvalidParameter {
                name: "symmetry_tolerance",
                reason: format!("{} is not positive", config.symmetry_tolerance),
            });
        }
        if config.max_symmetry == 0 {
            return Err(EigenError::InvalidParameter {
                name: "max_symmetry",
                reason: "must be at least 1".into(),
            });
        }
        let available = projections[0].as_ref().len();
        let l = config.components.unwrap_or(available);
        if l < 2 {
            return Err(EigenError::InvalidParameter {
                name: "components",
                reason: format!("{l} components cannot form a pair"),
            });
        }
        if l > MAX_COMPONENTS {
            return Err(EigenError::TooMany {
                what: "components",
                given: l,
                max: MAX_COMPONENTS,
            });
        }
        let mut points = Vec::with_capacity(k);
        for (index, p) in projections.iter().enumerate() {
            let p = p.as_ref();
            if p.len() < l {
                return Err(EigenError::SizeMismatch {
                    index,
                    expected: l,
                    actual: p.len(),
                });
            }
            check_projection(&p[..l], index)?;
            points.push(p[..l].to_vec());
        }

        let pairs: Vec<PairPeriod> = pair_order(l)
            .map(|(first, second)| {
                let graph: Vec<f64> = points.iter().map(|p| p[second].atan2(p[first])).collect();
                PairPeriod {
                    first,
                    second,
                    period: period_count(&graph),
                }
            })
            .collect();
        let symmetry = symmetry_order(&pairs, &points, angles, config);
        let coding = choose(&pairs, symmetry, l);
        let mut out = Self {
            components: l,
            coding,
            symmetry,
            pairs,
            angles: angles.to_vec(),
            table: Vec::new(),
        };
        out.table = points
            .iter()
            .map(|p| out.encode(p))
            .collect::<Result<_, _>>()?;
        Ok(out)
    }

    /// The chosen inputs.
    pub fn coding(&self) -> &Coding {
        &self.coding
    }

    /// Every pair searched with its period count, in search order.
    pub fn pairs(&self) -> &[PairPeriod] {
        &self.pairs
    }

    /// Symmetry order n: the part looks the same after a turn of 2π/n.
    pub fn symmetry(&self) -> u32 {
        self.symmetry
    }

    /// The angle period 2π/n within which a decoded angle is unique.
    pub fn modulo(&self) -> f64 {
        TAU / f64::from(self.symmetry)
    }

    /// Number of components l searched; projections need at least these.
    pub fn components(&self) -> usize {
        self.components
    }

    /// Length of a code: 1, 2 or l.
    pub fn code_len(&self) -> usize {
        code_len(&self.coding)
    }

    /// The orientation code of a projection (the controller input): one
    /// atan2 value in (−π, π], two, or the first l components.
    pub fn encode(&self, projection: &[f64]) -> Result<Vec<f64>, EigenError> {
        if projection.len() < self.components {
            return Err(EigenError::SizeMismatch {
                index: 0,
                expected: self.components,
                actual: projection.len(),
            });
        }
        let p = &projection[..self.components];
        check_projection(p, 0)?;
        let angle = |q: &PairPeriod| p[q.second].atan2(p[q.first]);
        Ok(match &self.coding {
            Coding::SinglePair(a) => vec![angle(a)],
            Coding::CoprimePairs(a, b) => vec![angle(a), angle(b)],
            Coding::FirstComponents(n) => p[..*n].to_vec(),
        })
    }

    /// The angle of a projection, unique modulo [`modulo`](Self::modulo).
    pub fn decode(&self, projection: &[f64]) -> Result<AngleEstimate, EigenError> {
        let code = self.encode(projection)?;
        let modulo = self.modulo();
        let n = f64::from(self.symmetry);
        let angle = match &self.coding {
            Coding::SinglePair(_) => circular_mean(&self.candidates(0, code[0]), n),
            Coding::CoprimePairs(_, _) => {
                let a = self.candidates(0, code[0]);
                let b = self.candidates(1, code[1]);
                let mut best = (f64::INFINITY, 0.0, 0.0);
                for &x in &a {
                    for &y in &b {
                        let d = wrap_upper(x - y, modulo).abs();
                        if d < best.0 {
                            best = (d, x, y);
                        }
                    }
                }
                circular_mean(&[best.1, best.2], n)
            }
            Coding::FirstComponents(_) => self.nearest_on_manifold(&code),
        };
        Ok(AngleEstimate {
            angle: angle.rem_euclid(modulo).min(modulo.next_down()),
            modulo,
        })
    }

    /// The coding as bare JSON, without kind or version (a file is
    /// [`Persist::save`]'s, in the envelope).
    pub fn to_json(&self) -> Result<String, EigenError> {
        serde_json::to_string(self).map_err(|e| EigenError::Corrupt(e.to_string()))
    }

    /// A coding from [`to_json`](Self::to_json) output; anything malformed
    /// or inconsistent is [`EigenError::Corrupt`].
    pub fn from_json(json: &str) -> Result<Self, EigenError> {
        serde_json::from_str(json).map_err(|e| EigenError::Corrupt(e.to_string()))
    }

    /// Segment v of the closed table runs from view v to view v + 1, the
    /// last one back to the first a full turn later.
    fn segment_angles(&self, v: usize) -> (f64, f64) {
        let k = self.angles.len();
        let end = if v + 1 < k {
            self.angles[v + 1]
        } else {
            self.angles[0] + TAU
        };
        (self.angles[v], end)
    }

    /// Every angle at which atan2 column `c` of the table passes `q`.
    fn candidates(&self, c: usize, q: f64) -> Vec<f64> {
        let k = self.table.len();
        let mut out = Vec::new();
        for v in 0..k {
            let from = self.table[v][c];
            let to = self.table[(v + 1) % k][c];
            let step = wrap_upper(to - from, TAU);
            let offset = wrap_upper(q - from, TAU);
            let (a0, a1) = self.segment_angles(v);
            if step == 0.0 {
                if offset == 0.0 {
                    out.push(a0);
                }
                continue;
            }
            let f = offset / step;
            if (0.0..1.0).contains(&f) {
                out.push(a0 + f * (a1 - a0));
            }
        }
        if out.is_empty() {
            // The code lies off the graph (a fold of a noisy graph): take
            // the nearest training view.
            let nearest = (0..k)
                .min_by(|&x, &y| {
                    let dx = wrap_upper(q - self.table[x][c], TAU).abs();
                    let dy = wrap_upper(q - self.table[y][c], TAU).abs();
                    dx.total_cmp(&dy)
                })
                .unwrap_or(0);
            out.push(self.angles[nearest]);
        }
        out
    }

    /// Angle of the point of the closed manifold nearest to `p`.
    fn nearest_on_manifold(&self, p: &[f64]) -> f64 {
        let k = self.table.len();
        let mut best = (f64::INFINITY, self.angles[0]);
        for v in 0..k {
            let a = &self.table[v];
            let b = &self.table[(v + 1) % k];
            let (mut ab, mut ap) = (0.0, 0.0);
            for ((x, y), q) in a.iter().zip(b).zip(p) {
                ab += (y - x) * (y - x);
                ap += (y - x) * (q - x);
            }
            let f = if ab > 0.0 {
                (ap / ab).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d: f64 = a
                .iter()
                .zip(b)
                .zip(p)
                .map(|((x, y), q)| {
                    let r = x + f * (y - x) - q;
                    r * r
                })
                .sum();
            if d < best.0 {
                let (a0, a1) = self.segment_angles(v);
                best = (d, a0 + f * (a1 - a0));
            }
        }
        best.1
    }
}

/// Saved as its serde form; an inconsistent one is
/// [`PersistError::Invalid`]. Version 0 is the bare JSON of
/// [`OrientationCoding::to_json`].
impl Persist for OrientationCoding {
    const KIND: &'static str = "orientation-coding";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

/// The fewest views a coding is searched on (and a saved one holds): the
/// decoding table needs a closed manifold of a few segments.
const MIN_VIEWS: usize = 4;

/// Every pair `(first, second)` of `l` components, `first < second`, in the
/// order the search tries them.
fn pair_order(l: usize) -> impl Iterator<Item = (usize, usize)> {
    (1..l).flat_map(|second| (0..second).map(move |first| (first, second)))
}

/// Refuses a projection with a NaN, an infinity or a value beyond
/// [`MAX_PROJECTION_MAGNITUDE`]; `index` names it in the error.
fn check_projection(p: &[f64], index: usize) -> Result<(), EigenError> {
    if let Some(position) = p.iter().position(|v| !v.is_finite()) {
        return Err(EigenError::NonFinite { index, position });
    }
    if let Some(position) = p.iter().position(|v| v.abs() > MAX_PROJECTION_MAGNITUDE) {
        return Err(EigenError::OutOfRange { index, position });
    }
    Ok(())
}

fn code_len(coding: &Coding) -> usize {
    match coding {
        Coding::SinglePair(_) => 1,
        Coding::CoprimePairs(_, _) => 2,
        Coding::FirstComponents(n) => *n,
    }
}

fn check_angles(angles: &[f64]) -> Result<(), EigenError> {
    if angles.iter().any(|a| !a.is_finite()) {
        return Err(EigenError::InvalidParameter {
            name: "angles",
            reason: "non-finite angle".into(),
        });
    }
    if angles.windows(2).any(|w| w[1] <= w[0]) {
        return Err(EigenError::InvalidParameter {
            name: "angles",
            reason: "not strictly increasing".into(),
        });
    }
    if let (Some(first), Some(last)) = (angles.first(), angles.last())
        && last - first >= TAU
    {
        return Err(EigenError::InvalidParameter {
            name: "angles",
            reason: "span a full turn or more".into(),
        });
    }
    Ok(())
}

/// Circular mean of angles modulo 2π/n.
fn circular_mean(angles: &[f64], n: f64) -> f64 {
    let (s, c) = angles.iter().fold((0.0, 0.0), |(s, c), a| {
        (s + (n * a).sin(), c + (n * a).cos())
    });
    s.atan2(c) / n
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// Symmetry order: the largest n ≤ `max_symmetry` that divides one of the
/// periods found and under which the manifold is invariant to a turn of
/// 2π/n; else 1. Asking only that n divide *one* period, not all, keeps a
/// single noisy pair from hiding a symmetry; the manifold test decides.
fn symmetry_order(
    pairs: &[PairPeriod],
    points: &[Vec<f64>],
    angles: &[f64],
    config: &CodingConfig,
) -> u32 {
    let periods: Vec<u32> = pairs.iter().filter_map(|p| p.period).collect();
    // An order divides a period, so none exceeds the largest one: this
    // bound keeps a huge `max_symmetry` from counting down for ever.
    let largest = periods.iter().copied().max().unwrap_or(1);
    (2..=config.max_symmetry.min(largest))
        .rev()
        .filter(|n| periods.iter().any(|p| p % n == 0))
        .find(|&n| shift_invariant(points, angles, n, config.symmetry_tolerance))
        .unwrap_or(1)
}

/// Whether turning every view by 2π/n lands it on the manifold point of
/// that angle, within `tolerance` of the manifold's RMS radius.
fn shift_invariant(points: &[Vec<f64>], angles: &[f64], n: u32, tolerance: f64) -> bool {
    let k = points.len();
    let l = points[0].len();
    let mut mean = vec![0.0; l];
    for p in points {
        for (m, v) in mean.iter_mut().zip(p) {
            *m += v / k as f64;
        }
    }
    let radius2: f64 = points
        .iter()
        .map(|p| {
            p.iter()
                .zip(&mean)
                .map(|(v, m)| (v - m) * (v - m))
                .sum::<f64>()
        })
        .sum::<f64>()
        / k as f64;
    let shift = TAU / f64::from(n);
    let start = angles[0];
    let mut miss2 = 0.0;
    for (p, &a) in points.iter().zip(angles) {
        let target = start + (a + shift - start).rem_euclid(TAU);
        let q = point_at(points, angles, target);
        miss2 += p
            .iter()
            .zip(&q)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>();
    }
    miss2 /= k as f64;
    miss2 <= tolerance * tolerance * radius2
}

/// The manifold point at `angle` (within one turn from the first view),
/// linearly interpolated on the closed sequence.
fn point_at(points: &[Vec<f64>], angles: &[f64], angle: f64) -> Vec<f64> {
    let k = points.len();
    let v = angles.partition_point(|&a| a <= angle).saturating_sub(1);
    let (a0, a1) = (
        angles[v],
        if v + 1 < k {
            angles[v + 1]
        } else {
            angles[0] + TAU
        },
    );
    let f = ((angle - a0) / (a1 - a0)).clamp(0.0, 1.0);
    let (p, q) = (&points[v], &points[(v + 1) % k]);
    p.iter().zip(q).map(|(x, y)| x + f * (y - x)).collect()
}

/// §5.5 in units of the symmetry order n.
fn choose(pairs: &[PairPeriod], n: u32, l: usize) -> Coding {
    let reduced = |p: &PairPeriod| p.period.filter(|q| q % n == 0).map(|q| q / n);
    let single = pairs
        .iter()
        .filter(|p| reduced(p) == Some(1))
        .min_by_key(|p| (p.second, p.first));
    if let Some(p) = single {
        return Coding::SinglePair(*p);
    }
    let multi: Vec<(&PairPeriod, u32)> = pairs
        .iter()
        .filter_map(|p| reduced(p).filter(|&r| r > 1).map(|r| (p, r)))
        .collect();
    let mut best: Option<((usize, usize, usize), Coding)> = None;
    for (i, &(a, ra)) in multi.iter().enumerate() {
        for &(b, rb) in &multi[i + 1..] {
            if gcd(ra, rb) != 1 {
                continue;
            }
            let mut used = vec![a.first, a.second, b.first, b.second];
            used.sort_unstable();
            used.dedup();
            let key = (used.len(), used[used.len() - 1], used[0]);
            if best.as_ref().is_none_or(|(k, _)| key < *k) {
                best = Some((key, Coding::CoprimePairs(*a, *b)));
            }
        }
    }
    best.map_or(Coding::FirstComponents(l), |(_, c)| c)
}
