//! Putting a held part down, force-guarded (§9: "by using visual
//! monitoring and force-guarded motion, the grasping hand can actively
//! place the object on the table"), and checking it with the overview
//! camera.
//!
//! [`place()`] carries the part to [`PlaceConfig::approach`] above the
//! pose where it is expected to touch the table (the caller's `to_drop`:
//! with the tool as high above the table as it was when it closed on the
//! part there, no model of the part needed), goes down in one move to
//! [`PlaceConfig::fine`] above it, then descends in small steps
//! ([`PlaceConfig::step`]) until the wrist sensor feels the table take
//! [`PlaceConfig::contact`] of the load off the gripper, backs off that
//! one step (so that the fingers let go of a part the table carries but
//! nothing presses), opens and withdraws. The one move keeps the small
//! steps few: a part held in the fingers creeps (turns) a little with
//! every physics step it is held, up to some 0.0004° per step in the
//! simulated cell, so 1,500 steps of 2 µm from 3 mm turned parts by
//! 1–3.5°. Where the table is felt already after the one move (the part
//! hung lower in the hand than `fine` allows for), the descent goes back
//! up and steps down the whole way, and the press of that move is
//! reported.
//!
//! **Pressing is bounded by design**: the force into the table (the load
//! the table takes off the fingers, the part's weight included) stays
//! under [`PlaceConfig::max_press`]. The descent stops at the first step
//! that feels `contact`, so the press at the stop is below `contact` plus
//! what one step into the table adds: `k · step` for a contact stiffness
//! `k` of the part held in the fingers on the table. The default step of
//! 1.5 µm keeps that under 0.25 N for `k` up to 145 N/mm (the simulated
//! cell's stiffest, a slippery steel cube re-grasped, is some 105–120
//! N/mm: rapier's contacts under the fingers' squeeze; at 2 µm it pressed
//! up to 0.295 N); a stiffer contact, which the bound does not cover, is
//! not hidden: a stop beyond `max_press` is reported
//! ([`PlaceReport::overpressed`]). The overview camera then compares the
//! part's silhouette with the one taught at the drop-off
//! ([`OverviewCheck`]).
//!
//! ```no_run
//! use eyeinhand::pick::{PlaceConfig, place};
//! use eyeinhand::servo::ToolMotion;
//! use eyeinhand::pick::{ForceTorqueSensor, Gripper};
//! use eyeinhand::servo::Arm;
//! # fn run<R: Arm + ForceTorqueSensor + Gripper>(cell: &mut R, to_drop: ToolMotion) -> Result<(), eyeinhand::pick::HandError> {
//! let report = place(cell, &to_drop, &PlaceConfig::default())?;
//! assert!(report.touched, "the table was never felt");
//! # Ok(()) }
//! ```

use super::hand_error::{HandError, boxed};
use super::{ForceTorqueSensor, Gripper, Workcell, Wrench};
use crate::servo::{Arm, Dof, ToolMotion};
use crate::vision::{GeometricFeatures, Preprocessor};
use nalgebra::{Isometry3, Translation3};
use serde::{Deserialize, Serialize};

/// How a part is put down.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlaceConfig {
    /// Height above the drop-off pose the descent starts from, metres.
    /// Default 0.003.
    pub approach: f64,
    /// Height above the drop-off pose from which the descent goes in
    /// [`step`](Self::step)s (from `approach` to here in one move),
    /// metres; at most `approach`. Default 0.0015: a part judged held
    /// firmly hung up to 1.1 mm lower in the hand than where it was
    /// grasped (a heavy slippery cube; the test motions and a brisk
    /// transport let it sag).
    #[serde(default = "default_fine")]
    pub fine: f64,
    /// Descent per step, metres. Default 1.5e-6 (1.5 µm: one step into
    /// the table adds `k · step`, 0.18 N for a contact stiffness `k` of
    /// 120 N/mm; a 20 µm step pressed a steel cube 0.75–2.5 N).
    pub step: f64,
    /// Most descent below the drop-off pose before giving up, metres.
    /// Default 0.003.
    pub overshoot: f64,
    /// Load the table must take off the gripper to count as touched,
    /// newtons. Default 0.03.
    pub contact: f64,
    /// The most force into the table (the load it takes off the fingers,
    /// weight included), newtons, above [`contact`](Self::contact): a stop
    /// beyond it is [`PlaceReport::overpressed`]. Default 0.25 (see the
    /// [module docs](self)).
    pub max_press: f64,
    /// Sensor readings averaged per step. Default 2.
    pub readings: usize,
    /// Opening of the gripper to let go, metres between the fingers.
    /// Default 0.04.
    pub release: f64,
    /// Withdrawal along the approach axis after letting go, metres.
    /// Default 0.02.
    pub withdraw: f64,
}

