//! Fine-positioning by reinforcement learning, online on the arm (paper
//! §6.1, §7.3, §7.4, Fig. 13).
//!
//! The supervised servo of [`crate::servo::supervised`] learns its mapping once,
//! from perturbation motions, and then only applies it: if the hand-eye
//! configuration changes, it "will not react to the changes by itself"
//! (§7.3). The [`ReinforceServo`] makes no such separation. Every
//! [`run`](ReinforceServo::run) is an episode of Q-learning on the arm: the
//! servo picks actions, moves, grabs the next image, is rewarded from the
//! images alone and updates its tables, run after run, until it is
//! [frozen](ReinforceServo::set_frozen).
//!
//! # The learners (§6.1, Fig. 13)
//!
//! Two Q tables ([`QTable`], the paper's `qlearnerERtable`) split the three
//! degrees of freedom of a gripper held perpendicular to the table at a
//! known height:
//!
//! - **mode 0, the translation-learner** ([`TRANSLATION`]): four actions,
//!   `+x`, `−x`, `+y`, `−y` in the tool frame; its state is the centroid of
//!   the silhouette relative to the goal view's, `(dx, dy)` in pixels of
//!   the image scaled to [`REFERENCE_WIDTH`] (320) wide, so that the
//!   defaults hold at any resolution;
//! - **mode 1, the rotation-learner** ([`ROTATION`]): two actions, `+θ` and
//!   `−θ` about the tool axis; its state is the orientation relative to the
//!   goal view's, radians (the moment axis for long parts, the eigenspace
//!   code of §5 for the others, as [`StateEncoder`] chose it).
//!
//! They are the two modes of a [`MultiModeLearner`] (`qlearnerERtable2Modes`)
//! inside a [`GraspLearner`] (`graspLearner`): the translation-learner runs
//! with long steps until its goal holds, then the rotation-learner, and the
//! turns repeat until both report their goals together. Actions are drawn
//! from the Boltzmann distribution of eq. 13 at the temperature of a
//! [`TemperatureSchedule`] over the episodes; every step is learned with
//! experience replay, reward distance reduction and backstep punishment
//! (`qlearnerER`).
//!
//! # Variable learning steps (§7.3)
//!
//! The paper's step is `clamp(gain · ‖s − g‖, min, max)`, the coding
//! distance of the current state from the goal state times a gain
//! ([`VariableStep`]): long steps far from the goal, short ones near it, so
//! that few images are needed. The translation-learner's actions move one
//! axis each, so a step as long as the whole distance overshoots along the
//! chosen axis whenever the offset lies mostly along the other. The servo
//! therefore takes [`StepSize::Projected`] steps: the distance *along what
//! the chosen action did to the coding so far* ([`ActionEffects`](crate::learn::ActionEffects), measured
//! from the arm's own motions as the tables learn, and from the warm
//! start's grid), clamped to the same bounds; until an action's effect is
//! measured, the paper's proportional step (defaults: about 0.8 of the
//! distance in translation, 0.85 in rotation). This is no camera model: a
//! mean of observed coding changes per step, per action, which follows a
//! bumped camera within a few steps. The bounds are 0.05–4 mm and
//! 0.15°–15°; the minima lie below the goal tolerances, so a final fine
//! step can always land inside them.
//!
//! # Rewards from the images alone
//!
//! The goal state is the coding of the goal view, grabbed once with the
//! gripper at the goal. A step is rewarded by [`RewardShaping`]: the goal
//! reward when the mode's state lies within its tolerance of the goal state,
//! the reduction of the coding distance (`k · (d − γ d′)`), a step cost, and
//! the backstep punishment for undoing the previous action. A step after
//! which the part is lost from view, touches the image border or leaves the
//! coded range ends the episode with [`ReinforceConfig::lost_penalty`].
//! No camera model, no hand-eye transform, and no truth: the simulator's
//! `Truth` only scores, in the tests and examples.
//!
//! # A warm start (§7.2 meets §7.3)
//!
//! Learning from scratch needs a few dozen random episodes. The
//! [`warm_start`](ReinforceServo::warm_start) spends the same kind of images
//! the supervised servo is taught with: at the goal, the arm visits a grid
//! of perturbations (in x/y, and in θ) and grabs one image at each. Because
//! the arm is repeatable, the move from one grid point to another along a
//! grid line is an action with a known step, so every such pair is an
//! experience `(s, a, r, s′)` of exactly the kind an episode makes; they are
//! learned, kept in the replay memory, and replayed.
//!
//! # When the camera moves
//!
//! The tables keep learning, so a changed image → motion mapping (a bumped
//! camera turns and shifts the image) is re-learned online, without a
//! calibration step and without the perturbation teaching. What no learner
//! can recover from images alone is *where the goal is*: the goal view
//! itself changes with the mount. After a bump the operator shows the goal
//! once ([`set_goal_view`](ReinforceServo::set_goal_view): one image, no
//! motion), and learning goes on from the tables it has.
//!
//! # Choices where the paper is vague
//!
//! - **Discretisation**: the codings are binned by [`Axis::asinh`], bins
//!   equal in `asinh(v / scale)`: about 0.5 px (0.5°) wide at the goal and
//!   growing logarithmically to ±48 px (±30°). With steps proportional to
//!   the distance, the best action depends on the direction of the offset
//!   more than on its size, so coarse far bins cost little, while the fine
//!   bins at the goal resolve the last step. 16 × 16 cells for translation
//!   and 16 for rotation.
//! - **Tolerances** (when a mode's goal holds, and when a run is
//!   [`Outcome::Converged`]): 0.5 reference pixel of centroid (on the
//!   simulated cell at 70 mm above the part, about 0.3 mm) and 0.25° of orientation — half
//!   the 0.5 mm / 0.5° the positioning is scored against.
//! - **Exploration**: `T(k) = max(0.1 · 0.9^k, 0.005)` over the learning
//!   episodes ([`ReinforceConfig::schedule`]), from tables whose Q values
//!   start at 0, not optimistic; a frozen servo is greedy.
//! - **Bounds**: at most [`ReinforceConfig::max_images`] images per run,
//!   every step at most the maximal variable step.
//! - **Seeding**: episode `k` draws from the ChaCha8 stream `k` of
//!   [`ReinforceConfig::seed`], so the same seed, tables and starts give the
//!   same episodes, and a saved servo continues as the unsaved one would.
//!
//! # Measured on the simulated cell
//!
//! `cargo run --release --example reinforce` (2-core machine, llvmpipe,
//! the default 640 × 480 camera 70 mm above the part; success = within
//! 0.5 mm and 0.5° by `Truth`, rolling over 20 episodes):
//!
//! | | 3-hole slat | cube |
//! |---|---|---|
//! | episodes to ≥ 95 %, from scratch | 22 | 26 |
//! | episodes to ≥ 95 %, warm-started (92 images) | ≤ 20 (from the first window) | ≤ 20 |
//! | learned, still learning (100 starts) | 100 %, median 7 images | 99 %, median 7 images |
//! | learned, frozen (100 starts, each on a fresh testbed) | 96 %, median 5 images | 100 %, median 6 images |
//!
//! With the paper's proportional steps alone (before [`StepSize::Projected`])
//! the same runs needed a median of 12 images, and 41 (slat) and 28 (cube)
//! episodes from scratch. After three seeded camera bumps (up to 10 mm and
//! 0.1 rad per axis) and one goal image, the slat servo succeeded in 100 %
//! of the first 10 episodes for each mount and in 100 % of the 100
//! episodes after the bump, median 6 images; the supervised servo taught
//! before the bump: 0 of 20 for each. One learning step (coding the states
//! of two 320 × 240 silhouettes, selection, the projected step, update, 4
//! replays) takes about 120 µs, of which the two codings take 2 × 59 µs (`cargo bench --bench
//! learn -- reinforce`), against several milliseconds to grab an image.
//!
//! # Example
//!
//! On the simulated cell (feature `sim`; `Truth` brings the gripper to the
//! goal, as an operator would, and places the coarse starts):
//!
#![cfg_attr(feature = "sim", doc = "```no_run")]
#![cfg_attr(not(feature = "sim"), doc = "```ignore")]
//! use eyeinhand::nalgebra::Isometry3;
//! use eyeinhand::prelude::*;
//! use eyeinhand::servo::reinforce::{ReinforceConfig, ReinforceServo, WarmStartConfig};
//! use eyeinhand::servo::EncoderConfig;
//! use eyeinhand::sim::render::{RenderConfig, Renderer};
//! use eyeinhand::sim::{parts::catalogue, Cell, Scenario, Testbed, Truth, DEFAULT_APPROACH};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let scenario = Scenario::builder().parts(vec![catalogue()[6].clone()]).build()?;
//! let mut cell = Cell::new(Testbed::new(scenario)?, Renderer::new(RenderConfig::default())?);
//! let goal = Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH);
//! Truth::place_tool(cell.testbed_mut(), &goal)?;
//! let mut servo = ReinforceServo::teach(
//!     &mut cell,
//!     Preprocessor::default(),
//!     &EncoderConfig::default(),
//!     ReinforceConfig::default(),
//! )?;
//! servo.warm_start(&mut cell, &WarmStartConfig::default())?;
//! let offset = Isometry3::new([0.004, -0.003, 0.0].into(), [0.0, 0.0, 0.14].into());
//! Truth::place_tool(cell.testbed_mut(), &(goal * offset))?;
//! let report = servo.run(&mut cell)?; // learns from this episode too
//! println!("{}: {} images", report.outcome, report.images);
//! # Ok(())
//! # }
//! ```

