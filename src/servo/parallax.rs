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
//!     let (_, state) = encoder.observe(&cell.grab()?)?;
//!     teacher.add_design_view(&state.expect("in view"), [0.0, 0.0, dz, 0.0]);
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
use crate::vision::{Background, Mask, Threshold, WhiteBalance, subpixel_coverage};
use image::RgbImage;
use nalgebra::{DMatrix, DVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The teaching images of a [`ParallaxTeacher`]: the probe pair at the
/// goal.
pub const PARALLAX_VIEWS: usize = 2;

/// Teaching views with their perturbations that a [`ParallaxTeacher`]
/// needs at least, for its fit of the scale in the four perturbations.
pub const MIN_DESIGN_VIEWS: usize = 6;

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
}

impl Default for ParallaxConfig {
    fn default() -> Self {
        Self {
            probe: 0.004,
            max_height_error: 0.3e-3,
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
            && data.per_height.abs() <= 1e9;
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
    /// The sub-pixel centre of `silhouette` in `image`; `None` without a
    /// part.
    fn centre(
        &self,
        image: &RgbImage,
        silhouette: &Mask,
    ) -> Result<Option<Vector2<f64>>, ServoError> {
        let balanced = self.balance.and_then(|b| b.apply(image));
        let image = balanced.as_ref().unwrap_or(image);
        let neutral = self.background.neutralise(image);
        let coverage = subpixel_coverage(&neutral, silhouette, self.radius, self.threshold)?;
        Ok(coverage.centroid().map(|c| c.coords))
    }
}

impl ParallaxCheck {
    /// How it probes and how strict it is.
    pub fn config(&self) -> &ParallaxConfig {
        &self.data.config
    }

    /// The height offset, metres (tool z, the sign of the teaching views' perturbations),
    /// that the views at the two probes from a pose read: `None` where a
    /// view shows no part.
    pub fn height_offset(
        &self,
        plus: (&RgbImage, &Mask),
        minus: (&RgbImage, &Mask),
    ) -> Result<Option<f64>, ServoError> {
        let d = &self.data;
        let reader = Reader {
            radius: d.radius,
            threshold: &d.threshold,
            balance: d.balance.as_ref(),
            background: d.background,
        };
        let (Some(a), Some(b)) = (
            reader.centre(plus.0, plus.1)?,
            reader.centre(minus.0, minus.1)?,
        ) else {
            return Ok(None);
        };
        let m = (a - b).dot(&Vector2::from(d.direction));
        Ok(Some((m - d.shift) / d.per_height))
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
        match self.height_offset(
            (plus.image, plus.silhouette),
            (minus.image, minus.silhouette),
        ) {
            Ok(Some(dh)) if dh.abs() <= self.data.config.max_height_error => None,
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
    /// The probe views' centres.
    centres: Vec<Vector2<f64>>,
    /// The teaching views' perturbations (x, y, z, θ) and scale changes.
    design: Vec<([f64; 4], f64)>,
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

    /// Adds one teaching view's state, coded by the encoder, with the
    /// perturbation (x, y, z in metres, θ in radians, in the tool frame)
    /// it was taken at. A state or perturbation that is not finite is
    /// skipped.
    pub fn add_design_view(&mut self, state: &State, perturbation: [f64; 4]) {
        let scale = (state.area / self.encoder.goal().area).sqrt() - 1.0;
        if scale.is_finite() && perturbation.iter().all(|v| v.is_finite()) {
            self.design.push((perturbation, scale));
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
        let front = self.encoder.front_end().config();
        let reader = Reader {
            radius: front.radius,
            threshold: &front.threshold,
            balance: self.encoder.balance(),
            background: front.background,
        };
        let centre = reader
            .centre(image, &silhouette)?
            .ok_or(ServoError::OutOfView)?;
        self.centres.push(centre);
        Ok(())
    }

    /// The scale change per metre of tool z over the teaching views: the z
    /// coefficient of a least-squares fit of the scale in 1, x, y, z, θ.
    fn scale_per_height(&self) -> Option<f64> {
        let n = self.design.len();
        if n < MIN_DESIGN_VIEWS {
            return None;
        }
        let a = DMatrix::from_fn(n, 5, |r, c| match c {
            0 => 1.0,
            c => self.design[r].0[c - 1],
        });
        let b = DVector::from_fn(n, |r, _| self.design[r].1);
        let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
        Some(x[3])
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
        let goal = c[0] - c[1];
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
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
    use crate::servo::{Arm, EncoderConfig, HandCamera, SupervisedConfig, SupervisedServo};
    use crate::vision::Preprocessor;

    /// The planar cell at its goal, its encoder and a guard taught there.
    fn taught() -> (PlanarCell, StateEncoder, ParallaxCheck) {
        let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
        let goal = cell.goal_pose();
        let encoder = StateEncoder::teach(
            &mut cell,
            Preprocessor::default(),
            &EncoderConfig::default(),
        )
        .unwrap();
        let mut teacher = ParallaxTeacher::new(&encoder, ParallaxConfig::default()).unwrap();
        for k in 0..8 {
            // The tool's z points down: a higher view is a negative z.
            let dz = 0.002 * f64::from(k) - 0.007;
            let dx = 0.001 * f64::from(k % 3);
            cell.place_tool(ToolPose {
                height: goal.height - dz,
                x: goal.x + dx,
                ..goal
            })
            .unwrap();
            let (_, state) = encoder.observe(&cell.grab().unwrap()).unwrap();
            teacher.add_design_view(&state.unwrap(), [dx, 0.0, dz, 0.0]);
        }
        cell.place_tool(goal).unwrap();
        for probe in teacher.probes() {
            cell.move_tool(&probe).unwrap();
            teacher.add(&cell.grab().unwrap()).unwrap();
            cell.place_tool(goal).unwrap();
        }
        let guard = teacher.finish().unwrap();
        (cell, encoder, guard)
    }

    /// The height offset the guard reads at `pose`.
    fn offset(
        cell: &mut PlanarCell,
        encoder: &StateEncoder,
        g: &ParallaxCheck,
        pose: ToolPose,
    ) -> f64 {
        let views: Vec<_> = g
            .probes()
            .iter()
            .map(|p| {
                cell.place_tool(pose).unwrap();
                cell.move_tool(p).unwrap();
                let image = cell.grab().unwrap();
                let (silhouette, _) = encoder.observe(&image).unwrap();
                (image, silhouette)
            })
            .collect();
        g.height_offset((&views[0].0, &views[0].1), (&views[1].0, &views[1].1))
            .unwrap()
            .unwrap()
    }

    #[test]
    fn the_parallax_reads_the_height_offset_the_outline_cannot() {
        let (mut cell, encoder, guard) = taught();
        let goal = cell.goal_pose();
        assert!(offset(&mut cell, &encoder, &guard, goal).abs() < 1e-5);
        // The cell's height is up from the table and the tool's z down:
        // a pose 1 mm higher reads about −1 mm of tool z (within a
        // quarter), sideways offsets and turns within the servo's
        // tolerance read none.
        for (dh, dx, angle) in [(0.001, 0.0, 0.0), (-0.0007, 0.0, 0.0), (0.0, 0.0003, 0.003)] {
            let pose = ToolPose {
                x: goal.x + dx,
                height: goal.height + dh,
                angle: goal.angle + angle,
                ..goal
            };
            let read = offset(&mut cell, &encoder, &guard, pose);
            assert!(
                (read + dh).abs() <= 0.25 * dh.abs() + 0.05e-3,
                "{dh}: read {read}"
            );
        }
    }

    #[test]
    fn a_converged_run_is_confirmed_by_its_probes_and_ends_where_it_converged() {
        let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
        let goal = cell.goal_pose();
        let config = SupervisedConfig::default();
        let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config).unwrap();
        let is_parallax =
            |g: &crate::servo::GuardKind| matches!(g, crate::servo::GuardKind::Parallax(_));
        assert!(servo.guards.iter().any(is_parallax));
        let mut without = servo.clone();
        without.guards = crate::servo::Guards::new();
        for g in servo.guards.iter().filter(|g| !is_parallax(g)) {
            without.guards.push(g.clone());
        }
        let start = ToolPose {
            x: goal.x + 0.003,
            y: goal.y - 0.002,
            height: goal.height + 0.006,
            angle: goal.angle + 0.1,
        };
        cell.place_tool(start).unwrap();
        let plain = without.run(&mut cell).unwrap();
        let end = cell.tool_pose();
        cell.place_tool(start).unwrap();
        let probed = servo.run(&mut cell).unwrap();
        assert_eq!(plain.outcome, Outcome::Converged);
        assert_eq!(probed.outcome, Outcome::Converged);
        // The same cycles, two probe images besides, and the tool back
        // where it converged.
        assert_eq!(probed.images, plain.images);
        assert_eq!((plain.probe_images, probed.probe_images), (0, 2));
        let back = cell.tool_pose();
        assert!((back.x - end.x).abs() < 1e-9 && (back.y - end.y).abs() < 1e-9);
        assert!((back.height - end.height).abs() < 1e-9);
    }

    #[test]
    fn bad_configurations_and_corrupt_saved_checks_are_refused() {
        for bad in [0.0, 0.02, f64::NAN] {
            let c = ParallaxConfig {
                probe: bad,
                ..ParallaxConfig::default()
            };
            assert!(matches!(
                c.validate(),
                Err(ServoError::InvalidConfig { .. })
            ));
        }
        let c = ParallaxConfig {
            max_height_error: -1.0,
            ..ParallaxConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(ServoError::InvalidConfig { .. })
        ));
        let (_, encoder, guard) = taught();
        let json = serde_json::to_string(&guard).unwrap();
        let back: ParallaxCheck = serde_json::from_str(&json).unwrap();
        assert_eq!(back, guard);
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        for (field, v) in [
            ("shift", serde_json::json!(0.0)),
            ("per_height", serde_json::json!(1e300)),
            ("direction", serde_json::json!([0.0, 0.0])),
            ("radius", serde_json::json!(1000)),
        ] {
            let mut corrupt = value.clone();
            corrupt[field] = v;
            let read = serde_json::from_value::<ParallaxCheck>(corrupt);
            assert!(read.is_err(), "{field}");
        }
        // A teacher takes two probe views, no more, and finishes on two
        // with enough teaching views only.
        let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
        let image = cell.grab().unwrap();
        let state = encoder.observe(&image).unwrap().1.unwrap();
        let teacher = || ParallaxTeacher::new(&encoder, ParallaxConfig::default()).unwrap();
        let mut one = teacher();
        one.add(&image).unwrap();
        assert!(matches!(one.finish(), Err(ServoError::Corrupt(_))));
        let mut undesigned = teacher();
        undesigned.add(&image).unwrap();
        undesigned.add(&image).unwrap();
        assert!(matches!(
            undesigned.add(&image),
            Err(ServoError::Corrupt(_))
        ));
        assert!(matches!(undesigned.finish(), Err(ServoError::Corrupt(_))));
        // Two views of one pose: no shift, no height reading.
        let mut still = teacher();
        for k in 0..MIN_DESIGN_VIEWS {
            still.add_design_view(&state, [0.0, 0.0, 0.001 * k as f64, 0.0]);
        }
        still.add(&image).unwrap();
        still.add(&image).unwrap();
        assert!(matches!(still.finish(), Err(ServoError::Corrupt(_))));
    }
}
