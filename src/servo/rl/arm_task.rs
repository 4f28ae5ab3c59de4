//! The arm as a [`Task`] of the learners: one episode of a
//! reinforcement-learning servo on the hand camera's images.
//!
//! Shared by [`crate::servo::ReinforceServo`] (x/y and θ) and
//! [`crate::servo::ReinforceCascadeServo`] (perspective, x/y, θ and height): they
//! differ only in what an image codes to, when a mode is at its goal and
//! what an action moves, which a [`Coder`] says. The task grabs an image
//! only after the arm moved, so every mode judges the same image until the
//! next motion, and it stops the episode (with the [`Outcome`] the coder
//! names) before any motion from a view that forbids one.
//!
//! The learners drive the cycles, so the run loop is not the engine's
//! [`engine::run`](crate::servo::engine), but every cycle goes through the same
//! pieces: the servo's guards may end the episode on each new image before
//! anything is decided on it, and the engine's [`judge`] bounds every
//! motion, applies the image budget and confirms a convergence.

use crate::learn::{LearnError, Mode, QLearnerEr, Task, Transition};
use crate::servo::engine::{Decision, GuardInput, Guards, judge};
use crate::servo::invalid_config::require;
use crate::servo::{
    Arm, Cycle, HandCamera, LearnerEvent, Observer, Outcome, ServoError, ServoReport, State,
    StateEncoder, ToolMotion, arm_err, camera_err,
};
use crate::vision::Mask;
use image::RgbImage;
use nalgebra::Isometry3;
use rand::RngCore;

/// What the images of one servo code to, and what its actions do.
pub(super) trait Coder {
    /// The codings of one image, every mode's together.
    type Codes: Clone;

    /// The encoder of the silhouettes and states.
    fn encoder(&self) -> &StateEncoder;

    /// The codings of `image` (silhouette `mask`, state `state`), or the
    /// outcome that ends the episode at this view (lost, at the border,
    /// out of the coded range).
    fn code(
        &self,
        image: &RgbImage,
        mask: &Mask,
        state: Option<&State>,
    ) -> Result<Result<Self::Codes, Outcome>, ServoError>;

    /// The coding `mode`'s learner sees (its goal is the zero vector of
    /// the same length); an unknown mode is an error.
    fn coding(&self, codes: &Self::Codes, mode: usize) -> Result<Vec<f64>, LearnError>;

    /// Whether `mode` is at its goal in `codes`.
    fn reached(&self, codes: &Self::Codes, mode: usize) -> bool;

    /// Whether every mode is at its goal in `codes`: the only
    /// [`Outcome::Converged`].
    fn converged(&self, codes: &Self::Codes) -> bool;

    /// The tool motion of `action` of `mode` with `step`, and the largest
    /// step that mode may take.
    fn motion(
        &self,
        mode: usize,
        action: usize,
        step: f64,
    ) -> Result<(ToolMotion, f64), LearnError>;
}

/// The mode, coding and action of a motion (the last one, to punish when
/// the episode ended lost).
pub(super) type LastMotion = (usize, Vec<f64>, usize);

/// The arm as a [`Task`], for one episode.
pub(super) struct ArmTask<'a, R, C: Coder> {
    pub robot: &'a mut R,
    pub coder: &'a C,
    pub observer: &'a mut dyn Observer,
    pub episode: usize,
    pub temperature: Option<f64>,
    pub max_images: usize,
    /// The servo's guards, a fresh copy for the episode.
    guards: Guards,
    /// The tool's motion since the episode's start.
    travelled: Isometry3<f64>,
    /// The codings of the current pose's image, once grabbed.
    current: Option<Result<C::Codes, Outcome>>,
    /// The last image, its silhouette and state, until the motion after it
    /// is known.
    pending: Option<(RgbImage, Mask, Option<State>)>,
    cycles: usize,
    pub report: ServoReport,
    /// Why the run stopped early, when it did.
    pub stop: Option<Outcome>,
    /// Mode, coding and action of every mode that made the last motion.
    pub last: Vec<LastMotion>,
}

