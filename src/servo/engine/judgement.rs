//! The judgement of one cycle, the same for every servo: what the servo
//! decided, checked by its guards and by the image budget.

use super::{Decision, GuardInput, Guards};
use crate::servo::Outcome;

/// The cycle's final decision from the servo's own `decision` on the
/// image `input` shows, after `images` of the run's `max_images`:
/// [`Outcome::Converged`] only when no guard overrules it
/// ([`Guards::confirm`]); a motion on the budget's last image becomes
/// [`Outcome::NotConverged`] (the last image is only judged, never acted
/// on, so every motion is judged by an image); any other motion is bounded
/// by the guards ([`Guards::bound`]).
pub(crate) fn judge(
    guards: &mut Guards,
    input: &GuardInput<'_>,
    decision: Decision,
    images: usize,
    max_images: usize,
) -> Decision {
    match decision {
        Err(Outcome::Converged) => Err(guards.confirm(input).unwrap_or(Outcome::Converged)),
        Ok(_) if images >= max_images => Err(Outcome::NotConverged),
        Ok(motion) => guards.bound(input, motion),
        ended => ended,
    }
}
