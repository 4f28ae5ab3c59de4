//! Fig. 16: the hand camera's images with the target's neighbours clipped,
//! by the positions the overview recogniser found — no camera model.
//!
//! The overview gives every part's extent box (centre, moment axis, length
//! and width, in overview pixels). The arm learned two maps: the coarse
//! map (overview pixels → tool motion across the table at the survey
//! pose) and, in the skill's servo, the image Jacobian (tool motion →
//! centroid offset in the hand image at the goal view). Their product,
//! turned by the tool's rotation since the survey pose (the orient stage's
//! turn and every turn the servo commands since), maps an offset from the
//! target in the overview to an offset from the target in the hand image.
//! Each hand-image pixel is mapped back into the overview and given to the
//! box it lies nearest (signed distance, negative inside); where the
//! target's box and a neighbour's overlap, the one lying on top (the one
//! less hidden, [`Detection::hidden`]) keeps the pixel. The pixels given
//! to a neighbour are painted grey, so that the
//! servo's front end — whatever the neighbour's colour — sees the target
//! alone.
//!
//! The target's place in the hand image is tracked: predicted from each
//! motion the servo commands (the Jacobian), then found where the whole
//! layout of footprints, mapped into the image, best covers its
//! silhouette of every part (a pair touching end to end fits at one place
//! only, where both far ends lie).
//!
//! What the clip cannot make right is caught by [`TaughtShape`]: a
//! silhouette whose scale-free shape (elongation, fill) is not the one the
//! skill was taught at the goal is not the taught part alone, and the
//! pick claims no positioning on it.

use crate::recognise::{Detection, Shape};
use crate::servo::{Arm, HandCamera, ServoError, StateEncoder, SupervisedServo, ToolMotion};
use crate::vision::{Mask, Preprocessor, PreprocessorConfig, Target, subpixel_coverage};
use image::{Rgb, RgbImage};
use nalgebra::{Matrix2, Point2, Rotation2, Vector2};
use serde::{Deserialize, Serialize};

use super::{CoarseMap, PickError};

/// How far (overview pixels, between extent boxes) a part may lie from
/// the target and still be clipped: 40 px, about 60 mm on the overview of
/// the simulated cell, more than a hand image shows beside a part.
const REACH: f64 = 40.0;

/// How far around its predicted place the target's place is searched,
/// hand-image pixels: 48 (about 10 mm at the goal view of the simulated
/// hand camera).
const SEARCH: f64 = 48.0;

/// Width of the ring around the footprints whose silhouette pixels count
/// against a registration, overview pixels: 2.5.
const RING: f64 = 2.5;

/// Spacing of the footprints' samples, overview pixels: 0.5.
const SAMPLE: f64 = 0.5;

/// How far outside a neighbour's footprint (overview pixels) a pixel
/// nearer it than the target is still clipped: 3; farther ones are left.
const PAINT_MARGIN: f64 = 3.0;

/// The tool motion per pixel of centroid offset at the goal view (the
/// servo's learned Jacobian, planar block), inverted: pixels of image
/// offset of a table point per metre of its offset in the tool frame.
/// Errors: a block that cannot be inverted.
pub(crate) fn pixels_per_metre(servo: &SupervisedServo) -> Result<Matrix2<f64>, PickError> {
    let column = |i: usize| {
        let mut d = [0.0; 4];
        d[i] = 1.0;
        let r = servo.remaining_relative(d);
        Vector2::new(r[0], r[1])
    };
    Matrix2::from_columns(&[column(0), column(1)])
        .try_inverse()
        .filter(|m| m.iter().all(|v| v.is_finite()))
        .ok_or(PickError::Servo(ServoError::InvalidConfig {
            name: "image Jacobian",
            value: 0.0,
            expected: "an invertible planar block",
        }))
}

/// One part's extent box in the overview.
#[derive(Debug, Clone, Copy)]
struct Footprint {
    centre: Point2<f64>,
    /// Unit vector along the box's length.
    axis: Vector2<f64>,
    half: Vector2<f64>,
    /// Round parts are discs of radius `half.x`.
    round: bool,
    hidden: f64,
}

