//! Watching a closed loop without changing it.
//!
//! Every servo's `run_observed` calls an [`Observer`] once per control
//! cycle with what the cycle saw and did: the image, the silhouette, the
//! state and the commanded motion; learners add their events, and runs of
//! several stages report each stage. A recorder (feature `record`) or a
//! progress display implements it; an observer only looks, so a run with
//! one does exactly what the same run does without (the same seed gives
//! the same episode).
//!
//! ```
//! use eyeinhand::servo::{Cycle, Observer};
//!
//! /// Counts cycles and motions.
//! #[derive(Default)]
//! struct Count { cycles: usize, motions: usize }
//!
//! impl Observer for Count {
//!     fn cycle(&mut self, cycle: &Cycle<'_>) {
//!         self.cycles += 1;
//!         self.motions += usize::from(cycle.motion.is_some());
//!     }
//! }
//!
//! // A servo calls it once per cycle; here by hand, with one cycle that
//! // commanded a motion and a last one that did not.
//! let image = eyeinhand::image::RgbImage::new(8, 6);
//! let silhouette = eyeinhand::vision::Mask::new(8, 6).expect("a small mask");
//! let step = eyeinhand::servo::ToolMotion::default();
//! let mut count = Count::default();
//! for (index, motion) in [Some(&step), None].into_iter().enumerate() {
//!     count.cycle(&Cycle { index, image: &image, silhouette: &silhouette, state: None, motion });
//! }
//! assert_eq!((count.cycles, count.motions), (2, 1));
//! ```

use crate::servo::{ServoReport, State, ToolMotion};
use crate::vision::Mask;
use image::RgbImage;

/// One control cycle as a servo saw it.
#[derive(Debug, Clone, Copy)]
pub struct Cycle<'a> {
    /// Cycle number within the run, from 0.
    pub index: usize,
    /// The hand-camera image grabbed.
    pub image: &'a RgbImage,
    /// The silhouette the front end made of it.
    pub silhouette: &'a Mask,
    /// The state coded from it; `None` when no part was seen.
    pub state: Option<&'a State>,
    /// The motion commanded after it; `None` when the run ended here.
    pub motion: Option<&'a ToolMotion>,
}

/// One action of a learner (reinforcement learning servos).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnerEvent {
    /// Episode number, from 0.
    pub episode: usize,
    /// The learner mode that acted (e.g. 0 translation, 1 rotation).
    pub mode: usize,
    /// The action index within the mode (`2k` is `+`, `2k + 1` is `−`
    /// along the mode's k-th degree of freedom).
    pub action: usize,
    /// The step size the action moved, metres or radians.
    pub step: f64,
    /// The Boltzmann temperature of the episode; `None` when greedy.
    pub temperature: Option<f64>,
}

/// One image grabbed while teaching: how far the teaching has come.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TeachEvent {
    /// Images grabbed so far in this teaching, this one included.
    pub image: usize,
    /// Images the whole teaching takes, as far as known when this one was
    /// grabbed (a state encoder knows whether it needs the rotation sweep
    /// only after the goal view).
    pub planned: usize,
}

/// Watches a run: called by the servo, never changes what it does.
///
/// Every method has an empty default, so an observer implements only what
/// it needs.
pub trait Observer {
    /// One control cycle.
    fn cycle(&mut self, _cycle: &Cycle<'_>) {}

    /// One learner action.
    fn learner(&mut self, _event: &LearnerEvent) {}

    /// A stage of a multi-stage run ended (its name, e.g. `"x/y"`, and its
    /// report).
    fn stage(&mut self, _name: &str, _report: &ServoReport) {}

    /// One image of a teaching (`teach_observed`), for progress displays.
    fn teaching(&mut self, _event: &TeachEvent) {}
}

/// Forwards everything, with teaching events counted on from `images`
/// already grabbed and `later` more still to come.
pub(crate) struct TeachOffset<'a> {
    pub(crate) inner: &'a mut dyn Observer,
    pub(crate) images: usize,
    pub(crate) later: usize,
}

impl Observer for TeachOffset<'_> {
    fn cycle(&mut self, cycle: &Cycle<'_>) {
        self.inner.cycle(cycle);
    }
    fn learner(&mut self, event: &LearnerEvent) {
        self.inner.learner(event);
    }
    fn stage(&mut self, name: &str, report: &ServoReport) {
        self.inner.stage(name, report);
    }
    fn teaching(&mut self, event: &TeachEvent) {
        self.inner.teaching(&TeachEvent {
            image: self.images + event.image,
            planned: self.images + event.planned + self.later,
        });
    }
}

/// The observer that watches nothing: what `run` passes to `run_observed`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoObserver;

impl Observer for NoObserver {}
