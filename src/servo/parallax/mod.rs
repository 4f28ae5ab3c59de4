//! Honesty by a test motion: whether a converged height is where the
//! goal's, read from the parallax of a small sideways motion, which no
//! bias of the outline moves.
//!
//! The servo reads its height from the silhouette's area (§4.2, M₀₀). A
//! changed light, a blur or a stain moves the outline by a fraction of a
//! pixel all round; the area reads larger or smaller, and the servo
//! settles where the biased area equals the goal's, converged by its own
//! judgement but off in height. The state cannot show it. A motion can
//! (§9's test motions): a sideways step of the tool by ±p shifts the
//! part's image by about 2p·f / Z (the focal length f, the camera's
//! distance Z), whatever the outline's bias, because the bias moves both
//! views' outlines alike and the shift is a difference of centres. So at
//! teaching, at the goal, [`ParallaxTeacher`] measures the shift
//! m<sub>0</sub> between the views at ±p along the tool's y (the
//! silhouette's sub-pixel [`Coverage`](crate::vision::Coverage) centres,
//! projected on the shift's direction). The shift scales with the image
//! as the height changes, so its change per metre of height is
//! k = m<sub>0</sub> · ds/dh, where ds/dh is the state's scale change
//! s = √(A / A<sub>goal</sub>) − 1 per metre of height, fitted over the
//! servo's own teaching views (a linear fit in the four perturbations): no
//! camera model, and only two more teaching images. When the servo and its
//! other guards judge a view converged,
//! [`ParallaxCheck`] makes the same two probes ([`Guard::probes`], the run
//! loop makes them and comes back) and reads the height offset
//!
//! &nbsp;&nbsp;Δh = (m − m<sub>0</sub>) / k,
//!
//! refusing the convergence as [`Outcome::Untrusted`] where
//! |Δh| > [`ParallaxConfig::max_height_error`], or where a probe's view
//! shows no part or a part cut by the border. A run that converges pays
//! two images and three motions.
//!
//! The same two views check the turn. The servo reads its turn from the
//! silhouette's pattern (the moment axis or the eigenspace code, §5),
//! which a blur or a stain changes unevenly: a defocused cube settles
//! 0.6° off, converged by its own judgement. The directions of the
//! part's straight edges do not move with either
//! ([`EdgeMoments`]: the phase of the n-fold
//! moment of the outer outline's gradient). So at teaching the check
//! also keeps the probe views' edge moments at the goal and fits their
//! turn over the servo's teaching views against the views' tool turns θ
//! (the same linear fit, in the θ coefficient: no camera model), for the
//! fold n ∈ {2, 4, 6} that reads θ most precisely ([`YawReading`]); a part
//! whose edges read no fold well enough (a disc) holds none. At a
//! convergence the mean of the two views' turns from the goal's, over the
//! slope, reads the tool's turn offset, and beyond
//! [`ParallaxConfig::max_yaw_error`] the convergence is refused as
//! [`Outcome::Untrusted`] too.
//!
//! # Example
//!
//! Taught on the simulator-free planar cell from views at eight heights
//! and the two probes at its goal; the goal is confirmed, a pose 2 mm
//! higher (where a biased area would have left the tool) is not.
//!
//! ```
//! use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
//! use eyeinhand::servo::{
//!     Arm, EncoderConfig, Guard, GuardInput, HandCamera, Outcome, ParallaxConfig,
//!     ParallaxTeacher, StateEncoder,
//! };
//! use eyeinhand::vision::Preprocessor;
//! use nalgebra::Isometry3;
//!
//! let mut cell = PlanarCell::new(PlanarCellConfig::default())?;
//! let goal = cell.goal_pose();
//! let encoder = StateEncoder::teach(&mut cell, Preprocessor::default(), &EncoderConfig::default())?;
//! let mut teacher = ParallaxTeacher::new(&encoder, ParallaxConfig::default())?;
//! for k in 0..8 {
//!     // Views above and below the goal, as a teaching sweep visits them
//!     // (the tool's z points down: a higher view is a negative z).
//!     let dz = 0.002 * f64::from(k) - 0.007;
//!     cell.place_tool(ToolPose { height: goal.height - dz, ..goal })?;
//!     let image = cell.grab()?;
//!     let (silhouette, state) = encoder.observe(&image)?;
//!     teacher.add_design_view(&image, &silhouette, &state.expect("in view"), [0.0, 0.0, dz, 0.0])?;
//! }
//! cell.place_tool(goal)?;
//! for probe in teacher.probes() {
//!     cell.move_tool(&probe)?;
//!     teacher.add(&cell.grab()?)?;
//!     cell.place_tool(goal)?;
//! }
//! let mut guard = teacher.finish()?;
//!
//! // The guard's verdict at a pose: its probes made there, as the run loop makes them.
//! let mut verdict = |cell: &mut PlanarCell, pose: ToolPose| -> Result<_, Box<dyn std::error::Error>> {
//!     cell.place_tool(pose)?;
//!     let views = guard
//!         .probes()
//!         .iter()
//!         .map(|p| {
//!             cell.place_tool(pose)?;
//!             cell.move_tool(p)?;
//!             let image = cell.grab()?;
//!             let (silhouette, state) = encoder.observe(&image)?;
//!             Ok((image, silhouette, state))
//!         })
//!         .collect::<Result<Vec<_>, Box<dyn std::error::Error>>>()?;
//!     let still = Isometry3::identity();
//!     let inputs: Vec<GuardInput<'_>> = views
//!         .iter()
//!         .map(|(image, silhouette, state)| GuardInput {
//!             index: 1,
//!             image,
//!             silhouette,
//!             state: state.as_ref(),
//!             travelled: &still,
//!         })
//!         .collect();
//!     Ok(guard.verify(&inputs[0], &inputs))
//! };
//! assert_eq!(verdict(&mut cell, goal)?, None);
//! let higher = ToolPose { height: goal.height + 0.002, ..goal };
//! assert_eq!(verdict(&mut cell, higher)?, Some(Outcome::Untrusted));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::engine::{Guard, GuardInput};
use super::{Outcome, ServoError, State, StateEncoder, ToolMotion};
use crate::vision::{
    Background, EdgeMoments, FOLDS, Mask, Threshold, WhiteBalance, subpixel_coverage,
};
use image::RgbImage;
use nalgebra::{DMatrix, DVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The teaching images of a [`ParallaxTeacher`]: the probe pair at the
/// goal.
pub const PARALLAX_VIEWS: usize = 2;

/// Teaching views with their perturbations that a [`ParallaxTeacher`]
/// needs at least, for its fit of the scale in the four perturbations.
pub const MIN_DESIGN_VIEWS: usize = 6;

/// The strength ([`EdgeMoments::strength`]) a fold's goal moment needs at
/// both probe views for its edges to read the turn: 0.2, well above a
/// disc's (a notch or a hole's rim gives a few hundredths).
pub const MIN_EDGE_STRENGTH: f64 = 0.2;

/// How a [`ParallaxCheck`] probes and how strict it is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ParallaxConfig {
    /// The sideways probe, metres: the tool visits ±`probe` along its y.
    /// Finite, in (0, 10 mm]. Default 4 mm: the image shifts by about
    /// 27 pixels between the two views with the default camera, so a
    /// sub-pixel centre's hundredths of a pixel read tenths of a
    /// millimetre of height, and the probes stay inside the safety
    /// envelope around a converged coarse start.
    pub probe: f64,
    /// The height offset, metres, beyond which a convergence is refused.
    /// Finite and > 0. Default 0.3 mm: inside the 0.5 mm a grasp allows,
    /// by more than the reading's noise.
    pub max_height_error: f64,
    /// The turn, radians, beyond which a convergence is refused, where the
    /// part's edges read one ([`YawReading`]). Finite, in (0, π]. Default
    /// 0.3°: inside the 0.5° a grasp allows, by more than the reading's
    /// noise.
    pub max_yaw_error: f64,
}

