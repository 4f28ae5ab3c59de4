//! Where the part lies against the fingers, from the hand camera (§9: "the
//! possible large position changes can be found by the hand-camera"): a
//! view taught at the grasp pose and the image Jacobian of four probe
//! motions, learned, not calibrated.
//!
//! [`HandView::teach`] is run once with the tool at a good grasp pose and
//! the gripper open: it grabs the part's silhouette, moves the tool by
//! [`PROBE`] along its x, y and z and turns it about z, and records how
//! the silhouette's [`ViewFeatures`] move (the image Jacobian, as the
//! servos of §5 learn theirs; the area is the height cue of §4.2).
//! [`HandView::correction`] then turns a later view's difference from the
//! taught one into the tool motion that undoes it: for re-positioning on a
//! part that a failed grasp moved, and for the part's offset in a closed
//! hand when placing it.

use super::hand_error::{HandError, boxed};
use crate::servo::{Arm, Dof, HandCamera, ToolMotion};
use crate::vision::{Mask, Moments, Preprocessor};
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The probe motions of teaching: 1 mm along x, y and z, 2° about z.
pub const PROBE: (f64, f64) = (0.001, 0.035);

/// Most translation a [`HandView::correction`] may give, metres: 6 mm,
/// beyond the gripper's 5 mm clearance. A larger one is not a part seen
/// off but a view the taught Jacobian does not cover (a long slat clipped
/// by the image's edges moves little in it along its length, so the
/// inverse blows a small change up).
pub const MAX_CORRECTION: f64 = 0.006;

/// What the hand view compares: the silhouette's centroid and area, and
/// its turn with the part's period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewFeatures {
    /// Centroid, pixels.
    pub centroid: [f64; 2],
    /// Area, pixels.
    pub area: f64,
    /// The turn, radians, modulo 2π/n for a part of n-fold symmetry: for
    /// n ≤ 2 the moments' long axis (eq. 10), for n ≥ 3 the argument of
    /// the silhouette's n-th angular harmonic about its centroid, over
    /// n. `None` when too round to tell.
    pub angle: Option<f64>,
}

impl ViewFeatures {
    /// The features of `mask` for a part of `symmetry`-fold symmetry;
    /// `None` for an empty mask.
    pub fn of(mask: &Mask, symmetry: u32, front_end: &Preprocessor) -> Option<Self> {
        let f = front_end.features(mask)?;
        let n = symmetry.max(1);
        let angle = if n <= 2 {
            f.orientation
        } else {
            let (cx, cy) = (f.centroid.x, f.centroid.y);
            let w = mask.width() as usize;
            let (mut re, mut im, mut norm) = (0.0, 0.0, 0.0);
            for (i, _) in mask.as_slice().iter().enumerate().filter(|(_, v)| **v != 0) {
                let (dx, dy) = ((i % w) as f64 - cx, (i / w) as f64 - cy);
                let r2 = dx * dx + dy * dy;
                let phi = dy.atan2(dx) * f64::from(n);
                re += r2 * phi.cos();
                im += r2 * phi.sin();
                norm += r2;
            }
            // A harmonic under 1 % of the total is noise, not a shape.
            (norm > 0.0 && re.hypot(im) > 0.01 * norm).then(|| im.atan2(re) / f64::from(n))
        };
        Some(Self {
            centroid: [f.centroid.x, f.centroid.y],
            area: Moments::of(mask).area(),
            angle,
        })
    }
}

/// The taught view of the part between the fingers and its image Jacobian.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandView {
    /// The part's symmetry (its turn is compared modulo 2π/n).
    pub symmetry: u32,
    /// The part's features at the taught grasp pose, gripper open.
    pub open: ViewFeatures,
    /// Its features with the gripper closed on it there.
    pub closed: ViewFeatures,
    /// Columns: the change of (centroid x, centroid y, area, turn) per
    /// metre along tool x, y, z and per radian about tool z.
    pub jacobian: Matrix4<f64>,
}