use crate::angle::wrap;
use crate::checked_serde::checked_serde;
use crate::learn::{
    Axis, Discretiser, GraspLearner, LearnError, Mode, MultiModeLearner, QLearnerEr, QTable,
    QTableConfig, RewardShaping, StepSize, TemperatureSchedule, Transition, Turns, VariableStep,
};
use crate::persist::{self, Persist, PersistError};
use crate::servo::engine::Guards;
use crate::servo::engine::sweep::Sweep;
use crate::servo::rl::arm_task::{ArmTask, Coder};
use crate::servo::rl::saved_learners;
use crate::servo::safety::{default_guards, learning_range, rebase_mount, teach_mount};
use crate::servo::{
    Arm, EncoderConfig, HandCamera, MAX_EPISODES, MAX_RUN_IMAGES, NoObserver, Observer, Outcome,
    ServoError, ServoReport, State, StateEncoder, ToolMotion, camera_err,
};
use crate::vision::{Mask, Preprocessor};
use image::RgbImage;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

mod coding;
mod config;
mod saved;
mod warm_start;

pub use coding::*;
pub use config::*;
pub use warm_start::*;

/// The task mode of the translation-learner (actions `+x`, `−x`, `+y`,
/// `−y`; state `(dx, dy)` in pixels).
pub const TRANSLATION: usize = 0;
/// The task mode of the rotation-learner (actions `+θ`, `−θ`; state `dθ` in
/// radians).
pub const ROTATION: usize = 1;