impl Footprint {
    fn of(d: &Detection) -> Self {
        let a = d.orientation.unwrap_or(0.0);
        let (l, w) = (d.shape.length / 2.0, d.shape.width / 2.0);
        Footprint {
            centre: d.centre,
            axis: Vector2::new(a.cos(), a.sin()),
            half: if d.orientation.is_some() {
                Vector2::new(l, w)
            } else {
                Vector2::repeat(l.max(w))
            },
            round: d.orientation.is_none(),
            hidden: d.hidden,
        }
    }

    /// Signed distance of `q` to the box, overview pixels (negative
    /// inside).
    fn distance(&self, q: Point2<f64>) -> f64 {
        let d = q - self.centre;
        if self.round {
            return d.norm() - self.half.x;
        }
        let local = Vector2::new(
            d.dot(&self.axis).abs(),
            (d.x * -self.axis.y + d.y * self.axis.x).abs(),
        ) - self.half;
        let outside = local.map(|v| v.max(0.0)).norm();
        outside + local.x.max(local.y).min(0.0)
    }
}

/// The hand camera's images with the target's neighbours clipped (see the
/// [module docs](self)).
#[derive(Debug, Clone)]
pub(crate) struct HandClip {
    target: Footprint,
    neighbours: Vec<Footprint>,
    /// Overview pixels → survey-frame metres (the coarse map's linear
    /// part).
    overview_to_metres: Matrix2<f64>,
    /// Tool-frame metres → hand-image pixels at the goal view.
    metres_to_pixels: Matrix2<f64>,
    /// The tool's turn about its axis since the survey pose, radians.
    turn: f64,
    /// The target's expected centroid in the hand image.
    anchor: Point2<f64>,
    /// Finds every part's silhouette (the skill's front end, no target
    /// selection) to register the overview's layout in.
    front_end: Preprocessor,
    /// The skill's encoder: reads the target's centre in a clipped view
    /// as its parallax check reads it.
    encoder: StateEncoder,
    /// The last view the servo grabbed outside a test motion, as grabbed:
    /// the converged view, when the test motions start.
    last: Option<RgbImage>,
    /// While the tool makes test motions: where they started.
    probing: Option<Probing>,
}

/// The test motions (§9) under way, from the view they started at.
#[derive(Debug, Clone)]
struct Probing {
    /// The anchor at that view.
    anchor: Point2<f64>,
    /// The target's centre there, less the anchor; `None` where it showed
    /// no target.
    offset: Option<Vector2<f64>>,
    /// The tool's translation across since then (tool frame, metres).
    travelled: Vector2<f64>,
}

