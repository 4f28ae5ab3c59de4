//! The complete task of the paper's §8 (Fig. 15–17): recognise the parts
//! on the table from the overview camera, move approximately above the
//! chosen one, fine-position on it with the hand camera — the other parts
//! clipped from the view — and grasp and lift it.
//!
//! Everything is learned, nothing calibrated:
//!
//! - the **recogniser** ([`Recogniser`]) names the parts from a catalogue
//!   taught from views of each part;
//! - the **coarse map** ([`CoarseMap`]) from overview pixels to tool
//!   motions is fitted to the arm's own motions: each time the arm was
//!   above a part (jogged there by the operator when teaching, or after a
//!   pick's fine-positioning), the part's overview pixel and the arm's
//!   motion from the survey pose there are one sample;
//! - each part's **skill** ([`PartSkill`]) is a [`SupervisedServo`] taught
//!   at its goal pose, with the part's colour learned from the goal view,
//!   and the approach height and gripper opening of that goal.
//!
//! One [`Picker::pick`] call runs the stages on any [`Workcell`]:
//!
//! 1. **survey**: the arm to its survey pose (clear of the overview
//!    camera's view of the table), an overview image, recognition;
//! 2. **choose**: the requested part's detection — a part not on the
//!    table is [`PickError::NotFound`], one the recogniser could not tell
//!    apart from another is [`PickError::Ambiguous`], never a grasp of the
//!    wrong part;
//! 3. **coarse move**: the coarse map's translation to above the part at
//!    the skill's approach height;
//! 4. **orient**: one turn about the tool axis by the orientation the hand
//!    camera's state codes (the servo's learned image Jacobian turns it
//!    into radians), so that any yaw on the table comes within the servo's
//!    taught range;
//! 5. **fine-position**: the skill's servo, with the target selected by
//!    its colour and the goal view's centroid, on hand images whose other
//!    parts — of any colour — are clipped by the places the overview found
//!    them at, mapped through the coarse map and the servo's Jacobian
//!    (Fig. 16; the orient stage's image is clipped too); a `Converged` on
//!    a silhouette whose scale-free shape is not the goal view's
//!    ([`TaughtShape`]: a neighbour merged into it) is
//!    [`Outcome::Untrusted`], never grasped;
//! 6. **grasp**: when the servo converged (or used up its images within
//!    [`GRASP_TOLERANCE`] of the goal view, by its learned Jacobian),
//!    for a skill with a [`Clearance`] turn and slide to a grasp whose
//!    fingers are clear of the other parts in the hand image — for a
//!    symmetric part blocked in that image, also in the views with the
//!    tool turned to the part's alike turns, see [`Clearance`]
//!    ([`PickOutcome::Blocked`] where none is), descend along the approach
//!    axis (less, by [`DESCEND_BACKOFF`] steps, where the arm refuses the
//!    full descent), close, lift;
//! 7. **grasp test** (§9): the test motions of [`GraspTester::check_lifted`]
//!    with the skill's front end, the hand camera and the wrist sensor
//!    (tared before the grasp, gripper empty) — [`PickOutcome::Picked`] only
//!    on the verdict [`GraspVerdict::HeldFirmly`], never from what the cell
//!    believes of the part; any other verdict is
//!    [`PickOutcome::NotHeldFirmly`], with the measurements in
//!    [`PickReport::grasp_check`].
//!
//! Each stage's result is in the [`PickReport`]; how the pick ended is a
//! [`PickOutcome`]. [`Picker::clear`] picks every part of a table, one
//! after another, chosen by given criteria ([`clear`]).
//!
//! ```no_run
//! # fn run<C: eyeinhand::pick::Workcell>(cell: &mut C, picker: &eyeinhand::pick::Picker) -> Result<(), eyeinhand::pick::PickError> {
//! let report = picker.pick(cell, "slat-3-red")?;
//! println!("{}: {:?}", report.part, report.outcome);
//! # Ok(()) }
//! ```

pub mod clear;
pub mod clearance;
mod clip;
mod coarse;
mod force;
mod gripper;
mod hand_error;
pub mod hand_view;
pub mod place;
pub mod placer;
mod skill_servo;
mod turn_bias;
pub mod verdict;

pub use clear::{ClearConfig, ClearReport, Cleared, Criterion, Left, MAX_CLEAR_ROUNDS};
pub use clearance::{
    CLEARANCE_MARGIN, Clearance, GraspChoice, MAX_FINGER, MAX_OPEN_WIDTH, MAX_SLIDE, MAX_SYMMETRY,
};
pub use clip::{SHAPE_TOLERANCE, TaughtShape};
pub use coarse::{
    CoarseMap, CoarseSample, MAX_COARSE_MOTION, MAX_COARSE_PIXEL, MAX_COARSE_SAMPLES,
};
pub use force::{ForceTorqueSensor, Wrench};
pub use gripper::Gripper;
pub use hand_error::HandError;
pub use hand_view::HandView;
pub use place::{MAX_PLACE_STEPS, OverviewCheck, PlaceConfig, PlaceReport, PlacedView, place};
pub use placer::{MAX_REGRASPS, Placer, PlacerConfig, PlacerReport};
pub use skill_servo::SkillServo;
pub use turn_bias::{
    MAX_TURN_GAP, MAX_TURN_MISREADING, MAX_TURN_VIEWS, MIN_TURN_VIEWS, TurnBias, TurnSample,
};
pub use verdict::{GraspCheck, GraspTestConfig, GraspTester, GraspVerdict};

