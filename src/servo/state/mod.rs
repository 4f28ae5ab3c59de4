//! The hybrid state of one hand-camera image (paper §4.2, §5, §7.2,
//! Fig. 9): what every controller of [`crate::servo`] sees.
//!
//! From the silhouette of the part in focus, [`StateEncoder`] codes
//! - the **planar position** by the centre of gravity (eq. 3), in pixels;
//! - the **height** by the area M₀₀ (§4.2, "Height Perception"): the
//!   nearer the camera, the larger the part. With [`Outline::Subpixel`]
//!   the area is measured with the outline placed at each edge's half
//!   contrast in linear light ([`crate::vision::subpixel_area()`]), so
//!   that a defocused camera or a changed light, which move a thresholded
//!   outline by a pixel, do not move the height the servo settles at;
//! - the **orientation**, by one of two codings chosen automatically at
//!   teaching time from the goal view:
//!   - the *moment axis* (eq. 10) for long parts: a silhouette whose
//!     anisotropy is at least [`EncoderConfig::axis_anisotropy`];
//!   - the *eigenspace coding* (§5) for every other shape: the arm turns the
//!     tool once about its axis in [`EncoderConfig::rotation_views`] steps,
//!     the centroid-centred crops of these views span an eigenspace
//!     (snapshot PCA, §5.1–5.2), and the pair search of §5.5 picks the PC
//!     pairs whose atan2 graphs code the turn uniquely (one single-period
//!     pair, two coprime pairs, or the first l PCs), detecting the part's
//!     symmetry order n on the way. The decoded angle is then unique
//!     modulo 2π/n, which is all a symmetric part has.
//!
//! The orientation in a [`State`] is relative to the goal view's, so it is
//! 0 at the goal: for the moment axis, the image-plane angle difference in
//! [−π/2, π/2); for the eigenspace coding, the tool rotation the view
//! decodes to (the training angles are the arm's own rotations), in
//! [−π/n, π/n).
//!
//! No camera model, no hand-eye transform, no object model: only images and
//! the arm's own motions.
//!
//! # Choices where the paper is vague
//! - **The crop** (Fig. 9) is sampled, not cut: a `crop_size`² grid centred
//!   on the sub-pixel centroid, read bilinearly from the silhouette, with a
//!   spacing that covers 1.25 times the goal silhouette's radius and scales
//!   with √(area / goal area). The sub-pixel centre removes the one-pixel
//!   jumps of a cut crop, and the scale makes the code blind to height,
//!   which the area codes already. With [`Outline::Subpixel`] the crop
//!   reads the silhouette's anti-aliased coverage and is centred on the
//!   coverage's centre of gravity. A thresholded crop moves in whole
//!   pixels, and a small part's flanks cross the threshold as light and
//!   focus change: the nut (about 2,400 px) taught so kept its accuracy in
//!   20 of 28 starts under the appearances of `tests/sim/appearance.rs`,
//!   and in 28 of 28 with the coverage.
//! - **The sweep** visits the angles in [−π, π) in increasing order, so the
//!   wrist turns at most half a turn either way from the goal.
//! - **Symmetry and duplicates**: a symmetric part's sweep repeats views, so
//!   the eigenspace is trained with duplicates allowed.
//!
//! # Example
//!
//! The state of a synthetic silhouette, without an arm: the goal is taught
//! from views made by hand (on an arm, [`StateEncoder::teach`] grabs them).
//!
//! ```
//! use eyeinhand::servo::{EncoderConfig, OrientationSource, StateEncoder};
//! use eyeinhand::vision::{Mask, Preprocessor};
//!
//! // A bar turned by `a` about (40, 30), moved by (dx, 0).
//! let bar = |a: f64, dx: f64| {
//!     Mask::from_fn(80, 60, |x, y| {
//!         let (u, v) = (x as f64 - 40.0 - dx, y as f64 - 30.0);
//!         let along = a.cos() * u + a.sin() * v;
//!         let across = -a.sin() * u + a.cos() * v;
//!         along.abs() < 20.0 && across.abs() < 4.0
//!     })
//!     .unwrap()
//! };
//! let encoder = StateEncoder::from_goal_views(
//!     Preprocessor::default(),
//!     &bar(0.0, 0.0),
//!     &[],
//!     &EncoderConfig::default(),
//! )?;
//! assert_eq!(encoder.source(), OrientationSource::Axis);
//! let state = encoder.encode_mask(&bar(0.1, 3.0))?;
//! assert!((state.centroid.x - 43.0).abs() < 0.1);
//! // The bar's pixels quantise the angle: 0.09 for a 0.1 turn.
//! assert!((state.orientation - 0.1).abs() < 0.02);
//! assert!(!state.touches_border);
//! # Ok::<(), eyeinhand::servo::ServoError>(())
//! ```

use super::{
    Arm, HandCamera, NoObserver, Observer, ServoError, TeachEvent, ToolMotion, arm_err, camera_err,
};
use crate::angle::wrap;
use crate::eigen::{Coding, CodingConfig, Eigenspace, EigenspaceConfig, OrientationCoding};
use crate::vision::{
    Coverage, MAX_MASK_PIXELS, Mask, Moments, Preprocessor, PreprocessorConfig, Target,
    WhiteBalance, subpixel_outline, subpixel_outline_and_coverage,
};
use image::RgbImage;
use nalgebra::{Point2, Vector3};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::f64::consts::{PI, TAU};

