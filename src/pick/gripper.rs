//! The gripper as the grasp test and the placing command it: close on what
//! is between the fingers, open to a width.

/// A two-finger gripper that closes force-limited (each finger stops when
/// it presses the part) and opens to a width.
pub trait Gripper {
    /// Why the gripper failed.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Closes the fingers on whatever is between them and holds them
    /// there; `false` when a finger closed fully without meeting anything
    /// (or could not close at all).
    fn close(&mut self) -> Result<bool, Self::Error>;

    /// Opens the fingers to `width` metres between them.
    fn open(&mut self, width: f64) -> Result<(), Self::Error>;
}
