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

mod config;
mod encoder;
mod orientation_source;
mod outline;

pub use config::EncoderConfig;
pub use encoder::StateEncoder;
pub use orientation_source::OrientationSource;
pub use outline::Outline;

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