use crate::persist::{self, Persist, PersistError};
use crate::recognise::{Detection, Label, RecogniseError, Recogniser};
use crate::servo::{
    Arm, HandCamera, NoObserver, Observer, Outcome, ParallaxConfig, ServoError, ServoReport,
    SupervisedConfig, SupervisedServo, ToolMotion,
};
use crate::vision::{ColourKey, Preprocessor, Target};
use clip::{Clipped, HandClip};
use image::RgbImage;
use nalgebra::{Point2, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How far from the goal view (across, metres; about the tool axis,
/// radians) a fine-positioning run that used up its images may have ended
/// for the pick still to grasp: 1.5 mm and 2°, well inside the gripper's
/// 5 mm clearance.
pub const GRASP_TOLERANCE: (f64, f64) = (1.5e-3, 0.035);

/// How the descent to the grasp is shortened when the arm refuses it
/// (metres per step, steps): 0.25 mm steps up to 2 mm, the spread of the
/// height a fine-positioning ends at. The descent goes the taught depth
/// and only as much less as the table forces: a slat is grasped 1 mm above
/// its bottom, and some 2 mm higher the fingers, on the top of its 4 mm
/// side, wedge it onto the table instead of lifting it.
pub const DESCEND_BACKOFF: (f64, usize) = (0.25e-3, 8);

/// A cell that can run the whole task: an [`Arm`] with a [`HandCamera`]
/// and a wrist [`ForceTorqueSensor`], an overview camera, a survey pose and
/// a gripper.
pub trait Workcell: Arm + HandCamera + ForceTorqueSensor {
    /// Why the overview camera, the survey move or the gripper failed.
    type CellError: std::error::Error + Send + Sync + 'static;

    /// Moves the tool to the cell's survey pose: pointing down above the
    /// table, clear of the overview camera's view of the parts. Every
    /// coarse motion starts there.
    fn survey(&mut self) -> Result<(), Self::CellError>;

    /// Grabs the overview camera's image of the table.
    fn overview(&mut self) -> Result<RgbImage, Self::CellError>;

    /// Opens the gripper to `width` metres between the jaws.
    fn open_gripper(&mut self, width: f64) -> Result<(), Self::CellError>;

    /// Closes the gripper, lifts and holds; `false` when the gripper
    /// itself knows it holds nothing (a finger closed fully without
    /// meeting anything, or could not close). Whether a part is held is
    /// not the cell's to say: the pick judges it by the grasp test
    /// ([`GraspTester::check_lifted`]).
    fn grasp(&mut self) -> Result<bool, Self::CellError>;

    /// Puts the held part away (into a bin) and opens the gripper.
    fn put_away(&mut self) -> Result<(), Self::CellError>;
}

/// Why a pick could not even start, or the cell failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PickError {
    /// No skill of that name was taught.
    #[error("no skill taught for {0:?}")]
    NotTaught(String),
    /// The requested part is not on the table (no detection names it).
    #[error("{0:?} is not on the table")]
    NotFound(String),
    /// The only detections that could be the requested part could as
    /// well be another: picking would be a guess.
    #[error("{name:?} cannot be told apart from {others:?}")]
    Ambiguous {
        /// The requested part.
        name: String,
        /// The catalogue entries it is confused with.
        others: Vec<String>,
    },
    /// A skill's orientation code repeats `coded` times per turn where the
    /// part repeats `part` times (see [`Clearance::fits`]).
    #[error("{name:?}: the orientation code repeats {coded} times a turn, the part {part} times")]
    Symmetry {
        /// The part.
        name: String,
        /// How often the code repeats per turn.
        coded: u32,
        /// How often the part does.
        part: u32,
    },
    /// The coarse map cannot be fitted or loaded.
    #[error("coarse map: {0}")]
    CoarseMap(String),
    /// The overview recogniser failed.
    #[error(transparent)]
    Recognise(#[from] RecogniseError),
    /// Teaching or running a servo failed.
    #[error(transparent)]
    Servo(#[from] ServoError),
    /// The cell (overview camera, survey move, gripper, hand camera)
    /// failed.
    #[error("cell: {0}")]
    Cell(Box<dyn std::error::Error + Send + Sync>),
}

fn cell_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> PickError {
    PickError::Cell(Box::new(e))
}

/// How a pick ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PickOutcome {
    /// The part was grasped and lifted.
    Picked,
    /// The arm refused the coarse motion (out of reach, joint limits, a
    /// finger into the table): the arm's error, in words.
    Unreachable(String),
    /// The part was not in the hand camera's view after the coarse move,
    /// or left it while servoing.
    LostFromView,
    /// Fine-positioning ended away from the goal view, for this reason.
    NotPositioned(Outcome),
    /// Positioned, but every grasp the skill allows would put a finger
    /// on another part (see [`Clearance`]): not tried.
    Blocked,
    /// Positioned, but the gripper closed on nothing (or could not close).
    GraspFailed,
    /// Closed on something, but the grasp test (§9) did not find the part
    /// held firmly: this verdict (slipping, lost or not grasped), with the
    /// measurements in [`PickReport::grasp_check`]. Whatever is in the
    /// gripper stays there (lifted, closed).
    NotHeldFirmly(GraspVerdict),
}

/// What each stage of one pick did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PickReport {
    /// The requested part.
    pub part: String,
    /// How it ended.
    pub outcome: PickOutcome,
    /// Every detection of the overview image.
    pub detections: Vec<Detection>,
    /// The detection chosen.
    pub chosen: Detection,
    /// The coarse motion from the survey pose.
    pub coarse: ToolMotion,
    /// The turn of the orient stage, radians.
    pub turn: f64,
    /// The fine-positioning run, where it ran (on the hand images with the
    /// target's neighbours clipped); a `Converged` on a silhouette that is
    /// not the skill's [`TaughtShape`] is reported as
    /// [`Outcome::Untrusted`].
    pub servo: Option<ServoReport>,
    /// The grasp chosen clear of the other parts, where the skill has a
    /// [`Clearance`] and the pick got that far.
    pub grasp: Option<GraspChoice>,
    /// The grasp test after the gripper closed on something: what decided
    /// between [`PickOutcome::Picked`] and [`PickOutcome::NotHeldFirmly`].
    #[serde(default)]
    pub grasp_check: Option<GraspCheck>,
    /// The motion that took back the skill's [`TurnBias`] at the
    /// positioning's yaw, where it was made.
    #[serde(default)]
    pub taken_back: Option<ToolMotion>,
}

impl PickReport {
    /// Whether the part was picked.
    pub fn picked(&self) -> bool {
        self.outcome == PickOutcome::Picked
    }
}

/// What the arm learned about one catalogue part to pick it, with the
/// servo `S` that fine-positions it (by default the supervised servo; any
/// [`SkillServo`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartSkill<S = SupervisedServo> {
    /// The recogniser's name of the part.
    pub name: String,
    /// The fine-positioning servo, taught at the goal (approach) pose,
    /// selecting the target by colour and the goal view's centroid.
    pub servo: S,
    /// The part's colour in the hand camera, learned from the goal view.
    pub colour: ColourKey,
    /// Tool translation along the survey pose's approach axis to the goal
    /// pose, metres (the coarse move's height), at most
    /// [`MAX_SKILL_DISTANCE`] either way.
    pub approach_height: f64,
    /// Motion along the approach axis from the goal to the grasp pose,
    /// metres, at most [`MAX_SKILL_DISTANCE`] either way.
    pub descend: f64,
    /// Gripper opening for the part, metres, in (0, [`MAX_OPEN_WIDTH`]].
    pub open_width: f64,
    /// Where the fingers go and which grasps are alike, to grasp clear of
    /// the other parts; `None` grasps at the goal whatever lies beside.
    pub clearance: Option<Clearance>,
    /// The scale-free shape of the goal view's silhouette: a positioning
    /// on a silhouette of another shape is not claimed (see
    /// [`TaughtShape`]). `None` in skills saved before it was learned,
    /// which are not checked.
    pub goal_shape: Option<TaughtShape>,
    /// What the servo misreads at the goal as the tool turns in the world
    /// (the fixed light's shadows elsewhere on the part), taken back after
    /// a positioning; `None` (the skill as taught, and skills saved before
    /// it) takes nothing back. See [`with_turns`](PartSkill::with_turns).
    pub turns: Option<TurnBias>,
}