impl Default for PlaceConfig {
    fn default() -> Self {
        Self {
            approach: 0.003,
            fine: 0.0015,
            step: 1.5e-6,
            overshoot: 0.003,
            contact: 0.03,
            max_press: 0.25,
            readings: 2,
            release: 0.04,
            withdraw: 0.02,
        }
    }
}

/// [`PlaceConfig::fine`] of a configuration saved without it.
fn default_fine() -> f64 {
    PlaceConfig::default().fine
}

impl PlaceConfig {
    /// A typed error for a value out of range (at most
    /// [`MAX_PLACE_STEPS`] steps, `contact` below `max_press`).
    pub fn validate(&self) -> Result<(), HandError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let ok = pos(self.approach)
            && pos(self.fine)
            && self.fine <= self.approach
            && pos(self.step)
            && self.overshoot.is_finite()
            && self.overshoot >= 0.0
            && (self.approach + self.overshoot) / self.step <= MAX_PLACE_STEPS as f64
            && pos(self.contact)
            && self.max_press.is_finite()
            && self.max_press > self.contact
            && (1..=100).contains(&self.readings)
            && pos(self.release)
            && self.withdraw.is_finite()
            && self.withdraw >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(HandError::InvalidInput {
                what: format!("place config out of range: {self:?}"),
            })
        }
    }
}

/// Most descent steps of one placing: 5,000 (7.5 mm at 1.5 µm).
pub const MAX_PLACE_STEPS: usize = 5000;

/// How a placing went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlaceReport {
    /// Whether the table was felt (and the part let go); `false` leaves
    /// the part held at the deepest step.
    pub touched: bool,
    /// Descent from the approach height until touched (or to the deepest
    /// step), metres.
    pub descent: f64,
    /// The load carried before the descent, tool frame.
    pub carried: Wrench,
    /// The largest load the table took off the gripper (sensed), newtons:
    /// at the stop, one step back up where the fingers let go, and after
    /// the one move to [`PlaceConfig::fine`].
    pub press: f64,
    /// Whether [`press`](Self::press) exceeded [`PlaceConfig::max_press`]:
    /// a contact stiffer than the step allows for (the part was still let
    /// go, one step up), a part that hung lower than
    /// [`PlaceConfig::fine`] allows for, or one that slid in the fingers.
    pub overpressed: bool,
    /// Whether the table was felt already after the one move to
    /// [`PlaceConfig::fine`] (the descent then went back up and stepped
    /// the whole way).
    #[serde(default)]
    pub early: bool,
}

/// Carries the held part by `to_drop` (a tool motion, from the arm's own
/// kinematics, to the tool pose that sets the part at its drop-off),
/// stopping [`PlaceConfig::approach`] short along the approach axis, and
/// descends force-guarded (see the [module docs](self)).
pub fn place<R>(
    robot: &mut R,
    to_drop: &ToolMotion,
    config: &PlaceConfig,
) -> Result<PlaceReport, HandError>
where
    R: Arm + ForceTorqueSensor + Gripper,
{
    place_tracked(robot, to_drop, config).map(|(report, _)| report)
}

/// [`place()`], and where the tool ends, relative to where it began (by
/// the motions commanded: the arm's own kinematics).
pub(super) fn place_tracked<R>(
    robot: &mut R,
    to_drop: &ToolMotion,
    config: &PlaceConfig,
) -> Result<(PlaceReport, Isometry3<f64>), HandError>
where
    R: Arm + ForceTorqueSensor + Gripper,
{
    config.validate()?;
    if !to_drop.is_finite() {
        return Err(HandError::InvalidInput {
            what: "drop-off motion not finite".into(),
        });
    }
    let above = to_drop.to_isometry() * Translation3::new(0.0, 0.0, -config.approach);
    move_by(robot, &motion_of(&above))?;
    // Depth along the tool's z below `above`: every later motion is along it.
    let mut depth = 0.0;
    let read = |robot: &mut R| read_mean(robot, config.readings);
    let carried = read(robot)?;
    let mut report = PlaceReport {
        touched: false,
        descent: 0.0,
        carried,
        press: 0.0,
        overpressed: false,
        early: false,
    };
    // One move down to `fine` above the expected contact; where the table
    // is felt there already, or the arm refuses, back up and step the
    // whole way.
    let quick = config.approach - config.fine;
    if quick > 0.0 && robot.move_tool(&Dof::Tz.motion(quick)).is_ok() {
        let press = carried.force.z - read(robot)?.force.z;
        depth = quick;
        if press < config.contact {
            report.descent = quick;
        } else {
            report.press = press;
            report.early = true;
            move_by(robot, &Dof::Tz.motion(-quick))?;
            depth = 0.0;
        }
    }
    let steps =
        ((config.approach + config.overshoot - report.descent) / config.step).ceil() as usize;
    for _ in 0..steps {
        // An arm that refuses to go lower (the simulated one refuses a
        // finger in the table) ends the descent untouched.
        if robot.move_tool(&Dof::Tz.motion(config.step)).is_err() {
            break;
        }
        report.descent += config.step;
        depth += config.step;
        // The part pulls the gripper along +z; the table takes that off.
        let press = carried.force.z - read(robot)?.force.z;
        if press >= config.contact {
            // One step back up: the table keeps the part's weight, the
            // fingers let go of a part that is not pressed. Read once
            // more there: a part that slid down in the fingers onto the
            // table loads them hardest as it settles, after the stop.
            move_by(robot, &Dof::Tz.motion(-config.step))?;
            let back = carried.force.z - read(robot)?.force.z;
            report.press = report.press.max(press).max(back);
            robot
                .open(config.release)
                .map_err(|e| HandError::Gripper(boxed(e)))?;
            move_by(robot, &Dof::Tz.motion(-config.withdraw))?;
            depth -= config.step + config.withdraw;
            report.touched = true;
            report.overpressed = report.press > config.max_press;
            return Ok((report, above * Translation3::new(0.0, 0.0, depth)));
        }
    }
    report.overpressed = report.press > config.max_press;
    Ok((report, above * Translation3::new(0.0, 0.0, depth)))
}