impl Default for ParallaxConfig {
    fn default() -> Self {
        Self {
            probe: 0.004,
            max_height_error: 0.3e-3,
            max_yaw_error: 0.3f64.to_radians(),
        }
    }
}

impl ParallaxConfig {
    /// Checks each value's range.
    pub fn validate(&self) -> Result<(), ServoError> {
        let checks = [
            (
                "parallax probe",
                self.probe,
                0.010,
                "finite, > 0 and <= 0.010",
            ),
            (
                "parallax max_height_error",
                self.max_height_error,
                f64::MAX,
                "finite and > 0",
            ),
            (
                "parallax max_yaw_error",
                self.max_yaw_error,
                std::f64::consts::PI,
                "finite, > 0 and <= pi",
            ),
        ];
        for (name, value, max, expected) in checks {
            if !(value.is_finite() && value > 0.0 && value <= max) {
                return Err(ServoError::InvalidConfig {
                    name,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// The guard of the module docs: a converged height confirmed by the
/// parallax of a sideways test motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ParallaxData", into = "ParallaxData")]
pub struct ParallaxCheck {
    data: ParallaxData,
}

/// What a [`ParallaxCheck`] saves; checked on load as when taught.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ParallaxData {
    config: ParallaxConfig,
    /// The front end's mean-filter radius and threshold, for the coverage.
    radius: u32,
    threshold: Threshold,
    /// The encoder's white balance, applied before the coverage is read.
    balance: Option<WhiteBalance>,
    /// The table the front end learned, taken out of each view before the
    /// coverage is read, as the state encoder does: on a colourful table
    /// every table pixel would otherwise pass the coverage's low cut.
    /// Checks saved without it read as before (`Learn`: the image as it
    /// is).
    #[serde(default)]
    background: Background,
    /// The unit direction of the goal's shift in the image.
    direction: [f64; 2],
    /// The goal's shift along it, pixels.
    shift: f64,
    /// The shift's change per metre of height offset (tool z), pixels.
    per_height: f64,
    /// The edges' turn at the probes, where the part's edges read one.
    /// Checks saved without it judge the height only.
    #[serde(default)]
    yaw: Option<YawReading>,
}

/// The second reading of the part's turn a [`ParallaxCheck`] holds: the
/// probe views' edge moments ([`EdgeMoments`]) at the goal, for the fold
/// that read the teaching views' turns most precisely.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct YawReading {
    /// The index in [`FOLDS`] of the fold read.
    pub fold: usize,
    /// The goal's moment of that fold at the +probe view, (re, im).
    pub plus: [f64; 2],
    /// The same at the −probe view.
    pub minus: [f64; 2],
    /// The reading's turn per radian of the tool's turn (θ), fitted over
    /// the teaching views; about ±1.
    pub per_yaw: f64,
    /// The fit's residual, radians of tool turn (root mean square).
    pub spread: f64,
}

impl YawReading {
    /// Whether its values are in range: a fold of [`FOLDS`], moments
    /// finite and not 0, a slope between 0.2 and 5 in size, a finite
    /// spread.
    fn valid(&self) -> bool {
        let moment = |m: &[f64; 2]| m.iter().all(|v| v.is_finite()) && m[0].hypot(m[1]) > 0.0;
        self.fold < FOLDS.len()
            && moment(&self.plus)
            && moment(&self.minus)
            && self.per_yaw.is_finite()
            && (0.2..=5.0).contains(&self.per_yaw.abs())
            && self.spread.is_finite()
            && self.spread >= 0.0
    }

    /// The moments of this fold, as [`EdgeMoments`] with only it set.
    fn reference(&self, m: [f64; 2]) -> EdgeMoments {
        let mut moments = [[0.0; 2]; 3];
        moments[self.fold] = m;
        EdgeMoments {
            weight: 1.0,
            moments,
        }
    }
}

impl TryFrom<ParallaxData> for ParallaxCheck {
    type Error = ServoError;
    fn try_from(data: ParallaxData) -> Result<Self, ServoError> {
        data.config.validate()?;
        if data.radius > crate::vision::MAX_MEAN_RADIUS {
            return Err(ServoError::InvalidConfig {
                name: "parallax radius",
                value: f64::from(data.radius),
                expected: "at most vision::MAX_MEAN_RADIUS",
            });
        }
        let norm = Vector2::from(data.direction).norm();
        // A shift of under a pixel, or a change of it with height under a
        // thousandth of a pixel per millimetre, reads no height.
        let valid = (norm - 1.0).abs() < 1e-6
            && data.shift.is_finite()
            && data.shift >= 1.0
            && data.per_height.is_finite()
            && data.per_height.abs() >= 1.0
            && data.per_height.abs() <= 1e9
            && data.yaw.is_none_or(|y| y.valid());
        if !valid {
            return Err(ServoError::Corrupt(
                "parallax check: a taught value is not finite or out of range".into(),
            ));
        }
        Ok(Self { data })
    }
}

impl From<ParallaxCheck> for ParallaxData {
    fn from(g: ParallaxCheck) -> Self {
        g.data
    }
}

/// The probes along the tool's y: +p, then −p.
fn pair(probe: f64) -> [ToolMotion; 2] {
    [probe, -probe].map(|y| ToolMotion {
        translation: Vector3::new(0.0, y, 0.0),
        rotation: Vector3::zeros(),
    })
}

/// How a view's part centre is read.
#[derive(Debug, Clone, Copy)]
struct Reader<'a> {
    radius: u32,
    threshold: &'a Threshold,
    balance: Option<&'a WhiteBalance>,
    background: Background,
}

impl Reader<'_> {
    /// The sub-pixel centre of `silhouette` in `image` and its coverage's
    /// edge moments; `None` without a part.
    fn read(
        &self,
        image: &RgbImage,
        silhouette: &Mask,
    ) -> Result<Option<(Vector2<f64>, EdgeMoments)>, ServoError> {
        let balanced = self.balance.and_then(|b| b.apply(image));
        let image = balanced.as_ref().unwrap_or(image);
        let neutral = self.background.neutralise(image);
        let coverage = subpixel_coverage(&neutral, silhouette, self.radius, self.threshold)?;
        Ok(coverage
            .centroid()
            .map(|c| (c.coords, EdgeMoments::of(&coverage))))
    }
}

impl ParallaxCheck {
    /// How it probes and how strict it is.
    pub fn config(&self) -> &ParallaxConfig {
        &self.data.config
    }

    /// The second reading of the turn it holds; `None` where the part's
    /// edges read none (a disc, a part without one dominant fold).
    pub fn yaw_reading(&self) -> Option<&YawReading> {
        self.data.yaw.as_ref()
    }

    /// The height offset, metres (tool z, the sign of the teaching views' perturbations),
    /// that the views at the two probes from a pose read: `None` where a
    /// view shows no part.
    pub fn height_offset(
        &self,
        plus: (&RgbImage, &Mask),
        minus: (&RgbImage, &Mask),
    ) -> Result<Option<f64>, ServoError> {
        Ok(self.offsets(plus, minus)?.map(|o| o.0))
    }

    /// The turn, radians of tool θ (the sign of the teaching views'
    /// perturbations), that the part's edges in the views at the two
    /// probes from a pose read against the goal's: `None` where a view
    /// shows no part or the check holds no [`YawReading`].
    pub fn yaw_offset(
        &self,
        plus: (&RgbImage, &Mask),
        minus: (&RgbImage, &Mask),
    ) -> Result<Option<f64>, ServoError> {
        Ok(self.offsets(plus, minus)?.and_then(|o| o.1))
    }

    /// The height offset and the turn the probe views read.
    fn offsets(
        &self,
        plus: (&RgbImage, &Mask),
        minus: (&RgbImage, &Mask),
    ) -> Result<Option<(f64, Option<f64>)>, ServoError> {
        let d = &self.data;
        let reader = Reader {
            radius: d.radius,
            threshold: &d.threshold,
            balance: d.balance.as_ref(),
            background: d.background,
        };
        let (Some((a, ma)), Some((b, mb))) =
            (reader.read(plus.0, plus.1)?, reader.read(minus.0, minus.1)?)
        else {
            return Ok(None);
        };
        let m = (a - b).dot(&Vector2::from(d.direction));
        let height = (m - d.shift) / d.per_height;
        let yaw = d.yaw.and_then(|y| {
            let p = ma.turn_from(&y.reference(y.plus), y.fold)?;
            let q = mb.turn_from(&y.reference(y.minus), y.fold)?;
            Some(0.5 * (p + q) / y.per_yaw)
        });
        Ok(Some((height, yaw)))
    }
}

impl Guard for ParallaxCheck {
    fn probes(&self) -> Vec<ToolMotion> {
        pair(self.data.config.probe).to_vec()
    }

    fn verify(&mut self, _at: &GuardInput<'_>, probed: &[GuardInput<'_>]) -> Option<Outcome> {
        let [plus, minus] = probed else {
            return Some(Outcome::Untrusted);
        };
        let cut = |v: &GuardInput<'_>| v.state.is_none_or(|s| s.touches_border);
        if cut(plus) || cut(minus) {
            return Some(Outcome::Untrusted);
        }
        let c = &self.data.config;
        match self.offsets(
            (plus.image, plus.silhouette),
            (minus.image, minus.silhouette),
        ) {
            Ok(Some((dh, turn)))
                if dh.abs() <= c.max_height_error
                    && (self.data.yaw.is_none()
                        || turn.is_some_and(|t| t.abs() <= c.max_yaw_error)) =>
            {
                None
            }
            _ => Some(Outcome::Untrusted),
        }
    }
}

/// Teaches a [`ParallaxCheck`]: the servo's teaching views with their
/// perturbations ([`add_design_view`](Self::add_design_view)), and the
/// views at its [`probes`](Self::probes), each from the goal
/// ([`add`](Self::add)).
#[derive(Debug)]
pub struct ParallaxTeacher<'e> {
    encoder: &'e StateEncoder,
    config: ParallaxConfig,
    /// The probe views' centres and edge moments.
    centres: Vec<(Vector2<f64>, EdgeMoments)>,
    /// The teaching views' perturbations (x, y, z, θ), scale changes and
    /// edge moments.
    design: Vec<([f64; 4], f64, EdgeMoments)>,
}