/// The hybrid state of one image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Centre of gravity of the silhouette (eq. 3), pixels.
    pub centroid: Point2<f64>,
    /// Area M₀₀ of the silhouette (holes filled where the encoder fills
    /// them), pixels: the height cue, measured as the encoder's
    /// [`Outline`] says.
    pub area: f64,
    /// Orientation relative to the goal view, radians: for the moment
    /// axis the image-plane angle difference in [−π/2, π/2), for the
    /// eigenspace coding the tool rotation the view decodes to, in
    /// [−π/n, π/n) for an n-fold symmetric part; 0 where the coding
    /// ignores rotation ([`OrientationSource::Uncoded`]).
    pub orientation: f64,
    /// Whether the part is cut by the image border (then its moments
    /// describe only the part of it in view): its silhouette reaches the
    /// front end's [`PreprocessorConfig::border_margin`], or, with
    /// [`Outline::Subpixel`], the outline its area is measured at reaches
    /// the image's edge.
    pub touches_border: bool,
}

impl State {
    /// The state relative to `goal` as the four controller inputs:
    /// centroid offset x and y (pixels), orientation (radians, already
    /// goal-relative) and the scale change √(area / goal area) − 1
    /// (dimensionless, nearly proportional to the height change).
    pub fn relative_to(&self, goal: &State) -> [f64; 4] {
        [
            self.centroid.x - goal.centroid.x,
            self.centroid.y - goal.centroid.y,
            self.orientation - goal.orientation,
            (self.area / goal.area).sqrt() - 1.0,
        ]
    }

    /// Checks that this state can be a goal view's: finite, with an area
    /// of at least one pixel ([`ServoError::Corrupt`] otherwise), and clear
    /// of the image border ([`ServoError::GoalAtBorder`]).
    pub(crate) fn check_goal(&self) -> Result<(), ServoError> {
        let finite = self.centroid.x.is_finite()
            && self.centroid.y.is_finite()
            && self.orientation.is_finite()
            && self.area.is_finite()
            && self.area >= 1.0;
        if !finite {
            return Err(ServoError::Corrupt("goal state not finite".into()));
        }
        if self.touches_border {
            return Err(ServoError::GoalAtBorder);
        }
        Ok(())
    }
}

/// How the orientation is coded, as chosen at teaching time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OrientationSource {
    /// The moment axis (eq. 10): long parts.
    Axis,
    /// The eigenspace coding (§5): its inputs and the part's symmetry
    /// order.
    Eigen {
        /// The inputs §5.5 chose.
        coding: Coding,
        /// The symmetry order found (the code is unique modulo 2π/n).
        symmetry: u32,
    },
    /// No orientation: the part looks the same at every angle.
    Uncoded,
}

impl std::fmt::Display for OrientationSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OrientationSource::Axis => f.write_str("moment axis"),
            OrientationSource::Eigen { coding, symmetry } => {
                match coding {
                    Coding::SinglePair(p) => write!(f, "PC{}-PC{}", p.first + 1, p.second + 1)?,
                    Coding::CoprimePairs(a, b) => write!(
                        f,
                        "PC{}-PC{} + PC{}-PC{}",
                        a.first + 1,
                        a.second + 1,
                        b.first + 1,
                        b.second + 1
                    )?,
                    Coding::FirstComponents(l) => write!(f, "first {l} PCs")?,
                }
                write!(f, ", {symmetry}-fold")
            }
            OrientationSource::Uncoded => f.write_str("none (round)"),
        }
    }
}

/// Where a [`StateEncoder`] takes the silhouette's outline to lie, for the
/// area that codes height and the crop that the eigenspace codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Outline {
    /// At the thresholded silhouette's pixels: the area is their count and
    /// the crop reads them. What an encoder taught from silhouettes alone
    /// ([`StateEncoder::from_goal_views`]) uses, and what encoders saved
    /// before the choice existed load with. Defocus and a changed light
    /// move this outline by a pixel, which reads as a millimetre or two of
    /// height.
    Thresholded,
    /// Placed to a fraction of a pixel, so that focus and light do not move
    /// it: the default. The area is measured with the outline at each
    /// edge's half contrast in linear light ([`crate::vision::subpixel_area()`]):
    /// blind to defocus and to the light's intensity and angle. The
    /// eigenspace crop reads the silhouette's coverage, the threshold's
    /// crossing anti-aliased ([`crate::vision::subpixel_coverage`]), so
    /// the orientation code moves continuously with the part rather than
    /// in jumps as edges cross pixel centres. It reads the image, so states
    /// come from [`StateEncoder::encode`], [`StateEncoder::observe`] or
    /// [`StateEncoder::encode_view`].
    #[default]
    Subpixel,
}

impl Outline {
    /// What an encoder saved before the choice existed was taught with.
    fn saved_before_the_choice() -> Self {
        Outline::Thresholded
    }
}