impl HandClip {
    /// The clip for picking `detections[chosen]` with `servo`, after the
    /// coarse move (the tool not turned since the survey pose); `None`
    /// when no other part lies within reach of it. Errors: a Jacobian that cannot map into the
    /// image, a coarse map that cannot map the target's place.
    pub(crate) fn new(
        detections: &[Detection],
        chosen: usize,
        map: &CoarseMap,
        servo: &SupervisedServo,
    ) -> Result<Option<Self>, PickError> {
        let Some(target) = detections.get(chosen) else {
            return Ok(None);
        };
        let t = Footprint::of(target);
        let neighbours: Vec<Footprint> = detections
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != chosen)
            .map(|(_, d)| Footprint::of(d))
            .filter(|n| {
                let gap = (n.centre - t.centre).norm() - n.half.norm() - t.half.norm();
                gap <= REACH
            })
            .collect();
        if neighbours.is_empty() {
            return Ok(None);
        }
        let c = target.centre;
        let bad_map = || PickError::CoarseMap("no motion for the target's pixel".to_owned());
        let at = map.motion(c).ok_or_else(bad_map)?;
        let dx = map.motion(c + Vector2::x()).ok_or_else(bad_map)? - at;
        let dy = map.motion(c + Vector2::y()).ok_or_else(bad_map)? - at;
        let encoder = servo.encoder();
        let goal = encoder.goal().centroid;
        let front_end = Preprocessor::new(PreprocessorConfig {
            target: Target::default(),
            largest_component: false,
            ..*encoder.front_end().config()
        })
        .map_err(ServoError::from)?;
        Ok(Some(HandClip {
            target: t,
            neighbours,
            overview_to_metres: Matrix2::from_columns(&[dx, dy]),
            metres_to_pixels: pixels_per_metre(servo)?,
            turn: 0.0,
            anchor: goal,
            front_end,
            encoder: encoder.clone(),
            last: None,
            probing: None,
        }))
    }

    /// Overview offset → hand-image offset, the tool turned as now.
    fn overview_to_hand(&self) -> Matrix2<f64> {
        let turn = Rotation2::new(-self.turn);
        self.metres_to_pixels * turn.matrix() * self.overview_to_metres
    }

    /// `image` with the pixels given to a neighbour ([`given_away`])
    /// painted as the table, the target taken at `anchor`; `None` when the
    /// maps cannot be inverted. The cut is anti-aliased over a hand-image
    /// pixel, so that the silhouette's sub-pixel outline there moves with
    /// `anchor` continuously, not in whole pixels.
    fn paint(&self, image: &RgbImage, anchor: Point2<f64>) -> Option<RgbImage> {
        self.paint_as(image, anchor, true)
    }

    /// [`paint`](Self::paint), the cut anti-aliased where `soft`, else
    /// whole pixels (those more than half given away), as the servo's
    /// cycles see it.
    fn paint_as(&self, image: &RgbImage, anchor: Point2<f64>, soft: bool) -> Option<RgbImage> {
        let back = self.overview_to_hand().try_inverse()?;
        // Overview pixels per hand-image pixel.
        let per_pixel = back.determinant().abs().sqrt();
        if !(per_pixel.is_finite() && per_pixel > 0.0) {
            return None;
        }
        let mut out = image.clone();
        for (x, y, p) in out.enumerate_pixels_mut() {
            let h = Vector2::new(f64::from(x), f64::from(y)) - anchor.coords;
            let q = self.target.centre + back * h;
            let share =
                (0.5 + given_away(&self.target, &self.neighbours, q) / per_pixel).clamp(0.0, 1.0);
            let share = if soft || share == 0.0 {
                share
            } else {
                f64::from(u8::from(share > 0.5))
            };
            if share > 0.0 {
                // Towards grey of its own brightness: no colour, so no
                // part.
                let v = (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0;
                for c in p.0.iter_mut() {
                    *c = (f64::from(*c) + share * (v - f64::from(*c))).round() as u8;
                }
            }
        }
        Some(out)
    }

    /// The clipped view of `image` now, the target's place tracked: the
    /// overview's layout (every footprint) registered by translation in
    /// the image's silhouette of every part, around the predicted place.
    ///
    /// During test motions the target is tracked instead so that every
    /// cut lies where it lay on the part in the view they started at
    /// ([`track`](Self::track)).
    pub(crate) fn clip(&mut self, image: &RgbImage) -> RgbImage {
        if let Some(probing) = self.probing.clone() {
            return self.track(image, &probing);
        }
        if let Ok(all) = self.front_end.silhouette(image) {
            self.register(&all);
        }
        self.last = Some(image.clone());
        self.paint_as(image, self.anchor, false)
            .unwrap_or_else(|| image.clone())
    }

    /// The target's centre in `image` clipped at `anchor`, read as the
    /// parallax check reads it (the encoder's silhouette, its sub-pixel
    /// coverage); `None` without a target.
    fn centre(&self, image: &RgbImage, anchor: Point2<f64>) -> Option<Point2<f64>> {
        let painted = self.paint(image, anchor)?;
        let (mask, _) = self.encoder.observe(&painted).ok()?;
        let balanced = self.encoder.balance().and_then(|b| b.apply(&painted));
        let front = self.encoder.front_end().config();
        subpixel_coverage(
            balanced.as_ref().unwrap_or(&painted),
            &mask,
            front.radius,
            &front.threshold,
        )
        .ok()?
        .centroid()
    }

    /// The clipped view at a test motion: the anchor where the target's
    /// centre lies as far from it as in the view the motions started at,
    /// by fixed-point steps from the place the motion predicts. The
    /// clipped image is then that view's clipped image moved with the
    /// part, whatever the motion's true shift (which the parallax check
    /// measures), because a cut that moves by δ moves the centre by less
    /// than δ. Where no such place is found near the prediction, the view
    /// is painted grey all over: no target, and the check refuses.
    fn track(&mut self, image: &RgbImage, probing: &Probing) -> RgbImage {
        let predicted = self.anchor;
        let found = probing.offset.and_then(|offset| {
            let mut at = predicted;
            for _ in 0..TRACK_STEPS {
                let next = self.centre(image, at)? - offset;
                if (next - predicted).norm() > TRACK_REACH {
                    return None;
                }
                let settled = (next - at).norm() <= TRACK_SETTLED;
                at = next;
                if settled {
                    return Some(at);
                }
            }
            None
        });
        match found.and_then(|at| Some((at, self.paint(image, at)?))) {
            Some((at, painted)) => {
                self.anchor = at;
                painted
            }
            None => {
                let mut grey = image.clone();
                for p in grey.pixels_mut() {
                    let v = ((u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2])) / 3) as u8;
                    *p = Rgb([v, v, v]);
                }
                grey
            }
        }
    }

    /// The tool made the test motion `motion` (§9): the first one starts
    /// tracking from the last view grabbed; the one back to where they
    /// started ends it, the anchor back where it was.
    fn tested(&mut self, motion: &ToolMotion) {
        let probing = match self.probing.take() {
            Some(p) => p,
            None => Probing {
                anchor: self.anchor,
                offset: self
                    .last
                    .as_ref()
                    .and_then(|last| self.centre(last, self.anchor))
                    .map(|c| c - self.anchor),
                travelled: Vector2::zeros(),
            },
        };
        self.moved(motion);
        let travelled = probing.travelled + motion.translation.xy();
        if travelled.norm() <= 1e-9 && motion.rotation.norm() <= 1e-12 {
            self.anchor = probing.anchor;
        } else {
            self.probing = Some(Probing {
                travelled,
                ..probing
            });
        }
    }

    /// Moves the anchor to where the footprints, mapped into the image,
    /// cover the most silhouette pixels inside and the fewest in a ring
    /// around them (a coarse search, then a fine one).
    fn register(&mut self, all: &Mask) {
        let fwd = self.overview_to_hand();
        let footprints: Vec<&Footprint> = std::iter::once(&self.target)
            .chain(&self.neighbours)
            .collect();
        // Samples half an overview pixel apart, as hand-image offsets from
        // the target's place: inside some footprint (+1) or in the ring
        // around them all (−1).
        let mut samples: Vec<(Vector2<f64>, i32)> = Vec::new();
        for f in &footprints {
            let r = f.half.norm() + RING;
            let n = (2.0 * r / SAMPLE).ceil() as i32;
            for i in 0..=n {
                for j in 0..=n {
                    let q = f.centre + Vector2::new(f64::from(i), f64::from(j)) * SAMPLE
                        - Vector2::repeat(r);
                    let inside = footprints
                        .iter()
                        .map(|g| g.distance(q))
                        .fold(f64::MAX, f64::min);
                    // Each point once: from the first footprint it is
                    // nearest to.
                    let owner = footprints
                        .iter()
                        .position(|g| g.distance(q) <= inside + 1e-9);
                    if owner.is_some_and(|o| !std::ptr::eq(footprints[o], *f)) {
                        continue;
                    }
                    let weight = if inside <= -0.5 {
                        1
                    } else if (0.5..=RING).contains(&inside) {
                        -1
                    } else {
                        continue;
                    };
                    samples.push((fwd * (q - self.target.centre), weight));
                }
            }
        }
        let score = |at: Point2<f64>| -> i32 {
            samples
                .iter()
                .filter_map(|(h, w)| {
                    let p = at + h;
                    let (x, y) = (p.x.round(), p.y.round());
                    (x >= 0.0
                        && y >= 0.0
                        && x < f64::from(all.width())
                        && y < f64::from(all.height()))
                    .then(|| if all.get(x as u32, y as u32) { *w } else { 0 })
                })
                .sum()
        };
        let mut best = (score(self.anchor), self.anchor);
        for (step, reach) in [(4.0, SEARCH), (1.0, 4.0)] {
            let centre = best.1;
            let k = (reach / step) as i32;
            for i in -k..=k {
                for j in -k..=k {
                    let at = centre + Vector2::new(f64::from(i), f64::from(j)) * step;
                    let s = score(at);
                    if s > best.0 {
                        best = (s, at);
                    }
                }
            }
        }
        self.anchor = best.1;
    }

    /// The tool moved by `motion`: the target's expected place moves by
    /// the Jacobian, the turn adds up.
    fn moved(&mut self, motion: &ToolMotion) {
        let t = motion.translation;
        self.anchor -= self.metres_to_pixels * Vector2::new(t.x, t.y);
        self.turn += motion.rotation.z;
    }
}

