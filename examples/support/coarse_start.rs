//! The seeded coarse starts of the supervised examples (each includes this
//! file with `#[path = "support/coarse_start.rs"]`): the coarse positioning
//! that precedes fine-positioning (§2) leaves the tool up to ±5 mm off in x
//! and y, ±15 mm in height and ±12° in θ.

use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::sim::DEFAULT_APPROACH;
use rand::{Rng, SeedableRng};

/// The approach pose in the grasp frame, moved by (dx, dy, dz, dθ) in the
/// tool frame.
pub fn approach(dx: f64, dy: f64, dz: f64, dtheta: f64) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH)
        * Isometry3::new(Vector3::new(dx, dy, dz), Vector3::new(0.0, 0.0, dtheta))
}

/// Start `trial` of the starts of `seed`: drawn from its own stream, so
/// that it does not depend on which thread runs it or what ran before.
pub fn coarse_start(seed: u64, trial: usize) -> Isometry3<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(trial as u64);
    approach(
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-15e-3..15e-3),
        rng.random_range(-12f64..12.0).to_radians(),
    )
}