/// Largest approach height and descent of a [`PartSkill`], metres: 2 m,
/// beyond any arm's reach.
pub const MAX_SKILL_DISTANCE: f64 = 2.0;

/// The approach height, descent and opening of a skill against their
/// stated ranges.
fn check_grasp(approach_height: f64, descend: f64, open_width: f64) -> Result<(), PickError> {
    let invalid = |name, value, expected| {
        Err(PickError::Servo(ServoError::InvalidConfig {
            name,
            value,
            expected,
        }))
    };
    for (name, v) in [("approach height", approach_height), ("descend", descend)] {
        if !(v.is_finite() && v.abs() <= MAX_SKILL_DISTANCE) {
            return invalid(name, v, "in [−MAX_SKILL_DISTANCE, MAX_SKILL_DISTANCE]");
        }
    }
    if !(open_width > 0.0 && open_width <= MAX_OPEN_WIDTH) {
        return invalid("open width", open_width, "in (0, MAX_OPEN_WIDTH]");
    }
    Ok(())
}

#[derive(Deserialize)]
struct SkillData<S> {
    name: String,
    servo: S,
    colour: ColourKey,
    approach_height: f64,
    descend: f64,
    open_width: f64,
    #[serde(default)]
    clearance: Option<Clearance>,
    #[serde(default)]
    goal_shape: Option<TaughtShape>,
    #[serde(default)]
    turns: Option<TurnBias>,
}

