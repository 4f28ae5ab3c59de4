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

use crate::recognize::{Detection, Shape};
use crate::servo::{Arm, HandCamera, ServoError, SupervisedServo, ToolMotion};
use crate::vision::{Mask, Preprocessor, PreprocessorConfig, Target};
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
        }))
    }

    /// Overview offset → hand-image offset, the tool turned as now.
    fn overview_to_hand(&self) -> Matrix2<f64> {
        let turn = Rotation2::new(-self.turn);
        self.metres_to_pixels * turn.matrix() * self.overview_to_metres
    }

    /// `image` with the pixels nearer a neighbour than the target painted
    /// as the table, the target taken at `anchor`; `None` when the maps
    /// cannot be inverted.
    fn paint(&self, image: &RgbImage, anchor: Point2<f64>) -> Option<RgbImage> {
        let back = self.overview_to_hand().try_inverse()?;
        let mut out = image.clone();
        for (x, y, p) in out.enumerate_pixels_mut() {
            let h = Vector2::new(f64::from(x), f64::from(y)) - anchor.coords;
            let q = self.target.centre + back * h;
            let dt = self.target.distance(q);
            let mine = self.neighbours.iter().all(|n| {
                let dn = n.distance(q);
                let t = &self.target;
                // Inside both: the one on top (less hidden) keeps the
                // pixel; of two as whole, the one it lies deeper in.
                if dt <= 0.0 && dn <= 0.0 && n.hidden > t.hidden + HIDDEN_MARGIN {
                    true
                } else if dt <= 0.0 && dn <= 0.0 && t.hidden > n.hidden + HIDDEN_MARGIN {
                    false
                } else {
                    dn >= dt || dn > PAINT_MARGIN
                }
            });
            if !mine {
                // Grey of its own brightness: no colour, so no part.
                let v = ((u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2])) / 3) as u8;
                *p = Rgb([v, v, v]);
            }
        }
        Some(out)
    }

    /// The clipped view of `image` now, the target's place tracked: the
    /// overview's layout (every footprint) registered by translation in
    /// the image's silhouette of every part, around the predicted place.
    pub(crate) fn clip(&mut self, image: &RgbImage) -> RgbImage {
        if let Ok(all) = self.front_end.silhouette(image) {
            self.register(&all);
        }
        self.paint(image, self.anchor)
            .unwrap_or_else(|| image.clone())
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
