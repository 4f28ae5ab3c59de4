//! A grasp the fingers can descend to (stage 6 of the [pick](super)):
//! the hand image at the goal view shows where the other parts lie beside
//! the target, and the servo's learned image Jacobian says where the
//! fingers will be in that image — no camera model.
//!
//! A finger at the grasp covers a rectangle of the table beside the part
//! (its width along the tool x axis, its thickness outward from the open
//! jaw along the closing y axis). Mapped into the goal-view image by the
//! inverse of the Jacobian's planar block (metres of tool motion per pixel
//! of centroid offset, measured at the part's depth), the rectangle must
//! hold no pixel of another part: a silhouette pixel of the image that the
//! target selection did not keep. Where the nominal grasp is blocked, the
//! grasps the skill allows are tried nearest first: turned by the part's
//! symmetry (a cube's other pair of faces) and slid along the tool x axis
//! (along a slat). None free is [`super::PickOutcome::Blocked`], not a
//! grasp into a neighbour. A colour seen under both fingers is taken for a
//! part passing under the target (the target is whole in view, so it lies
//! on top), which the jaws straddle.
//!
//! One image says nothing of heights: a tall neighbour's top, seen in
//! perspective, can lean over a footprint that is clear at the table. The
//! hand camera looks from one side of the tool, so a symmetric part is
//! looked at again from its other sides — the tool turned by the part's
//! symmetry, where it shows its goal view again and the same Jacobian maps
//! the footprints ([`Clearance::free_grasp_seen`]) — and a grasp is
//! blocked only where every view shows another part under a finger. A
//! part on the table under a footprint lies there in every view; a
//! neighbour that only leans over it does not (on table 7 of
//! `examples/pick.rs` a 25 mm cube beside a nut blocked every grasp seen
//! from where the servo ended; from the nut's other sides one grasp was
//! clear, and lifted it).
//!
//! Limits, as measured on the seeded tables of `examples/pick.rs`: a part
//! without symmetry has one view; and the Jacobian's planar block is the
//! image's linear part at the goal, so footprints far from the goal
//! centroid are placed less well (a 44 mm slide along a 7-hole slat,
//! judged clear, came down on a neighbour).
//!
//! A skill's orientation code must repeat as the part does
//! ([`Clearance::fits`]), or its goal view is matched by views turned from
//! it.

use super::PickError;
use crate::angle::wrap_upper;
use crate::servo::{OrientationSource, ServoError, SupervisedServo};
use crate::vision::{
    DEFAULT_COLOUR_TOLERANCE, Mask, Preprocessor, PreprocessorConfig, Target, hue, hue_difference,
};
use image::RgbImage;
use nalgebra::{Rotation2, Vector2};
use serde::{Deserialize, Serialize};

/// Margin around each finger's footprint, metres: the positioning's
/// spread across (within 0.5 mm) and a neighbour's flank, which the image
/// shows foreshortened.
pub const CLEARANCE_MARGIN: f64 = 1e-3;

/// Spacing of the samples of a footprint and of the slides tried, metres.
const SAMPLE_STEP: f64 = 5e-4;

/// Samples on another part that block a footprint: a patch of about
/// 1 mm², not a stray pixel of the colour clipping at the target's seam.
const MIN_HITS: usize = 3;

/// Slides tried along the tool x axis, metres apart.
const SLIDE_STEP: f64 = 2e-3;

/// Largest [`Clearance::finger`] size, metres: 50 mm, a finger's footprint
/// many times the gripper's own.
pub const MAX_FINGER: f64 = 0.05;

/// Largest [`Clearance::slide`], metres: 50 mm either way.
pub const MAX_SLIDE: f64 = 0.05;

/// Largest [`Clearance::symmetry`]: 12, the eigenspace coding's default
/// largest symmetry order.
///
/// With [`MAX_FINGER`] and [`MAX_SLIDE`] it bounds the work of one
/// [`Clearance::free_grasp_seen`]: at most 12 × 51 grasps, each judged
/// from at most 2 × 105² samples of its footprints in each view.
pub const MAX_SYMMETRY: u32 = 12;