/// The name the servo's [`GraspLearner`] carries.
pub const SUBTASK: &str = "x/y/θ";

checked_serde! {
    /// The Q-learning fine-positioning servo (see the [module docs](self)).
    #[derive(Debug, Clone, PartialEq)]
    pub struct ReinforceServo saved SavedServo {
        encoder: StateEncoder,
        goal: State,
        learner: GraspLearner,
        config: ReinforceConfig,
        episodes: usize,
        frozen: bool,
        /// The checks of every episode.
        #[serde(default, skip_serializing_if = "Guards::is_empty")]
        pub(crate) guards: Guards,
    }
    extra
    /// Each mode's replay memory, oldest first (a table saves without it).
    #[serde(default)]
    memories: Vec<Vec<Transition>> = saved::memories;
}

impl ReinforceServo {
    /// A servo over a taught `encoder` (its goal view is the goal state)
    /// with fresh tables.
    pub fn new(encoder: StateEncoder, config: ReinforceConfig) -> Result<Self, ServoError> {
        let learner = config.learner()?;
        let goal = *encoder.goal();
        goal.check_goal()?;
        Ok(Self {
            encoder,
            goal,
            learner,
            config,
            episodes: 0,
            frozen: false,
            guards: default_guards(None, learning_range()?)?,
        })
    }