impl<'de, S: SkillServo + Deserialize<'de>> Deserialize<'de> for PartSkill<S> {
    /// Checks what [`PartSkill::teach`] and [`PartSkill::with_clearance`]
    /// check.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let d = SkillData::<S>::deserialize(deserializer)?;
        check_grasp(d.approach_height, d.descend, d.open_width)
            .map_err(serde::de::Error::custom)?;
        if d.goal_shape.is_some_and(|g| !g.valid()) {
            return Err(serde::de::Error::custom("goal shape out of range"));
        }
        let skill = PartSkill {
            goal_shape: d.goal_shape,
            name: d.name,
            servo: d.servo,
            colour: d.colour,
            approach_height: d.approach_height,
            descend: d.descend,
            open_width: d.open_width,
            clearance: None,
            turns: d.turns,
        };
        match d.clearance {
            Some(c) => skill.with_clearance(c).map_err(serde::de::Error::custom),
            None => Ok(skill),
        }
    }
}

/// The height offset, metres, beyond which a pick skill's parallax check
/// refuses a convergence ([`ParallaxConfig::max_height_error`]): 1 mm,
/// not the servo's 0.3 mm. On a solid part under the cell's fixed light,
/// away from where it was taught, the reading itself is off by up to
/// about 1 mm (its flanks shaded otherwise); a silhouette merged with a
/// neighbour of its colour reads 2.5–8 mm on the simulated slats.
pub const SKILL_PARALLAX_BOUND: f64 = 1e-3;

impl PartSkill {
    /// Teaches the skill with a [`SupervisedServo`] taught by `config`
    /// ([`teach_with`](Self::teach_with)), less its
    /// [`parallax`](SupervisedConfig::parallax) check: the pick judges its
    /// result by the grasp test (`Picked` only when the part is held
    /// firmly). [`teach_probed`](Self::teach_probed) keeps the check.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        name: &str,
        config: &SupervisedConfig,
        approach_height: f64,
        descend: f64,
        open_width: f64,
    ) -> Result<Self, PickError> {
        let config = SupervisedConfig {
            parallax: None,
            ..config.clone()
        };
        Self::teach_supervised(robot, name, &config, approach_height, descend, open_width)
    }

    /// As [`teach`](Self::teach), the servo's
    /// [`parallax`](SupervisedConfig::parallax) check kept and bounded by
    /// [`SKILL_PARALLAX_BOUND`]: a silhouette merged with a neighbour of
    /// the target's colour reads a height millimetres off, which the
    /// check's test motions measure. Among such neighbours the hand images
    /// of those motions are clipped as the servo's are, the target tracked
    /// through them so that every cut lies where it lay on the part at the
    /// converged view (Fig. 16, [`Arm::test_motion`]).
    pub fn teach_probed<R: Arm + HandCamera>(
        robot: &mut R,
        name: &str,
        config: &SupervisedConfig,
        approach_height: f64,
        descend: f64,
        open_width: f64,
    ) -> Result<Self, PickError> {
        let config = SupervisedConfig {
            parallax: config.parallax.map(|p| ParallaxConfig {
                max_height_error: SKILL_PARALLAX_BOUND,
                ..p
            }),
            ..config.clone()
        };
        Self::teach_supervised(robot, name, &config, approach_height, descend, open_width)
    }

    /// [`teach_with`](Self::teach_with) a [`SupervisedServo`] taught by
    /// `config` as it is.
    fn teach_supervised<R: Arm + HandCamera>(
        robot: &mut R,
        name: &str,
        config: &SupervisedConfig,
        approach_height: f64,
        descend: f64,
        open_width: f64,
    ) -> Result<Self, PickError> {
        Self::teach_with(robot, name, approach_height, descend, open_width, |r, f| {
            SupervisedServo::teach(r, f, config)
        })
    }
}

