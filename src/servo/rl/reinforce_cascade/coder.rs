//! What the cascade's learners see of an image (decoupled codings of
//! tilt, x/y, θ and height) and what their actions move.

use super::*;

/// The codings of one image: `[dx, dy, dθ]` of the planar learners, the
/// scale change, and the tilt reading; the first four decoupled
/// ([`Decoupling`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Codes {
    pub(super) planar: [f64; 3],
    pub(super) height: f64,
    pub(super) tilt: TiltReading,
}

/// The taught image Jacobian (the planar servo's, motion ≈ J · Δs over
/// the codings `[dx, dy, dθ, scale]`, reference pixels) split by stage:
/// each stage's coding is the one its own degrees of freedom would show
/// once the other stages' share of the view is taken out (see the module
/// docs, "Decoupled codings").
#[derive(Debug, Clone, Copy)]
pub(super) struct Decoupling {
    pub(super) jacobian: Matrix4<f64>,
    /// The x/y block's inverse: reference pixels per metre.
    pub(super) translation: Matrix2<f64>,
    /// Radians of tool rotation per radian of orientation code.
    pub(super) rotation: f64,
    /// Metres along the tool axis per unit of scale change.
    pub(super) height: f64,
}

impl Decoupling {
    pub(super) fn of(perspective: &CascadeServo) -> Result<Self, ServoError> {
        let planar = perspective.planar();
        let pixels = f64::from(planar.encoder().image_size().0) / REFERENCE_WIDTH;
        // The Jacobian is linear in the goal-relative state: its columns
        // are its readings of unit offsets (in reference pixels for x, y).
        let mut jacobian = Matrix4::zeros();
        for c in 0..4 {
            let mut unit = [0.0; 4];
            unit[c] = if c < 2 { pixels } else { 1.0 };
            jacobian.set_column(c, &Vector4::from(planar.remaining_relative(unit)));
        }
        Self::from_jacobian(jacobian)
    }

    pub(super) fn from_jacobian(jacobian: Matrix4<f64>) -> Result<Self, ServoError> {
        let block = Matrix2::new(
            jacobian[(0, 0)],
            jacobian[(0, 1)],
            jacobian[(1, 0)],
            jacobian[(1, 1)],
        );
        let singular = || {
            ServoError::Corrupt(
                "the taught image Jacobian does not separate x/y, θ and height".into(),
            )
        };
        let translation = block.try_inverse().ok_or_else(singular)?;
        let (rotation, height) = (jacobian[(3, 2)], jacobian[(2, 3)]);
        if !(translation.iter().all(|v| v.is_finite())
            && rotation.abs() > 1e-9
            && height.abs() > 1e-12)
        {
            return Err(singular());
        }
        Ok(Self {
            jacobian,
            translation,
            rotation,
            height,
        })
    }

    /// `[dx, dy, dθ]` and the scale change of a view, each with the other
    /// stages' share taken out.
    pub(super) fn decouple(&self, planar: [f64; 3], height: f64) -> ([f64; 3], f64) {
        let r = self.jacobian * Vector4::new(planar[0], planar[1], planar[2], height);
        let t = self.translation * Vector2::new(r[0], r[1]);
        ([t[0], t[1], r[3] / self.rotation], r[2] / self.height)
    }
}

pub(super) struct CascadeCoder<'a> {
    pub(super) perspective: &'a CascadeServo,
    pub(super) goal: &'a State,
    pub(super) config: &'a ReinforceCascadeConfig,
    pub(super) decoupling: Decoupling,
}

pub(super) fn tilt_values(t: TiltReading) -> [f64; 2] {
    match t {
        TiltReading::Fine(v) | TiltReading::Coarse(v) => v,
    }
}

impl CascadeCoder<'_> {
    pub(super) fn others_reached(&self, c: &Codes) -> bool {
        [TRANSLATION, ROTATION, HEIGHT]
            .iter()
            .all(|&m| self.reached(c, m))
    }
}

