//! What a skill's servo misreads at the true goal as the tool turns in the
//! world, taught from goal views and taken back after a positioning.
//!
//! The cell's light is fixed in the world; the part and the gripper cast
//! shadows along it. At the goal the part lies where it lay at teaching
//! relative to the camera, but with the tool turned by ψ in the world the
//! shadows fall elsewhere on and around it, the silhouette's sub-pixel
//! outline (§4.2, M₀₀ for the height) moves by a fraction of a pixel, and
//! the servo converges off by what it misreads there: a 7-hole slat taught
//! at one yaw and run 45° turned converges 0.8 mm high (within 0.2 mm
//! without shadows; `docs/results/pick.md`). The state cannot show it.
//!
//! So the operator shows the skill its goal at a few turns (the part turned
//! on the table, the tool at its goal each time), and each view's
//! remaining motion by the servo's learned Jacobian
//! ([`SupervisedServo::remaining`]), zero at the goal view it was taught
//! at, is kept with the tool's yaw from the survey pose. A run converges
//! where the remaining motion vanishes: by that motion off the true goal
//! (to first order). After it, [`TurnBias::at`] interpolates the run's
//! yaw's misreading, and the pick moves the tool back by its translation
//! (the misread turn about the axis did not foretell a run's).
//!
//! # Example
//!
//! ```
//! use eyeinhand::pick::{TurnBias, TurnSample};
//! use std::f64::consts::PI;
//!
//! let samples = (0..8)
//!     .map(|k| {
//!         let yaw = f64::from(k) * PI / 4.0;
//!         TurnSample { yaw, remaining: [0.0, 0.0, 1e-4 * f64::from(k), 0.0] }
//!     })
//!     .collect();
//! let bias = TurnBias::new(samples)?;
//! // Half-way between the samples at 45° and 90°: half-way between their readings.
//! let z = bias.at(3.0 * PI / 8.0).expect("inside the taught turns")[2];
//! assert!((z - 1.5e-4).abs() < 1e-12);
//! # Ok::<(), eyeinhand::pick::PickError>(())
//! ```

use super::PickError;
use crate::servo::{ServoError, SupervisedServo};
use image::RgbImage;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Fewest goal views a [`TurnBias`] is taught from: 4.
pub const MIN_TURN_VIEWS: usize = 4;

/// Most goal views a [`TurnBias`] holds: 360.
pub const MAX_TURN_VIEWS: usize = 360;

/// Widest gap, radians, between two taught turns across which
/// [`TurnBias::at`] interpolates: 50°. The misreading changes by up to
/// 0.8 mm over 45° of turn; beyond a wider gap (turns the arm could not
/// reach at teaching) it is not known.
pub const MAX_TURN_GAP: f64 = 50.0 * std::f64::consts::PI / 180.0;

/// Largest misreading a taught view may show: 3 mm across or in height,
/// 3° about the tool axis. A view off by more is not at its goal.
pub const MAX_TURN_MISREADING: (f64, f64) = (3e-3, 3.0 * std::f64::consts::PI / 180.0);

/// One goal view's misreading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TurnSample {
    /// The tool's yaw from the survey pose at the view, radians (any
    /// finite value; reduced to [0, 2π)).
    pub yaw: f64,
    /// The motion the servo reads as still needed at the true goal: x, y,
    /// z (metres) and the turn about z (radians), in the tool frame.
    pub remaining: [f64; 4],
}

impl TurnSample {
    /// Whether the yaw and the misreading are finite and within
    /// [`MAX_TURN_MISREADING`].
    fn valid(&self) -> bool {
        let (across, turn) = MAX_TURN_MISREADING;
        self.yaw.is_finite()
            && self.remaining[..3]
                .iter()
                .all(|v| v.is_finite() && v.abs() <= across)
            && self.remaining[3].is_finite()
            && self.remaining[3].abs() <= turn
    }
}

/// The misreadings of a skill's servo at its goal over the turns it was
/// shown (see [`PartSkill::with_turns`](super::PartSkill::with_turns)), sorted by yaw in [0, 2π).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TurnBias {
    samples: Vec<TurnSample>,
}

