//! Where the part lies against the fingers, from the hand camera (§9: "the
//! possible large position changes can be found by the hand-camera"): a
//! view taught at the grasp pose and the image Jacobian of three probe
//! motions, learned, not calibrated.
//!
//! [`HandView::teach`] is run once with the tool at a good grasp pose and
//! the gripper open: it grabs the part's silhouette, moves the tool by
//! [`PROBE`] along its x and y and turns it about the approach axis, and
//! records how the centroid and the orientation move (the image Jacobian,
//! as the servos of §5 learn theirs). [`HandView::correction`] then turns a
//! later view's difference from the taught one into the tool motion that
//! undoes it: for re-positioning on a part that a failed grasp moved, and
//! for the part's offset in a closed hand when placing it.

use super::hand_error::{HandError, boxed};
use crate::servo::{Arm, Dof, HandCamera, ToolMotion};
use crate::vision::{GeometricFeatures, Preprocessor};
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The probe motions of teaching: 1 mm along x and y, 2° about z.
pub const PROBE: (f64, f64) = (0.001, 0.035);

/// The taught view of the part between the fingers and its image Jacobian.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandView {
    /// The part's features at the taught grasp pose, gripper open.
    pub open: GeometricFeatures,
    /// Its features with the gripper closed on it there.
    pub closed: GeometricFeatures,
    /// Columns: the change of (centroid x, centroid y, orientation) per
    /// metre along tool x, per metre along tool y, per radian about tool z.
    pub jacobian: Matrix3<f64>,
}

fn features<R: HandCamera>(
    robot: &mut R,
    front_end: &Preprocessor,
) -> Result<GeometricFeatures, HandError> {
    let image = robot.grab().map_err(|e| HandError::Camera(boxed(e)))?;
    let mask = front_end.silhouette(&image)?;
    front_end
        .features(&mask)
        .ok_or_else(|| HandError::InvalidInput {
            what: "no part in the hand image".into(),
        })
}

fn move_by<R: Arm>(robot: &mut R, motion: &ToolMotion) -> Result<(), HandError> {
    robot
        .move_tool(motion)
        .map_err(|e| HandError::Arm(boxed(e)))
}

impl HandView {
    /// Teaches the view at the current (good grasp) pose, gripper open
    /// (see the [module docs](self)); `close` closes the gripper and
    /// `open` opens it again, for the closed view. Ends where it began.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: &Preprocessor,
        close: impl FnOnce(&mut R) -> Result<(), HandError>,
        open: impl FnOnce(&mut R) -> Result<(), HandError>,
    ) -> Result<Self, HandError> {
        let at = features(robot, front_end)?;
        let mut jacobian = Matrix3::zeros();
        for (k, (dof, amount)) in [(Dof::Tx, PROBE.0), (Dof::Ty, PROBE.0), (Dof::Rz, PROBE.1)]
            .into_iter()
            .enumerate()
        {
            move_by(robot, &dof.motion(amount))?;
            let f = features(robot, front_end)?;
            move_by(robot, &dof.motion(-amount))?;
            let d = difference(&f, &at);
            jacobian.set_column(k, &(d / amount));
        }
        close(robot)?;
        let closed = features(robot, front_end)?;
        open(robot)?;
        Ok(Self {
            open: at,
            closed,
            jacobian,
        })
    }

    /// The tool motion (x, y in the tool frame and a turn about its z)
    /// that brings a view with features `now` to the `reference` view
    /// (e.g. [`HandView::open`]), by the taught Jacobian; the turn only
    /// where both silhouettes have an orientation. `None` when the
    /// Jacobian cannot be inverted or the result is not finite.
    pub fn correction(
        &self,
        reference: &GeometricFeatures,
        now: &GeometricFeatures,
    ) -> Option<ToolMotion> {
        let d = difference(reference, now);
        let (dx, dy, dr) = if reference.orientation.is_some() && now.orientation.is_some() {
            let s = self.jacobian.try_inverse()? * d;
            (s.x, s.y, s.z)
        } else {
            let j = Matrix2::new(
                self.jacobian[(0, 0)],
                self.jacobian[(0, 1)],
                self.jacobian[(1, 0)],
                self.jacobian[(1, 1)],
            );
            let s = j.try_inverse()? * Vector2::new(d.x, d.y);
            (s.x, s.y, 0.0)
        };
        let m = ToolMotion {
            translation: Vector3::new(dx, dy, 0.0),
            rotation: Vector3::new(0.0, 0.0, dr),
        };
        m.is_finite().then_some(m)
    }
}

/// (centroid x, centroid y, orientation) of `a` less `b`; the orientation
/// difference 0 where either has none, reduced modulo π.
fn difference(a: &GeometricFeatures, b: &GeometricFeatures) -> Vector3<f64> {
    let turn = match (a.orientation, b.orientation) {
        (Some(x), Some(y)) => crate::angle::wrap_upper(x - y, std::f64::consts::PI),
        _ => 0.0,
    };
    Vector3::new(
        a.centroid.x - b.centroid.x,
        a.centroid.y - b.centroid.y,
        turn,
    )
}