/// Largest gripper opening [`Clearance::free_grasp`] takes, metres: 0.2.
pub const MAX_OPEN_WIDTH: f64 = 0.2;

/// Where a skill's fingers go at the grasp, and which other grasps of the
/// part are as good (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clearance {
    /// Each finger's footprint on the table at the grasp, metres: its
    /// width along the tool x axis and its thickness along the closing
    /// (tool y) axis, outward from the open jaw; each in
    /// (0, [`MAX_FINGER`]].
    pub finger: [f64; 2],
    /// How far the grasp may slide along the tool x axis either way,
    /// metres (0 for a part grasped only at its centre), at most
    /// [`MAX_SLIDE`].
    pub slide: f64,
    /// The part's rotational symmetry order about the approach axis:
    /// grasps 360°/n apart are the same grasp. In [1, [`MAX_SYMMETRY`]].
    pub symmetry: u32,
}

#[derive(Deserialize)]
struct ClearanceData {
    finger: [f64; 2],
    slide: f64,
    symmetry: u32,
}

impl<'de> Deserialize<'de> for Clearance {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let d = ClearanceData::deserialize(deserializer)?;
        let c = Clearance {
            finger: d.finger,
            slide: d.slide,
            symmetry: d.symmetry,
        };
        c.validate().map_err(serde::de::Error::custom)?;
        Ok(c)
    }
}

/// The grasp chosen: a turn about the tool axis, then a slide along the
/// turned tool x axis, from the goal pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GraspChoice {
    /// Turn about the approach axis, radians.
    pub turn: f64,
    /// Slide along the (turned) tool x axis, metres.
    pub slide: f64,
}

impl Clearance {
    /// Checks every field against its stated range (what
    /// [`PartSkill::with_clearance`](super::PartSkill::with_clearance),
    /// deserialising and every grasp choice check).
    pub fn validate(&self) -> Result<(), PickError> {
        let invalid = |name, value, expected| {
            Err(PickError::Servo(ServoError::InvalidConfig {
                name,
                value,
                expected,
            }))
        };
        for v in self.finger {
            if !(v > 0.0 && v <= MAX_FINGER) {
                return invalid("clearance.finger", v, "in (0, MAX_FINGER]");
            }
        }
        if !(self.slide >= 0.0 && self.slide <= MAX_SLIDE) {
            return invalid("clearance.slide", self.slide, "in [0, MAX_SLIDE]");
        }
        if !(1..=MAX_SYMMETRY).contains(&self.symmetry) {
            return invalid(
                "clearance.symmetry",
                f64::from(self.symmetry),
                "in [1, MAX_SYMMETRY]",
            );
        }
        Ok(())
    }

    /// How many times per turn `servo`'s orientation code repeats: 2 for
    /// the moment axis, the symmetry order the eigenspace coding found;
    /// `None` for a coding blind to rotation.
    pub fn coded_symmetry(servo: &SupervisedServo) -> Option<u32> {
        match servo.encoder().source() {
            OrientationSource::Axis => Some(2),
            OrientationSource::Eigen { symmetry, .. } => Some(symmetry),
            OrientationSource::Uncoded => None,
        }
    }

    /// Whether `servo`'s orientation code repeats as often per turn as the
    /// part does ([`symmetry`](Self::symmetry)), or ignores rotation. A
    /// code that repeats less often holds views 2π/n apart that look
    /// alike yet decode to different angles, so that its goal view is
    /// matched, within the tolerance, by a view turned from the goal (on
    /// table 15 of `examples/pick.rs` a cube whose sweep showed no 4-fold
    /// symmetry — shading under the fixed light — was reported converged
    /// 3.7° off and not lifted); one that repeats more often converges to
    /// grasps that are not alike.
    pub fn fits(&self, servo: &SupervisedServo) -> bool {
        Self::coded_symmetry(servo).is_none_or(|n| n == self.symmetry)
    }