impl<'e> ParallaxTeacher<'e> {
    /// A teacher for the servo of `encoder`, probing as `config` says.
    pub fn new(encoder: &'e StateEncoder, config: ParallaxConfig) -> Result<Self, ServoError> {
        config.validate()?;
        Ok(Self {
            encoder,
            config,
            centres: Vec::with_capacity(PARALLAX_VIEWS),
            design: Vec::new(),
        })
    }

    /// The probe pair, each a motion from the goal: +probe, then −probe
    /// along the tool's y.
    pub fn probes(&self) -> Vec<ToolMotion> {
        pair(self.config.probe).to_vec()
    }

    /// Adds one teaching view: its image, the silhouette and state the
    /// encoder read from it, and the perturbation (x, y, z in metres, θ in
    /// radians, in the tool frame) it was taken at. A state or
    /// perturbation that is not finite, or a view without a part, is
    /// skipped. Errors: the front end's.
    pub fn add_design_view(
        &mut self,
        image: &RgbImage,
        silhouette: &Mask,
        state: &State,
        perturbation: [f64; 4],
    ) -> Result<(), ServoError> {
        let scale = (state.area / self.encoder.goal().area).sqrt() - 1.0;
        if scale.is_finite()
            && perturbation.iter().all(|v| v.is_finite())
            && let Some((_, moments)) = self.reader().read(image, silhouette)?
        {
            self.design.push((perturbation, scale, moments));
        }
        Ok(())
    }

