//! What one cascade run did ([`CascadeReport`]).

use super::*;

/// What one cascade run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CascadeReport {
    /// The run as one servo run: outcome, images, motions, last state,
    /// largest steps.
    pub servo: ServoReport,
    /// For each image, the stage that was active on it (the first stage of
    /// Fig. 10 not at its goal); `None` for an image that ended the run.
    pub trace: Vec<Option<Stage>>,
    /// The remaining tilt the last image read (about the tool's x and y
    /// axes, radians), where it could be read.
    pub last_tilt: Option<[f64; 2]>,
}

impl CascadeReport {
    /// Whether every stage ended at its goal ([`Outcome::Converged`]).
    pub fn converged(&self) -> bool {
        self.servo.converged()
    }

    /// Images on which `stage` was the active one.
    pub fn images_in(&self, stage: Stage) -> usize {
        self.trace.iter().filter(|s| **s == Some(stage)).count()
    }

    /// How often a stage became active again after a later one had acted
    /// (the re-checks of §6.1 that found work).
    pub fn reactivations(&self) -> usize {
        self.trace
            .iter()
            .flatten()
            .collect::<Vec<_>>()
            .windows(2)
            .filter(|w| w[1] < w[0])
            .count()
    }
}