    /// The turns about the tool axis from the goal, radians in (−π, π],
    /// after which the part shows its goal view again: the multiples of
    /// 2π/[`symmetry`](Self::symmetry) but 0, ascending (none for a
    /// symmetry out of its range).
    pub fn alike_turns(&self) -> Vec<f64> {
        if !(1..=MAX_SYMMETRY).contains(&self.symmetry) {
            return Vec::new();
        }
        let n = self.symmetry;
        let mut turns: Vec<f64> = (1..n)
            .map(|k| {
                wrap_upper(
                    std::f64::consts::TAU * f64::from(k) / f64::from(n),
                    std::f64::consts::TAU,
                )
            })
            .collect();
        turns.sort_by(f64::total_cmp);
        turns
    }

    /// The first free grasp, nearest the nominal one first, for `servo`
    /// at its goal view in `image` with the jaws open to `open_width`
    /// metres, in (0, [`MAX_OPEN_WIDTH`]]; `None` when every one allowed
    /// is blocked. Errors: an invalid clearance or opening, the front
    /// end's, and a servo whose Jacobian cannot map tool motions into the
    /// image.
    pub fn free_grasp(
        &self,
        servo: &SupervisedServo,
        image: &RgbImage,
        open_width: f64,
    ) -> Result<Option<GraspChoice>, PickError> {
        self.free_grasp_seen(servo, &[(0.0, image)], open_width)
    }

    /// [`free_grasp`](Self::free_grasp) judged in several views of the
    /// part: each `(turn, image)` was grabbed with the tool turned by
    /// `turn` from the goal (one of the [`alike_turns`](Self::alike_turns),
    /// or 0), where the part shows its goal view again, so that the same
    /// Jacobian maps the footprints into it. A grasp is blocked only where
    /// every view shows another part under a finger: a part on the table
    /// under a footprint lies there in every view, a tall neighbour's top
    /// that leans over it in perspective only in some. Errors: as
    /// `free_grasp`, and no views.
    pub fn free_grasp_seen(
        &self,
        servo: &SupervisedServo,
        views: &[(f64, &RgbImage)],
        open_width: f64,
    ) -> Result<Option<GraspChoice>, PickError> {
        self.validate()?;
        if views.is_empty() {
            return Err(PickError::Servo(ServoError::InvalidConfig {
                name: "clearance views",
                value: 0.0,
                expected: "at least one view",
            }));
        }
        let mut seen = Vec::with_capacity(views.len());
        let views: Vec<_> = views.iter().map(|&(t, i)| (t, i, None)).collect();
        self.observe(servo, &views, &mut seen)?;
        self.choose(servo, &seen, open_width)
    }