    /// How the encoder's views are read.
    fn reader(&self) -> Reader<'e> {
        let front = self.encoder.front_end().config();
        Reader {
            radius: front.radius,
            threshold: &front.threshold,
            balance: self.encoder.balance(),
            background: front.background,
        }
    }

    /// Adds the next probe view. Errors: more views than
    /// [`probes`](Self::probes), a view without a part or at the border
    /// ([`ServoError::OutOfView`]: teach a smaller probe), and the front
    /// end's errors.
    pub fn add(&mut self, image: &RgbImage) -> Result<(), ServoError> {
        if self.centres.len() >= PARALLAX_VIEWS {
            return Err(ServoError::Corrupt(format!(
                "parallax teaching: more than {PARALLAX_VIEWS} probe views"
            )));
        }
        let (silhouette, state) = self.encoder.observe(image)?;
        if state.is_none_or(|s| s.touches_border) {
            return Err(ServoError::OutOfView);
        }
        let read = self
            .reader()
            .read(image, &silhouette)?
            .ok_or(ServoError::OutOfView)?;
        self.centres.push(read);
        Ok(())
    }

    /// The least-squares fit of `value` over the teaching views in 1, x,
    /// y, z, θ: the coefficients and the residual's root mean square.
    fn fit(&self, value: &[f64]) -> Option<(DVector<f64>, f64)> {
        let n = self.design.len();
        if n < MIN_DESIGN_VIEWS || value.len() != n {
            return None;
        }
        let a = DMatrix::from_fn(n, 5, |r, c| match c {
            0 => 1.0,
            c => self.design[r].0[c - 1],
        });
        let b = DVector::from_column_slice(value);
        let x = a.clone().svd(true, true).solve(&b, 1e-12).ok()?;
        let rms = ((&a * &x - b).norm_squared() / n as f64).sqrt();
        Some((x, rms))
    }

    /// The scale change per metre of tool z over the teaching views: the z
    /// coefficient of the fit of the scale.
    fn scale_per_height(&self) -> Option<f64> {
        let scales: Vec<f64> = self.design.iter().map(|d| d.1).collect();
        Some(self.fit(&scales)?.0[3])
    }

    /// The edges' reading of the turn: for each fold whose goal moment is
    /// strong at both probe views, the teaching views' turns from the
    /// +probe's fitted in 1, x, y, z, θ; the fold whose fit reads the
    /// tool's turn most precisely (the residual over the slope), where that
    /// is under a third of the bound.
    fn yaw_reading(&self) -> Option<YawReading> {
        let [(_, plus), (_, minus)] = self.centres.as_slice() else {
            return None;
        };
        (0..FOLDS.len())
            .filter(|&f| plus.strength(f).min(minus.strength(f)) >= MIN_EDGE_STRENGTH)
            .filter_map(|fold| {
                let turns = self
                    .design
                    .iter()
                    .map(|d| d.2.turn_from(plus, fold))
                    .collect::<Option<Vec<f64>>>()?;
                let (x, rms) = self.fit(&turns)?;
                let reading = YawReading {
                    fold,
                    plus: plus.moments[fold],
                    minus: minus.moments[fold],
                    per_yaw: x[4],
                    spread: rms / x[4].abs(),
                };
                reading.valid().then_some(reading)
            })
            .filter(|r| r.spread <= self.config.max_yaw_error)
            .min_by(|a, b| a.spread.total_cmp(&b.spread))
    }

    /// The guard. Errors: fewer probe views than [`probes`](Self::probes),
    /// fewer than [`MIN_DESIGN_VIEWS`] teaching views, or a shift that
    /// reads no height (under a pixel, or a scale unchanged by height):
    /// [`ServoError::Corrupt`].
    pub fn finish(self) -> Result<ParallaxCheck, ServoError> {
        let c = &self.centres;
        if c.len() != PARALLAX_VIEWS {
            return Err(ServoError::Corrupt(format!(
                "parallax teaching: {} of {PARALLAX_VIEWS} probe views",
                c.len()
            )));
        }
        let k = self.scale_per_height().ok_or_else(|| {
            ServoError::Corrupt(format!(
                "parallax teaching: fewer than {MIN_DESIGN_VIEWS} teaching views"
            ))
        })?;
        let yaw = self.yaw_reading();
        let goal = c[0].0 - c[1].0;
        let norm = goal.norm();
        let direction = if norm > 0.0 { goal / norm } else { goal };
        let front = self.encoder.front_end().config();
        ParallaxCheck::try_from(ParallaxData {
            config: self.config,
            radius: front.radius,
            threshold: front.threshold,
            balance: self.encoder.balance().copied(),
            background: front.background,
            direction: [direction.x, direction.y],
            shift: norm,
            per_height: norm * k,
            yaw,
        })
    }
}

#[cfg(test)]
mod tests;