/// How a [`StateEncoder`] is taught.
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderConfig {
    /// Anisotropy (see [`Moments::anisotropy`]) of the goal silhouette from
    /// which on the moment axis codes the orientation; rounder parts get
    /// the eigenspace coding. Default 0.5 (an axis ratio of about 1.7).
    pub axis_anisotropy: f64,
    /// Views of the rotation sweep over one full turn, for the eigenspace
    /// coding, at least 8. Default 36 (10° apart).
    pub rotation_views: usize,
    /// Side of the sampled crop, samples, at least 8. Default 48.
    pub crop_size: u32,
    /// Principal components kept (at most `rotation_views − 1`). Default 8.
    pub components: usize,
    /// The pair search of §5.5. Default [`CodingConfig::default`] with a
    /// symmetry tolerance of 0.3: under a light fixed in the cell, a
    /// symmetric part's shading (and so its silhouette's darker flanks)
    /// turns with the camera, so its views repeat only roughly — a nut's
    /// shifted manifold misses by 0.2–0.3 of its radius at 320 × 240,
    /// where an asymmetric part misses by more than 1.
    pub coding: CodingConfig,
    /// Whether holes in the silhouette are filled before coding: what
    /// shows through a hole changes with the view direction, the outline
    /// does not. Default `true`.
    pub fill_holes: bool,
    /// Whether [`StateEncoder::teach`] remembers the goal view's table
    /// colour and white-balances later images back to it when the light's
    /// colour has changed ([`WhiteBalance`]): a coloured light tints the
    /// grey table until it passes the colourfulness threshold. Default
    /// `true`.
    pub white_balance: bool,
    /// Where [`StateEncoder::teach`] takes the outline to lie. Default
    /// [`Outline::Subpixel`]: it keeps the accuracy of every catalogue
    /// part under defocus, sensor noise, soiling and changed light
    /// (`tests/sim/appearance.rs`); [`Outline::Thresholded`] reads a
    /// defocus of 2 px as 1–2 mm of height.
    pub outline: Outline,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            axis_anisotropy: 0.5,
            rotation_views: 36,
            crop_size: 48,
            components: 8,
            coding: CodingConfig {
                symmetry_tolerance: 0.3,
                ..CodingConfig::default()
            },
            fill_holes: true,
            white_balance: true,
            outline: Outline::default(),
        }
    }
}

impl EncoderConfig {
    fn validate(&self) -> Result<(), ServoError> {
        let invalid = |name, value: f64, expected| {
            Err(ServoError::InvalidConfig {
                name,
                value,
                expected,
            })
        };
        if !(self.axis_anisotropy.is_finite() && (0.0..=1.0).contains(&self.axis_anisotropy)) {
            return invalid("axis_anisotropy", self.axis_anisotropy, "in [0, 1]");
        }
        if !(8..=720).contains(&self.rotation_views) {
            return invalid("rotation_views", self.rotation_views as f64, "in [8, 720]");
        }
        if !(8..=256).contains(&self.crop_size) {
            return invalid("crop_size", f64::from(self.crop_size), "in [8, 256]");
        }
        if self.components < 2 || self.components >= self.rotation_views {
            return invalid(
                "components",
                self.components as f64,
                ">= 2 and < rotation_views",
            );
        }
        Ok(())
    }
}

/// The sampling grid of the crop at the goal: side and spacing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct CropGrid {
    size: u32,
    /// Pixels between samples at the goal's area.
    spacing: f64,
}

impl CropGrid {
    /// The crop of `silhouette` centred on `centre`, bilinear, its spacing
    /// scaled by `scale`.
    fn sample(&self, silhouette: &Read<'_>, centre: Point2<f64>, scale: f64) -> Vec<f64> {
        let at = |x: i64, y: i64| silhouette.at(x, y);
        let n = self.size as usize;
        let half = (n as f64 - 1.0) / 2.0;
        let step = self.spacing * scale;
        let mut out = Vec::with_capacity(n * n);
        for v in 0..n {
            let y = centre.y + (v as f64 - half) * step;
            let (y0, fy) = (y.floor(), y - y.floor());
            for u in 0..n {
                let x = centre.x + (u as f64 - half) * step;
                let (x0, fx) = (x.floor(), x - x.floor());
                let (xi, yi) = (x0 as i64, y0 as i64);
                let top = at(xi, yi) * (1.0 - fx) + at(xi + 1, yi) * fx;
                let bottom = at(xi, yi + 1) * (1.0 - fx) + at(xi + 1, yi + 1) * fx;
                out.push(top * (1.0 - fy) + bottom * fy);
            }
        }
        out
    }
}

/// The eigenspace coding of a taught part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct EigenModel {
    space: Eigenspace,
    coding: OrientationCoding,
    grid: CropGrid,
    /// The decoded angle of the goal view.
    goal_angle: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum OrientationModel {
    Axis { goal_axis: f64 },
    Eigen(Box<EigenModel>),
    Uncoded,
}

/// Turns hand-camera images into [`State`]s; taught once at the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "EncoderData", into = "EncoderData")]
pub struct StateEncoder {
    front_end: Preprocessor,
    balance: Option<WhiteBalance>,
    fill_holes: bool,
    outline: Outline,
    model: OrientationModel,
    goal: State,
    teaching_images: usize,
    /// Width and height of the images taught from.
    image_size: (u32, u32),
}

#[derive(Serialize, Deserialize)]
struct EncoderData {
    front_end: PreprocessorConfig,
    balance: Option<WhiteBalance>,
    fill_holes: bool,
    #[serde(default = "Outline::saved_before_the_choice")]
    outline: Outline,
    model: OrientationModel,
    goal: State,
    teaching_images: usize,
    /// Width and height of the images taught from.
    image_size: (u32, u32),
}

