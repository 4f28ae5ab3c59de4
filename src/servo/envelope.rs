//! The safety envelope of a servo run: a region around the run's start that
//! the tool never leaves, learning or frozen.
//!
//! A servo is taught over a range of poses around the goal (the teaching
//! sweep's perturbations, or the coarse starts a learner trains from), and
//! a run starts within that range of the goal. The goal is then at most
//! that range from the start, so a run that needs to travel further than
//! the taught range (plus a margin for the servo's own overshoot) is not
//! positioning any more: it is walking away — a frozen greedy policy that
//! repeats one action, a model extrapolating under a changed camera mount.
//! An [`Envelope`] measures each proposed motion against it and refuses
//! the motion that would leave it ([`Outcome::OutsideEnvelope`]) before
//! it is made.
//!
//! The region, in the tool frame of the run's start: the tool point stays
//! inside the box of half extents [`TaughtRange::translation`] +
//! [`EnvelopeConfig::margin`] per axis, and the tool's approach axis (its z)
//! stays within [`TaughtRange::tilt`] + [`EnvelopeConfig::tilt_margin`] of
//! its direction at the start. A turn about the approach axis is not
//! bounded: it moves nothing off the part's axis.
//!
//! ```
//! use eyeinhand::nalgebra::{Isometry3, Vector3};
//! use eyeinhand::servo::{Dof, Envelope, EnvelopeConfig, Outcome, TaughtRange};
//!
//! // Taught ±5 mm in x and y, ±15 mm in height, no tilt.
//! let taught = TaughtRange::new(Vector3::new(0.005, 0.005, 0.015), 0.0)?;
//! let envelope = Envelope::new(taught, EnvelopeConfig::default())?;
//! let start = Isometry3::identity();
//! // 4 mm along x is inside (5 mm + the 5 mm margin) ...
//! assert!(envelope.check(&start, &Dof::Tx.motion(0.004)).is_ok());
//! // ... 12 mm is not.
//! let travelled = Isometry3::translation(0.008, 0.0, 0.0);
//! assert_eq!(
//!     envelope.check(&travelled, &Dof::Tx.motion(0.004)),
//!     Err(Outcome::OutsideEnvelope)
//! );
//! # Ok::<(), eyeinhand::servo::ServoError>(())
//! ```

use super::{Guard, GuardInput, Outcome, ServoError, ToolMotion};
use crate::checked_serde::{CheckedLoad, checked_serde};
use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

/// The margins of an [`Envelope`] beyond the taught range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EnvelopeConfig {
    /// Extra travel allowed per translation axis beyond the taught range,
    /// metres, finite and ≥ 0. Default 0.005 (5 mm: a servo's overshoot
    /// of about one of its largest steps).
    pub margin: f64,
    /// Extra tilt of the approach axis allowed beyond the taught tilt,
    /// radians, finite and in [0, π/2]. Default 5° (0.0873).
    pub tilt_margin: f64,
}

impl Default for EnvelopeConfig {
    fn default() -> Self {
        Self {
            margin: 0.005,
            tilt_margin: 5f64.to_radians(),
        }
    }
}

impl EnvelopeConfig {
    /// Checks the margins.
    pub fn validate(&self) -> Result<(), ServoError> {
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(ServoError::InvalidConfig {
                name: "envelope margin",
                value: self.margin,
                expected: "finite and >= 0",
            });
        }
        if !(self.tilt_margin.is_finite()
            && (0.0..=std::f64::consts::FRAC_PI_2).contains(&self.tilt_margin))
        {
            return Err(ServoError::InvalidConfig {
                name: "envelope tilt_margin",
                value: self.tilt_margin,
                expected: "finite and in [0, pi/2]",
            });
        }
        Ok(())
    }
}

checked_serde! {
    /// The range a servo was taught over, around the goal: the largest offset
    /// per translation axis of the tool frame and the largest tilt of the
    /// approach axis.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct TaughtRange saved RangeData {
        translation: Vector3<f64>,
        tilt: f64,
    }
}

impl CheckedLoad for TaughtRange {
    type Extra = ();
    type Error = ServoError;

    fn check_loaded(&mut self, (): ()) -> Result<(), ServoError> {
        Self::new(self.translation, self.tilt).map(drop)
    }
}

/// Largest extent of a taught range per translation axis, metres: 0.5 m,
/// beyond any fine-positioning range.
const MAX_EXTENT: f64 = 0.5;

impl TaughtRange {
    /// The range of `translation` metres per tool axis (each finite, in
    /// [0, 0.5]) and `tilt` radians (finite, in [0, π/2]).
    pub fn new(translation: Vector3<f64>, tilt: f64) -> Result<Self, ServoError> {
        for &t in translation.iter() {
            if !(t.is_finite() && (0.0..=MAX_EXTENT).contains(&t)) {
                return Err(ServoError::InvalidConfig {
                    name: "taught range translation",
                    value: t,
                    expected: "finite and in [0, 0.5] m",
                });
            }
        }
        if !(tilt.is_finite() && (0.0..=std::f64::consts::FRAC_PI_2).contains(&tilt)) {
            return Err(ServoError::InvalidConfig {
                name: "taught range tilt",
                value: tilt,
                expected: "finite and in [0, pi/2]",
            });
        }
        Ok(Self { translation, tilt })
    }

