//! One positioning subtask, and the cascade of subtasks (paper §6.2,
//! Fig. 10, §7.4, Fig. 13: `graspLearner`, `graspLearnerCascade`).
//!
//! A [`GraspLearner`] is one subtask with its own state coding, actions and
//! goal; it holds a [`MultiModeLearner`] (one mode for a simple subtask, two
//! for the `x/y` and `θ` learners of §6.1). A [`GraspLearnerCascade`] runs
//! its subtasks in order, each to its goal, as in the four steps of §6.2:
//! tilt the gripper perpendicular to the table, then `x/y`, then `θ`, then
//! the height. A subtask that fails stops the cascade, because the later
//! ones rely on what it should have achieved.
//!
//! ```
//! use eyeinhand::learn::{
//!     Axis, Discretiser, GraspLearner, GraspLearnerCascade, LearnError, Mode, MultiModeLearner,
//!     QTable, QTableConfig, RunOptions, Selection, StepSize, Task,
//! };
//! use rand::SeedableRng;
//!
//! /// Planar position (mode 0) and height (mode 1) of a point.
//! struct Cell { x: f64, z: f64 }
//! impl Task for Cell {
//!     type Error = LearnError;
//!     fn observe(&mut self, m: usize) -> Result<Vec<f64>, LearnError> {
//!         Ok(vec![if m == 0 { self.x.tanh() } else { (1.0 + self.z).ln() }])
//!     }
//!     fn goal_coding(&mut self, _: usize) -> Result<Vec<f64>, LearnError> { Ok(vec![0.0]) }
//!     fn execute(&mut self, m: usize, a: usize, step: f64) -> Result<(), LearnError> {
//!         let d = if a == 0 { step } else { -step };
//!         if m == 0 { self.x += d } else { self.z += d }
//!         Ok(())
//!     }
//!     fn goal_reached(&mut self, m: usize) -> Result<bool, LearnError> {
//!         Ok((if m == 0 { self.x } else { self.z }).abs() <= 0.05)
//!     }
//! }
//!
//! let stage = |name: &str, mode| -> Result<GraspLearner, LearnError> {
//!     let table = QTable::new(Discretiser::new(vec![Axis::new(-1.0, 1.0, 21)?])?, 2, QTableConfig::default())?;
//!     let modes = MultiModeLearner::new(vec![Mode::new(mode, table).with_step(StepSize::Fixed(0.05))?])?;
//!     Ok(GraspLearner::new(name, modes))
//! };
//! let mut cascade = GraspLearnerCascade::new(vec![stage("x", 0)?, stage("height", 1)?])?;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
//! let train = RunOptions { selection: Selection::explore(0.3)?, learn: true, ..RunOptions::default() };
//! for k in 0..40 {
//!     let s = 0.6 - 0.03 * k as f64;
//!     cascade.run(&mut Cell { x: s, z: -0.5 * s }, &train, &mut rng)?;
//! }
//! let report = cascade.run(&mut Cell { x: -0.5, z: 0.4 }, &RunOptions::default(), &mut rng)?;
//! assert!(report.success);
//! assert_eq!(report.stages.len(), 2);
//! # Ok::<(), LearnError>(())
//! ```

use super::{EpisodeReport, LearnError, MultiModeLearner, RunOptions, Task};
use crate::persist::{self, Persist, PersistError};
use rand::RngCore;
use serde::{Deserialize, Serialize};

/// One subtask with its own coding, actions and goal (paper:
/// `graspLearner`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspLearner {
    name: String,
    learner: MultiModeLearner,
}

impl GraspLearner {
    /// The subtask `name` (for reports, e.g. `"x/y"`) learned by `learner`.
    pub fn new(name: impl Into<String>, learner: MultiModeLearner) -> Self {
        Self {
            name: name.into(),
            learner,
        }
    }

    /// The subtask's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The multi-mode learner of the subtask.
    pub fn learner(&self) -> &MultiModeLearner {
        &self.learner
    }

    /// The multi-mode learner, to change.
    pub fn learner_mut(&mut self) -> &mut MultiModeLearner {
        &mut self.learner
    }

    /// Runs the subtask to its goal (one episode of its learner).
    pub fn run<T: Task>(
        &mut self,
        task: &mut T,
        options: &RunOptions,
        rng: &mut dyn RngCore,
    ) -> Result<EpisodeReport, T::Error> {
        self.learner.run_episode(task, options, rng)
    }
}

/// The outcome of one run of a cascade.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CascadeReport {
    /// Whether every subtask reached its goal.
    pub success: bool,
    /// The report of each subtask that ran, in order; a failed one is last.
    pub stages: Vec<EpisodeReport>,
    /// Actions executed over all subtasks.
    pub steps: usize,
}

/// The ordered cascade of subtasks of §6.2 (paper: `graspLearnerCascade`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CascadeData")]
pub struct GraspLearnerCascade {
    stages: Vec<GraspLearner>,
}

#[derive(Deserialize)]
struct CascadeData {
    stages: Vec<GraspLearner>,
}

impl TryFrom<CascadeData> for GraspLearnerCascade {
    type Error = LearnError;
    fn try_from(d: CascadeData) -> Result<Self, LearnError> {
        GraspLearnerCascade::new(d.stages)
    }
}

impl GraspLearnerCascade {
    /// The cascade of `stages` (at least one), run in the given order.
    pub fn new(stages: Vec<GraspLearner>) -> Result<Self, LearnError> {
        if stages.is_empty() {
            return Err(LearnError::Config {
                field: "stages",
                reason: "at least one subtask is needed",
            });
        }
        Ok(Self { stages })
    }

    /// The subtasks, in order.
    pub fn stages(&self) -> &[GraspLearner] {
        &self.stages
    }

    /// The subtasks, to change.
    pub fn stages_mut(&mut self) -> &mut [GraspLearner] {
        &mut self.stages
    }

    /// Runs every subtask in order to its goal, stopping at the first that
    /// fails.
    pub fn run<T: Task>(
        &mut self,
        task: &mut T,
        options: &RunOptions,
        rng: &mut dyn RngCore,
    ) -> Result<CascadeReport, T::Error> {
        let mut report = CascadeReport {
            success: true,
            stages: Vec::with_capacity(self.stages.len()),
            steps: 0,
        };
        for stage in &mut self.stages {
            let r = stage.run(task, options, rng)?;
            report.steps += r.steps;
            let ok = r.success;
            report.stages.push(r);
            if !ok {
                report.success = false;
                break;
            }
        }
        Ok(report)
    }

    /// Runs every subtask's modes together
    /// ([`Turns::Together`](super::Turns::Together)): every
    /// mode of every subtask not at its goal acts on the same observation,
    /// until one shows them all at their goals or `options.max_rounds`
    /// joint steps have passed. For re-checks once the cascade has run in
    /// order: a later subtask that disturbed an earlier one, slightly,
    /// corrects with it rather than in turn.
    pub fn run_together<T: Task>(
        &mut self,
        task: &mut T,
        options: &RunOptions,
        rng: &mut dyn RngCore,
    ) -> Result<EpisodeReport, T::Error> {
        let modes = self
            .stages
            .iter_mut()
            .flat_map(|s| s.learner.modes_mut().iter_mut())
            .collect();
        super::modes::run_together(modes, task, options, rng)
    }
}

/// Saved with every subtask's learner; a cascade that breaks its
/// invariants is [`PersistError::Invalid`]. Version 0 is the bare JSON
/// written before the envelope.
impl Persist for GraspLearnerCascade {
    const KIND: &'static str = "grasp-learner-cascade";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}
