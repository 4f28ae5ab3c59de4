//! Several tables over disjoint degrees of freedom, applied alternately
//! (paper §6.1, §7.4, Fig. 13: `qlearnerERtable2Modes`).
//!
//! A monolithic learner for `x`, `y` and `θ` would choose among `3³` actions
//! over the product of all codings. §6.1 splits it: a translation learner
//! with four actions (`±x`, `±y`) over the centroid coding and a rotation
//! learner with two (`±θ`) over the orientation coding. They run in turn,
//! each with long (variable, §7.3) steps until it reports its own goal; since
//! the rotation may disturb the translation goal, the turns repeat until all
//! learners report their goals together.
//!
//! "Together" is decided without extra observations: the episode succeeds
//! once the last `n` activations (for `n` modes) all ended at their goals and
//! only the first of them moved, so no later one disturbed an earlier goal.
//!
//! Where observations cost more than actions (every one is a camera image),
//! the modes may instead act together ([`Turns::Together`]): each mode not
//! at its goal takes its own action from the same observation, the task
//! executes them as one step, and one observation judges them all.
//!
//! ```
//! use eyeinhand::learn::{
//!     Axis, Discretiser, LearnError, Mode, MultiModeLearner, QTable, QTableConfig, RunOptions,
//!     Selection, StepSize, Task,
//! };
//! use rand::SeedableRng;
//!
//! /// Two independent points on lines, one per mode.
//! struct Two { x: [f64; 2] }
//! impl Task for Two {
//!     type Error = LearnError;
//!     fn observe(&mut self, m: usize) -> Result<Vec<f64>, LearnError> { Ok(vec![self.x[m].tanh()]) }
//!     fn goal_coding(&mut self, _: usize) -> Result<Vec<f64>, LearnError> { Ok(vec![0.0]) }
//!     fn execute(&mut self, m: usize, a: usize, step: f64) -> Result<(), LearnError> {
//!         self.x[m] += if a == 0 { step } else { -step };
//!         Ok(())
//!     }
//!     fn goal_reached(&mut self, m: usize) -> Result<bool, LearnError> { Ok(self.x[m].abs() <= 0.05) }
//! }
//!
//! let table = || -> Result<QTable, LearnError> {
//!     QTable::new(Discretiser::new(vec![Axis::new(-1.0, 1.0, 21)?])?, 2, QTableConfig::default())
//! };
//! let mut learner = MultiModeLearner::new(vec![
//!     Mode::new(0, table()?).with_step(StepSize::Fixed(0.05))?,
//!     Mode::new(1, table()?).with_step(StepSize::Fixed(0.05))?,
//! ])?;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
//! let train = RunOptions { selection: Selection::explore(0.3)?, learn: true, ..RunOptions::default() };
//! for episode in 0..40 {
//!     let start = [0.6 - 0.03 * episode as f64, -0.5 + 0.025 * episode as f64];
//!     learner.run_episode(&mut Two { x: start }, &train, &mut rng)?;
//! }
//! let report = learner.run_episode(&mut Two { x: [0.7, -0.4] }, &RunOptions::default(), &mut rng)?;
//! assert!(report.success);
//! # Ok::<(), LearnError>(())
//! ```

use super::step::coding_distance;
use super::{
    ActionEffects, LearnError, QLearner, QLearnerEr, QTable, Selection, StepSize, Task, Transition,
    inverse_action,
};
use crate::persist::{self, Persist, PersistError};
use rand::RngCore;
use serde::{Deserialize, Serialize};

/// The most steps one activation of a [`Mode`] may take: 2²⁰. Each step
/// moves the arm and grabs an image, so real budgets are in the hundreds;
/// the limit stops a saved learner with an absurd budget from running
/// practically forever.
pub const MAX_STEPS_PER_ACTIVATION: usize = 1 << 20;

/// One learner of a [`MultiModeLearner`]: a table, the task view (mode) it
/// reads and moves, its step size and its step budget per activation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModeData")]
pub struct Mode {
    task_mode: usize,
    table: QTable,
    step: StepSize,
    max_steps: usize,
    /// What each action did to the coding, once a step measured it.
    effects: Option<ActionEffects>,
}