impl<'de> Deserialize<'de> for TurnBias {
    /// Checks what [`TurnBias::new`] checks.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Data {
            samples: Vec<TurnSample>,
        }
        let d = Data::deserialize(deserializer)?;
        TurnBias::new(d.samples).map_err(serde::de::Error::custom)
    }
}

fn invalid(name: &'static str, value: f64, expected: &'static str) -> PickError {
    PickError::Servo(ServoError::InvalidConfig {
        name,
        value,
        expected,
    })
}

impl TurnBias {
    /// The table of `samples`. Errors ([`ServoError::InvalidConfig`]):
    /// fewer than [`MIN_TURN_VIEWS`] or more than [`MAX_TURN_VIEWS`], a
    /// yaw or misreading not finite or beyond [`MAX_TURN_MISREADING`], and
    /// two samples at one yaw.
    pub fn new(mut samples: Vec<TurnSample>) -> Result<Self, PickError> {
        let n = samples.len();
        if !(MIN_TURN_VIEWS..=MAX_TURN_VIEWS).contains(&n) {
            return Err(invalid(
                "turn views",
                n as f64,
                "in [MIN_TURN_VIEWS, MAX_TURN_VIEWS]",
            ));
        }
        if let Some(s) = samples.iter().find(|s| !s.valid()) {
            return Err(invalid(
                "turn misreading",
                s.remaining.iter().fold(s.yaw, |a, v| a + v),
                "finite, within MAX_TURN_MISREADING",
            ));
        }
        for s in &mut samples {
            s.yaw = s.yaw.rem_euclid(TAU);
            // rem_euclid of a value just below zero rounds up to 2π.
            if s.yaw >= TAU {
                s.yaw = 0.0;
            }
        }
        samples.sort_by(|a, b| a.yaw.total_cmp(&b.yaw));
        if let Some(w) = samples.windows(2).find(|w| w[1].yaw - w[0].yaw < 1e-9) {
            return Err(invalid("turn yaw", w[1].yaw, "one view a yaw"));
        }
        Ok(Self { samples })
    }

    /// Teaches the table from goal views, each with the tool's yaw from
    /// the survey pose (radians) and the tool at the part's true goal:
    /// each view's remaining motion by `servo`. A view without the part, or
    /// misread by more than [`MAX_TURN_MISREADING`] (the servo does not
    /// read its goal there), is left out: its turn stays a gap, where
    /// nothing is taken back. Errors: the front end's, and
    /// [`new`](Self::new)'s (fewer than [`MIN_TURN_VIEWS`] left).
    pub fn learn(servo: &SupervisedServo, views: &[(f64, &RgbImage)]) -> Result<Self, PickError> {
        let mut samples = Vec::with_capacity(views.len());
        for &(yaw, image) in views {
            let (_, Some(state)) = servo.encoder().observe(image)? else {
                continue;
            };
            let Ok(remaining) = servo.remaining(&state) else {
                continue;
            };
            let sample = TurnSample { yaw, remaining };
            if sample.valid() {
                samples.push(sample);
            }
        }
        Self::new(samples)
    }

    /// The taught views' misreadings, sorted by yaw in [0, 2π).
    pub fn samples(&self) -> &[TurnSample] {
        &self.samples
    }