/// How far `q` (overview pixels) lies inside the part of the plane given
/// to one of the `neighbours` of `target`, overview pixels: positive there
/// (the pixel is painted), negative where the target keeps it. A point
/// nearer a neighbour than the target, and within [`PAINT_MARGIN`] of it,
/// is the neighbour's; where the target's box and a neighbour's overlap,
/// the one on top (less hidden by [`HIDDEN_MARGIN`]) keeps it. Continuous
/// in `q`, so that a cut can move by a fraction of a pixel.
fn given_away(target: &Footprint, neighbours: &[Footprint], q: Point2<f64>) -> f64 {
    let t = target;
    let dt = t.distance(q);
    neighbours
        .iter()
        .map(|n| {
            let dn = n.distance(q);
            let nearer = (dt - dn).min(PAINT_MARGIN - dn);
            let inside_both = (-dt).min(-dn);
            if n.hidden > t.hidden + HIDDEN_MARGIN {
                nearer.min(-inside_both)
            } else if t.hidden > n.hidden + HIDDEN_MARGIN {
                nearer.max(inside_both)
            } else {
                nearer
            }
        })
        .fold(f64::MIN, f64::max)
}

/// Fixed-point steps of [`HandClip::track`] at most: 12 (each halves a
/// cut's error at worst, where a bar is cut at one end).
const TRACK_STEPS: usize = 12;

