//! The wrist force/torque sensor (§9: "the slip motion between the object
//! and the hand can be detected by evaluating the force/torque sensors"):
//! what it reads ([`Wrench`]) and the trait a sensor implements
//! ([`ForceTorqueSensor`]), the simulated cell's and a real arm's alike.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A force and a torque in the tool frame (tool z along the approach, down
/// when the tool points at the table): what a wrist sensor between flange
/// and gripper reads of the gripper's load.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// Force on the gripper, newtons, tool frame. A part hanging in the
    /// gripper pulls along +z (down) with its weight.
    pub force: Vector3<f64>,
    /// Torque on the gripper about the tool point, newton-metres, tool
    /// frame.
    pub torque: Vector3<f64>,
}

impl Wrench {
    /// This reading less `tare` (the reading with nothing held).
    pub fn minus(&self, tare: &Wrench) -> Wrench {
        Wrench {
            force: self.force - tare.force,
            torque: self.torque - tare.torque,
        }
    }

    /// The mean of `readings`; zero for none.
    pub fn mean(readings: &[Wrench]) -> Wrench {
        let n = readings.len().max(1) as f64;
        let (force, torque) = readings
            .iter()
            .fold((Vector3::zeros(), Vector3::zeros()), |(f, t), w| {
                (f + w.force, t + w.torque)
            });
        Wrench {
            force: force / n,
            torque: torque / n,
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.force
            .iter()
            .chain(self.torque.iter())
            .all(|v| v.is_finite())
    }
}

/// A wrist force/torque sensor.
///
/// ```
/// use eyeinhand::pick::{ForceTorqueSensor, Wrench};
/// # use std::convert::Infallible;
/// /// A sensor that always reads the same.
/// struct Fixed(Wrench);
/// impl ForceTorqueSensor for Fixed {
///     type Error = Infallible;
///     fn wrench(&mut self) -> Result<Wrench, Infallible> {
///         Ok(self.0)
///     }
/// }
/// let mut s = Fixed(Wrench::default());
/// assert_eq!(s.wrench().unwrap(), Wrench::default());
/// ```
pub trait ForceTorqueSensor {
    /// Why the sensor could not be read.
    type Error: std::error::Error + Send + Sync + 'static;

    /// One reading of the gripper's load, tool frame.
    fn wrench(&mut self) -> Result<Wrench, Self::Error>;
}
