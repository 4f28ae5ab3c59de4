//! The task a learner runs against (paper §6, §7.3).
//!
//! The learners never see the world, only what a task reports: the state
//! coding of one *mode* (one learner's view: the translation learner sees the
//! centroid, the rotation learner the orientation code), the goal coding of
//! that mode, and whether the mode's goal is reached; they act by an action
//! index and a step size. The same learners thus run on the toy tasks of the
//! tests and, through `crate::servo`, on the arm, where a mode's coding comes
//! from the hand-camera image and an action becomes a tool motion.
//!
//! Actions come in pairs: action `2k` is the `+` and `2k + 1` the `−` motion
//! along the mode's `k`-th degree of freedom (so backstep punishment knows
//! which action undoes which).
//!
//! ```
//! use eyeinhand::learn::{LearnError, Task};
//!
//! /// A point on a line that must reach |x| ≤ 0.01.
//! struct Line { x: f64 }
//!
//! impl Task for Line {
//!     type Error = LearnError;
//!     fn observe(&mut self, _mode: usize) -> Result<Vec<f64>, LearnError> {
//!         Ok(vec![self.x.tanh()]) // a smooth, monotone coding
//!     }
//!     fn goal_coding(&mut self, _mode: usize) -> Result<Vec<f64>, LearnError> {
//!         Ok(vec![0.0])
//!     }
//!     fn execute(&mut self, _mode: usize, action: usize, step: f64) -> Result<(), LearnError> {
//!         self.x += if action == 0 { step } else { -step };
//!         Ok(())
//!     }
//!     fn goal_reached(&mut self, _mode: usize) -> Result<bool, LearnError> {
//!         Ok(self.x.abs() <= 0.01)
//!     }
//! }
//!
//! let mut line = Line { x: 0.5 };
//! line.execute(0, 1, 0.495)?;
//! assert!(line.goal_reached(0)?);
//! # Ok::<(), LearnError>(())
//! ```

use super::LearnError;

/// What a learner observes and moves: the state coding of a mode, its goal
/// coding, whether its goal is reached, and the execution of an action with
/// a step size.
///
/// `mode` numbers the task's views (translation, rotation, …); a learner's
/// modes each name the view they read and move, and the task decides what
/// each view is. Actions come in pairs: `2k` is the `+` and `2k + 1` the `−`
/// motion along the mode's `k`-th degree of freedom.
pub trait Task {
    /// Why observing or moving failed; learner errors convert into it, so a
    /// run returns one error type.
    type Error: From<LearnError>;

    /// The current state coding of `mode`.
    fn observe(&mut self, mode: usize) -> Result<Vec<f64>, Self::Error>;

    /// The coding of `mode` at its goal (recorded at the goal pose), for
    /// reward distance reduction and variable steps.
    fn goal_coding(&mut self, mode: usize) -> Result<Vec<f64>, Self::Error>;

    /// Executes `action` of `mode` with step size `step` (metres or radians).
    fn execute(&mut self, mode: usize, action: usize, step: f64) -> Result<(), Self::Error>;

    /// Executes the actions `(mode, action, step)` of several modes (each
    /// mode at most once, their degrees of freedom disjoint) as one step,
    /// for learners whose modes act together on one observation
    /// ([`Turns::Together`](super::Turns::Together)). By default one after
    /// the other; a task whose observations are expensive (an arm with a
    /// camera) makes them one motion.
    fn execute_together(&mut self, actions: &[(usize, usize, f64)]) -> Result<(), Self::Error> {
        for &(mode, action, step) in actions {
            self.execute(mode, action, step)?;
        }
        Ok(())
    }

    /// Whether `mode` is at its goal.
    fn goal_reached(&mut self, mode: usize) -> Result<bool, Self::Error>;
}
