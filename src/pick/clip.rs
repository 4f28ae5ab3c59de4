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
use crate::vision::{Mask, Preprocessor, PreprocessorConfig, Target, subpixel_area};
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
    /// Breadth of the straight middle of a long part's silhouette at the
    /// goal, pixels ([`subpixel_breadth`]): the part's scale, which
    /// neither a clipped end nor a neighbour merged end to end changes.
    /// `None` for a compact part (elongation under [`LONG`]) and for a
    /// skill saved without it.
    #[serde(default)]
    pub breadth: Option<f64>,
}

/// Elongation from which a silhouette has a straight middle whose
/// [`breadth`] is its scale: 1.8 (the 3-hole slat's is about 3, the
/// cube's and the nut's about 1).
pub const LONG: f64 = 1.8;

/// How far the height the servo settled at may lie from the one its
/// silhouette's [`breadth`] says, by the servo's own Jacobian: 0.5 mm.
/// The servo goes by the area, and an area that a neighbour's stub adds to
/// or a clip takes from the silhouette moves the height it settles at (by
/// half the change in area, times the camera's distance) while the
/// scale-free shape barely changes; the breadth of the part's middle is
/// the part's scale. A stub of a part lying under the middle widens the
/// breadth, which refuses it too.
pub const HEIGHT_BY_BREADTH: f64 = 0.5e-3;

/// Breadth of the middle of `mask`'s silhouette (holes filled), pixels:
/// from the spread across the moment axis of the pixels within half a
/// breadth (along the axis) of the silhouette's median, where a band `w`
/// wide has variance `w²/12`, each pixel adding `1/12`. The median, not
/// the centroid, so that a stub at one end does not move the band off the
/// part's straight middle. `None` for fewer than 16 pixels in the band.
pub fn breadth(mask: &Mask) -> Option<f64> {
    let filled = mask.fill_holes();
    let w = filled.width() as usize;
    let pts: Vec<(f64, f64)> = filled
        .as_slice()
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0)
        .map(|(i, _)| ((i % w) as f64, (i / w) as f64))
        .collect();
    if pts.len() < 16 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for p in &pts {
        let (x, y) = (p.0 - mx, p.1 - my);
        a += x * x / n;
        b += 2.0 * x * y / n;
        c += y * y / n;
    }
    let axis = 0.5 * b.atan2(a - c);
    let (u, v) = ((axis.cos(), axis.sin()), (-axis.sin(), axis.cos()));
    let project = |p: &(f64, f64), d: (f64, f64)| (p.0 - mx) * d.0 + (p.1 - my) * d.1;
    // The breadth of a band of these offsets across the axis.
    let spread = |qs: &[f64]| {
        let k = qs.len() as f64;
        let mean = qs.iter().sum::<f64>() / k;
        let var = qs.iter().map(|q| (q - mean).powi(2)).sum::<f64>() / k;
        (12.0 * (var - 1.0 / 12.0)).max(0.0).sqrt()
    };
    let across: Vec<f64> = pts.iter().map(|p| project(p, v)).collect();
    let rough = spread(&across);
    let mut along: Vec<f64> = pts.iter().map(|p| project(p, u)).collect();
    along.sort_unstable_by(f64::total_cmp);
    let median = along[along.len() / 2];
    let band: Vec<f64> = pts
        .iter()
        .filter(|p| (project(p, u) - median).abs() <= rough / 2.0)
        .map(|p| project(p, v))
        .collect();
    (band.len() >= 16).then(|| spread(&band))
}

