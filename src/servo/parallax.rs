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
//! projected on the shift's direction), and the same shift at heights ±l
//! about the goal: its change k per metre of height, no camera model
//! needed. When the servo and its other guards judge a view converged,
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
//! Taught on the simulator-free planar cell at its goal; the goal is
//! confirmed, a pose 2 mm higher (where a biased area would have left the
//! tool) is not.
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
use super::{Outcome, ServoError, StateEncoder, ToolMotion};
use crate::vision::{Mask, Threshold, WhiteBalance, subpixel_coverage};
use image::RgbImage;
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The teaching views of a [`ParallaxTeacher`]: the probe pair at the
/// goal's height and at ±lift.
pub const PARALLAX_VIEWS: usize = 6;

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
    /// The height steps of teaching, metres: the shift is taught at the
    /// goal and ±`lift` about it. Finite, in (0, 20 mm]. Default 3 mm.
    pub lift: f64,
    /// The height offset, metres, beyond which a convergence is refused.
    /// Finite and > 0. Default 0.3 mm: inside the 0.5 mm a grasp allows,
    /// by more than the reading's noise.
    pub max_height_error: f64,
}

impl Default for ParallaxConfig {
    fn default() -> Self {
        Self {
            probe: 0.004,
            lift: 0.003,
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
                "parallax lift",
                self.lift,
                0.020,
                "finite, > 0 and <= 0.020",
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

/// The probes along the tool's y at height offset `z`: +p, then −p.
fn pair(probe: f64, z: f64) -> [ToolMotion; 2] {
    [probe, -probe].map(|y| ToolMotion {
        translation: Vector3::new(0.0, y, z),
        rotation: Vector3::zeros(),
    })
}

/// How a view's part centre is read.
#[derive(Debug, Clone, Copy)]
struct Reader<'a> {
    radius: u32,
    threshold: &'a Threshold,
    balance: Option<&'a WhiteBalance>,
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
        let coverage = subpixel_coverage(image, silhouette, self.radius, self.threshold)?;
        Ok(coverage.centroid().map(|c| c.coords))
    }
}

impl ParallaxCheck {
    /// How it probes and how strict it is.
    pub fn config(&self) -> &ParallaxConfig {
        &self.data.config
    }

    /// The height offset, metres (tool z, the sign of the taught lift),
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
        pair(self.data.config.probe, 0.0).to_vec()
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

/// Teaches a [`ParallaxCheck`] at the goal: the views at its
/// [`probes`](Self::probes), each from the goal, added in order.
#[derive(Debug)]
pub struct ParallaxTeacher<'e> {
    encoder: &'e StateEncoder,
    config: ParallaxConfig,
    centres: Vec<Vector2<f64>>,
}

impl<'e> ParallaxTeacher<'e> {
    /// A teacher for the servo of `encoder`, probing as `config` says.
    pub fn new(encoder: &'e StateEncoder, config: ParallaxConfig) -> Result<Self, ServoError> {
        config.validate()?;
        Ok(Self {
            encoder,
            config,
            centres: Vec::with_capacity(PARALLAX_VIEWS),
        })
    }

    /// The teaching views, each a motion from the goal: the probe pair at
    /// the goal's height, then at −lift and +lift.
    pub fn probes(&self) -> Vec<ToolMotion> {
        let (p, l) = (self.config.probe, self.config.lift);
        [0.0, -l, l].into_iter().flat_map(|z| pair(p, z)).collect()
    }

    /// Adds the next teaching view. Errors: more views than
    /// [`probes`](Self::probes), a view without a part or at the border
    /// ([`ServoError::OutOfView`]: teach a smaller probe), and the front
    /// end's errors.
    pub fn add(&mut self, image: &RgbImage) -> Result<(), ServoError> {
        if self.centres.len() >= PARALLAX_VIEWS {
            return Err(ServoError::Corrupt(
                "parallax teaching: more than 6 views".into(),
            ));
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
        };
        let centre = reader
            .centre(image, &silhouette)?
            .ok_or(ServoError::OutOfView)?;
        self.centres.push(centre);
        Ok(())
    }