/// A tracked anchor has settled when a step moves it by at most this,
/// hand-image pixels: 0.005 (a hundredth of a millimetre of height in the
/// parallax check).
const TRACK_SETTLED: f64 = 0.005;

/// How far from the place its motion predicts a tracked anchor may lie,
/// hand-image pixels: 8 (about 1 mm of height in the parallax of a 4 mm
/// test motion, three times the Jacobian's error over it).
const TRACK_REACH: f64 = 8.0;

/// How much more hidden (share of the taught area) a part must be than
/// another it overlaps to count as lying under it: 0.1.
const HIDDEN_MARGIN: f64 = 0.1;

/// A cell whose hand camera sees through a [`HandClip`]: what the servo
/// runs on during a pick.
pub(crate) struct Clipped<'a, C> {
    pub(crate) cell: &'a mut C,
    pub(crate) clip: &'a mut HandClip,
}

impl<C: Arm> Arm for Clipped<'_, C> {
    type Error = C::Error;

    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), C::Error> {
        self.cell.move_tool(motion)?;
        self.clip.moved(motion);
        Ok(())
    }

    fn test_motion(&mut self, motion: &ToolMotion) -> Result<(), C::Error> {
        self.cell.test_motion(motion)?;
        self.clip.tested(motion);
        Ok(())
    }

    fn joint_positions(&self) -> Option<Vec<f64>> {
        self.cell.joint_positions()
    }
}

impl<C: HandCamera> HandCamera for Clipped<'_, C> {
    type Error = C::Error;

    fn grab(&mut self) -> Result<RgbImage, C::Error> {
        let image = self.cell.grab()?;
        Ok(self.clip.clip(&image))
    }
}

/// The scale-free shape of the silhouette a skill was taught at its goal
/// view: a positioning claimed on a silhouette of another shape (two
/// parts merged, a part half cut away) is not the taught part's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaughtShape {
    /// Length over width along the moment axis.
    pub elongation: f64,
    /// Area with holes filled over the extent box.
    pub fill: f64,
}

/// How far a silhouette's [`TaughtShape`] may lie from the taught one
/// and still be the taught part: elongation within 12 %, fill within
/// 0.08 — two slats end to end double the elongation, a slat across a
/// slat halves the fill.
pub const SHAPE_TOLERANCE: (f64, f64) = (0.12, 0.08);

impl TaughtShape {
    /// The shape of `mask`'s silhouette; `None` for an empty one.
    pub fn of(mask: &Mask) -> Option<Self> {
        let s = Shape::of_mask(mask)?;
        Some(Self {
            elongation: s.length / s.width.max(1.0),
            fill: s.fill,
        })
    }