impl<'a, R: Arm + HandCamera, C: Coder> ArmTask<'a, R, C> {
    pub fn new(
        robot: &'a mut R,
        coder: &'a C,
        observer: &'a mut dyn Observer,
        episode: usize,
        temperature: Option<f64>,
        max_images: usize,
        guards: &Guards,
    ) -> Self {
        Self {
            robot,
            coder,
            observer,
            episode,
            temperature,
            max_images,
            guards: guards.clone(),
            travelled: Isometry3::identity(),
            current: None,
            pending: None,
            cycles: 0,
            report: ServoReport::start(),
            stop: None,
            last: Vec::new(),
        }
    }

    fn halt<T>(&mut self, outcome: Outcome) -> Result<T, ServoError> {
        self.stop = Some(outcome);
        // Only a marker: `finish` reads `stop` and reports the outcome.
        Err(ServoError::OutOfView)
    }

    /// The engine's judgement ([`judge`]) of `decision` on the current
    /// image (the one pending; `decision` as it is when none is, which a
    /// successful [`look`](Self::look) rules out).
    fn judged(&mut self, decision: Decision) -> Decision {
        let Some((image, mask, state)) = &self.pending else {
            return decision;
        };
        let input = GuardInput {
            index: self.cycles,
            image,
            silhouette: mask,
            state: state.as_ref(),
            travelled: &self.travelled,
        };
        judge(
            &mut self.guards,
            &input,
            decision,
            self.report.images,
            self.max_images,
        )
    }

    fn flush(&mut self, motion: Option<&ToolMotion>) {
        if let Some((image, mask, state)) = self.pending.take() {
            self.observer.cycle(&Cycle {
                index: self.cycles,
                image: &image,
                silhouette: &mask,
                state: state.as_ref(),
                motion,
            });
            self.cycles += 1;
        }
    }

    /// The codings at the current pose, grabbing an image if the arm moved.
    pub fn look(&mut self) -> Result<C::Codes, ServoError> {
        let codes = match &self.current {
            Some(c) => c.clone(),
            None => {
                let image = self.robot.grab().map_err(camera_err)?;
                self.report.images += 1;
                let (mask, state) = self.coder.encoder().observe(&image)?;
                let input = GuardInput {
                    index: self.cycles,
                    image: &image,
                    silhouette: &mask,
                    state: state.as_ref(),
                    travelled: &self.travelled,
                };
                let codes = match self.guards.before_decision(&input) {
                    Some(outcome) => {
                        self.report.mount = self.guards.changed_mount(outcome, &image);
                        Err(outcome)
                    }
                    None => self.coder.code(&image, &mask, state.as_ref())?,
                };
                self.pending = Some((image, mask, state));
                self.current = Some(codes.clone());
                self.report.last_state = state;
                codes
            }
        };
        match codes {
            Ok(c) => Ok(c),
            Err(outcome) => self.halt(outcome),
        }
    }

    /// Ends the episode after the learners returned `result`: the report
    /// with its outcome (converged only when the last image shows every
    /// mode at its goal), and the actions of the last motion when the
    /// episode ended lost, at the border or out of range (to be punished).
    pub fn finish<T>(
        mut self,
        result: Result<T, ServoError>,
    ) -> Result<(ServoReport, Vec<LastMotion>), ServoError> {
        if let Err(e) = result
            && self.stop.is_none()
        {
            return Err(e);
        }
        let outcome = match self.stop {
            Some(o) => o,
            None => match self.look() {
                Ok(c) if self.coder.converged(&c) => self
                    .judged(Err(Outcome::Converged))
                    .err()
                    .unwrap_or(Outcome::Converged),
                Ok(_) => Outcome::NotConverged,
                Err(_) => self.stop.unwrap_or(Outcome::NotConverged),
            },
        };
        self.flush(None);
        let mut report = self.report;
        report.outcome = outcome;
        let punish = matches!(
            outcome,
            Outcome::Lost | Outcome::AtBorder | Outcome::OutOfRange | Outcome::OutsideEnvelope
        );
        let last = if punish { self.last } else { Vec::new() };
        Ok((report, last))
    }