impl<S: SkillServo> PartSkill<S> {
    /// Teaches the skill at the current pose, which must be the part's
    /// goal (approach) pose, reached from the survey pose by a motion
    /// whose translation along the approach axis is `approach_height`:
    /// the table learned from the goal view, the hand-camera colour of the
    /// part (that view's largest component), then the servo, by `teach`
    /// from the front end that selects that colour (e.g. [`SupervisedServo::teach`]).
    /// `descend` and `open_width` are what the operator knows of the
    /// grasp. Errors: the servo's, a goal view without a part, and an
    /// approach height, descent or opening out of its range.
    pub fn teach_with<R: Arm + HandCamera>(
        robot: &mut R,
        name: &str,
        approach_height: f64,
        descend: f64,
        open_width: f64,
        teach: impl FnOnce(&mut R, Preprocessor) -> Result<S, ServoError>,
    ) -> Result<Self, PickError> {
        check_grasp(approach_height, descend, open_width)?;
        let image = robot
            .grab()
            .map_err(|e| PickError::Servo(ServoError::Camera(Box::new(e))))?;
        // The table learned before the part's colour is read off it: on a
        // table that is not grey, eq. 1 alone takes the table for the part.
        let front_end = Preprocessor::default()
            .learn_table(&image)
            .map_err(ServoError::from)?;
        let goal = front_end.silhouette(&image).map_err(ServoError::from)?;
        let colour = ColourKey::learn(&image, &goal).map_err(ServoError::from)?;

        // Taught through the same colour clipping it runs with, so the
        // goal view's silhouette is the one the runs compare with.
        let front_end = front_end
            .with_target(Target::colour(colour))
            .map_err(ServoError::from)?;
        let mut servo = teach(robot, front_end)?;
        let centre = servo.planar().encoder().goal().centroid;
        servo.set_target(Target::colour(colour).near(centre))?;
        // The goal view's silhouette as the runs select it.
        let (seen, _) = servo.planar().encoder().observe(&image)?;
        let goal_shape = TaughtShape::of(&seen);
        Ok(Self {
            name: name.to_owned(),
            servo,
            colour,
            approach_height,
            descend,
            open_width,
            clearance: None,
            goal_shape,
            turns: None,
        })
    }

    /// The skill, taking back what its servo misreads at the goal with the
    /// tool turned ([`TurnBias`]): `views` are goal views, each with the
    /// tool's yaw from the survey pose (radians), the part turned on the
    /// table and the tool at its goal each time (as the operator brought it
    /// there at teaching, [`teach_at_goal`]'s jog turned with the part).
    /// Errors: [`TurnBias::learn`]'s.
    pub fn with_turns(self, views: &[(f64, &RgbImage)]) -> Result<Self, PickError> {
        let turns = TurnBias::learn(self.servo.planar(), views)?;
        Ok(Self {
            turns: Some(turns),
            ..self
        })
    }

    /// The skill, grasping clear of the other parts as `clearance` allows.
    /// Errors: a clearance out of its ranges ([`Clearance::validate`]), and
    /// [`PickError::Symmetry`] where the servo's orientation code
    /// does not repeat as the part does ([`Clearance::fits`]): the goal
    /// view it was taught at does not code the part's turn, and it is to
    /// be taught again (elsewhere, under another light on the part).
    pub fn with_clearance(self, clearance: Clearance) -> Result<Self, PickError> {
        clearance.validate()?;
        if !clearance.fits(self.servo.planar()) {
            return Err(PickError::Symmetry {
                name: self.name,
                coded: Clearance::coded_symmetry(self.servo.planar()).unwrap_or(0),
                part: clearance.symmetry,
            });
        }
        Ok(Self {
            clearance: Some(clearance),
            ..self
        })
    }
}

/// The recogniser, the coarse map and the skills: everything needed to
/// pick taught parts (see the [module docs](self)), its skills running
/// servos `S`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(deserialize = "S: SkillServo + Deserialize<'de>"))]
pub struct Picker<S = SupervisedServo> {
    /// The overview recogniser.
    pub recogniser: Recogniser,
    /// The overview → motion map.
    pub map: CoarseMap,
    /// The taught parts.
    pub skills: Vec<PartSkill<S>>,
}

/// A picker of supervised skills, saved with its recogniser, coarse map and
/// skills (their payloads, not their envelopes), each part checked as its
/// own load checks it, and for each skill what [`PartSkill::teach`] and
/// [`PartSkill::with_clearance`] check ([`PersistError::Invalid`]
/// otherwise). Version 0 is the bare payload written before the envelope.
impl Persist for Picker {
    const KIND: &'static str = "picker";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

impl<S: SkillServo> Picker<S> {
    /// The skill for `name`.
    pub fn skill(&self, name: &str) -> Option<&PartSkill<S>> {
        self.skills.iter().find(|s| s.name == name)
    }

    /// Survey, recognise and choose (stages 1–2): the overview image's
    /// detections and the index of the one to pick. Errors:
    /// [`PickError::NotTaught`], [`PickError::NotFound`],
    /// [`PickError::Ambiguous`], and the cell's and recogniser's.
    pub fn locate<C: Workcell>(
        &self,
        cell: &mut C,
        name: &str,
    ) -> Result<(Vec<Detection>, usize), PickError> {
        let entry = self
            .recogniser
            .find(name)
            .ok_or_else(|| PickError::NotTaught(name.to_owned()))?;
        cell.survey().map_err(cell_err)?;
        let image = cell.overview().map_err(cell_err)?;
        let detections = self.recogniser.recognise(&image)?;
        let best = detections
            .iter()
            .enumerate()
            .filter(|(_, d)| d.label == Label::Part(entry))
            .max_by(|a, b| a.1.confidence.total_cmp(&b.1.confidence))
            .map(|(i, _)| i);
        if let Some(i) = best {
            return Ok((detections, i));
        }
        let confused: Vec<String> = detections
            .iter()
            .filter_map(|d| match &d.label {
                Label::Ambiguous(v) if v.contains(&entry) => Some(v),
                _ => None,
            })
            .flatten()
            .filter(|&&k| k != entry)
            .map(|&k| self.recogniser.label_name(&Label::Part(k)))
            .collect();
        if confused.is_empty() {
            Err(PickError::NotFound(name.to_owned()))
        } else {
            Err(PickError::Ambiguous {
                name: name.to_owned(),
                others: confused,
            })
        }
    }