    /// Adds each `(turn, image, clipped)` of `views` to `seen` as
    /// [`free_grasp_seen`](Self::free_grasp_seen) reads it (the target's
    /// silhouette — in `clipped`, the image with its neighbours clipped,
    /// where there is one — and every part's in `image`), so that a caller who looks around
    /// only when the first view blocks every grasp observes that view once.
    pub(crate) fn observe<'a>(
        &self,
        servo: &SupervisedServo,
        views: &[(f64, &'a RgbImage, Option<&RgbImage>)],
        seen: &mut Vec<SeenView<'a>>,
    ) -> Result<(), PickError> {
        self.validate()?;
        let encoder = servo.encoder();
        let all_parts = Preprocessor::new(PreprocessorConfig {
            target: Target::default(),
            largest_component: false,
            ..*encoder.front_end().config()
        })
        .map_err(ServoError::from)?;
        for &(turn, image, clipped) in views {
            // The target as the servo saw it: through the hand clip where
            // the pick clipped its neighbours.
            let (target, _) = encoder.observe(clipped.unwrap_or(image))?;
            let all = all_parts.silhouette(image).map_err(ServoError::from)?;
            seen.push(SeenView {
                turn,
                image,
                all,
                target,
            });
        }
        Ok(())
    }

    /// The first free grasp, nearest the nominal one first, judged in the
    /// views `seen` (see [`free_grasp_seen`](Self::free_grasp_seen)).
    pub(crate) fn choose(
        &self,
        servo: &SupervisedServo,
        seen: &[SeenView<'_>],
        open_width: f64,
    ) -> Result<Option<GraspChoice>, PickError> {
        self.validate()?;
        if !(open_width > 0.0 && open_width <= MAX_OPEN_WIDTH) {
            return Err(PickError::Servo(ServoError::InvalidConfig {
                name: "open_width",
                value: open_width,
                expected: "in (0, MAX_OPEN_WIDTH]",
            }));
        }
        let encoder = servo.encoder();
        let to_pixels = super::clip::pixels_per_metre(servo)?;
        let grasp_pixel = encoder.goal().centroid.coords;
        let blocked_in = |view: &SeenView<'_>, choice: &GraspChoice| {
            let turn = Rotation2::new(choice.turn - view.turn);
            let [w, t] = self.finger.map(|v| v + 2.0 * CLEARANCE_MARGIN);
            let inner = open_width / 2.0 - CLEARANCE_MARGIN;
            let (nx, ny) = (
                (w / SAMPLE_STEP).ceil() as usize,
                (t / SAMPLE_STEP).ceil() as usize,
            );
            // The hues of the other parts' pixels under each finger.
            let hues: Vec<Vec<f64>> = [-1.0, 1.0]
                .iter()
                .map(|side| {
                    let mut out = Vec::new();
                    for i in 0..=nx {
                        for j in 0..=ny {
                            let x = choice.slide - w / 2.0 + w * i as f64 / nx as f64;
                            let y = side * (inner + t * j as f64 / ny as f64);
                            let p = grasp_pixel + to_pixels * (turn * Vector2::new(x, y));
                            if let Some(h) = other_part(view.image, &view.all, &view.target, p) {
                                out.push(h);
                            }
                        }
                    }
                    out
                })
                .collect();
            // A colour under both fingers is a part passing under the
            // target, whole in view and so on top: the jaws straddle it.
            let beneath = |h: f64, other: &[f64]| {
                other
                    .iter()
                    .any(|&g| hue_difference(h, g) <= DEFAULT_COLOUR_TOLERANCE)
            };
            let beside = |k: usize| {
                hues[k]
                    .iter()
                    .filter(|&&h| !beneath(h, &hues[1 - k]))
                    .count()
            };
            beside(0) + beside(1) >= MIN_HITS
        };
        let blocked = |choice: &GraspChoice| seen.iter().all(|v| blocked_in(v, choice));
        let n = self.symmetry;
        let slides = (self.slide / SLIDE_STEP).floor() as i64;
        let mut choices: Vec<GraspChoice> = (0..n)
            .flat_map(|k| {
                // Turns either way, the smaller first: k·2π/n in (−π, π].
                let turn = wrap_upper(
                    std::f64::consts::TAU * f64::from(k) / f64::from(n),
                    std::f64::consts::TAU,
                );
                (-slides..=slides).map(move |s| GraspChoice {
                    turn,
                    slide: s as f64 * SLIDE_STEP,
                })
            })
            .collect();
        // Nearest first: the least slide, then the least turn.
        choices.sort_by(|a, b| {
            a.slide
                .abs()
                .total_cmp(&b.slide.abs())
                .then(a.turn.abs().total_cmp(&b.turn.abs()))
        });
        Ok(choices.into_iter().find(|c| !blocked(c)))
    }
}

/// One view of the part as the clearance test reads it.
#[derive(Debug, Clone)]
pub(crate) struct SeenView<'a> {
    /// The tool's turn from the goal when it was grabbed.
    turn: f64,
    image: &'a RgbImage,
    /// Every part's silhouette.
    all: Mask,
    /// The target's silhouette.
    target: Mask,
}

/// The hue of pixel `p` of `image` where it is a silhouette pixel of
/// `all` that the target's silhouette does not hold (an infinite hue for a
/// grey one); `None` elsewhere and outside the image (unseen, so free).
fn other_part(image: &RgbImage, all: &Mask, target: &Mask, p: Vector2<f64>) -> Option<f64> {
    let (x, y) = (p.x.round(), p.y.round());
    if !(x >= 0.0 && y >= 0.0 && x < f64::from(all.width()) && y < f64::from(all.height())) {
        return None;
    }
    let (x, y) = (x as u32, y as u32);
    (all.get(x, y) && !target.get(x, y))
        .then(|| hue(image.get_pixel(x, y).0.map(f64::from)).unwrap_or(f64::INFINITY))
}