    /// The misreading at `yaw` (radians from the survey pose), linear
    /// between the two taught turns around it (across 2π); `None` for a
    /// yaw that is not finite or lies in a gap wider than [`MAX_TURN_GAP`].
    pub fn at(&self, yaw: f64) -> Option<[f64; 4]> {
        if !yaw.is_finite() {
            return None;
        }
        let y = yaw.rem_euclid(TAU);
        let n = self.samples.len();
        // The first sample above y, and the one before it (across 2π).
        let above = self.samples.iter().position(|s| s.yaw > y).unwrap_or(n);
        let (lo, hi) = (&self.samples[(above + n - 1) % n], &self.samples[above % n]);
        let gap = (hi.yaw - lo.yaw).rem_euclid(TAU);
        let from = (y - lo.yaw).rem_euclid(TAU);
        if gap > MAX_TURN_GAP {
            return None;
        }
        let t = if gap > 0.0 { from / gap } else { 0.0 };
        let mut r = [0.0; 4];
        for (k, v) in r.iter_mut().enumerate() {
            *v = lo.remaining[k] + t * (hi.remaining[k] - lo.remaining[k]);
        }
        Some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn sample(yaw: f64, z: f64) -> TurnSample {
        TurnSample {
            yaw,
            remaining: [0.0, 0.0, z, 0.0],
        }
    }

    /// The naive reference: the two samples nearest on either side found
    /// by scanning every sample's signed angular distance.
    fn naive(samples: &[TurnSample], yaw: f64) -> Option<f64> {
        let y = yaw.rem_euclid(TAU);
        let before = samples.iter().min_by(|a, b| {
            (y - a.yaw)
                .rem_euclid(TAU)
                .total_cmp(&(y - b.yaw).rem_euclid(TAU))
        })?;
        let after = samples
            .iter()
            .filter(|s| (s.yaw - y).rem_euclid(TAU) > 0.0 || samples.len() == 1)
            .min_by(|a, b| {
                (a.yaw - y)
                    .rem_euclid(TAU)
                    .total_cmp(&(b.yaw - y).rem_euclid(TAU))
            })
            .unwrap_or(before);
        let from = (y - before.yaw).rem_euclid(TAU);
        let gap = (after.yaw - before.yaw).rem_euclid(TAU);
        if gap > MAX_TURN_GAP {
            return None;
        }
        let t = if gap > 0.0 { from / gap } else { 0.0 };
        Some(before.remaining[2] + t * (after.remaining[2] - before.remaining[2]))
    }

    #[test]
    fn a_taught_turn_reads_its_own_misreading_and_a_gap_reads_none() {
        let b = TurnBias::new(vec![
            sample(0.0, 1e-4),
            sample(0.5, 2e-4),
            sample(0.9, 3e-4),
            sample(-0.4, 4e-4),
        ])
        .unwrap();
        assert_eq!(b.at(0.5).unwrap()[2], 2e-4);
        assert_eq!(b.at(TAU - 0.4).unwrap()[2], 4e-4);
        // Across 2π: half-way between −0.4 and 0.
        assert!((b.at(-0.2).unwrap()[2] - 2.5e-4).abs() < 1e-12);
        // Between 0.9 and 2π − 0.4: a gap of 5 rad.
        assert_eq!(b.at(PI), None);
        assert_eq!(b.at(f64::NAN), None);
    }

    #[test]
    fn bad_tables_are_refused() {
        let ok = |k: usize| sample(k as f64, 0.0);
        assert!(TurnBias::new((0..3).map(ok).collect()).is_err());
        let mut twice: Vec<_> = (0..4).map(ok).collect();
        twice.push(sample(TAU, 0.0));
        assert!(TurnBias::new(twice).is_err());
        for bad in [f64::NAN, f64::INFINITY, 4e-3] {
            let mut s: Vec<_> = (0..4).map(ok).collect();
            s[1].remaining[0] = bad;
            assert!(TurnBias::new(s).is_err(), "{bad}");
        }
        let mut s: Vec<_> = (0..4).map(ok).collect();
        s[2].yaw = f64::NAN;
        assert!(TurnBias::new(s).is_err());
        let json = r#"{"samples":[{"yaw":0.0,"remaining":[0.0,0.0,0.0,0.0]}]}"#;
        assert!(serde_json::from_str::<TurnBias>(json).is_err());
    }

    proptest! {
        #[test]
        fn the_interpolation_agrees_with_the_naive_scan(
            yaws in proptest::collection::btree_set(0u32..3600, MIN_TURN_VIEWS..40),
            zs in proptest::collection::vec(-2e-3..2e-3f64, 40),
            at in -20.0..20.0f64,
        ) {
            let samples: Vec<TurnSample> = yaws
                .iter()
                .zip(&zs)
                .map(|(&y, &z)| sample(f64::from(y) * TAU / 3600.0, z))
                .collect();
            let b = TurnBias::new(samples.clone()).unwrap();
            let fast = b.at(at).map(|r| r[2]);
            let slow = naive(b.samples(), at);
            match (fast, slow) {
                (Some(f), Some(s)) => prop_assert!((f - s).abs() < 1e-12, "{f} {s}"),
                (f, s) => prop_assert_eq!(f.is_some(), s.is_some()),
            }
        }
    }
}
