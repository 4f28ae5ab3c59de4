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
//! shift three quarters of the rows agree on), which an opening moves only along itself; its y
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

mod edges;
mod finger;
pub mod recovery;
mod teaching;
#[cfg(test)]
mod tests;

use super::{Guard, GuardInput, Outcome, ServoError};
use crate::checked_serde::{CheckedLoad, checked_serde};
use edges::{EdgeField, energy};
use finger::FingerTemplate;
use image::RgbImage;
pub use recovery::{
    Recovering, RecoveringReport, Recovery, RecoveryConfig, RecoveryReport, Relation, Unrecovered,
};
use serde::{Deserialize, Serialize};
pub use teaching::MountTeaching;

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
    /// The span of the search for the fingers, full-resolution pixels, in
    /// 4..=256: each finger is looked for within ±`search`/2 pixels of its
    /// taught place (at quarter resolution, then refined by ±2 pixels at
    /// half resolution). Default 160, a reach of ±80 pixels: a finger moved
    /// from fully open to closed (about 110 pixels) is beyond it.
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

checked_serde! {
    /// The mount check of a servo: see the [module](self).
    #[derive(Debug, Clone, PartialEq)]
    pub struct MountCheck saved MountData {
        config: MountCheckConfig,
        /// The image size it was taught at, pixels.
        size: (u32, u32),
        fingers: [FingerTemplate; 2],
        /// The reading that counts as the taught mount: zero when taught, the
        /// reading of the new goal view after [`MountCheck::rebase`]; absent in
        /// files saved before that, which read the taught mount.
        #[serde(default)]
        reference: MountReference,
    }
}

/// The fingers' shift and turn that a [`MountCheck`] reads as its mount.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct MountReference {
    /// Full-resolution pixels.
    shift: [f64; 2],
    /// Radians.
    turn: f64,
}

impl CheckedLoad for MountCheck {
    type Extra = ();
    type Error = ServoError;

    fn check_loaded(&mut self, (): ()) -> Result<(), ServoError> {
        let d = &*self;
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
        Ok(())
    }
}

/// Smallest and largest image side the check takes, pixels.
const MIN_SIDE: u32 = 32;
const MAX_SIDE: u32 = 8192;

impl MountCheck {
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
