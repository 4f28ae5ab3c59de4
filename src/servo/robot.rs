//! What a servo needs of a robot: an arm that moves its tool relative to
//! the tool frame ([`Arm`]) and the camera in the hand ([`HandCamera`]).

use super::*;

/// A robot arm that can move its tool relative to the current tool frame.
///
/// The real PUMA 260 and the simulated testbed both implement it; the
/// controllers need nothing else of the arm.
pub trait Arm {
    /// Why a motion failed (unreachable, joint limit, hardware fault, …).
    type Error: std::error::Error + Send + Sync + 'static;

    /// Moves the tool by `motion`, in the current tool frame, and waits until
    /// the arm has settled.
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), Self::Error>;

    /// The current joint positions (radians for revolute joints), where
    /// the arm reports them; no servo needs them. Default `None`.
    fn joint_positions(&self) -> Option<Vec<f64>> {
        None
    }
}

/// The camera in the hand.
pub trait HandCamera {
    /// Why a frame could not be grabbed.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Grabs one RGB frame.
    fn grab(&mut self) -> Result<image::RgbImage, Self::Error>;
}