#[derive(Deserialize)]
struct ModeData {
    task_mode: usize,
    table: QTable,
    step: StepSize,
    max_steps: usize,
    #[serde(default)]
    effects: Option<ActionEffects>,
}

impl TryFrom<ModeData> for Mode {
    type Error = LearnError;
    fn try_from(d: ModeData) -> Result<Self, LearnError> {
        let mut mode = Mode::new(d.task_mode, d.table)
            .with_step(d.step)?
            .with_max_steps(d.max_steps)?;
        if let Some(effects) = d.effects {
            if effects.actions() != mode.table.action_count()
                || effects.dims() != mode.table.state_dims()
            {
                return Err(LearnError::Config {
                    field: "effects",
                    reason: "must have the table's actions and dimensions",
                });
            }
            mode.effects = Some(effects);
        }
        Ok(mode)
    }
}

impl Mode {
    /// The learner `table` on the task's view `task_mode`, with the default
    /// step ([`StepSize::default`]) and 200 steps per activation.
    pub fn new(task_mode: usize, table: QTable) -> Self {
        Self {
            task_mode,
            table,
            step: StepSize::default(),
            max_steps: 200,
            effects: None,
        }
    }

    /// Sets the step size (validated).
    pub fn with_step(mut self, step: StepSize) -> Result<Self, LearnError> {
        step.validate()?;
        self.step = step;
        Ok(self)
    }

    /// Sets the steps one activation may take before it gives up, in
    /// `1..=`[`MAX_STEPS_PER_ACTIVATION`].
    pub fn with_max_steps(mut self, max_steps: usize) -> Result<Self, LearnError> {
        if !(1..=MAX_STEPS_PER_ACTIVATION).contains(&max_steps) {
            return Err(LearnError::Config {
                field: "max_steps",
                reason: "must lie in 1..=MAX_STEPS_PER_ACTIVATION",
            });
        }
        self.max_steps = max_steps;
        Ok(self)
    }

    /// The task view this learner reads and moves.
    pub fn task_mode(&self) -> usize {
        self.task_mode
    }

    /// The Q table.
    pub fn table(&self) -> &QTable {
        &self.table
    }

    /// The Q table, to change.
    pub fn table_mut(&mut self) -> &mut QTable {
        &mut self.table
    }

    /// The step size.
    pub fn step(&self) -> StepSize {
        self.step
    }

    /// The step budget of one activation.
    pub fn max_steps(&self) -> usize {
        self.max_steps
    }

    /// What each action did to the coding per unit of step, once measured
    /// (see [`ActionEffects`]; the direction of [`StepSize::Projected`]).
    pub fn effects(&self) -> Option<&ActionEffects> {
        self.effects.as_ref()
    }

    /// Records that `action` with `step` moved the coding from `before` to
    /// `after`, for a mode with [`StepSize::Projected`] steps (no other
    /// uses the effects) and a step long enough to measure
    /// ([`StepSize::measures`]). A run records its own steps while it
    /// learns; a warm start records the motions it made.
    pub fn record_effect(
        &mut self,
        action: usize,
        before: &[f64],
        after: &[f64],
        step: f64,
    ) -> Result<(), LearnError> {
        if !matches!(self.step, StepSize::Projected(_)) || !self.step.measures(step) {
            return Ok(());
        }
        let effects = match &mut self.effects {
            Some(e) => e,
            None => self.effects.insert(ActionEffects::new(
                self.table.action_count(),
                self.table.state_dims(),
            )?),
        };
        effects.record(action, before, after, step)
    }

    /// The step this mode takes with `action` from `state` towards `goal`:
    /// its [`StepSize`], projected on the action's measured effect where
    /// the step is [`StepSize::Projected`].
    pub fn step_for(&self, action: usize, state: &[f64], goal: &[f64]) -> Result<f64, LearnError> {
        let distance = coding_distance(state, goal)?;
        let along = match (&self.effects, self.step) {
            (Some(e), StepSize::Projected(_)) => e.step_to_goal(action, state, goal)?,
            _ => None,
        };
        self.step.size_along(distance, along)
    }