    /// Teaches the state encoder at the current pose, which must be the
    /// goal ([`StateEncoder::teach`]: one image for a long part, a turn of
    /// the tool for the others), and the mount check (the goal view and
    /// sixteen images out and back to the corners of the coarse range; none
    /// where the camera does not see the fingers), and starts with fresh
    /// tables.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        encoder: &EncoderConfig,
        config: ReinforceConfig,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let encoder = StateEncoder::teach(robot, front_end, encoder)?;
        let mount = teach_mount(robot)?;
        let mut servo = Self::new(encoder, config)?;
        servo.guards = default_guards(mount, learning_range()?)?;
        Ok(servo)
    }

    /// The state encoder.
    pub fn encoder(&self) -> &StateEncoder {
        &self.encoder
    }

    /// The goal state (the coding of the goal view).
    pub fn goal(&self) -> &State {
        &self.goal
    }

    /// The configuration.
    pub fn config(&self) -> &ReinforceConfig {
        &self.config
    }

    /// The learners: one [`GraspLearner`] of two modes.
    pub fn learner(&self) -> &GraspLearner {
        &self.learner
    }

    /// Learning episodes run so far (the exploration schedule's clock).
    pub fn episodes(&self) -> usize {
        self.episodes
    }

    /// Whether runs only apply the tables (greedy, no learning).
    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Freezes the tables (greedy runs that learn nothing) or thaws them.
    pub fn set_frozen(&mut self, frozen: bool) {
        self.frozen = frozen;
    }

    /// The exploration temperature the next learning run uses.
    pub fn temperature(&self) -> Result<f64, ServoError> {
        Ok(self.config.schedule.temperature(self.episodes)?)
    }

    /// Takes the current view as the goal view: one image, no motion. The
    /// operator shows the goal again after the camera was moved (see the
    /// [module docs](self#when-the-camera-moves)); the tables are kept.
    ///
    /// A new goal view is enough when only the goal's image moved: the
    /// camera's mount shifted or turned a little (a bump of up to 10 mm and
    /// 0.1 rad per axis, `docs/results/reinforce.md`) and the part's image
    /// still changes with each motion as it did when taught. Re-teach (a
    /// new `teach`) when the view of the part itself changed beyond its
    /// codings: a turn of the camera after which the eigenspace code no
    /// longer tracks yaw one to one (the cube after a large rotation gave
    /// false successes, issue 38), another part, another approach height.
    ///
    /// Where the new goal view's fingers say the mount held, the mount
    /// check is [rebased](crate::servo::MountCheck::rebase) on it; where
    /// they say it changed, the check is dropped (its template is the old
    /// mount's) and the servo runs with the envelope alone until taught
    /// again ([`teach`](Self::teach)). The supervised servos' mount check
    /// is taught with their sweep, so they are re-taught after any mount
    /// change it reports.
    pub fn set_goal_view<C: HandCamera>(&mut self, camera: &mut C) -> Result<State, ServoError> {
        let image = camera.grab().map_err(camera_err)?;
        let state = self.encoder.encode(&image)?;
        state.check_goal()?;
        let guards = rebase_mount(&self.guards, &image)?;
        self.guards = guards;
        self.goal = state;
        Ok(state)
    }

    /// One episode from the current pose (see
    /// [`run_observed`](Self::run_observed)).
    pub fn run<R: Arm + HandCamera>(&mut self, robot: &mut R) -> Result<ServoReport, ServoError> {
        self.run_observed(robot, &mut NoObserver)
    }

    /// One episode from the current pose: the two learners in turn until
    /// both goals hold, learning from every step unless frozen. The report
    /// is [`Outcome::Converged`] only when the last image's state lies
    /// within the tolerances of the goal state; a lost part, a silhouette at
    /// the border and a state beyond the coded range stop the run before
    /// any further motion. `observer` sees every cycle and learner action.
    pub fn run_observed<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError> {
        let (options, temperature, mut rng) =
            self.config
                .episode(Turns::Alternating, self.episodes, self.frozen)?;
        let coder = PlanarCoder {
            encoder: &self.encoder,
            goal: &self.goal,
            config: &self.config,
        };
        let mut task = ArmTask::new(
            robot,
            &coder,
            observer,
            self.episodes,
            temperature,
            self.config.max_images,
            &self.guards,
        );
        let result = self.learner.run(&mut task, &options, &mut rng);
        let report = task.end(
            result,
            options.learn,
            self.learner.learner_mut().modes_mut().iter_mut(),
            self.config.lost_penalty,
            &mut rng,
        )?;
        if options.learn {
            self.episodes = (self.episodes + 1).min(MAX_EPISODES);
        }
        Ok(report)
    }

    /// The warm start from perturbation motions around the goal (see the
    /// [module docs](self#a-warm-start-72-meets-73)). The tool must be at
    /// the goal; it is there again afterwards. Every grid point costs one
    /// image; the experiences are learned, kept for replay and replayed
    /// `sweeps` times each.
    pub fn warm_start<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
        design: &WarmStartConfig,
    ) -> Result<WarmStartReport, ServoError> {
        self.warm_start_observed(robot, design, &mut NoObserver)
    }

    /// [`warm_start`](Self::warm_start), telling `observer` of every image
    /// grabbed ([`Observer::teaching`]), for a progress bar.
    pub fn warm_start_observed<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
        design: &WarmStartConfig,
        observer: &mut dyn Observer,
    ) -> Result<WarmStartReport, ServoError> {
        design.validate()?;
        let xs = WarmStartConfig::grid(&design.translations, "translations")?;
        let thetas = WarmStartConfig::grid(&design.rotations, "rotations")?;
        let mut report = WarmStartReport {
            images: 0,
            experiences: 0,
            skipped: 0,
        };
        let planned = xs.len() * xs.len() + thetas.len();
        let mut sweep = Sweep::new(robot, observer, 0, planned);
        let mut view = |motion: ToolMotion| -> Result<Option<State>, ServoError> {
            let image = sweep.out_and_back(&motion)?;
            report.images += 1;
            let state = self.encoder.observe(&image)?.1;
            Ok(state.filter(|s| !s.touches_border))
        };
        // Codings on the grid: [i][j] at (xs[i], xs[j]); θ line at thetas[k].
        let mut plane = vec![vec![None; xs.len()]; xs.len()];
        for (i, &x) in xs.iter().enumerate() {
            for (j, &y) in xs.iter().enumerate() {
                let s = view(ToolMotion {
                    translation: Vector3::new(x, y, 0.0),
                    rotation: Vector3::zeros(),
                })?;
                plane[i][j] = s.map(|s| codings(&s, &self.goal, &self.encoder));
            }
        }
        let mut line = Vec::with_capacity(thetas.len());
        for &t in &thetas {
            let s = view(ToolMotion {
                translation: Vector3::zeros(),
                rotation: Vector3::new(0.0, 0.0, t),
            })?;
            line.push(s.map(|s| codings(&s, &self.goal, &self.encoder)));
        }
        report.skipped = plane.iter().flatten().filter(|s| s.is_none()).count()
            + line.iter().filter(|s| s.is_none()).count();

        let config = self.config;
        let reached_t = |c: &[f64; 3]| c[0].hypot(c[1]) <= config.tolerance_px;
        let reached_r = |c: &[f64; 3]| c[2].abs() <= config.tolerance_angle;
        let modes = self.learner.learner_mut().modes_mut();
        let mut translation = Vec::new();
        let n = xs.len();
        for i in 0..n {
            for j in 0..n {
                let Some(s) = plane[i][j] else { continue };
                if reached_t(&s) {
                    continue;
                }
                let d = s[0].hypot(s[1]);
                let step = StepSize::Variable(config.translation_step).size(d)?;
                for action in 0..4 {
                    // The grid point along the action's line nearest in log
                    // ratio to the paper's proportional step here (the
                    // effects, and so the projected steps, are measured from
                    // these same grid motions below).
                    let sign = if action % 2 == 0 { 1.0 } else { -1.0 };
                    let best = (0..n)
                        .filter_map(|k| {
                            let delta = if action < 2 {
                                xs[k] - xs[i]
                            } else {
                                xs[k] - xs[j]
                            };
                            (delta * sign > 0.0).then(|| (k, (delta.abs() / step).ln().abs()))
                        })
                        .min_by(|a, b| a.1.total_cmp(&b.1));
                    let Some((k, ratio)) = best else { continue };
                    if ratio > 3f64.ln() {
                        continue;
                    }
                    let (next, moved) = if action < 2 {
                        (plane[k][j], xs[k] - xs[i])
                    } else {
                        (plane[i][k], xs[k] - xs[j])
                    };
                    let Some(next) = next else { continue };
                    translation.push((s, action, next, moved.abs()));
                }
            }
        }
        let mut rotation = Vec::new();
        for (i, s) in line.iter().enumerate() {
            let Some(s) = *s else { continue };
            if reached_r(&s) {
                continue;
            }
            let step = StepSize::Variable(config.rotation_step).size(s[2].abs())?;
            for action in 0..2 {
                let sign = if action == 0 { 1.0 } else { -1.0 };
                let best = (0..thetas.len())
                    .filter_map(|k| {
                        let delta = thetas[k] - thetas[i];
                        (delta * sign > 0.0).then(|| (k, (delta.abs() / step).ln().abs()))
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let Some((k, ratio)) = best else { continue };
                if ratio > 3f64.ln() {
                    continue;
                }
                let Some(next) = line[k] else { continue };
                rotation.push((s, action, next, (thetas[k] - thetas[i]).abs()));
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        rng.set_stream(u64::MAX);
        for m in modes.iter_mut() {
            let mode = m.task_mode();
            let experiences = if mode == TRANSLATION {
                &translation
            } else {
                &rotation
            };
            // The grid's motions measure what each action does, so the
            // first episode's steps are already projected ones.
            for (s, action, next, moved) in experiences {
                m.record_effect(
                    *action,
                    &mode_coding(s, mode),
                    &mode_coding(next, mode),
                    *moved,
                )?;
            }
            let table = m.table_mut();
            let (shaping, discount) = (*table.shaping(), table.discount());
            for (s, action, next, _) in experiences {
                let (before, after) = (mode_coding(s, mode), mode_coding(next, mode));
                let distance = |c: &[f64]| c.iter().map(|v| v * v).sum::<f64>().sqrt();
                let done = if mode == TRANSLATION {
                    reached_t(next)
                } else {
                    reached_r(next)
                };
                let reward =
                    shaping.reward(distance(&before), distance(&after), discount, done, false);
                table.experience(Transition::new(before, *action, reward, after, done))?;
            }
            table.replay(design.sweeps * experiences.len(), &mut rng)?;
            report.experiences += experiences.len();
        }
        Ok(report)
    }
}

#[cfg(test)]
mod tests;
