//! A cap on the size of every motion, whatever the servo decided: a guard
//! a cell sets for its own safety (e.g. a slow first run on a new part),
//! beside each servo's own per-degree-of-freedom step limits.

use super::{Guard, GuardInput};
use crate::servo::invalid_config::positive;
use crate::servo::{Outcome, ServoError, ToolMotion};
use serde::{Deserialize, Serialize};

/// Shortens every motion so that its translation is at most
/// `translation` metres long and its rotation at most `rotation` radians,
/// keeping its direction (translation and rotation scaled by the same
/// factor, so a motion still heads where the servo sent it). Never ends a
/// run: the next image judges the shorter motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Caps", into = "Caps")]
pub struct StepCap {
    caps: Caps,
}

/// The two caps, as saved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Caps {
    translation: f64,
    rotation: f64,
}

impl StepCap {
    /// The cap of `translation` metres and `rotation` radians per motion.
    ///
    /// Errors: [`ServoError::InvalidConfig`] unless both are finite and
    /// above zero.
    pub fn new(translation: f64, rotation: f64) -> Result<Self, ServoError> {
        Self::try_from(Caps {
            translation,
            rotation,
        })
    }

    /// The longest translation of a motion, metres.
    pub fn translation(&self) -> f64 {
        self.caps.translation
    }

    /// The largest rotation of a motion, radians.
    pub fn rotation(&self) -> f64 {
        self.caps.rotation
    }
}

impl TryFrom<Caps> for StepCap {
    type Error = ServoError;

    fn try_from(caps: Caps) -> Result<Self, ServoError> {
        for (name, value) in [
            ("step cap translation", caps.translation),
            ("step cap rotation", caps.rotation),
        ] {
            positive(name, value)?;
        }
        Ok(Self { caps })
    }
}

impl From<StepCap> for Caps {
    fn from(cap: StepCap) -> Self {
        cap.caps
    }
}

impl Guard for StepCap {
    fn bound(
        &mut self,
        _input: &GuardInput<'_>,
        motion: ToolMotion,
    ) -> Result<ToolMotion, Outcome> {
        let (t, r) = (motion.translation.norm(), motion.rotation.norm());
        let scale = 1f64
            .min(self.caps.translation / t.max(f64::MIN_POSITIVE))
            .min(self.caps.rotation / r.max(f64::MIN_POSITIVE));
        Ok(ToolMotion {
            translation: motion.translation * scale,
            rotation: motion.rotation * scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::Mask;
    use nalgebra::{Isometry3, Vector3};

    fn bounded(cap: StepCap, motion: ToolMotion) -> ToolMotion {
        let image = image::RgbImage::new(4, 4);
        let silhouette = Mask::new(4, 4).unwrap();
        let input = GuardInput {
            index: 0,
            image: &image,
            silhouette: &silhouette,
            state: None,
            travelled: &Isometry3::identity(),
        };
        let mut cap = cap;
        cap.bound(&input, motion).unwrap()
    }

    #[test]
    fn a_long_motion_is_shortened_along_its_direction_and_a_short_one_kept() {
        let cap = StepCap::new(0.001, 0.01).unwrap();
        let long = ToolMotion {
            translation: Vector3::new(0.003, -0.004, 0.0),
            rotation: Vector3::new(0.0, 0.0, 0.001),
        };
        let m = bounded(cap, long);
        assert!((m.translation.norm() - 0.001).abs() < 1e-15);
        assert!((m.translation.x / m.translation.y + 0.75).abs() < 1e-12);
        assert!((m.rotation.z - 0.0002).abs() < 1e-15);
        let turn = ToolMotion {
            translation: Vector3::new(0.0005, 0.0, 0.0),
            rotation: Vector3::new(0.0, 0.0, 0.04),
        };
        let m = bounded(cap, turn);
        assert!((m.rotation.norm() - 0.01).abs() < 1e-15);
        assert!((m.translation.x - 0.000125).abs() < 1e-15);
        let short = ToolMotion {
            translation: Vector3::new(0.0002, 0.0, 0.0),
            rotation: Vector3::new(0.0, 0.001, 0.0),
        };
        assert_eq!(bounded(cap, short), short);
        assert_eq!(bounded(cap, ToolMotion::default()), ToolMotion::default());
    }

    #[test]
    fn caps_that_are_not_positive_and_finite_are_refused_also_when_loaded() {
        for (t, r) in [
            (0.0, 0.1),
            (0.001, -1.0),
            (f64::NAN, 0.1),
            (0.001, f64::INFINITY),
        ] {
            assert!(matches!(
                StepCap::new(t, r),
                Err(ServoError::InvalidConfig { .. })
            ));
        }
        assert!(serde_json::from_str::<StepCap>(r#"{"translation":0.0,"rotation":0.1}"#).is_err());
        let cap = StepCap::new(0.002, 0.05).unwrap();
        let saved = serde_json::to_string(&cap).unwrap();
        assert_eq!(serde_json::from_str::<StepCap>(&saved).unwrap(), cap);
    }
}