impl From<StateEncoder> for EncoderData {
    fn from(e: StateEncoder) -> Self {
        EncoderData {
            front_end: *e.front_end.config(),
            balance: e.balance,
            fill_holes: e.fill_holes,
            outline: e.outline,
            model: e.model,
            goal: e.goal,
            teaching_images: e.teaching_images,
            image_size: e.image_size,
        }
    }
}

impl TryFrom<EncoderData> for StateEncoder {
    type Error = ServoError;

    fn try_from(d: EncoderData) -> Result<Self, ServoError> {
        let corrupt = |why: &str| Err(ServoError::Corrupt(why.to_owned()));
        let g = &d.goal;
        let finite_goal =
            g.centroid.x.is_finite() && g.centroid.y.is_finite() && g.area.is_finite();
        if !finite_goal || g.area < 1.0 || g.orientation != 0.0 || g.touches_border {
            return corrupt("goal state invalid");
        }
        let (w, h) = d.image_size;
        let model_ok = match &d.model {
            OrientationModel::Axis { goal_axis } => goal_axis.is_finite(),
            OrientationModel::Eigen(m) => {
                // Teaching spaces the samples 2.5 part radii over the crop,
                // well under a pixel per sample of the image's side; a
                // spacing beyond the side samples nothing but overflows
                // the sample coordinates.
                m.space.components() >= m.coding.components()
                    && m.space.dim() == (m.grid.size as usize).pow(2)
                    && (8..=256).contains(&m.grid.size)
                    && m.grid.spacing > 0.0
                    && m.grid.spacing <= f64::from(w.max(h))
                    && m.goal_angle.is_finite()
            }
            OrientationModel::Uncoded => true,
        };
        if !model_ok {
            return corrupt("orientation model inconsistent");
        }
        let inside = g.centroid.x < f64::from(w) && g.centroid.y < f64::from(h);
        let pixels = u64::from(w) * u64::from(h);
        if pixels == 0 || pixels > MAX_MASK_PIXELS || !inside || g.area > pixels as f64 {
            return corrupt("image size inconsistent with the goal state");
        }
        Ok(StateEncoder {
            front_end: Preprocessor::new(d.front_end)?,
            balance: d.balance,
            fill_holes: d.fill_holes,
            outline: d.outline,
            model: d.model,
            goal: d.goal,
            teaching_images: d.teaching_images,
            image_size: d.image_size,
        })
    }
}

/// Axis angle difference reduced to [−π/2, π/2): a moment axis has no
/// direction.
pub(crate) fn axis_difference(a: f64) -> f64 {
    wrap(a, PI)
}

/// The moment axis ½·atan2(b, a − c), defined for every silhouette that is
/// not exactly round (the round tolerance is for reporting, not coding).
fn raw_axis(moments: &Moments) -> Option<f64> {
    let (a, b, c) = moments.central_second()?;
    Some(0.5 * b.atan2(a - c))
}

/// One silhouette read as the encoder codes it.
struct Read<'m> {
    mask: Cow<'m, Mask>,
    moments: Moments,
    /// The planar position: the silhouette's centre of gravity.
    centroid: Point2<f64>,
    /// The height cue's area.
    area: f64,
    /// What the eigenspace crop reads, for the sub-pixel outline; the
    /// thresholded silhouette otherwise.
    coverage: Option<Coverage>,
    /// Where the eigenspace crop is centred: the centre of what it reads.
    crop_centre: Point2<f64>,
    /// Whether the part is cut by the image border ([`State::touches_border`]).
    at_border: bool,
}

/// `mask` (as coded: holes filled where the encoder fills them) of `image`
/// read with `outline`, with the coverage for an eigenspace crop where
/// `crop` asks for one; [`ServoError::ImageNeeded`] when it needs the
/// image and there is none, [`ServoError::OutOfView`] for an empty
/// silhouette.
fn read_view<'m>(
    outline: Outline,
    front_end: &PreprocessorConfig,
    image: Option<&RgbImage>,
    mask: Cow<'m, Mask>,
    crop: bool,
) -> Result<Read<'m>, ServoError> {
    let moments = Moments::of(&mask);
    let centroid = moments.centroid().ok_or(ServoError::OutOfView)?;
    let (coverage, area, crop_centre, outline_cut) = match (outline, image) {
        (Outline::Thresholded, _) => (None, moments.area(), centroid, false),
        (Outline::Subpixel, Some(image)) if !crop => {
            let (area, cut) = subpixel_outline(image, &mask, front_end.radius)?;
            (None, area, centroid, cut)
        }
        (Outline::Subpixel, Some(image)) => {
            let (area, cut, coverage) = subpixel_outline_and_coverage(
                image,
                &mask,
                front_end.radius,
                &front_end.threshold,
            )?;
            let centre = coverage.centroid().ok_or(ServoError::OutOfView)?;
            (Some(coverage), area, centre, cut)
        }
        (Outline::Subpixel, None) => return Err(ServoError::ImageNeeded),
    };
    let at_border = outline_cut || mask.touches_border(front_end.border_margin());
    // An outline with less than one pixel inside it is no part.
    if !(area >= 1.0 && area.is_finite()) {
        return Err(ServoError::OutOfView);
    }
    Ok(Read {
        mask,
        moments,
        centroid,
        area,
        coverage,
        crop_centre,
        at_border,
    })
}