impl Coder for CascadeCoder<'_> {
    type Codes = Codes;

    fn encoder(&self) -> &StateEncoder {
        self.perspective.planar().encoder()
    }

    fn code(
        &self,
        image: &RgbImage,
        mask: &Mask,
        state: Option<&State>,
    ) -> Result<Result<Codes, Outcome>, ServoError> {
        let Some(state) = state else {
            return Ok(Err(Outcome::Lost));
        };
        if state.touches_border {
            return Ok(Err(Outcome::AtBorder));
        }
        let Some(f) = PerspectiveFeatures::of(image, mask) else {
            return Ok(Err(Outcome::Lost));
        };
        let tilt = match self
            .perspective
            .read_tilt(&f, state.relative_to(self.goal))?
        {
            Ok(t) => t,
            Err(o) => return Ok(Err(o)),
        };
        let (planar, height) = self.decoupling.decouple(
            codings(state, self.goal, self.encoder()),
            state.relative_to(self.goal)[3],
        );
        let (p, k) = (&self.config.planar, self.config.planar.out_of_range);
        let t = tilt_values(tilt);
        if planar[0].abs().max(planar[1].abs()) > k * p.translation_range
            || planar[2].abs() > k * p.rotation_range
            || height.abs() > k * self.config.height_range
            || t[0].abs().max(t[1].abs()) > k * self.config.tilt_range
        {
            return Ok(Err(Outcome::OutOfRange));
        }
        Ok(Ok(Codes {
            planar,
            height,
            tilt,
        }))
    }

    fn coding(&self, c: &Codes, mode: usize) -> Result<Vec<f64>, LearnError> {
        match mode {
            TRANSLATION => Ok(vec![c.planar[0], c.planar[1]]),
            ROTATION => Ok(vec![c.planar[2]]),
            TILT_X | TILT_Y => Ok(vec![tilt_values(c.tilt)[mode - TILT_X]]),
            HEIGHT => Ok(vec![c.height]),
            _ => Err(LearnError::Config {
                field: "mode",
                reason: "the cascade has modes 0 (x/y), 1 (θ), 2 and 3 (tilt x, y) and 4 (height)",
            }),
        }
    }

    fn reached(&self, c: &Codes, mode: usize) -> bool {
        match mode {
            TILT_X | TILT_Y => match c.tilt {
                TiltReading::Fine(t) => t[mode - TILT_X].abs() <= self.config.tilt_tolerance,
                TiltReading::Coarse(t) => {
                    t[mode - TILT_X].abs() <= self.config.coarse_tilt_tolerance
                        && !self.others_reached(c)
                }
            },
            HEIGHT => c.height.abs() <= self.config.height_tolerance,
            _ => reached(&self.config.planar, &c.planar, mode),
        }
    }

    fn converged(&self, c: &Codes) -> bool {
        matches!(c.tilt, TiltReading::Fine(_))
            && [TILT_X, TILT_Y, TRANSLATION, ROTATION, HEIGHT]
                .iter()
                .all(|&m| self.reached(c, m))
    }

    fn motion(
        &self,
        mode: usize,
        action: usize,
        step: f64,
    ) -> Result<(ToolMotion, f64), LearnError> {
        let out_of_range = |actions| LearnError::ActionOutOfRange { action, actions };
        let mut m = ToolMotion::default();
        let sign = if action.is_multiple_of(2) {
            step
        } else {
            -step
        };
        match mode {
            TILT_X | TILT_Y | HEIGHT if action > 1 => Err(out_of_range(2)),
            TILT_X => {
                m.rotation.x = sign;
                Ok((m, self.config.tilt_step.max))
            }
            TILT_Y => {
                m.rotation.y = sign;
                Ok((m, self.config.tilt_step.max))
            }
            HEIGHT => {
                m.translation.z = sign;
                Ok((m, self.config.height_step.max))
            }
            _ => {
                let p = &self.config.planar;
                let bound = if mode == TRANSLATION {
                    p.translation_step.max
                } else {
                    p.rotation_step.max
                };
                Ok((action_motion(mode, action, step)?, bound))
            }
        }
    }
}