    /// The range spanned by the tool poses `offsets` (each in the goal's
    /// tool frame, as the teaching sweep moved them): the largest offset
    /// per axis and the largest tilt; an empty list spans nothing.
    pub fn spanned<'a>(
        offsets: impl IntoIterator<Item = &'a Isometry3<f64>>,
    ) -> Result<Self, ServoError> {
        let mut translation = Vector3::zeros();
        let mut tilt = 0.0f64;
        for o in offsets {
            translation = translation.sup(&o.translation.vector.abs());
            tilt = tilt.max(tilt_of(o));
        }
        Self::new(translation, tilt)
    }

    /// The largest offset per translation axis, metres.
    pub fn translation(&self) -> Vector3<f64> {
        self.translation
    }

    /// The largest tilt of the approach axis, radians.
    pub fn tilt(&self) -> f64 {
        self.tilt
    }
}

/// The angle between the approach axis (z) of `pose` and that of the
/// frame it is expressed in, radians.
fn tilt_of(pose: &Isometry3<f64>) -> f64 {
    let z = pose.rotation * Vector3::z();
    z.z.clamp(-1.0, 1.0).acos()
}

checked_serde! {
    /// The safety envelope around a run's start: see the [module](self).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Envelope saved EnvelopeData {
        taught: TaughtRange,
        config: EnvelopeConfig,
    }
}

impl CheckedLoad for Envelope {
    type Extra = ();
    type Error = ServoError;

    fn check_loaded(&mut self, (): ()) -> Result<(), ServoError> {
        self.config.validate()
    }
}

impl Envelope {
    /// The envelope of `taught` with the margins of `config`.
    pub fn new(taught: TaughtRange, config: EnvelopeConfig) -> Result<Self, ServoError> {
        config.validate()?;
        Ok(Self { taught, config })
    }

    /// The range it was taught over.
    pub fn taught(&self) -> &TaughtRange {
        &self.taught
    }

    /// Its margins.
    pub fn config(&self) -> &EnvelopeConfig {
        &self.config
    }

    /// Half extents of the allowed box per tool axis, metres.
    pub fn half_extents(&self) -> Vector3<f64> {
        self.taught.translation.add_scalar(self.config.margin)
    }

    /// The largest allowed tilt of the approach axis, radians.
    pub fn max_tilt(&self) -> f64 {
        self.taught.tilt + self.config.tilt_margin
    }

    /// Whether the tool at `travelled` (its pose in the start's tool frame)
    /// is inside the envelope.
    pub fn contains(&self, travelled: &Isometry3<f64>) -> bool {
        let t = travelled.translation.vector;
        let h = self.half_extents();
        t.iter().all(|v| v.is_finite())
            && (0..3).all(|i| t[i].abs() <= h[i])
            && tilt_of(travelled) <= self.max_tilt()
    }

    /// The motion `motion` from the tool at `travelled` (its pose in the
    /// start's tool frame), if the tool stays inside; else
    /// [`Outcome::OutsideEnvelope`]. A motion that is not finite is refused
    /// too. A motion that brings a tool already outside back towards the
    /// start is allowed: nothing else could bring it back in.
    pub fn check(
        &self,
        travelled: &Isometry3<f64>,
        motion: &ToolMotion,
    ) -> Result<ToolMotion, Outcome> {
        if !motion.is_finite() {
            return Err(Outcome::OutsideEnvelope);
        }
        let next = travelled * motion.to_isometry();
        if self.contains(&next) || self.closer(travelled, &next) {
            Ok(*motion)
        } else {
            Err(Outcome::OutsideEnvelope)
        }
    }

    /// Whether `next` is nearer the envelope than `now` on every bound it
    /// breaks (and breaks no new one).
    fn closer(&self, now: &Isometry3<f64>, next: &Isometry3<f64>) -> bool {
        let h = self.half_extents();
        let excess = |p: &Isometry3<f64>| {
            let t = p.translation.vector;
            [
                t.x.abs() - h.x,
                t.y.abs() - h.y,
                t.z.abs() - h.z,
                tilt_of(p) - self.max_tilt(),
            ]
        };
        let (a, b) = (excess(now), excess(next));
        a.iter().zip(&b).all(|(a, b)| *b <= 0.0 || b < a)
    }
}