impl Read<'_> {
    /// The value the crop reads at pixel (x, y): 0 outside the image.
    fn at(&self, x: i64, y: i64) -> f64 {
        if let Some(c) = &self.coverage {
            return f64::from(c.at(x, y));
        }
        let (w, h) = (i64::from(self.mask.width()), i64::from(self.mask.height()));
        if x < 0 || y < 0 || x >= w || y >= h {
            0.0
        } else {
            f64::from(self.mask.as_slice()[(y * w + x) as usize])
        }
    }
}

/// Largest distance of a foreground pixel centre from `c`.
fn radius_of(mask: &Mask, c: Point2<f64>) -> f64 {
    let w = mask.width() as usize;
    let mut r2: f64 = 0.0;
    for (i, &v) in mask.as_slice().iter().enumerate() {
        if v != 0 {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            r2 = r2.max((x - c.x).powi(2) + (y - c.y).powi(2));
        }
    }
    r2.sqrt()
}

/// A pure rotation about the tool axis.
fn turn(angle: f64) -> ToolMotion {
    ToolMotion {
        translation: Vector3::zeros(),
        rotation: Vector3::new(0.0, 0.0, angle),
    }
}

impl StateEncoder {
    /// Teaches the encoder at the current pose, which must be the goal:
    /// grabs the goal view and, for a part without a long axis, turns the
    /// tool once about its axis in [`EncoderConfig::rotation_views`] steps
    /// (ending back at the goal) to learn the eigenspace coding.
    ///
    /// Errors: [`ServoError::OutOfView`] without a part in the goal view,
    /// [`ServoError::GoalAtBorder`] when it touches the image border (in
    /// the goal view or, for the sweep, in any turned view), and the errors
    /// of the arm, the camera and the eigenspace.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: &EncoderConfig,
    ) -> Result<Self, ServoError> {
        Self::teach_observed(robot, front_end, config, &mut NoObserver)
    }

    /// [`teach`](Self::teach), telling `observer` of every image grabbed
    /// ([`Observer::teaching`]).
    pub fn teach_observed<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: &EncoderConfig,
        observer: &mut dyn Observer,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let goal_image = robot.grab().map_err(camera_err)?;
        // The table around the goal's part: grey stays the paper's eq. 1.
        let front_end = front_end.learn_table(&goal_image)?;
        let balance = config
            .white_balance
            .then(|| WhiteBalance::from_image(&goal_image))
            .flatten();
        let goal = front_end.silhouette(&goal_image)?;
        let axis = Self::wants_axis(&goal, config)?;
        let planned = if axis { 1 } else { 1 + config.rotation_views };
        observer.teaching(&TeachEvent { image: 1, planned });
        // The sub-pixel outline reads the images as `encode` will: balanced.
        let subpixel = config.outline == Outline::Subpixel;
        let balanced = |image: RgbImage| match balance.and_then(|b| b.apply(&image)) {
            Some(b) => b,
            None => image,
        };
        let goal_image = subpixel.then(|| balanced(goal_image));
        if axis {
            return Ok(
                Self::from_views(front_end, (&goal, goal_image.as_ref()), &[], config)?
                    .with_balance(balance),
            );
        }
        let views = config.rotation_views;
        // Angles in [−π, π), visited in increasing order.
        let angles: Vec<f64> = (0..views)
            .map(|i| -PI + TAU * i as f64 / views as f64)
            .collect();
        let mut sweep = Vec::with_capacity(views);
        let mut at = 0.0;
        for &a in &angles {
            robot.move_tool(&turn(a - at)).map_err(arm_err)?;
            at = a;
            let image = robot.grab().map_err(camera_err)?;
            let mask = front_end.silhouette(&image)?;
            sweep.push((mask, subpixel.then(|| balanced(image)), a));
            observer.teaching(&TeachEvent {
                image: 1 + sweep.len(),
                planned,
            });
        }
        robot.move_tool(&turn(-at)).map_err(arm_err)?;
        let sweep: Vec<_> = sweep
            .iter()
            .map(|(m, image, a)| ((m, image.as_ref()), *a))
            .collect();
        Ok(
            Self::from_views(front_end, (&goal, goal_image.as_ref()), &sweep, config)?
                .with_balance(balance),
        )
    }

    /// The silhouette as coded: holes filled where the encoder fills them.
    fn prepared<'m>(&self, mask: &'m Mask) -> Cow<'m, Mask> {
        if self.fill_holes {
            Cow::Owned(mask.fill_holes())
        } else {
            Cow::Borrowed(mask)
        }
    }

    /// Where the encoder takes the outline to lie.
    pub fn outline(&self) -> Outline {
        self.outline
    }

    /// The encoder balancing images to `balance` before the front end
    /// (`None`: images as they come); [`teach`](Self::teach) sets the goal
    /// view's when [`EncoderConfig::white_balance`] is on.
    pub fn with_balance(self, balance: Option<WhiteBalance>) -> Self {
        Self { balance, ..self }
    }

    /// The white balance applied before the front end, if any.
    pub fn balance(&self) -> Option<&WhiteBalance> {
        self.balance.as_ref()
    }

    fn wants_axis(goal: &Mask, config: &EncoderConfig) -> Result<bool, ServoError> {
        let m = Moments::of(goal);
        let anisotropy = m.anisotropy().ok_or(ServoError::OutOfView)?;
        Ok(anisotropy >= config.axis_anisotropy)
    }

    /// The encoder of a goal silhouette and, for the eigenspace coding, the
    /// silhouettes of a rotation sweep with the tool rotation of each
    /// (radians, strictly increasing, spanning less than a turn). With an
    /// empty sweep the part must be long enough for the moment axis.
    ///
    /// [`teach`](Self::teach) grabs these views on an arm; this is the same
    /// step for views obtained otherwise, with the thresholded outline
    /// whatever `config.outline` says ([`Outline::Subpixel`] reads the
    /// images, which `teach` keeps).
    pub fn from_goal_views(
        front_end: Preprocessor,
        goal_view: &Mask,
        sweep: &[(Mask, f64)],
        config: &EncoderConfig,
    ) -> Result<Self, ServoError> {
        let sweep: Vec<_> = sweep.iter().map(|(m, a)| ((m, None), *a)).collect();
        Self::from_views(
            front_end,
            (goal_view, None),
            &sweep,
            &EncoderConfig {
                outline: Outline::Thresholded,
                ..config.clone()
            },
        )
    }

    /// [`from_goal_views`](Self::from_goal_views) with each silhouette's
    /// image where `config` asks for the sub-pixel outline (then every view
    /// must come with its image).
    fn from_views<'v>(
        front_end: Preprocessor,
        goal_view: (&'v Mask, Option<&RgbImage>),
        sweep: &[((&'v Mask, Option<&RgbImage>), f64)],
        config: &EncoderConfig,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let outline = config.outline;
        let front_config = *front_end.config();
        fn prepared<'m>(mask: &'m Mask, config: &EncoderConfig) -> Cow<'m, Mask> {
            if config.fill_holes {
                Cow::Owned(mask.fill_holes())
            } else {
                Cow::Borrowed(mask)
            }
        }
        // Teaching reads the coverage of every view: whether the goal gets
        // an eigenspace crop is decided from this read.
        let read = |(mask, image): (&'v Mask, Option<&RgbImage>)| {
            read_view(outline, &front_config, image, prepared(mask, config), true)
        };
        let image_size = (goal_view.0.width(), goal_view.0.height());
        if let Some(((m, _), _)) = sweep
            .iter()
            .find(|((m, _), _)| (m.width(), m.height()) != image_size)
        {
            return Err(ServoError::ImageSize {
                expected: image_size,
                found: (m.width(), m.height()),
            });
        }
        let goal_read = read(goal_view)?;
        if goal_read.at_border {
            return Err(ServoError::GoalAtBorder);
        }
        let goal = State {
            centroid: goal_read.centroid,
            area: goal_read.area,
            orientation: 0.0,
            touches_border: false,
        };
        if Self::wants_axis(&goal_read.mask, config)? {
            let goal_axis = raw_axis(&goal_read.moments).ok_or(ServoError::OutOfView)?;
            return Ok(Self {
                front_end,
                balance: None,
                fill_holes: config.fill_holes,
                outline,
                model: OrientationModel::Axis { goal_axis },
                goal,
                teaching_images: 1,
                image_size,
            });
        }
        if sweep.len() < 8 {
            return Err(ServoError::InvalidConfig {
                name: "rotation sweep views",
                value: sweep.len() as f64,
                expected: ">= 8 for a part without a long axis",
            });
        }
        let grid = CropGrid {
            size: config.crop_size,
            spacing: 2.5 * radius_of(&goal_read.mask, goal.centroid).max(1.0)
                / f64::from(config.crop_size),
        };
        let mut crops = Vec::with_capacity(sweep.len());
        let mut angles = Vec::with_capacity(sweep.len());
        for (view, angle) in sweep {
            let r = read(*view)?;
            if r.at_border {
                return Err(ServoError::GoalAtBorder);
            }
            crops.push(grid.sample(&r, r.crop_centre, (r.area / goal.area).sqrt()));
            angles.push(*angle);
        }
        let space = Eigenspace::train(
            &crops,
            &EigenspaceConfig {
                components: config.components,
                allow_duplicates: true,
                ..EigenspaceConfig::default()
            },
        )?;
        let projections = crops
            .iter()
            .map(|c| space.project(c))
            .collect::<Result<Vec<_>, _>>()?;
        let coding = OrientationCoding::search(&projections, &angles, &config.coding)?;
        let goal_crop = grid.sample(&goal_read, goal_read.crop_centre, 1.0);
        let goal_angle = coding.decode(&space.project(&goal_crop)?)?.angle;
        Ok(Self {
            front_end,
            balance: None,
            fill_holes: config.fill_holes,
            outline,
            model: OrientationModel::Eigen(Box::new(EigenModel {
                space,
                coding,
                grid,
                goal_angle,
            })),
            goal,
            teaching_images: 1 + sweep.len(),
            image_size,
        })
    }

    /// The state of a hand-camera image; [`ServoError::OutOfView`] when no
    /// part is in it.
    pub fn encode(&self, image: &RgbImage) -> Result<State, ServoError> {
        let (_, state) = self.observe(image)?;
        state.ok_or(ServoError::OutOfView)
    }

    /// The silhouette of `image` and its state (`None` without a part).
    pub fn observe(&self, image: &RgbImage) -> Result<(Mask, Option<State>), ServoError> {
        let balanced = self.balance.and_then(|b| b.apply(image));
        let image = balanced.as_ref().unwrap_or(image);
        let mask = self.front_end.silhouette(image)?;
        let state = match self.encode_balanced(Some(image), &mask) {
            Ok(s) => Some(s),
            Err(ServoError::OutOfView) => None,
            Err(e) => return Err(e),
        };
        Ok((mask, state))
    }

    /// The state of a silhouette of `image` (for example one a target
    /// selection made); [`ServoError::OutOfView`] when it is empty.
    pub fn encode_view(&self, image: &RgbImage, mask: &Mask) -> Result<State, ServoError> {
        let balanced = self.balance.and_then(|b| b.apply(image));
        self.encode_balanced(Some(balanced.as_ref().unwrap_or(image)), mask)
    }

    /// The state of a silhouette alone; [`ServoError::OutOfView`] when it
    /// is empty. Only for an encoder whose height cue is the
    /// [`Outline::Thresholded`]; the sub-pixel outline reads the image
    /// ([`encode_view`](Self::encode_view)), and without it this is
    /// [`ServoError::ImageNeeded`].
    pub fn encode_mask(&self, mask: &Mask) -> Result<State, ServoError> {
        self.encode_balanced(None, mask)
    }

    fn encode_balanced(&self, image: Option<&RgbImage>, mask: &Mask) -> Result<State, ServoError> {
        let found = (mask.width(), mask.height());
        if found != self.image_size {
            return Err(ServoError::ImageSize {
                expected: self.image_size,
                found,
            });
        }
        let r = read_view(
            self.outline,
            self.front_end.config(),
            image,
            self.prepared(mask),
            matches!(self.model, OrientationModel::Eigen(_)),
        )?;
        let orientation = match &self.model {
            OrientationModel::Axis { goal_axis } => {
                axis_difference(raw_axis(&r.moments).ok_or(ServoError::OutOfView)? - goal_axis)
            }
            OrientationModel::Eigen(m) => {
                let crop = m
                    .grid
                    .sample(&r, r.crop_centre, (r.area / self.goal.area).sqrt());
                let estimate = m.coding.decode(&m.space.project(&crop)?)?;
                wrap(estimate.angle - m.goal_angle, estimate.modulo)
            }
            OrientationModel::Uncoded => 0.0,
        };
        Ok(State {
            centroid: r.centroid,
            area: r.area,
            orientation,
            touches_border: r.at_border,
        })
    }

    /// Width and height of the images the encoder was taught from; it
    /// encodes only images of this size.
    pub fn image_size(&self) -> (u32, u32) {
        self.image_size
    }

    /// The goal view's state.
    pub fn goal(&self) -> &State {
        &self.goal
    }

    /// How the orientation is coded.
    pub fn source(&self) -> OrientationSource {
        match &self.model {
            OrientationModel::Axis { .. } => OrientationSource::Axis,
            OrientationModel::Eigen(m) => OrientationSource::Eigen {
                coding: *m.coding.coding(),
                symmetry: m.coding.symmetry(),
            },
            OrientationModel::Uncoded => OrientationSource::Uncoded,
        }
    }

    /// The period of the orientation, radians: π for the moment axis,
    /// 2π/n for an n-fold symmetric part's eigenspace coding.
    pub fn orientation_period(&self) -> f64 {
        match &self.model {
            OrientationModel::Axis { .. } => PI,
            OrientationModel::Eigen(m) => m.coding.modulo(),
            OrientationModel::Uncoded => TAU,
        }
    }

    /// Images grabbed to teach it (the goal view and the sweep).
    pub fn teaching_images(&self) -> usize {
        self.teaching_images
    }

    /// The front end it codes silhouettes with.
    pub fn front_end(&self) -> &Preprocessor {
        &self.front_end
    }

    /// Selects the target silhouette by `target` from now on (§8, Fig. 16:
    /// the other parts in view clipped); typically the target's colour and
    /// the goal view's centroid as its expected place. Errors: a target
    /// the front end refuses.
    pub fn set_target(&mut self, target: Target) -> Result<(), ServoError> {
        self.front_end = self.front_end.with_target(target)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn blob(w: u32, h: u32, f: impl Fn(f64, f64) -> bool) -> Mask {
        Mask::from_fn(w, h, |x, y| f(x as f64, y as f64)).unwrap()
    }

    /// A notched square (no long axis, no symmetry) turned by `a` about
    /// (50, 40), shifted by `dx`.
    fn notched(a: f64, dx: f64) -> Mask {
        blob(100, 80, |x, y| {
            let (u, v) = (x - 50.0 - dx, y - 40.0);
            let p = a.cos() * u + a.sin() * v;
            let q = -a.sin() * u + a.cos() * v;
            p.abs() < 14.0 && q.abs() < 14.0 && !(p > 4.0 && q > 4.0)
        })
    }

    #[test]
    fn a_notched_square_gets_an_eigen_coding_that_reads_its_turn() {
        let config = EncoderConfig::default();
        let sweep: Vec<(Mask, f64)> = (0..36)
            .map(|i| {
                let a = -PI + TAU * i as f64 / 36.0;
                // Turning the tool by a turns the view by −a.
                (notched(-a, 0.0), a)
            })
            .collect();
        let enc = StateEncoder::from_goal_views(
            Preprocessor::default(),
            &notched(0.0, 0.0),
            &sweep,
            &config,
        )
        .unwrap();
        assert!(matches!(
            enc.source(),
            OrientationSource::Eigen { symmetry: 1, .. }
        ));
        for a in [-0.2, -0.05, 0.0, 0.07, 0.21] {
            let s = enc.encode_mask(&notched(-a, 2.0)).unwrap();
            assert!((s.orientation - a).abs() < 0.02, "{a}: {}", s.orientation);
        }
        let json = serde_json::to_string(&enc).unwrap();
        let back: StateEncoder = serde_json::from_str(&json).unwrap();
        assert_eq!(back, enc);
    }

    #[test]
    fn a_goal_view_at_the_border_is_refused() {
        let edge = blob(60, 40, |x, y| x < 30.0 && (y - 20.0).abs() < 3.0);
        let err = StateEncoder::from_goal_views(
            Preprocessor::default(),
            &edge,
            &[],
            &EncoderConfig::default(),
        )
        .unwrap_err();
        assert!(matches!(err, ServoError::GoalAtBorder), "{err}");
    }

    /// Regression: the border check looked at the outermost pixel ring,
    /// which the front end's cleanup always empties, so a part cut by the
    /// border was coded as if whole.
    #[test]
    fn a_part_cut_by_the_border_is_at_the_border_for_either_outline() {
        use image::{Rgb, RgbImage};
        // A red bar, 40 × 8 px, centred at (cx, 30) on a grey table.
        let bar = |cx: f64| {
            RgbImage::from_fn(80, 60, |x, y| {
                let on = (x as f64 + 0.5 - cx).abs() < 20.0 && (y as f64 - 29.5).abs() < 4.0;
                Rgb(if on { [200, 40, 40] } else { [120, 120, 120] })
            })
        };
        let front_end = Preprocessor::default();
        // Cut by the left edge by 8 px; whole, 2 px from it; centred.
        let (cut, whole, centred) = (bar(12.0), bar(22.0), bar(40.0));
        let cut_mask = front_end.silhouette(&cut).unwrap();
        assert!(!cut_mask.touches_border(0), "the cleanup empties the edge");
        for outline in [Outline::Thresholded, Outline::Subpixel] {
            let config = EncoderConfig {
                outline,
                ..EncoderConfig::default()
            };
            let teach = |image: &RgbImage| {
                let mask = front_end.silhouette(image).unwrap();
                StateEncoder::from_views(front_end.clone(), (&mask, Some(image)), &[], &config)
            };
            assert!(
                matches!(teach(&cut), Err(ServoError::GoalAtBorder)),
                "{outline:?}"
            );
            let encoder = teach(&centred).unwrap();
            assert!(encoder.encode(&cut).unwrap().touches_border, "{outline:?}");
            assert!(
                !encoder.encode(&whole).unwrap().touches_border,
                "{outline:?}"
            );
            assert!(
                !encoder.encode(&centred).unwrap().touches_border,
                "{outline:?}"
            );
        }
    }

    #[test]
    fn axis_difference_reduces_into_a_half_open_range() {
        assert!((axis_difference(PI - 0.1) + 0.1).abs() < 1e-12);
        assert_eq!(axis_difference(FRAC_PI_2), -FRAC_PI_2);
    }

    #[test]
    fn corrupt_saved_encoders_are_refused() {
        let enc = StateEncoder::from_goal_views(
            Preprocessor::default(),
            &blob(80, 60, |x, y| {
                (x - 40.0).abs() < 20.0 && (y - 30.0).abs() < 4.0
            }),
            &[],
            &EncoderConfig::default(),
        )
        .unwrap();
        let json = serde_json::to_string(&enc).unwrap();
        let bad = json.replace("\"touches_border\":false", "\"touches_border\":true");
        assert!(serde_json::from_str::<StateEncoder>(&bad).is_err());
        // Saved before the outline was a choice: the thresholded one.
        let old = json.replace(",\"outline\":\"Thresholded\"", "");
        assert_ne!(old, json);
        let loaded: StateEncoder = serde_json::from_str(&old).unwrap();
        assert_eq!(loaded.outline(), Outline::Thresholded);
    }

    #[test]
    fn the_sub_pixel_outline_reads_the_image_and_says_so_without_it() {
        use image::{Rgb, RgbImage};
        // A red bar on a grey table: 39 px long, and 7.5 px wide, its long
        // edges antialiased a quarter pixel into their outer rows.
        let image = RgbImage::from_fn(80, 60, |x, y| {
            let across = (4.25 - (y as f64 - 30.0).abs()).clamp(0.0, 1.0);
            let a = if (x as f64 - 40.0).abs() < 20.0 {
                across
            } else {
                0.0
            };
            let mix = |p: f64| (a * p + (1.0 - a) * 120.0) as u8;
            Rgb([mix(200.0), mix(40.0), mix(40.0)])
        });
        let front_end = Preprocessor::default();
        let mask = front_end.silhouette(&image).unwrap();
        let encoder = StateEncoder::from_views(
            front_end,
            (&mask, Some(&image)),
            &[],
            &EncoderConfig {
                outline: Outline::Subpixel,
                ..EncoderConfig::default()
            },
        )
        .unwrap();
        assert_eq!(encoder.outline(), Outline::Subpixel);
        // 39 × 7.5 px inside the outline, where the cleaned-up silhouette
        // counts fewer.
        let goal = encoder.goal().area;
        assert!((goal - 292.5).abs() < 3.0, "{goal}");
        assert!(mask.count() as f64 <= goal - 20.0);
        let state = encoder.encode(&image).unwrap();
        assert_eq!(state.area, goal);
        assert_eq!(encoder.encode_view(&image, &mask).unwrap(), state);
        assert!(matches!(
            encoder.encode_mask(&mask),
            Err(ServoError::ImageNeeded)
        ));
    }
}