/// The overview camera's check of a placing: the part's silhouette
/// against the one taught with the part at its drop-off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OverviewCheck {
    /// The taught view of the part at its drop-off.
    pub reference: GeometricFeatures,
    /// Most centroid shift for a good placing, overview pixels. Default
    /// use: 1 (about 1.5 mm in the simulated cell's overview).
    pub max_shift: f64,
    /// Most turn for a good placing, radians.
    pub max_turn: f64,
}

/// What the overview camera saw of a placed part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlacedView {
    /// Centroid shift from the taught view, pixels (infinite when the
    /// part is not seen).
    pub shift: f64,
    /// Turn from the taught view, radians (0 for a round silhouette).
    pub turn: f64,
    /// Whether both are within the check's limits.
    pub placed: bool,
}

impl OverviewCheck {
    /// Moves to the survey pose, grabs the overview image and compares the
    /// part's silhouette (found by `front_end`) with the reference.
    pub fn check<C: Workcell>(
        &self,
        cell: &mut C,
        front_end: &Preprocessor,
    ) -> Result<PlacedView, HandError> {
        cell.survey().map_err(|e| HandError::Arm(boxed(e)))?;
        let image = cell.overview().map_err(|e| HandError::Camera(boxed(e)))?;
        let mask = front_end.silhouette(&image)?;
        let Some(f) = front_end.features(&mask) else {
            return Ok(PlacedView {
                shift: f64::INFINITY,
                turn: 0.0,
                placed: false,
            });
        };
        let shift = (f.centroid - self.reference.centroid).norm();
        let turn = match (self.reference.orientation, f.orientation) {
            (Some(a), Some(b)) => crate::angle::wrap_upper(b - a, std::f64::consts::PI).abs(),
            _ => 0.0,
        };
        Ok(PlacedView {
            shift,
            turn,
            placed: shift <= self.max_shift && turn <= self.max_turn,
        })
    }
}

/// The mean of `readings` readings of the wrist sensor; a typed error for
/// a non-finite one.
pub(super) fn read_mean<R: ForceTorqueSensor>(
    robot: &mut R,
    readings: usize,
) -> Result<Wrench, HandError> {
    let mut all = Vec::with_capacity(readings);
    for _ in 0..readings {
        let w = robot.wrench().map_err(|e| HandError::Sensor(boxed(e)))?;
        if !w.is_finite() {
            return Err(HandError::InvalidInput {
                what: "wrist sensor read a non-finite value".into(),
            });
        }
        all.push(w);
    }
    Ok(Wrench::mean(&all))
}

fn motion_of(iso: &Isometry3<f64>) -> ToolMotion {
    ToolMotion {
        translation: iso.translation.vector,
        rotation: iso.rotation.scaled_axis(),
    }
}

fn move_by<R: Arm>(robot: &mut R, motion: &ToolMotion) -> Result<(), HandError> {
    robot
        .move_tool(motion)
        .map_err(|e| HandError::Arm(boxed(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_place_config_is_valid_and_bad_values_are_refused() {
        assert!(PlaceConfig::default().validate().is_ok());
        for bad in [
            PlaceConfig {
                step: 0.0,
                ..PlaceConfig::default()
            },
            PlaceConfig {
                contact: f64::NAN,
                ..PlaceConfig::default()
            },
            PlaceConfig {
                approach: 1.0,
                ..PlaceConfig::default()
            },
            PlaceConfig {
                readings: 0,
                ..PlaceConfig::default()
            },
            PlaceConfig {
                max_press: 0.02,
                ..PlaceConfig::default()
            },
            PlaceConfig {
                step: 1e-7,
                ..PlaceConfig::default()
            },
            PlaceConfig {
                fine: 0.004,
                ..PlaceConfig::default()
            },
            PlaceConfig {
                fine: 0.0,
                ..PlaceConfig::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