/// [`breadth`] with the outline moved to where the part's edge has half
/// its contrast: by the difference between the holes-filled silhouette's
/// area so read ([`subpixel_area()`]) and its pixel count, spread over its
/// perimeter (a slat's: two straight flanks and two round ends). A
/// thresholded flank moves by a pixel as the fixed light shades the part
/// differently at another place; the half-contrast outline does not.
pub fn subpixel_breadth(image: &RgbImage, mask: &Mask, radius: u32) -> Option<f64> {
    let b = breadth(mask)?;
    let filled = mask.fill_holes();
    let length = Shape::of_mask(&filled)?.length;
    let area = subpixel_area(image, &filled, radius).ok()?;
    let perimeter = 2.0 * (length - b).max(0.0) + std::f64::consts::PI * b;
    let b = b + 2.0 * (area - filled.count() as f64) / perimeter;
    (b.is_finite() && b > 0.0).then_some(b)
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
        let elongation = s.length / s.width.max(1.0);
        Some(Self {
            elongation,
            fill: s.fill,
            breadth: breadth(mask).filter(|_| elongation >= LONG),
        })
    }

    /// [`of`](Self::of), with the breadth read at the outline's half
    /// contrast ([`subpixel_breadth`]) of `image`, whose silhouette `mask`
    /// is (a front end's of mean filter `radius`).
    pub fn of_view(image: &RgbImage, mask: &Mask, radius: u32) -> Option<Self> {
        let shape = Self::of(mask)?;
        Some(Self {
            breadth: shape
                .breadth
                .and_then(|_| subpixel_breadth(image, mask, radius)),
            ..shape
        })
    }

    /// The scale of `mask`'s silhouette of `image` against the taught one
    /// by their breadths ([`subpixel_breadth`]), minus one: the servo's
    /// height cue's units (√(area / goal area) − 1). `None` where this
    /// shape has no breadth or `mask`'s cannot be measured.
    pub fn scale_change(&self, image: &RgbImage, mask: &Mask, radius: u32) -> Option<f64> {
        let taught = self.breadth?;
        Some(subpixel_breadth(image, mask, radius)? / taught - 1.0)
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

    /// A bar `breadth` wide, `length` long, turned by `angle` about
    /// (60, 60), with a hole in its middle, in a 120² mask.
    fn bar(length: f64, breadth: f64, angle: f64, extra: impl Fn(f64, f64) -> bool) -> Mask {
        let (c, s) = (angle.cos(), angle.sin());
        Mask::from_fn(120, 120, |x, y| {
            let (dx, dy) = (f64::from(x) - 60.0, f64::from(y) - 60.0);
            let (u, v) = (dx * c + dy * s, -dx * s + dy * c);
            let inside = u.abs() <= length / 2.0 && v.abs() <= breadth / 2.0;
            let hole = u.hypot(v) < breadth / 4.0;
            (inside && !hole) || extra(u, v)
        })
        .unwrap()
    }

    #[test]
    fn the_breadth_is_the_bars_and_moves_with_scale_and_stubs_not_with_its_ends() {
        for angle in [0.0, 0.3, 1.0, 2.2] {
            let whole = breadth(&bar(60.0, 16.0, angle, |_, _| false)).unwrap();
            assert!((whole - 16.5).abs() < 1.0, "{angle}: {whole}");
            // A clipped end, a neighbour merged end to end.
            for length in [50.0, 75.0] {
                let b = breadth(&bar(length, 16.0, angle, |_, _| false)).unwrap();
                assert!((b / whole - 1.0).abs() < 0.03, "{angle} {length}: {b}");
            }
            let nearer = breadth(&bar(67.5, 18.0, angle, |_, _| false)).unwrap();
            assert!((nearer / whole - 1.125).abs() < 0.04, "{angle}: {nearer}");
            // A stub of a part lying under it, across its middle.
            let crossed = bar(60.0, 16.0, angle, |u, v| u.abs() < 6.0 && v.abs() < 14.0);
            assert!(breadth(&crossed).unwrap() / whole > 1.1, "{angle}");
        }
        let empty = Mask::new(5, 5).unwrap();
        let full = Mask::from_fn(5, 5, |_, _| true).unwrap();
        let line = Mask::from_fn(40, 1, |_, _| true).unwrap();
        let column = Mask::from_fn(1, 40, |_, _| true).unwrap();
        assert!(breadth(&empty).is_none());
        assert!(breadth(&full).is_some_and(|b| b.is_finite()));
        for m in [&line, &column] {
            assert!(breadth(m).is_none_or(|b| b.is_finite() && b < 2.0));
        }
        let square = TaughtShape::of(&bar(20.0, 20.0, 0.0, |_, _| false)).unwrap();
        assert!(square.breadth.is_none());
        assert!(
            TaughtShape::of(&bar(60.0, 16.0, 0.3, |_, _| false))
                .is_some_and(|t| t.breadth.is_some())
        );
    }
}
