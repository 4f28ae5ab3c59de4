//! The warm start's design and what it did ([`WarmStartConfig`],
//! [`WarmStartReport`]); the sweep itself is
//! [`ReinforceServo::warm_start`].

use super::*;
use crate::servo::invalid_config::require;

/// Most offsets of each of [`WarmStartConfig`]'s grids: 16, a grid of
/// 33 × 33 images and a line of 33.
pub const MAX_WARM_START_OFFSETS: usize = 16;

/// Most [`WarmStartConfig::sweeps`]: 1,000.
pub const MAX_WARM_START_SWEEPS: usize = 1_000;

/// The perturbation design of [`ReinforceServo::warm_start`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WarmStartConfig {
    /// Offsets of the x/y grid from the goal, metres, positive and
    /// increasing, at most [`MAX_WARM_START_OFFSETS`]; the grid is
    /// `{0} ∪ ±offsets` in each axis. Default 0.3, 1, 2.5, 5.5 mm (a
    /// 9 × 9 grid, 81 images).
    pub translations: Vec<f64>,
    /// Offsets of the θ line from the goal, radians, positive and
    /// increasing, at most [`MAX_WARM_START_OFFSETS`]. Default 0.4°, 1.5°,
    /// 4°, 8°, 14° (11 images).
    pub rotations: Vec<f64>,
    /// Experiences replayed after the grid, per recorded experience, at
    /// most [`MAX_WARM_START_SWEEPS`]. Default 20.
    pub sweeps: usize,
}

impl Default for WarmStartConfig {
    fn default() -> Self {
        Self {
            translations: vec![0.3e-3, 1e-3, 2.5e-3, 5.5e-3],
            rotations: [0.4f64, 1.5, 4.0, 8.0, 14.0]
                .iter()
                .map(|d| d.to_radians())
                .collect(),
            sweeps: 20,
        }
    }
}

impl WarmStartConfig {
    /// Checks every field against its stated range.
    pub fn validate(&self) -> Result<(), ServoError> {
        Self::grid(&self.translations, "translations")?;
        Self::grid(&self.rotations, "rotations")?;
        require(
            self.sweeps <= MAX_WARM_START_SWEEPS,
            "sweeps",
            self.sweeps as f64,
            "at most MAX_WARM_START_SWEEPS",
        )?;
        Ok(())
    }

    pub(super) fn grid(offsets: &[f64], name: &'static str) -> Result<Vec<f64>, ServoError> {
        require(
            offsets.len() <= MAX_WARM_START_OFFSETS,
            name,
            offsets.len() as f64,
            "at most MAX_WARM_START_OFFSETS offsets",
        )?;
        let mut last = 0.0;
        for &o in offsets {
            require(
                o.is_finite() && o > last,
                name,
                o,
                "finite, > 0 and increasing",
            )?;
            last = o;
        }
        let mut grid: Vec<f64> = offsets.iter().rev().map(|o| -o).collect();
        grid.push(0.0);
        grid.extend_from_slice(offsets);
        Ok(grid)
    }
}

/// What a warm start did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WarmStartReport {
    /// Images grabbed (one per grid point).
    pub images: usize,
    /// Experiences made from them (translation and rotation).
    pub experiences: usize,
    /// Grid points skipped because the part was lost or touched the border
    /// there.
    pub skipped: usize,
}