    /// The guard. Errors: fewer views than [`probes`](Self::probes), or a
    /// shift that reads no height (under a pixel, or unchanged by the
    /// lift): [`ServoError::Corrupt`].
    pub fn finish(self) -> Result<ParallaxCheck, ServoError> {
        let c = &self.centres;
        if c.len() != PARALLAX_VIEWS {
            return Err(ServoError::Corrupt(format!(
                "parallax teaching: {} of {PARALLAX_VIEWS} views",
                c.len()
            )));
        }
        let goal = c[0] - c[1];
        let norm = goal.norm();
        let direction = if norm > 0.0 { goal / norm } else { goal };
        let lower = (c[2] - c[3]).dot(&direction);
        let upper = (c[4] - c[5]).dot(&direction);
        let front = self.encoder.front_end().config();
        ParallaxCheck::try_from(ParallaxData {
            config: self.config,
            radius: front.radius,
            threshold: front.threshold,
            balance: self.encoder.balance().copied(),
            direction: [direction.x, direction.y],
            shift: norm,
            per_height: (upper - lower) / (2.0 * self.config.lift),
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
        // a pose 1 mm higher reads about −1 mm of tool z (the linear
        // model of the taught ±3 mm reads it within a quarter), sideways
        // offsets and turns within the servo's tolerance read none.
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
        assert!(
            servo
                .guards
                .iter()
                .any(|g| matches!(g, crate::servo::GuardKind::Parallax(_)))
        );
        let without = {
            let mut s = servo.clone();
            let mut kept = crate::servo::Guards::new();
            for g in servo.guards.iter() {
                if !matches!(g, crate::servo::GuardKind::Parallax(_)) {
                    kept.push(g.clone());
                }
            }
            s.guards = kept;
            s
        };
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
        // Two probe images, and the tool back where it converged.
        assert_eq!(probed.images, plain.images + 2);
        let back = cell.tool_pose();
        assert!((back.x - end.x).abs() < 1e-9 && (back.y - end.y).abs() < 1e-9);
        assert!((back.height - end.height).abs() < 1e-9);
    }

    #[test]
    fn bad_configurations_and_corrupt_saved_checks_are_refused() {
        for bad in [
            ParallaxConfig {
                probe: 0.0,
                ..ParallaxConfig::default()
            },
            ParallaxConfig {
                probe: 0.02,
                ..ParallaxConfig::default()
            },
            ParallaxConfig {
                lift: f64::NAN,
                ..ParallaxConfig::default()
            },
            ParallaxConfig {
                max_height_error: -1.0,
                ..ParallaxConfig::default()
            },
        ] {
            assert!(matches!(
                bad.validate(),
                Err(ServoError::InvalidConfig { .. })
            ));
        }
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
            assert!(
                serde_json::from_value::<ParallaxCheck>(corrupt).is_err(),
                "{field}"
            );
        }
        // A teacher takes six views, no more, and finishes on six only.
        let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
        let image = cell.grab().unwrap();
        let mut teacher = ParallaxTeacher::new(&encoder, ParallaxConfig::default()).unwrap();
        teacher.add(&image).unwrap();
        let mut short = ParallaxTeacher::new(&encoder, ParallaxConfig::default()).unwrap();
        short.add(&image).unwrap();
        assert!(matches!(short.finish(), Err(ServoError::Corrupt(_))));
        for _ in 1..PARALLAX_VIEWS {
            teacher.add(&image).unwrap();
        }
        assert!(matches!(teacher.add(&image), Err(ServoError::Corrupt(_))));
        // Six views of one pose: no shift, no height reading.
        assert!(matches!(teacher.finish(), Err(ServoError::Corrupt(_))));
    }
}
