//! The simulated wrist: a force/torque sensor read from rapier
//! ([`super::scene::Scene::gripper_load`]) with seeded noise, and the
//! gripper's close and open, for the grasp test and placing of
//! [`crate::pick`].
//!
//! The sensor model ([`WristConfig`]): a real wrist sensor (an ATI Nano17
//! class sensor resolves some 3 mN and 0.015 N·mm) reads the true load plus
//! a constant offset drawn once per cell (the drift since its last tare,
//! which the grasp test tares away with the gripper empty) plus white
//! noise on each reading, all from the scenario's seed.

use super::cell::Cell;
use super::{SimError, Testbed};
use crate::pick::{ForceTorqueSensor, Gripper, Wrench};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How the simulated wrist sensor errs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristConfig {
    /// Standard deviation of each force component's noise, newtons.
    /// Default 0.003 (3 mN).
    pub force_noise: f64,
    /// Standard deviation of each torque component's noise, newton-metres.
    /// Default 1.5e-5 (0.015 N·mm).
    pub torque_noise: f64,
    /// Largest constant force offset per component, newtons (drawn
    /// uniformly once per cell). Default 0.02.
    pub force_offset: f64,
    /// Seed of the offset and the noise. Default 0 (the testbed uses its
    /// scenario's seed).
    pub seed: u64,
}

impl Default for WristConfig {
    fn default() -> Self {
        Self {
            force_noise: 0.003,
            torque_noise: 1.5e-5,
            force_offset: 0.02,
            seed: 0,
        }
    }
}

impl WristConfig {
    /// A typed error for a negative or non-finite noise or offset.
    pub fn validate(&self) -> Result<(), SimError> {
        let ok = [self.force_noise, self.torque_noise, self.force_offset]
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0);
        if ok {
            Ok(())
        } else {
            Err(SimError::InvalidInput {
                what: "wrist noise and offset must be finite and non-negative".into(),
            })
        }
    }
}

/// The simulated sensor's state: its offset and its noise generator.
#[derive(Debug, Clone)]
pub(crate) struct Wrist {
    config: WristConfig,
    offset: Vector3<f64>,
    rng: ChaCha8Rng,
}

impl Wrist {
    pub(crate) fn new(config: WristConfig) -> Result<Self, SimError> {
        config.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let a = config.force_offset;
        let mut u = || {
            if a > 0.0 {
                rng.random_range(-a..=a)
            } else {
                0.0
            }
        };
        let offset = Vector3::new(u(), u(), u());
        Ok(Self {
            config,
            offset,
            rng,
        })
    }

    /// One standard normal number (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u1: f64 = self.rng.random_range(f64::EPSILON..1.0);
        let u2: f64 = self.rng.random_range(0.0..1.0);
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// `truth` as the sensor reads it.
    fn read(&mut self, truth: &Wrench) -> Wrench {
        let (sf, st) = (self.config.force_noise, self.config.torque_noise);
        let force = truth.force
            + self.offset
            + Vector3::new(self.normal(), self.normal(), self.normal()) * sf;
        let torque = truth.torque + Vector3::new(self.normal(), self.normal(), self.normal()) * st;
        Wrench { force, torque }
    }
}

impl Testbed {
    /// The gripper's load without the sensor's errors, tool frame: what a
    /// perfect wrist sensor would read (for scoring; the grasp test reads
    /// [`ForceTorqueSensor::wrench`]).
    pub(crate) fn true_wrench(&self) -> Wrench {
        let (force, torque) = self.scene.gripper_load();
        let r = self.tool_pose().rotation.inverse();
        Wrench {
            force: r * force,
            torque: r * torque,
        }
    }

    /// Replaces the wrist sensor's error model (offset and noise drawn
    /// afresh from `config.seed`).
    pub fn set_wrist(&mut self, config: WristConfig) -> Result<(), SimError> {
        self.wrist = Wrist::new(config)?;
        Ok(())
    }
}

impl ForceTorqueSensor for Testbed {
    type Error = SimError;

    /// The load read from rapier (see [`super::scene::Scene::gripper_load`])
    /// with the [`WristConfig`] offset and noise.
    fn wrench(&mut self) -> Result<Wrench, SimError> {
        let truth = self.true_wrench();
        Ok(self.wrist.read(&truth))
    }
}

impl Gripper for Testbed {
    type Error = SimError;

    /// [`Testbed::close_gripper`]: `false` when a finger met nothing or
    /// the open fingers already collided.
    fn close(&mut self) -> Result<bool, SimError> {
        Ok(self.close_gripper().is_ok())
    }

    /// [`Testbed::open_gripper`].
    fn open(&mut self, width: f64) -> Result<(), SimError> {
        self.open_gripper(width);
        Ok(())
    }
}

impl ForceTorqueSensor for Cell {
    type Error = SimError;

    fn wrench(&mut self) -> Result<Wrench, SimError> {
        self.testbed_mut().wrench()
    }
}

impl Gripper for Cell {
    type Error = SimError;

    fn close(&mut self) -> Result<bool, SimError> {
        Gripper::close(self.testbed_mut())
    }

    fn open(&mut self, width: f64) -> Result<(), SimError> {
        Gripper::open(self.testbed_mut(), width)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_is_seeded_and_of_the_documented_size() {
        let config = WristConfig {
            seed: 9,
            ..WristConfig::default()
        };
        let truth = Wrench::default();
        let mut a = Wrist::new(config).unwrap();
        let mut b = Wrist::new(config).unwrap();
        let ra: Vec<_> = (0..2000).map(|_| a.read(&truth)).collect();
        let rb: Vec<_> = (0..2000).map(|_| b.read(&truth)).collect();
        assert_eq!(ra, rb);
        let mean = Wrench::mean(&ra);
        // The mean is the offset, within its bound.
        assert!(mean.force.amax() <= config.force_offset + 1e-3, "{mean:?}");
        let sd = (ra
            .iter()
            .map(|w| (w.force.x - mean.force.x).powi(2))
            .sum::<f64>()
            / ra.len() as f64)
            .sqrt();
        assert!((sd / config.force_noise - 1.0).abs() < 0.1, "{sd}");
    }

    #[test]
    fn a_negative_noise_is_refused() {
        let bad = WristConfig {
            force_noise: -1.0,
            ..WristConfig::default()
        };
        assert!(Wrist::new(bad).is_err());
    }
}