    /// Picks the part called `name` (every stage of the [module
    /// docs](self)); the part stays held on [`PickOutcome::Picked`].
    pub fn pick<C: Workcell>(&self, cell: &mut C, name: &str) -> Result<PickReport, PickError> {
        self.pick_observed(cell, name, &mut NoObserver)
    }

    /// [`pick`](Self::pick), with `observer` watching the servo's cycles.
    pub fn pick_observed<C: Workcell>(
        &self,
        cell: &mut C,
        name: &str,
        observer: &mut dyn Observer,
    ) -> Result<PickReport, PickError> {
        let skill = self
            .skill(name)
            .ok_or_else(|| PickError::NotTaught(name.to_owned()))?;
        let (detections, chosen) = self.locate(cell, name)?;
        self.pick_detection(cell, skill, detections, chosen, observer)
    }

    /// Stages 3–6 of a pick of `detections[chosen]` with `skill`, the cell
    /// at its survey pose.
    pub(crate) fn pick_detection<C: Workcell>(
        &self,
        cell: &mut C,
        skill: &PartSkill<S>,
        detections: Vec<Detection>,
        chosen: usize,
        observer: &mut dyn Observer,
    ) -> Result<PickReport, PickError> {
        let name = skill.name.as_str();
        let detection = detections[chosen].clone();
        let xy = self
            .map
            .motion(detection.centre)
            .unwrap_or_else(Vector2::zeros);
        let coarse = ToolMotion {
            translation: Vector3::new(xy.x, xy.y, skill.approach_height),
            rotation: Vector3::zeros(),
        };
        let mut report = PickReport {
            part: name.to_owned(),
            outcome: PickOutcome::LostFromView,
            detections,
            chosen: detection,
            coarse,
            turn: 0.0,
            servo: None,
            grasp: None,
            grasp_check: None,
            taken_back: None,
        };
        cell.open_gripper(skill.open_width).map_err(cell_err)?;
        // The wrist sensor tared at the survey pose, the gripper empty and
        // pointing down as at the grasp.
        let tester = GraspTester::new(
            GraspTestConfig::default(),
            skill.servo.planar().encoder().front_end().clone(),
        )
        .map_err(cell_err)?;
        let tare = tester.read(cell).map_err(cell_err)?;
        if let Err(e) = cell.move_tool(&coarse) {
            report.outcome = PickOutcome::Unreachable(e.to_string());
            return Ok(report);
        }
        let planar = skill.servo.planar();
        // Fig. 16: the neighbours the overview found clipped from the
        // hand images, from the first one on. Only those the skill's colour
        // selection could take for the target (its own colour, or a region
        // no entry explains): the selection already keeps every other
        // colour apart, and a clip off by a little only adds error there.
        let entries = self.recogniser.entries();
        let alike_entry = |i: usize| {
            entries
                .get(i)
                .is_none_or(|e| colour_alike(&e.colour, &skill.colour))
        };
        let alike = |d: &Detection| match &d.label {
            Label::Part(i) => alike_entry(*i),
            Label::Ambiguous(is) => is.iter().any(|&i| alike_entry(i)),
            Label::Unknown => true,
        };
        let (near, target): (Vec<Detection>, usize) = {
            let mut kept = Vec::new();
            let mut at = 0;
            for (i, d) in report.detections.iter().enumerate() {
                if i == chosen {
                    at = kept.len();
                    kept.push(d.clone());
                } else if alike(d) {
                    kept.push(d.clone());
                }
            }
            (kept, at)
        };
        let mut clip = HandClip::new(&near, target, &self.map, planar)?;
        let encoder = planar.encoder();
        let image = cell.grab().map_err(cell_err)?;
        let image = match clip.as_mut() {
            Some(c) => c.clip(&image),
            None => image,
        };
        let Ok(state) = encoder.encode(&image) else {
            return Ok(report);
        };
        let Ok([.., turn]) = planar.remaining(&state) else {
            return Ok(report);
        };
        if turn.abs() > planar.limits().tolerance.rotation {
            let m = ToolMotion {
                translation: Vector3::zeros(),
                rotation: Vector3::new(0.0, 0.0, turn),
            };
            let moved = match clip.as_mut() {
                Some(clip) => Clipped { cell, clip }.move_tool(&m),
                None => cell.move_tool(&m),
            };
            if let Err(e) = moved {
                report.outcome = PickOutcome::Unreachable(e.to_string());
                return Ok(report);
            }
            report.turn = turn;
        }
        // The tool's yaw from the survey pose (the coarse move turns
        // nothing), for the skill's turn bias.
        let mut turning = Turning {
            cell: &mut *cell,
            yaw: report.turn,
        };
        let mut servo = match clip.as_mut() {
            Some(clip) => skill.servo.position(
                &mut Clipped {
                    cell: &mut turning,
                    clip,
                },
                observer,
            )?,
            None => skill.servo.position(&mut turning, observer)?,
        };
        let yaw = turning.yaw;
        // A run that used up its images may still have ended close enough
        // to grasp: judged from its last image by the learned Jacobian.
        let mut close = servo.last_state.is_some_and(|s| {
            planar.remaining(&s).is_ok_and(|r| {
                r[0].hypot(r[1]) <= GRASP_TOLERANCE.0 && r[3].abs() <= GRASP_TOLERANCE.1
            })
        });
        // The view the grasp is judged in: as grabbed, and as the servo saw
        // it; positioned on a silhouette that is not the taught part's
        // (a neighbour merged into it, a part cut away) is not positioned.
        let positioned = servo.outcome == Outcome::Converged || close;
        if let Some(r) = skill
            .turns
            .as_ref()
            .and_then(|t| t.at(yaw))
            .filter(|_| positioned)
        {
            // Converged where the misreading's motion vanished: that far
            // off the true goal (to first order), so moved back by it. Not
            // the turn about the axis: a turned goal's misread turn did not
            // foretell a run's (cubes: 0.6° taken back from runs 0.05° off).
            let back = ToolMotion {
                translation: Vector3::new(-r[0], -r[1], -r[2]),
                rotation: Vector3::zeros(),
            };
            let moved = match clip.as_mut() {
                Some(clip) => Clipped {
                    cell: &mut *cell,
                    clip,
                }
                .move_tool(&back),
                None => cell.move_tool(&back),
            };
            if let Err(e) = moved {
                report.servo = Some(servo);
                report.outcome = PickOutcome::Unreachable(e.to_string());
                return Ok(report);
            }
            report.taken_back = Some(back);
        }
        let mut at_end = None;
        if positioned {
            let image = cell.grab().map_err(cell_err)?;
            let clipped = clip.as_mut().map(|c| c.clip(&image));
            let (mask, _) = planar
                .encoder()
                .observe(clipped.as_ref().unwrap_or(&image))?;
            if skill.goal_shape.is_some_and(|g| !g.matches(&mask)) {
                servo.outcome = Outcome::Untrusted;
                close = false;
            }
            at_end = Some((image, clipped));
        }
        let outcome = servo.outcome;
        report.servo = Some(servo);
        report.outcome = match (outcome, at_end) {
            (Outcome::Converged | Outcome::NotConverged, Some((image, clipped)))
                if outcome == Outcome::Converged || close =>
            {
                if let Some(clearance) = &skill.clearance {
                    // Declared before `seen`, which borrows its images.
                    let turned: Vec<(f64, RgbImage)>;
                    let mut seen = Vec::new();
                    clearance.observe(planar, &[(0.0, &image, clipped.as_ref())], &mut seen)?;
                    let mut choice = clearance.choose(planar, &seen, skill.open_width)?;
                    if choice.is_none() && clearance.symmetry > 1 {
                        turned = match look_around(cell, &clearance.alike_turns()) {
                            Ok(views) => views,
                            Err(LookError::Cell(e)) => return Err(e),
                            Err(LookError::Arm(e)) => {
                                report.outcome = PickOutcome::Unreachable(e);
                                return Ok(report);
                            }
                        };
                        let views: Vec<(f64, &RgbImage, Option<&RgbImage>)> =
                            turned.iter().map(|(t, i)| (*t, i, None)).collect();
                        clearance.observe(planar, &views, &mut seen)?;
                        choice = clearance.choose(planar, &seen, skill.open_width)?;
                    }
                    let Some(choice) = choice else {
                        report.outcome = PickOutcome::Blocked;
                        return Ok(report);
                    };
                    report.grasp = Some(choice);
                    if let Err(e) = move_to_grasp(cell, &choice) {
                        report.outcome = PickOutcome::Unreachable(e);
                        return Ok(report);
                    }
                }
                if let Err(e) = descend(cell, skill.descend) {
                    report.outcome = PickOutcome::Unreachable(e);
                    return Ok(report);
                }
                // §9: the grasp judged by the hand camera and the wrist
                // sensor, not by what the cell believes it lifted.
                if cell.grasp().map_err(cell_err)? {
                    let check = tester.check_lifted(cell, &tare).map_err(cell_err)?;
                    let verdict = check.verdict;
                    report.grasp_check = Some(check);
                    match verdict {
                        GraspVerdict::HeldFirmly => PickOutcome::Picked,
                        other => PickOutcome::NotHeldFirmly(other),
                    }
                } else {
                    PickOutcome::GraspFailed
                }
            }
            (Outcome::Lost, _) => PickOutcome::LostFromView,
            (other, _) => PickOutcome::NotPositioned(other),
        };
        Ok(report)
    }
}

/// The cell, the tool's turns about its axis summed (radians): the tool
/// stays pointing down, so the sum is its yaw from where it started.
struct Turning<'a, C> {
    cell: &'a mut C,
    yaw: f64,
}

