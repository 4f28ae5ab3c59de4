//! What the x/y and θ learners see of an image and what their actions
//! move: the codings in reference pixels and radians, shared with the
//! six-DOF learner cascade.

use super::*;

/// The motion of `action` of `mode` with `step`.
pub(crate) fn action_motion(
    mode: usize,
    action: usize,
    step: f64,
) -> Result<ToolMotion, LearnError> {
    let mut m = ToolMotion::default();
    match (mode, action) {
        (TRANSLATION, 0) => m.translation.x = step,
        (TRANSLATION, 1) => m.translation.x = -step,
        (TRANSLATION, 2) => m.translation.y = step,
        (TRANSLATION, 3) => m.translation.y = -step,
        (ROTATION, 0) => m.rotation.z = step,
        (ROTATION, 1) => m.rotation.z = -step,
        (TRANSLATION | ROTATION, _) => {
            return Err(LearnError::ActionOutOfRange {
                action,
                actions: if mode == TRANSLATION { 4 } else { 2 },
            });
        }
        _ => {
            return Err(LearnError::Config {
                field: "mode",
                reason: "the arm task has modes 0 (translation) and 1 (rotation)",
            });
        }
    }
    Ok(m)
}

/// The image width the translation coding is measured in: pixels of the
/// image scaled to 320 wide ("reference pixels"), so that the tolerances,
/// bins and step gains of [`ReinforceConfig`] mean the same at any camera
/// resolution.
pub const REFERENCE_WIDTH: f64 = 320.0;

/// The codings of `state` relative to `goal`: `[dx, dy]` in reference
/// pixels ([`REFERENCE_WIDTH`]) and `[dθ]` radians (wrapped into the
/// orientation's period).
pub(crate) fn codings(state: &State, goal: &State, encoder: &StateEncoder) -> [f64; 3] {
    let r = state.relative_to(goal);
    let scale = REFERENCE_WIDTH / f64::from(encoder.image_size().0);
    [
        r[0] * scale,
        r[1] * scale,
        wrap(r[2], encoder.orientation_period()),
    ]
}

/// What the servo's images code to and its actions do (see
/// [`Coder`]).
pub(super) struct PlanarCoder<'a> {
    pub(super) encoder: &'a StateEncoder,
    pub(super) goal: &'a State,
    pub(super) config: &'a ReinforceConfig,
}

impl Coder for PlanarCoder<'_> {
    type Codes = [f64; 3];

    fn encoder(&self) -> &StateEncoder {
        self.encoder
    }

    fn code(
        &self,
        _image: &RgbImage,
        _mask: &Mask,
        state: Option<&State>,
    ) -> Result<Result<[f64; 3], Outcome>, ServoError> {
        let Some(state) = state else {
            return Ok(Err(Outcome::Lost));
        };
        if state.touches_border {
            return Ok(Err(Outcome::AtBorder));
        }
        let c = codings(state, self.goal, self.encoder);
        let k = self.config.out_of_range;
        if c[0].abs().max(c[1].abs()) > k * self.config.translation_range
            || c[2].abs() > k * self.config.rotation_range
        {
            return Ok(Err(Outcome::OutOfRange));
        }
        Ok(Ok(c))
    }

    fn coding(&self, c: &[f64; 3], mode: usize) -> Result<Vec<f64>, LearnError> {
        check_mode(mode)?;
        Ok(mode_coding(c, mode))
    }

    fn reached(&self, c: &[f64; 3], mode: usize) -> bool {
        reached(self.config, c, mode)
    }

    fn converged(&self, c: &[f64; 3]) -> bool {
        self.reached(c, TRANSLATION) && self.reached(c, ROTATION)
    }

    fn motion(
        &self,
        mode: usize,
        action: usize,
        step: f64,
    ) -> Result<(ToolMotion, f64), LearnError> {
        let bound = if mode == TRANSLATION {
            self.config.translation_step.max
        } else {
            self.config.rotation_step.max
        };
        Ok((action_motion(mode, action, step)?, bound))
    }
}

/// Whether the translation (mode 0) or rotation (mode 1) goal holds in the
/// codings `c` (`[dx, dy, dθ]`).
pub(crate) fn reached(config: &ReinforceConfig, c: &[f64; 3], mode: usize) -> bool {
    if mode == TRANSLATION {
        c[0].hypot(c[1]) <= config.tolerance_px
    } else {
        c[2].abs() <= config.tolerance_angle
    }
}

pub(super) fn mode_coding(c: &[f64; 3], mode: usize) -> Vec<f64> {
    if mode == TRANSLATION {
        vec![c[0], c[1]]
    } else {
        vec![c[2]]
    }
}

pub(super) fn check_mode(mode: usize) -> Result<(), LearnError> {
    if mode == TRANSLATION || mode == ROTATION {
        Ok(())
    } else {
        Err(LearnError::Config {
            field: "mode",
            reason: "the arm task has modes 0 (translation) and 1 (rotation)",
        })
    }
}