impl Guard for Envelope {
    /// The motion, if it keeps the tool inside ([`Envelope::check`]).
    fn bound(&mut self, input: &GuardInput<'_>, motion: ToolMotion) -> Result<ToolMotion, Outcome> {
        self.check(input.travelled, &motion)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::Dof;
    use proptest::prelude::*;

    fn envelope() -> Envelope {
        let taught = TaughtRange::new(Vector3::new(0.005, 0.005, 0.015), 0.1).unwrap();
        Envelope::new(taught, EnvelopeConfig::default()).unwrap()
    }

    #[test]
    fn a_greedy_walk_is_refused_within_the_margin() {
        // The walk-away of a frozen greedy policy: +x at the 4 mm maximum
        // step, over and over.
        let e = envelope();
        let mut at = Isometry3::identity();
        let mut steps = 0;
        let step = Dof::Tx.motion(0.004);
        while let Ok(m) = e.check(&at, &step) {
            at *= m.to_isometry();
            steps += 1;
            assert!(steps < 100);
        }
        assert_eq!(steps, 2, "10 mm allowed, so two 4 mm steps");
        assert!(at.translation.x <= e.half_extents().x);
    }

    #[test]
    fn a_tilt_beyond_the_taught_one_is_refused() {
        let e = envelope();
        let tilt = Dof::Rx.motion(e.max_tilt() + 0.01);
        assert_eq!(
            e.check(&Isometry3::identity(), &tilt),
            Err(Outcome::OutsideEnvelope)
        );
        let yaw = Dof::Rz.motion(3.0);
        assert!(e.check(&Isometry3::identity(), &yaw).is_ok());
    }

    #[test]
    fn a_motion_back_in_is_allowed_and_nan_refused() {
        let e = envelope();
        let outside = Isometry3::translation(0.02, 0.0, 0.0);
        assert!(e.check(&outside, &Dof::Tx.motion(-0.004)).is_ok());
        assert!(e.check(&outside, &Dof::Tx.motion(0.001)).is_err());
        assert!(e.check(&outside, &Dof::Ty.motion(0.001)).is_err());
        let nan = Dof::Ty.motion(f64::NAN);
        assert_eq!(
            e.check(&Isometry3::identity(), &nan),
            Err(Outcome::OutsideEnvelope)
        );
    }

    #[test]
    fn bad_values_are_typed_errors_when_built_and_loaded() {
        assert!(TaughtRange::new(Vector3::new(f64::NAN, 0.0, 0.0), 0.0).is_err());
        assert!(TaughtRange::new(Vector3::new(-0.001, 0.0, 0.0), 0.0).is_err());
        assert!(TaughtRange::new(Vector3::zeros(), 2.0).is_err());
        let bad = EnvelopeConfig {
            margin: f64::INFINITY,
            ..EnvelopeConfig::default()
        };
        assert!(Envelope::new(*envelope().taught(), bad).is_err());
        let json = serde_json::to_string(&envelope()).unwrap();
        let back: Envelope = serde_json::from_str(&json).unwrap();
        assert_eq!(back, envelope());
        let broken = json.replace("0.015", "-1.0");
        assert!(serde_json::from_str::<Envelope>(&broken).is_err());
    }

    #[test]
    fn the_span_of_the_teaching_offsets() {
        let offsets = [
            Isometry3::new(Vector3::new(0.004, -0.005, 0.01), Vector3::zeros()),
            Isometry3::new(
                Vector3::new(-0.002, 0.001, -0.015),
                Vector3::new(0.1, 0.0, 0.0),
            ),
            Isometry3::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 0.3)),
        ];
        let r = TaughtRange::spanned(&offsets).unwrap();
        assert_eq!(r.translation(), Vector3::new(0.004, 0.005, 0.015));
        assert!((r.tilt() - 0.1).abs() < 1e-9);
    }

    proptest! {
        /// Whatever motions a policy proposes, the accepted ones keep the
        /// tool inside: checked against the naive reference, the pose's
        /// own offsets and tilt.
        #[test]
        fn accepted_motions_stay_inside(
            steps in proptest::collection::vec(
                (-0.01f64..0.01, -0.01f64..0.01, -0.01f64..0.01, -0.2f64..0.2, -0.2f64..0.2, -0.5f64..0.5),
                1..40,
            )
        ) {
            let e = envelope();
            let mut at = Isometry3::identity();
            for (x, y, z, rx, ry, rz) in steps {
                let m = ToolMotion {
                    translation: Vector3::new(x, y, z),
                    rotation: Vector3::new(rx, ry, rz),
                };
                if let Ok(m) = e.check(&at, &m) {
                    at *= m.to_isometry();
                }
                let t = at.translation.vector;
                let h = e.half_extents();
                prop_assert!(t.x.abs() <= h.x + 1e-12 && t.y.abs() <= h.y + 1e-12 && t.z.abs() <= h.z + 1e-12);
                let z_axis = at.rotation * Vector3::z();
                prop_assert!(z_axis.angle(&Vector3::z()) <= e.max_tilt() + 1e-9);
            }
        }
    }
}