impl<C: Arm> Arm for Turning<'_, C> {
    type Error = C::Error;

    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), C::Error> {
        self.cell.move_tool(motion)?;
        self.yaw += motion.rotation.z;
        Ok(())
    }

    fn test_motion(&mut self, motion: &ToolMotion) -> Result<(), C::Error> {
        self.cell.test_motion(motion)?;
        self.yaw += motion.rotation.z;
        Ok(())
    }

    fn joint_positions(&self) -> Option<Vec<f64>> {
        self.cell.joint_positions()
    }
}

impl<C: HandCamera> HandCamera for Turning<'_, C> {
    type Error = C::Error;

    fn grab(&mut self) -> Result<RgbImage, C::Error> {
        self.cell.grab()
    }
}

/// Why [`look_around`] stopped.
enum LookError {
    /// The camera failed.
    Cell(PickError),
    /// The arm refused a turn, in words (the tool may not be back at the
    /// goal).
    Arm(String),
}

/// The hand-camera views with the tool turned by each of `turns` (radians
/// from the goal, ascending), and the tool back at the goal: where a
/// symmetric part shows its goal view again, from other sides. A turn the
/// arm refuses is left out; a refused return to the goal is an error.
fn look_around<C: Workcell>(
    cell: &mut C,
    turns: &[f64],
) -> Result<Vec<(f64, RgbImage)>, LookError> {
    let turn = |a: f64| ToolMotion {
        translation: Vector3::zeros(),
        rotation: Vector3::new(0.0, 0.0, a),
    };
    let mut views = Vec::with_capacity(turns.len());
    let mut at = 0.0;
    for &a in turns {
        if cell.move_tool(&turn(a - at)).is_err() {
            continue;
        }
        at = a;
        let image = cell.grab().map_err(|e| LookError::Cell(cell_err(e)))?;
        views.push((a, image));
    }
    if at != 0.0 {
        cell.move_tool(&turn(-at))
            .map_err(|e| LookError::Arm(e.to_string()))?;
    }
    Ok(views)
}