    /// Whether `mask` shows this shape within [`SHAPE_TOLERANCE`].
    pub fn matches(&self, mask: &Mask) -> bool {
        Self::of(mask).is_some_and(|s| {
            (s.elongation / self.elongation).ln().abs() <= SHAPE_TOLERANCE.0.ln_1p()
                && (s.fill - self.fill).abs() <= SHAPE_TOLERANCE.1
        })
    }

    /// Checks that both values are finite and positive (what loading a
    /// skill checks).
    pub(crate) fn valid(&self) -> bool {
        self.elongation.is_finite()
            && self.elongation > 0.0
            && self.fill.is_finite()
            && self.fill > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_distance_is_negative_inside_and_euclidean_outside() {
        let f = Footprint {
            centre: Point2::new(10.0, 10.0),
            axis: Vector2::new(0.0, 1.0),
            half: Vector2::new(5.0, 2.0),
            round: false,
            hidden: 0.0,
        };
        assert!((f.distance(Point2::new(10.0, 10.0)) + 2.0).abs() < 1e-9);
        assert!((f.distance(Point2::new(10.0, 18.0)) - 3.0).abs() < 1e-9);
        assert!((f.distance(Point2::new(15.0, 19.0)) - 5.0).abs() < 1e-9);
    }

    /// The rule of [`given_away`] as a yes or no, written out case by
    /// case (the clip's rule before it was made continuous).
    fn given_away_naive(t: &Footprint, neighbours: &[Footprint], q: Point2<f64>) -> bool {
        let dt = t.distance(q);
        neighbours.iter().any(|n| {
            let dn = n.distance(q);
            let both = dt < 0.0 && dn < 0.0;
            if both && n.hidden > t.hidden + HIDDEN_MARGIN {
                false
            } else if both && t.hidden > n.hidden + HIDDEN_MARGIN {
                true
            } else {
                dn < dt && dn < PAINT_MARGIN
            }
        })
    }

    fn footprint(v: [f64; 6], round: bool) -> Footprint {
        let [x, y, a, l, w, hidden] = v;
        Footprint {
            centre: Point2::new(x, y),
            axis: Vector2::new(a.cos(), a.sin()),
            half: Vector2::new(l, w),
            round,
            hidden,
        }
    }

    proptest::proptest! {
        /// The continuous rule paints where the naive one does, away from
        /// the boundary (where the two may round apart), for footprints of
        /// every size down to a pixel, round or not, overlapping or not.
        #[test]
        fn the_continuous_cut_gives_away_what_the_naive_rule_does(
            t in proptest::array::uniform6(0.0..1.0f64),
            ns in proptest::collection::vec((proptest::array::uniform6(0.0..1.0f64), proptest::bool::ANY), 0..4),
            q in proptest::array::uniform2(-10.0..50.0f64),
            round in proptest::bool::ANY,
        ) {
            let scale = |v: [f64; 6]| [40.0 * v[0], 40.0 * v[1], 6.3 * v[2], 0.5 + 20.0 * v[3], 0.5 + 5.0 * v[4], v[5]];
            let target = footprint(scale(t), round);
            let neighbours: Vec<Footprint> = ns.iter().map(|(n, r)| footprint(scale(*n), *r)).collect();
            let q = Point2::new(q[0], q[1]);
            let v = given_away(&target, &neighbours, q);
            proptest::prop_assert!(v.is_finite() || neighbours.is_empty());
            if v.abs() > 1e-6 {
                proptest::prop_assert_eq!(v > 0.0, given_away_naive(&target, &neighbours, q));
            }
        }
    }

    #[test]
    fn a_merged_pair_is_not_the_taught_shape() {
        let bar = |len: u32| {
            Mask::from_fn(80, 40, |x, y| {
                (10..10 + len).contains(&x) && (15..25).contains(&y)
            })
            .unwrap()
        };
        let taught = TaughtShape::of(&bar(30)).unwrap();
        assert!(taught.matches(&bar(31)));
        assert!(!taught.matches(&bar(60)), "two bars end to end");
        let cross = Mask::from_fn(80, 80, |x, y| {
            ((10..40).contains(&x) && (35..45).contains(&y))
                || ((20..30).contains(&x) && (25..55).contains(&y))
        })
        .unwrap();
        assert!(!taught.matches(&cross), "a bar across a bar");
        assert!(TaughtShape::of(&Mask::new(5, 5).unwrap()).is_none());
    }
}