fn look<R: HandCamera>(
    robot: &mut R,
    front_end: &Preprocessor,
    symmetry: u32,
) -> Result<ViewFeatures, HandError> {
    let image = robot.grab().map_err(|e| HandError::Camera(boxed(e)))?;
    let mask = front_end.silhouette(&image)?;
    ViewFeatures::of(&mask, symmetry, front_end).ok_or_else(|| HandError::InvalidInput {
        what: "no part in the hand image".into(),
    })
}

fn move_by<R: Arm>(robot: &mut R, motion: &ToolMotion) -> Result<(), HandError> {
    robot
        .move_tool(motion)
        .map_err(|e| HandError::Arm(boxed(e)))
}

impl HandView {
    /// Teaches the view of a part of `symmetry`-fold symmetry at the
    /// current (good grasp) pose, gripper open (see the
    /// [module docs](self)); `close` closes the gripper and `open` opens
    /// it again, for the closed view. The z probe goes up (away from the
    /// table). Ends where it began.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: &Preprocessor,
        symmetry: u32,
        close: impl FnOnce(&mut R) -> Result<(), HandError>,
        open: impl FnOnce(&mut R) -> Result<(), HandError>,
    ) -> Result<Self, HandError> {
        let at = look(robot, front_end, symmetry)?;
        let mut jacobian = Matrix4::zeros();
        let probes = [
            (Dof::Tx, PROBE.0),
            (Dof::Ty, PROBE.0),
            (Dof::Tz, -PROBE.0),
            (Dof::Rz, PROBE.1),
        ];
        for (k, (dof, amount)) in probes.into_iter().enumerate() {
            move_by(robot, &dof.motion(amount))?;
            let f = look(robot, front_end, symmetry)?;
            move_by(robot, &dof.motion(-amount))?;
            let d = difference(&f, &at, symmetry);
            jacobian.set_column(k, &(d / amount));
        }
        close(robot)?;
        let closed = look(robot, front_end, symmetry)?;
        open(robot)?;
        Ok(Self {
            symmetry,
            open: at,
            closed,
            jacobian,
        })
    }

    /// The features of the part in `mask`, for this view's part.
    pub fn features(&self, mask: &Mask, front_end: &Preprocessor) -> Option<ViewFeatures> {
        ViewFeatures::of(mask, self.symmetry, front_end)
    }

    /// The tool motion (x, y, z in the tool frame and a turn about its z)
    /// that brings a view with features `now` to the `reference` view
    /// (e.g. [`HandView::open`]), by the taught Jacobian; no turn where
    /// either view has no angle. `None` when the Jacobian cannot be
    /// inverted, the result is not finite or it moves more than
    /// [`MAX_CORRECTION`].
    pub fn correction(&self, reference: &ViewFeatures, now: &ViewFeatures) -> Option<ToolMotion> {
        let d = difference(reference, now, self.symmetry);
        let s = if reference.angle.is_some() && now.angle.is_some() {
            self.jacobian.try_inverse()? * d
        } else {
            let j: Matrix3<f64> = self.jacobian.fixed_view::<3, 3>(0, 0).into_owned();
            let s = j.try_inverse()? * Vector3::new(d.x, d.y, d.z);
            Vector4::new(s.x, s.y, s.z, 0.0)
        };
        let m = ToolMotion {
            translation: Vector3::new(s.x, s.y, s.z),
            rotation: Vector3::new(0.0, 0.0, s.w),
        };
        (m.is_finite() && m.translation.norm() <= MAX_CORRECTION).then_some(m)
    }
}

/// (centroid x, centroid y, area, turn) of `a` less `b`; the turn
/// difference 0 where either has none, reduced modulo the part's period.
fn difference(a: &ViewFeatures, b: &ViewFeatures, symmetry: u32) -> Vector4<f64> {
    let n = symmetry.max(1);
    let period = if n <= 2 { PI } else { TAU / f64::from(n) };
    let turn = match (a.angle, b.angle) {
        (Some(x), Some(y)) => crate::angle::wrap_upper(x - y, period),
        _ => 0.0,
    };
    Vector4::new(
        a.centroid[0] - b.centroid[0],
        a.centroid[1] - b.centroid[1],
        a.area - b.area,
        turn,
    )
}
