//! Guards: the checks that must hold in every servo, written once and
//! called by the run loop ([`super`]) of every servo at the same three
//! points of a cycle.
//!
//! A guard sees each cycle's image, silhouette and state and the tool's
//! motion since the run's start ([`GuardInput`]). Before the servo decides
//! it may end the run ([`Guard::before_decision`], e.g. the camera mount
//! moved); it may refuse or shorten the motion the servo proposes
//! ([`Guard::bound`], e.g. a safety envelope); and it may overrule the
//! servo's own [`Outcome::Converged`] ([`Guard::confirm`], e.g. a reading
//! that is not to be trusted there), so that no check of another servo's
//! making is skipped because a servo's loop forgot it.
//!
//! A servo holds its [`Guards`], saved with its model (an empty set, the
//! default, is not written, so files saved before guards existed load and
//! files without guards are as before). Each run works on a fresh copy, so
//! what a guard keeps during a run starts anew with every run.

use super::StepCap;
use crate::servo::{Outcome, State, ToolMotion};
use crate::vision::Mask;
use image::RgbImage;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

/// What a guard sees each cycle.
#[derive(Debug, Clone, Copy)]
pub struct GuardInput<'a> {
    /// The image's number in this run, from 0.
    pub index: usize,
    /// The hand camera's frame.
    pub image: &'a RgbImage,
    /// The silhouette the front end made of it.
    pub silhouette: &'a Mask,
    /// The encoded state, where a part was seen.
    pub state: Option<&'a State>,
    /// The tool's motion since the run's start, in the tool frame at the
    /// start (the product of the motions made so far).
    pub travelled: &'a Isometry3<f64>,
}

/// A check every servo's run loop makes, at the same three points of a
/// cycle in every servo.
///
/// A guard sees each cycle's image, silhouette and state and the tool's
/// motion since the run's start ([`GuardInput`]). Before the servo decides
/// it may end the run ([`before_decision`](Self::before_decision), e.g.
/// the camera mount moved); it may refuse or shorten the motion the servo
/// proposes ([`bound`](Self::bound), e.g. a safety envelope); and it may
/// overrule the servo's own [`Outcome::Converged`]
/// ([`confirm`](Self::confirm), e.g. a reading not to be trusted there).
/// A servo holds its [`Guards`], saved with its model; each run works on a
/// fresh copy, so what a guard keeps during a run starts anew every run.
///
/// Every method has a default that lets the cycle go on unchanged.
pub trait Guard {
    /// Before the loop acts on a cycle: `Some(outcome)` ends the run with
    /// it, no motion made.
    fn before_decision(&mut self, _input: &GuardInput<'_>) -> Option<Outcome> {
        None
    }

    /// The proposed motion: `Err(outcome)` refuses it and ends the run;
    /// `Ok(motion)` may shorten it.
    fn bound(
        &mut self,
        _input: &GuardInput<'_>,
        motion: ToolMotion,
    ) -> Result<ToolMotion, Outcome> {
        Ok(motion)
    }

    /// When the servo's own judgement is [`Outcome::Converged`]:
    /// `Some(outcome)` replaces it (honesty checks).
    fn confirm(&mut self, _input: &GuardInput<'_>) -> Option<Outcome> {
        None
    }

    /// Test motions (§9) to make from a pose the servo and every guard's
    /// [`confirm`](Self::confirm) judged converged, each from that pose;
    /// the run loop visits them in order, one image at each, comes back
    /// and hands the images to [`verify`](Self::verify). None by default.
    fn probes(&self) -> Vec<ToolMotion> {
        Vec::new()
    }

    /// The converged view `at` judged again with the views `probed` at
    /// the [`probes`](Self::probes): `Some(outcome)` replaces the
    /// convergence (honesty checks that need the tool to move).
    fn verify(&mut self, _at: &GuardInput<'_>, _probed: &[GuardInput<'_>]) -> Option<Outcome> {
        None
    }
}

