//! The Q-learner hierarchy (paper §6, §7.3, §7.4, Fig. 13).
//!
//! Each class of Fig. 13 is a type or trait here, named in its docs:
//!
//! | paper (Fig. 13)          | here                                              |
//! |--------------------------|---------------------------------------------------|
//! | `qlearner`               | [`QLearner`], with [`Boltzmann`] selection (eq. 13) |
//! | `qlearnerER`             | [`QLearnerEr`], [`ReplayMemory`], [`RewardShaping`] |
//! | `qlearnerERtable`        | [`QTable`] over a [`Discretiser`]                 |
//! | `qlearnerERtable2Modes`  | [`MultiModeLearner`] of [`Mode`]s (§6.1)          |
//! | `graspLearner`           | [`GraspLearner`]                                  |
//! | `graspLearnerCascade`    | [`GraspLearnerCascade`] (§6.2)                    |
//!
//! plus the variable learning steps of §7.3 ([`StepSize`]; projected on
//! each action's measured effect, [`ActionEffects`], where a mode's actions
//! move different degrees of freedom), planning from those effects
//! ([`Mode::plan`], Dyna-Q) and the [`Task`] the learners run
//! against. The module depends on nothing else in the
//! crate: a task is anything that can report a state coding, execute an
//! action with a step size and say whether the goal is reached.
//!
//! A translation learner (4 actions) and a rotation learner (2 actions)
//! bring a point in `(x, y, θ)` to its goal from a coding that is a smooth,
//! nonlinear function of the pose — the toy version of §6.1:
//!
//! ```
//! use eyeinhand::learn::*;
//! use rand::{Rng, SeedableRng};
//!
//! struct Pose { x: f64, y: f64, theta: f64 }
//!
//! impl Task for Pose {
//!     type Error = LearnError;
//!     fn observe(&mut self, mode: usize) -> Result<Vec<f64>, LearnError> {
//!         Ok(match mode {
//!             0 => vec![(self.x / 0.05).tanh(), (self.y / 0.05).tanh()],
//!             _ => vec![self.theta + 0.3 * self.theta.sin()],
//!         })
//!     }
//!     fn goal_coding(&mut self, mode: usize) -> Result<Vec<f64>, LearnError> {
//!         Ok(vec![0.0; if mode == 0 { 2 } else { 1 }])
//!     }
//!     fn execute(&mut self, mode: usize, action: usize, step: f64) -> Result<(), LearnError> {
//!         let s = if action.is_multiple_of(2) { step } else { -step };
//!         match (mode, action / 2) {
//!             (0, 0) => self.x += s,
//!             (0, _) => self.y += s,
//!             _ => {
//!                 // Turning about the tool axis turns the point's offset too.
//!                 let (sin, cos) = s.sin_cos();
//!                 (self.x, self.y) = (cos * self.x + sin * self.y, cos * self.y - sin * self.x);
//!                 self.theta -= s;
//!             }
//!         }
//!         Ok(())
//!     }
//!     fn goal_reached(&mut self, mode: usize) -> Result<bool, LearnError> {
//!         Ok(if mode == 0 { self.x.abs().max(self.y.abs()) <= 0.005 } else { self.theta.abs() <= 0.02 })
//!     }
//! }
//!
//! let translation = QTable::new(
//!     Discretiser::new(vec![Axis::new(-1.0, 1.0, 21)?, Axis::new(-1.0, 1.0, 21)?])?,
//!     4,
//!     QTableConfig::default(),
//! )?;
//! let rotation = QTable::new(Discretiser::new(vec![Axis::new(-1.5, 1.5, 61)?])?, 2, QTableConfig::default())?;
//! let mut learner = MultiModeLearner::new(vec![
//!     Mode::new(0, translation).with_step(StepSize::Variable(VariableStep { min: 0.002, max: 0.02, gain: 0.025 }))?,
//!     Mode::new(1, rotation).with_step(StepSize::Variable(VariableStep { min: 0.005, max: 0.2, gain: 0.5 }))?,
//! ])?;
//!
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let mut start = |rng: &mut rand_chacha::ChaCha8Rng| Pose {
//!     x: rng.random_range(-0.1..0.1),
//!     y: rng.random_range(-0.1..0.1),
//!     theta: rng.random_range(-1.0..1.0),
//! };
//! let schedule = TemperatureSchedule { initial: 0.5, decay: 0.99, minimum: 0.02 };
//! for episode in 0..300 {
//!     let options = RunOptions { selection: schedule.selection(episode)?, learn: true, ..RunOptions::default() };
//!     let mut pose = start(&mut rng);
//!     learner.run_episode(&mut pose, &options, &mut rng)?;
//! }
//! let successes = (0..100)
//!     .filter(|_| {
//!         let mut pose = start(&mut rng);
//!         learner.run_episode(&mut pose, &RunOptions::default(), &mut rng).unwrap().success
//!     })
//!     .count();
//! assert!(successes >= 95, "{successes}");
//! # Ok::<(), LearnError>(())
//! ```

mod effect;
mod error;
mod grasp;
mod modes;
mod planning;
mod policy;
mod qlearner;
mod replay;
mod step;
mod table;
mod task;

pub use effect::{ActionEffects, EFFECT_WEIGHT, MAX_EFFECT_SIZE, Projection};
pub use error::LearnError;
pub use grasp::{CascadeReport, GraspLearner, GraspLearnerCascade};
pub use modes::MAX_STEPS_PER_ACTIVATION;
pub use modes::{EpisodeReport, Mode, MultiModeLearner, RunOptions, Turns};
pub use policy::{Boltzmann, Selection, TemperatureSchedule, greedy};
pub use qlearner::{QLearner, Transition};
pub use replay::{QLearnerEr, ReplayMemory, RewardShaping, inverse_action};
pub use step::{MIN_ALIGNMENT, StepSize, VariableStep, coding_distance};
pub use table::{
    Axis, Discretiser, MAX_Q_MAGNITUDE, MAX_REPLAY_CAPACITY, MAX_REPLAYS_PER_STEP,
    MAX_TABLE_ENTRIES, QTable, QTableConfig,
};
pub use task::Task;
