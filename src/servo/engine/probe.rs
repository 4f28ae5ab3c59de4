//! The test motions (§9) that confirm a convergence: at the pose the servo
//! and its guards judged converged, the arm makes each guard's
//! [`Guard::probes`](super::Guard::probes), one image at each, comes back
//! and lets the guard [`verify`](super::Guard::verify) the convergence on
//! them. Every probe step is bounded by the guards like any motion (a step
//! a guard would shorten or refuse is not made, and the convergence is
//! then not confirmed); the report counts the probes' images apart from
//! the cycles' ([`ServoReport::probe_images`](crate::servo::ServoReport)).

use super::{Guards, Policy};
use crate::servo::{
    Arm, GuardInput, HandCamera, Outcome, ServoError, State, ToolMotion, arm_err, camera_err,
};
use crate::vision::Mask;
use image::RgbImage;
use nalgebra::Isometry3;

/// One probe's view.
struct Probed {
    image: RgbImage,
    silhouette: Mask,
    state: Option<State>,
    /// The tool's motion since the run's start.
    travelled: Isometry3<f64>,
}

/// The guards' judgement of the convergence `at` after their test
/// motions: `Some(outcome)` replaces it. The tool ends where it started.
/// `images` counts the probes' images.
pub(crate) fn verify<R: Arm + HandCamera, P: Policy>(
    robot: &mut R,
    policy: &mut P,
    guards: &mut Guards,
    at: &GuardInput<'_>,
    images: &mut usize,
) -> Result<Option<Outcome>, ServoError> {
    for i in 0..guards.len() {
        let motions = guards.probes_of(i);
        if motions.is_empty() {
            continue;
        }
        let Some(seen) = visit(robot, policy, guards, at, &motions, images)? else {
            return Ok(Some(Outcome::Untrusted));
        };
        let inputs: Vec<GuardInput<'_>> = seen
            .iter()
            .enumerate()
            .map(|(k, p)| GuardInput {
                index: at.index + 1 + k,
                image: &p.image,
                silhouette: &p.silhouette,
                state: p.state.as_ref(),
                travelled: &p.travelled,
            })
            .collect();
        if let Some(outcome) = guards.verify_of(i, at, &inputs) {
            return Ok(Some(outcome));
        }
    }
    Ok(None)
}

/// The views at `motions` from the converged pose, the tool back there
/// after; `None` where a guard would not let a step be made as asked.
fn visit<R: Arm + HandCamera, P: Policy>(
    robot: &mut R,
    policy: &mut P,
    guards: &mut Guards,
    at: &GuardInput<'_>,
    motions: &[ToolMotion],
    images: &mut usize,
) -> Result<Option<Vec<Probed>>, ServoError> {
    // Where the tool is, in the converged pose's tool frame.
    let mut here = Isometry3::identity();
    let mut seen = Vec::with_capacity(motions.len());
    for motion in motions {
        let step = ToolMotion::from_isometry(&(here.inverse() * motion.to_isometry()));
        let travelled = at.travelled * here;
        let input = GuardInput {
            travelled: &travelled,
            ..*at
        };
        if guards.bound(&input, step) != Ok(step) {
            back(robot, &here)?;
            return Ok(None);
        }
        robot.test_motion(&step).map_err(arm_err)?;
        here = motion.to_isometry();
        let image = robot.grab().map_err(camera_err)?;
        *images += 1;
        let view = policy.observe(&image)?;
        seen.push(Probed {
            image,
            silhouette: view.silhouette,
            state: view.state,
            travelled: at.travelled * here,
        });
    }
    back(robot, &here)?;
    Ok(Some(seen))
}

/// Moves the tool from `here` back to the converged pose.
fn back<R: Arm>(robot: &mut R, here: &Isometry3<f64>) -> Result<(), ServoError> {
    if *here == Isometry3::identity() {
        return Ok(());
    }
    robot
        .test_motion(&ToolMotion::from_isometry(&here.inverse()))
        .map_err(arm_err)
}