/// Declares the guards a servo can hold and save: one variant per guard
/// type, its `From` and its dispatch. A new guard is one more line here.
macro_rules! guard_kinds {
    ($($(#[cfg($cfg:meta)])? $(#[doc = $doc:literal])* $variant:ident($guard:ty),)*) => {
        /// One guard of a [`Guards`] set, as saved with a servo's model.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[non_exhaustive]
        // The tests' guard is private to the engine's tests.
        #[cfg_attr(test, allow(private_interfaces))]
        pub enum GuardKind {
            $($(#[cfg($cfg)])? $(#[doc = $doc])* $variant($guard),)*
        }

        impl GuardKind {
            fn guard(&mut self) -> &mut dyn Guard {
                match *self {
                    $($(#[cfg($cfg)])? GuardKind::$variant(ref mut g) => g,)*
                }
            }
        }

        $($(#[cfg($cfg)])? impl From<$guard> for GuardKind {
            fn from(g: $guard) -> Self {
                GuardKind::$variant(g)
            }
        })*
    };
}

guard_kinds! {
    /// A cap on every motion's size ([`StepCap`]).
    StepCap(StepCap),
    /// A converged height reading checked against the silhouette's other
    /// readings ([`OutlineAgreement`](crate::servo::OutlineAgreement)).
    OutlineAgreement(crate::servo::OutlineAgreement),
    /// The camera mount's check by the fingers in view
    /// ([`MountCheck`](crate::servo::MountCheck)).
    MountCheck(crate::servo::MountCheck),
    /// The safety envelope around the run's start
    /// ([`Envelope`](crate::servo::Envelope)).
    Envelope(crate::servo::Envelope),
    /// A converged height checked by a test motion's parallax
    /// ([`ParallaxCheck`](crate::servo::ParallaxCheck)).
    Parallax(crate::servo::ParallaxCheck),
    #[cfg(test)]
    /// The engine's tests' guard, answering as scripted.
    Scripted(super::tests::Scripted),
}

/// The guards a servo holds, called in the order they were added: the
/// first to end the run or refuse a motion decides. Empty by default.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Guards {
    list: Vec<GuardKind>,
}

impl Guards {
    /// No guards: the default.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `guard` after those already held.
    pub fn push(&mut self, guard: impl Into<GuardKind>) {
        self.list.push(guard.into());
    }

    /// Whether no guard is held.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The guards held, in order.
    pub fn iter(&self) -> impl Iterator<Item = &GuardKind> {
        self.list.iter()
    }

    /// What the mount check among them reads in `image`, where a guard
    /// ended the run on it with `outcome` [`Outcome::MountChanged`]: the
    /// reading the run's report carries.
    pub(crate) fn changed_mount(
        &self,
        outcome: Outcome,
        image: &image::RgbImage,
    ) -> Option<crate::servo::MountReading> {
        if outcome != Outcome::MountChanged {
            return None;
        }
        self.iter().find_map(|g| match g {
            GuardKind::MountCheck(m) => m.measure(image).ok(),
            _ => None,
        })
    }

    /// The first guard's ending of the run before the decision, if any.
    pub(crate) fn before_decision(&mut self, input: &GuardInput<'_>) -> Option<Outcome> {
        self.list
            .iter_mut()
            .find_map(|g| g.guard().before_decision(input))
    }

    /// `motion` bounded by every guard in turn, or the first refusal.
    pub(crate) fn bound(
        &mut self,
        input: &GuardInput<'_>,
        motion: ToolMotion,
    ) -> Result<ToolMotion, Outcome> {
        self.list
            .iter_mut()
            .try_fold(motion, |m, g| g.guard().bound(input, m))
    }

    /// The first guard's replacement of a [`Outcome::Converged`], if any.
    pub(crate) fn confirm(&mut self, input: &GuardInput<'_>) -> Option<Outcome> {
        self.list.iter_mut().find_map(|g| g.guard().confirm(input))
    }

    /// How many guards are held.
    pub(crate) fn len(&self) -> usize {
        self.list.len()
    }

    /// The test motions of the `i`-th guard (none beyond the last).
    pub(crate) fn probes_of(&mut self, i: usize) -> Vec<ToolMotion> {
        self.list
            .get_mut(i)
            .map_or_else(Vec::new, |g| g.guard().probes())
    }

    /// The `i`-th guard's judgement of its test motions' views.
    pub(crate) fn verify_of(
        &mut self,
        i: usize,
        at: &GuardInput<'_>,
        probed: &[GuardInput<'_>],
    ) -> Option<Outcome> {
        self.list
            .get_mut(i)
            .and_then(|g| g.guard().verify(at, probed))
    }
}