    /// What this mode would do at the task's current observation: `None`
    /// at its goal, else its coding, the chosen action and its step.
    fn propose<T: Task>(
        &self,
        task: &mut T,
        selection: Selection,
        rng: &mut dyn RngCore,
    ) -> Result<Option<Proposal>, T::Error> {
        let m = self.task_mode;
        if task.goal_reached(m)? {
            return Ok(None);
        }
        let goal = task.goal_coding(m)?;
        let state = task.observe(m)?;
        let distance = coding_distance(&state, &goal)?;
        let action = self.table.choose(&state, selection, rng)?;
        let step = self.step_for(action, &state, &goal)?;
        Ok(Some(Proposal {
            goal,
            state,
            distance,
            action,
            step,
        }))
    }

    /// Observes the outcome of the executed proposal `p` and, when
    /// `learn`, learns from it (`backstep`: it undid this mode's previous
    /// action); returns the new coding and whether the goal holds.
    fn judge<T: Task>(
        &mut self,
        task: &mut T,
        p: Proposal,
        backstep: bool,
        learn: bool,
        rng: &mut dyn RngCore,
    ) -> Result<(Vec<f64>, bool), T::Error> {
        let m = self.task_mode;
        let next = task.observe(m)?;
        let next_distance = coding_distance(&next, &p.goal)?;
        let done = task.goal_reached(m)?;
        if learn {
            self.record_effect(p.action, &p.state, &next, p.step)?;
            let reward = self.table.shaping().reward(
                p.distance,
                next_distance,
                self.table.discount(),
                done,
                backstep,
            );
            self.table.experience(Transition::new(
                p.state,
                p.action,
                reward,
                next.clone(),
                done,
            ))?;
            let replays = self.table.replays_per_step();
            self.table.replay(replays, rng)?;
        }
        Ok((next, done))
    }

    /// Runs this mode until its goal or its step budget; returns whether it
    /// ended at its goal and how many steps it took.
    pub fn run<T: Task>(
        &mut self,
        task: &mut T,
        selection: Selection,
        learn: bool,
        rng: &mut dyn RngCore,
    ) -> Result<(bool, usize), T::Error> {
        let mut previous = None;
        for steps in 1..=self.max_steps {
            let Some(p) = self.propose(task, selection, rng)? else {
                return Ok((true, steps - 1));
            };
            let action = p.action;
            task.execute(self.task_mode, action, p.step)?;
            let backstep = previous == Some(inverse_action(action));
            if self.judge(task, p, backstep, learn, rng)?.1 {
                return Ok((true, steps));
            }
            previous = Some(action);
        }
        Ok((false, self.max_steps))
    }
}

/// One mode's decision at one observation, kept until its outcome is seen.
struct Proposal {
    goal: Vec<f64>,
    state: Vec<f64>,
    distance: f64,
    action: usize,
    step: f64,
}

/// How an episode runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// How actions are picked. Default [`Selection::Greedy`].
    pub selection: Selection,
    /// Whether the tables learn from the episode. Default `false`.
    pub learn: bool,
    /// Rounds (each mode activated once) before the episode gives up, ≥ 1.
    /// Default 10. Under [`Turns::Together`] a round is one joint step.
    pub max_rounds: usize,
    /// Whether the modes take turns (§6.1) or act together on one
    /// observation. Default [`Turns::Alternating`].
    pub turns: Turns,
}

/// How the modes of a [`MultiModeLearner`] share the observations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Turns {
    /// Each mode runs until its goal or its step budget, then the next
    /// (§6.1): every action is judged on an observation of its own.
    #[default]
    Alternating,
    /// Every mode not at its goal chooses its action from the same
    /// observation, and the actions are executed as one
    /// ([`Task::execute_together`]); one observation then judges them all,
    /// each mode by its own coding. For modes whose degrees of freedom are
    /// disjoint, where observations cost more than actions: each table
    /// still learns only its own actions, and what another mode's action
    /// did to its coding in the same step is noise it learns over, as it
    /// learns over the coding's own. A mode that steps back (the inverse of
    /// its action in the previous joint step: it overshot its goal) takes
    /// at most the secant step that overshoot measured
    /// ([`StepSize::after_backstep`]), so that a coding steeper near the
    /// goal than its mean measured effect says is closed in on rather than
    /// jumped across without end.
    Together,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            selection: Selection::Greedy,
            learn: false,
            max_rounds: 10,
            turns: Turns::Alternating,
        }
    }
}