    /// [`finish`](Self::finish) for an episode that `learned` (else only
    /// the report): the last motion of an episode that ended lost is
    /// punished in `modes` with reward −`penalty`.
    pub fn end<'m, T>(
        self,
        result: Result<T, ServoError>,
        learned: bool,
        modes: impl Iterator<Item = &'m mut Mode>,
        penalty: f64,
        rng: &mut dyn RngCore,
    ) -> Result<ServoReport, ServoError> {
        let (report, lost) = self.finish(result)?;
        if learned {
            punish_lost(modes, lost, penalty, rng)?;
        }
        Ok(report)
    }
}

impl<R: Arm + HandCamera, C: Coder> Task for ArmTask<'_, R, C> {
    type Error = ServoError;

    fn observe(&mut self, mode: usize) -> Result<Vec<f64>, ServoError> {
        let c = self.look()?;
        Ok(self.coder.coding(&c, mode)?)
    }

    fn goal_coding(&mut self, mode: usize) -> Result<Vec<f64>, ServoError> {
        let c = self.look()?;
        Ok(vec![0.0; self.coder.coding(&c, mode)?.len()])
    }

    fn execute(&mut self, mode: usize, action: usize, step: f64) -> Result<(), ServoError> {
        self.execute_together(&[(mode, action, step)])
    }

    fn execute_together(&mut self, actions: &[(usize, usize, f64)]) -> Result<(), ServoError> {
        // The modes' degrees of freedom are disjoint, so their motions add
        // (rotations about different axes only to second order in the
        // angles, which the next image judges).
        let mut motion = ToolMotion::default();
        for &(mode, action, step) in actions {
            let (m, bound) = self.coder.motion(mode, action, step)?;
            require(
                step.is_finite() && step > 0.0 && step <= bound && m.is_finite(),
                "step",
                step,
                "finite, > 0 and <= the maximal step",
            )?;
            motion.translation += m.translation;
            motion.rotation += m.rotation;
        }
        // Every mode observed the current image before acting, so this
        // grabs nothing: the motion is judged on that image.
        let c = self.look()?;
        let motion = match self.judged(Ok(motion)) {
            Ok(m) => m,
            Err(outcome) => {
                // A motion the envelope refused is the one to punish, so
                // that the learner stops proposing it.
                if outcome == Outcome::OutsideEnvelope {
                    self.last.clear();
                    for &(mode, action, _) in actions {
                        self.last.push((mode, self.coder.coding(&c, mode)?, action));
                    }
                }
                return self.halt(outcome);
            }
        };
        self.last.clear();
        for &(mode, action, step) in actions {
            self.last.push((mode, self.coder.coding(&c, mode)?, action));
            self.observer.learner(&LearnerEvent {
                episode: self.episode,
                mode,
                action,
                step,
                temperature: self.temperature,
            });
        }
        self.flush(Some(&motion));
        self.robot.move_tool(&motion).map_err(arm_err)?;
        self.report.record_motion(&motion);
        self.travelled *= motion.to_isometry();
        self.current = None;
        Ok(())
    }

    fn goal_reached(&mut self, mode: usize) -> Result<bool, ServoError> {
        let c = self.look()?;
        self.coder.coding(&c, mode)?;
        Ok(self.coder.reached(&c, mode))
    }
}

/// Teaches the modes among `modes` that made the `lost` motion (from
/// [`ArmTask::finish`]) that it lost the part: a terminal experience from
/// each one's coding with reward `−penalty`, then a replay.
fn punish_lost<'a>(
    modes: impl Iterator<Item = &'a mut Mode>,
    lost: Vec<LastMotion>,
    penalty: f64,
    rng: &mut dyn RngCore,
) -> Result<(), LearnError> {
    for m in modes {
        let mode = m.task_mode();
        for (_, coding, action) in lost.iter().filter(|l| l.0 == mode) {
            let table = m.table_mut();
            table.experience(Transition::new(
                coding.clone(),
                *action,
                -penalty,
                coding.clone(),
                true,
            ))?;
            let replays = table.replays_per_step();
            table.replay(replays, rng)?;
        }
    }
    Ok(())
}
