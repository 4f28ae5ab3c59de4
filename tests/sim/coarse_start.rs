//! The approach pose moved as coarse positioning leaves it (§2), shared by
//! the tests that start a servo off the goal in x, y, height and θ.

use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::sim::DEFAULT_APPROACH;

/// The approach pose in the grasp frame, moved by (dx, dy, dz, dθ) in the
/// tool frame.
pub fn approach(dx: f64, dy: f64, dz: f64, dtheta: f64) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH)
        * Isometry3::new(Vector3::new(dx, dy, dz), Vector3::new(0.0, 0.0, dtheta))
}