/// Turns and slides the tool from the goal to `choice`'s grasp (nothing
/// for the nominal one); the arm's refusal in words.
fn move_to_grasp<C: Workcell>(cell: &mut C, choice: &GraspChoice) -> Result<(), String> {
    let turn = ToolMotion {
        translation: Vector3::zeros(),
        rotation: Vector3::new(0.0, 0.0, choice.turn),
    };
    let slide = ToolMotion {
        translation: Vector3::new(choice.slide, 0.0, 0.0),
        rotation: Vector3::zeros(),
    };
    for m in [turn, slide] {
        if m.translation.norm() + m.rotation.norm() > 0.0 {
            cell.move_tool(&m).map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Descends `depth` along the approach axis to the grasp, or as far as
/// the arm allows: a positioning that ended low by a fraction of a
/// millimetre puts the taught depth into the table, which the arm refuses;
/// the descent is then shortened by [`DESCEND_BACKOFF`] steps (a guarded
/// descent) rather than grasping higher on every part. The arm's last
/// refusal, in words, when even the shortest one is refused.
fn descend<C: Workcell>(cell: &mut C, depth: f64) -> Result<(), String> {
    let (step, steps) = DESCEND_BACKOFF;
    let mut refused = String::new();
    for k in 0..=steps {
        let down = ToolMotion {
            translation: Vector3::new(0.0, 0.0, depth - k as f64 * step),
            rotation: Vector3::zeros(),
        };
        match cell.move_tool(&down) {
            Ok(()) => return Ok(()),
            Err(e) => refused = e.to_string(),
        }
    }
    Err(refused)
}

/// Gathers one coarse-map sample and teaches one skill, with the operator
/// bringing the tool from the survey pose to the part's goal: the cell at
/// its survey pose saw the part at `pixel` in the overview; `jog` is the
/// operator's motion from the survey pose to the goal, which the arm makes
/// now. The sample pairs `pixel` with the jog's translation across the
/// table, the skill takes its translation along the approach axis as the
/// approach height. The arm ends at the goal.
pub fn teach_at_goal<R: Arm + HandCamera>(
    robot: &mut R,
    name: &str,
    pixel: Point2<f64>,
    jog: &ToolMotion,
    config: &SupervisedConfig,
    descend: f64,
    open_width: f64,
) -> Result<(CoarseSample, PartSkill), PickError> {
    robot
        .move_tool(jog)
        .map_err(|e| PickError::Servo(ServoError::Arm(Box::new(e))))?;
    let t = jog.translation;
    let skill = PartSkill::teach(robot, name, config, t.z, descend, open_width)?;
    Ok((
        CoarseSample {
            pixel,
            motion: Vector2::new(t.x, t.y),
        },
        skill,
    ))
}

/// Whether the colour selection of `key` could take a part of colour
/// `other` for its own (its hue within `key`'s tolerance).
fn colour_alike(other: &ColourKey, key: &ColourKey) -> bool {
    crate::vision::hue_difference(other.hue, key.hue) <= key.tolerance
}
