//! # eyeinhand
//!
//! Calibration-free, learned visual fine-positioning of robot arms with an
//! eye-in-hand camera.
#![deny(missing_docs)]

pub mod eigen;
pub mod error;
pub mod fuzzy;
pub mod learn;
pub mod servo;
#[cfg(feature = "sim")]
pub mod sim;
pub mod vision;

pub use error::{Error, Result};
pub use image;
pub use nalgebra;

/// The types most programs need.
pub mod prelude {
    pub use crate::error::{Error, Result};
    pub use crate::servo::{Arm, Dof, HandCamera, ToolMotion};
    pub use crate::vision::Mask;
}
