//! What the controllers command: a relative motion of the tool in its own
//! frame ([`ToolMotion`]), and its six degrees of freedom ([`Dof`]).

use super::*;

/// One degree of freedom of the tool, in the tool frame (paper §3:
/// t<sub>x</sub>, t<sub>y</sub>, t<sub>z</sub>, r<sub>x</sub>, r<sub>y</sub>, r<sub>z</sub>).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Dof {
    /// Translation along the tool's x axis.
    Tx,
    /// Translation along the tool's y axis.
    Ty,
    /// Translation along the tool's z axis (the approach direction).
    Tz,
    /// Rotation about the tool's x axis.
    Rx,
    /// Rotation about the tool's y axis.
    Ry,
    /// Rotation about the tool's z axis.
    Rz,
}

impl Dof {
    /// All six, in the paper's order.
    pub const ALL: [Dof; 6] = [Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz];

    /// The motion of `amount` (metres or radians) along this degree of freedom.
    pub fn motion(self, amount: f64) -> ToolMotion {
        let mut m = ToolMotion::default();
        match self {
            Dof::Tx => m.translation.x = amount,
            Dof::Ty => m.translation.y = amount,
            Dof::Tz => m.translation.z = amount,
            Dof::Rx => m.rotation.x = amount,
            Dof::Ry => m.rotation.y = amount,
            Dof::Rz => m.rotation.z = amount,
        }
        m
    }
}

/// A relative motion of the tool, expressed in the current tool frame.
///
/// `translation` is in metres; `rotation` is a rotation vector (axis times
/// angle, radians). The motion is applied as one rigid transform: the new
/// tool pose is `current * Isometry3(translation, exp(rotation))`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ToolMotion {
    /// Translation in the tool frame, metres. Default zero.
    pub translation: Vector3<f64>,
    /// Rotation vector in the tool frame, radians. Default zero.
    pub rotation: Vector3<f64>,
}

impl ToolMotion {
    /// The motion as a rigid transform in the tool frame.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_scaled_axis(self.rotation),
        )
    }

    /// The motion of the rigid transform `i` in the tool frame (its
    /// rotation as a rotation vector): the inverse of
    /// [`to_isometry`](Self::to_isometry).
    pub fn from_isometry(i: &Isometry3<f64>) -> Self {
        Self {
            translation: i.translation.vector,
            rotation: i.rotation.scaled_axis(),
        }
    }

    /// Whether every component is finite (no NaN, no infinity).
    pub fn is_finite(&self) -> bool {
        self.translation
            .iter()
            .chain(self.rotation.iter())
            .all(|v| v.is_finite())
    }
}