/// The outcome of one episode.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EpisodeReport {
    /// Whether all modes reported their goals together.
    pub success: bool,
    /// Steps executed (on the arm: motions made and images grabbed); under
    /// [`Turns::Together`] one step carries every acting mode's action.
    pub steps: usize,
    /// Mode activations made (under [`Turns::Together`]: mode actions).
    pub activations: usize,
}

/// A container of tables over disjoint degrees of freedom, applied in turn
/// (paper: `qlearnerERtable2Modes`, §6.1).
///
/// Each mode runs with its (long, variable) steps until it reports its own
/// goal, then the next; the turns repeat, because a later mode (rotation)
/// may disturb an earlier one's goal (translation). The episode succeeds once
/// the last `n` activations (for `n` modes) all ended at their goals and only
/// the first of them moved: then no later mode disturbed an earlier goal, and
/// all goals hold together without extra observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MultiModeData")]
pub struct MultiModeLearner {
    modes: Vec<Mode>,
}

#[derive(Deserialize)]
struct MultiModeData {
    modes: Vec<Mode>,
}

impl TryFrom<MultiModeData> for MultiModeLearner {
    type Error = LearnError;
    fn try_from(d: MultiModeData) -> Result<Self, LearnError> {
        MultiModeLearner::new(d.modes)
    }
}

impl MultiModeLearner {
    /// The learner of `modes` (at least one), activated in the given order.
    pub fn new(modes: Vec<Mode>) -> Result<Self, LearnError> {
        if modes.is_empty() {
            return Err(LearnError::Config {
                field: "modes",
                reason: "at least one mode is needed",
            });
        }
        Ok(Self { modes })
    }

    /// The modes, in activation order.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }

    /// The modes, to change.
    pub fn modes_mut(&mut self) -> &mut [Mode] {
        &mut self.modes
    }

    /// Runs the modes in turn ([`RunOptions::turns`]) until all report
    /// their goals together or `options.max_rounds` rounds have passed.
    pub fn run_episode<T: Task>(
        &mut self,
        task: &mut T,
        options: &RunOptions,
        rng: &mut dyn RngCore,
    ) -> Result<EpisodeReport, T::Error> {
        if options.max_rounds == 0 {
            return Err(LearnError::Config {
                field: "max_rounds",
                reason: "must be >= 1",
            }
            .into());
        }
        if options.turns == Turns::Together {
            return self.run_together(task, options, rng);
        }
        let n = self.modes.len();
        let mut report = EpisodeReport {
            success: false,
            steps: 0,
            activations: 0,
        };
        let mut streak = 0;
        for _ in 0..options.max_rounds {
            for mode in &mut self.modes {
                let (reached, steps) = mode.run(task, options.selection, options.learn, rng)?;
                report.steps += steps;
                report.activations += 1;
                streak = match (reached, steps) {
                    (false, _) => 0,
                    (true, 0) => streak + 1,
                    (true, _) => 1,
                };
                if streak >= n {
                    report.success = true;
                    return Ok(report);
                }
            }
        }
        Ok(report)
    }

    fn run_together<T: Task>(
        &mut self,
        task: &mut T,
        options: &RunOptions,
        rng: &mut dyn RngCore,
    ) -> Result<EpisodeReport, T::Error> {
        run_together(self.modes.iter_mut().collect(), task, options, rng)
    }
}

