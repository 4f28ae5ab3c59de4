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

    /// Moves the tool by `motion` as [`move_tool`](Self::move_tool) does,
    /// for a test motion (§9) that a guard makes to confirm a convergence
    /// and that comes back after; a camera that clips its views by the
    /// target's place (the pick's, Fig. 16) tracks the target through them
    /// apart. Default: [`move_tool`](Self::move_tool).
    fn test_motion(&mut self, motion: &ToolMotion) -> Result<(), Self::Error> {
        self.move_tool(motion)
    }
}

/// The camera in the hand.
pub trait HandCamera {
    /// Why a frame could not be grabbed.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Grabs one RGB frame.
    fn grab(&mut self) -> Result<image::RgbImage, Self::Error>;
}
