//! The guard calls of the run loop and of the Q-learner's task, on the
//! planar cell: a guard ends a run before the decision, refuses a motion,
//! and overrules a convergence, in the supervised loop and the RL episode
//! alike.

use super::Guard;
use super::GuardInput;
use crate::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
use crate::servo::{
    EncoderConfig, Outcome, ReinforceConfig, ReinforceServo, Servo, ServoReport, SupervisedConfig,
    SupervisedServo, ToolMotion,
};
use crate::vision::Preprocessor;
use serde::{Deserialize, Serialize};

/// A guard that answers as scripted.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Scripted {
    /// Ends the run with [`Outcome::MountChanged`] before deciding on this
    /// image.
    stop_at: Option<usize>,
    /// Refuses every motion with this.
    refuse: Option<Outcome>,
    /// Replaces a convergence with this.
    overrule: Option<Outcome>,
}

impl Guard for Scripted {
    fn before_decision(&mut self, input: &GuardInput<'_>) -> Option<Outcome> {
        (Some(input.index) == self.stop_at).then_some(Outcome::MountChanged)
    }

    fn bound(&mut self, _: &GuardInput<'_>, motion: ToolMotion) -> Result<ToolMotion, Outcome> {
        self.refuse.map_or(Ok(motion), Err)
    }

    fn confirm(&mut self, _: &GuardInput<'_>) -> Option<Outcome> {
        self.overrule
    }
}

fn off(goal: ToolPose) -> ToolPose {
    ToolPose {
        x: goal.x + 0.003,
        y: goal.y - 0.002,
        angle: goal.angle + 0.1,
        ..goal
    }
}

/// Runs `servo` from `start` once with no guard and once with each
/// script: the reports, in that order.
fn runs<S: Servo + Clone>(
    servo: &S,
    cell: &mut PlanarCell,
    start: ToolPose,
    scripts: &[Scripted],
) -> Vec<ServoReport> {
    let mut reports = Vec::new();
    for script in std::iter::once(None).chain(scripts.iter().map(Some)) {
        let mut s = servo.clone();
        if let Some(script) = script {
            s.guards_mut().push(script.clone());
        }
        cell.place_tool(start).unwrap();
        reports.push(s.run(cell).unwrap());
        if script.is_some_and(|g| g.refuse.is_some()) {
            assert_eq!(cell.tool_pose(), start, "a refused motion is not made");
        }
    }
    reports
}

fn scripts() -> [Scripted; 3] {
    [
        Scripted {
            stop_at: Some(1),
            ..Scripted::default()
        },
        Scripted {
            refuse: Some(Outcome::OutsideEnvelope),
            ..Scripted::default()
        },
        Scripted {
            overrule: Some(Outcome::Untrusted),
            ..Scripted::default()
        },
    ]
}

/// The first two scripts' runs: stopped by the guard on the second image
/// after one motion, and the first motion refused.
fn check_stop_and_refusal(stopped: &ServoReport, refused: &ServoReport) {
    assert_eq!(
        (stopped.outcome, stopped.images, stopped.motions),
        (Outcome::MountChanged, 2, 1)
    );
    assert_eq!(
        (refused.outcome, refused.images, refused.motions),
        (Outcome::OutsideEnvelope, 1, 0)
    );
}

/// The outcomes and counts every servo must show under the scripts, after
/// a free run that converged with motions.
fn check(reports: &[ServoReport]) {
    let [free, stopped, refused, overruled] = reports else {
        panic!("{reports:?}")
    };
    assert!(free.converged() && free.motions > 0, "{free:?}");
    check_stop_and_refusal(stopped, refused);
    assert_eq!(overruled.outcome, Outcome::Untrusted);
    assert_eq!(
        (overruled.images, overruled.motions),
        (free.images, free.motions)
    );
}

#[test]
fn the_supervised_loop_calls_every_guard_hook() {
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    let servo = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    let start = off(cell.goal_pose());
    check(&runs(&servo, &mut cell, start, &scripts()));
}

#[test]
fn the_q_learners_task_calls_every_guard_hook() {
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    let mut servo = ReinforceServo::teach(
        &mut cell,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig::default(),
    )
    .unwrap();
    // Greedy and unchanged by the runs, so each run is the free one.
    servo.set_frozen(true);
    let goal = cell.goal_pose();
    let [stop, refuse, overrule] = scripts();
    let reports = runs(&servo, &mut cell, off(goal), &[stop, refuse]);
    let [free, stopped, refused] = &reports[..] else {
        panic!("{reports:?}")
    };
    assert!(free.motions > 0, "{free:?}");
    check_stop_and_refusal(stopped, refused);
    // At the goal: converged on the first image, unless overruled.
    let reports = runs(&servo, &mut cell, goal, &[overrule]);
    assert_eq!(reports[0].outcome, Outcome::Converged, "{reports:?}");
    assert_eq!(
        (reports[1].outcome, reports[1].images, reports[1].motions),
        (Outcome::Untrusted, 1, 0)
    );
}