/// Saved with every mode's table, step size and budget; a learner that
/// breaks its invariants is [`PersistError::Invalid`]. Version 0 is the
/// bare JSON written before the envelope.
impl Persist for MultiModeLearner {
    const KIND: &'static str = "multi-mode-learner";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

/// [`Turns::Together`] over `modes` (of one learner, or of several whose
/// degrees of freedom are disjoint): joint steps until one observation
/// shows every mode at its goal, at most `options.max_rounds` of them.
pub(super) fn run_together<T: Task>(
    mut modes: Vec<&mut Mode>,
    task: &mut T,
    options: &RunOptions,
    rng: &mut dyn RngCore,
) -> Result<EpisodeReport, T::Error> {
    let mut report = EpisodeReport {
        success: false,
        steps: 0,
        activations: 0,
    };
    // Per mode: its action, step and distance from the goal before it, in
    // the previous joint step.
    let mut previous: Vec<Option<(usize, f64, f64)>> = vec![None; modes.len()];
    for _ in 0..options.max_rounds {
        let mut proposals = Vec::with_capacity(modes.len());
        for (k, mode) in modes.iter().enumerate() {
            if let Some(mut p) = mode.propose(task, options.selection, rng)? {
                if let Some((a, step, before)) = previous[k]
                    && p.action == inverse_action(a)
                {
                    p.step = mode.step.after_backstep(p.step, step, before, p.distance);
                }
                proposals.push((k, p));
            }
        }
        if proposals.is_empty() {
            report.success = true;
            return Ok(report);
        }
        let actions: Vec<_> = proposals
            .iter()
            .map(|(k, p)| (modes[*k].task_mode, p.action, p.step))
            .collect();
        task.execute_together(&actions)?;
        report.steps += 1;
        report.activations += actions.len();
        let mut acted = vec![None; modes.len()];
        for (k, p) in proposals {
            let (action, step, before) = (p.action, p.step, p.distance);
            let backstep = previous[k].is_some_and(|(a, ..)| a == inverse_action(action));
            modes[k].judge(task, p, backstep, options.learn, rng)?;
            acted[k] = Some((action, step, before));
        }
        previous = acted;
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::{Axis, Discretiser, QTableConfig};
    use rand::SeedableRng;

    /// Two independent points on lines, one per mode; counts the joint
    /// steps it was asked to execute.
    struct Two {
        x: [f64; 2],
        joint: Vec<usize>,
    }

    impl Task for Two {
        type Error = LearnError;
        fn observe(&mut self, m: usize) -> Result<Vec<f64>, LearnError> {
            Ok(vec![self.x[m].tanh()])
        }
        fn goal_coding(&mut self, _: usize) -> Result<Vec<f64>, LearnError> {
            Ok(vec![0.0])
        }
        fn execute(&mut self, m: usize, a: usize, step: f64) -> Result<(), LearnError> {
            self.x[m] += if a == 0 { step } else { -step };
            Ok(())
        }
        fn execute_together(&mut self, actions: &[(usize, usize, f64)]) -> Result<(), LearnError> {
            self.joint.push(actions.len());
            for &(m, a, step) in actions {
                self.execute(m, a, step)?;
            }
            Ok(())
        }
        fn goal_reached(&mut self, m: usize) -> Result<bool, LearnError> {
            Ok(self.x[m].abs() <= 0.05)
        }
    }

    #[test]
    fn modes_acting_together_share_the_observations() {
        let table = || {
            QTable::new(
                Discretiser::new(vec![Axis::new(-1.0, 1.0, 21).unwrap()]).unwrap(),
                2,
                QTableConfig::default(),
            )
            .unwrap()
        };
        let mode = |m| {
            Mode::new(m, table())
                .with_step(StepSize::Fixed(0.05))
                .unwrap()
        };
        let mut learner = MultiModeLearner::new(vec![mode(0), mode(1)]).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let train = RunOptions {
            selection: Selection::explore(0.3).unwrap(),
            learn: true,
            ..RunOptions::default()
        };
        for episode in 0..40 {
            let x = [0.6 - 0.03 * episode as f64, -0.5 + 0.025 * episode as f64];
            let mut task = Two { x, joint: vec![] };
            learner.run_episode(&mut task, &train, &mut rng).unwrap();
        }
        let start = [0.3, -0.25];
        let mut turns = Two {
            x: start,
            joint: vec![],
        };
        let alternating = learner
            .run_episode(&mut turns, &RunOptions::default(), &mut rng)
            .unwrap();
        let mut joint = Two {
            x: start,
            joint: vec![],
        };
        let options = RunOptions {
            turns: Turns::Together,
            max_rounds: 20,
            ..RunOptions::default()
        };
        let together = learner.run_episode(&mut joint, &options, &mut rng).unwrap();
        assert!(alternating.success && together.success);
        assert!(turns.joint.is_empty(), "taking turns executes one by one");
        assert_eq!(together.steps, joint.joint.len());
        assert_eq!(together.activations, joint.joint.iter().sum::<usize>());
        assert_eq!(joint.joint[0], 2, "both modes act on the first observation");
        assert!(
            together.steps < alternating.steps,
            "{} joint steps, {} in turns",
            together.steps,
            alternating.steps
        );
    }
}
