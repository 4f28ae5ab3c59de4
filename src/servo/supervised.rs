//! Supervised fine-positioning (paper §7.2, Fig. 12, in the three-DOF
//! setting of §6.1): teach a B-spline fuzzy controller from the arm's own
//! perturbation motions, then servo with it.
//!
//! *Teaching.* With the gripper at the goal pose (brought there once, as an
//! operator would), the arm makes a systematic grid of perturbation motions
//! in x, y and the rotation θ about the tool axis, grabs an image at each,
//! and records the motion back to the goal. No camera model, no hand-eye
//! transform: the mapping image → correction is learned from these pairs.
//!
//! *State.* The geometric features of §4.2: the centroid (eq. 3) codes the
//! planar position, the moment axis (eq. 10), taken relative to the goal
//! view's, the rotation. That restricts this controller to long parts; the
//! eigenspace coding of §5 is the route for round ones.
//!
//! *Controller.* One [`FuzzyController`] with three inputs and three
//! outputs (t<sub>x</sub>, t<sub>y</sub>, r<sub>z</sub>), its input ranges
//! those seen while teaching, fitted by batch least squares — the fast,
//! exact alternative to the paper's gradient descent on the same model.
//!
//! *Servoing.* Grab, code, evaluate, move; stop when the commanded
//! correction is below the tolerance, or after a bounded number of images.
//!
//! The whole loop runs on anything that is an [`Arm`] and a [`HandCamera`]:
//! the simulated cell (`sim::Cell`) or a real robot.

use super::{Arm, HandCamera, ServoError, ToolMotion};
use crate::fuzzy::{BSplineBasis, FuzzyController, LeastSquaresConfig, TrainingSet};
use crate::vision::Preprocessor;
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, PI};

/// How to teach and run the planar controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarConfig {
    /// Largest perturbation taught in x and y, metres. Default 0.006.
    pub teach_translation: f64,
    /// Largest perturbation taught about the tool axis, radians. Default
    /// 15° (0.2618).
    pub teach_rotation: f64,
    /// Grid points per perturbed axis, odd so that the goal is one of them;
    /// teaching takes the cube of this many images. Default 5.
    pub teach_steps: usize,
    /// Linguistic terms (B-spline basis functions) per input. Default 5.
    pub terms: usize,
    /// Ridge of the least-squares fit. Default 1e-6.
    pub ridge: f64,
    /// A commanded translation below this ends servoing, metres. Default
    /// 0.0002.
    pub done_translation: f64,
    /// A commanded rotation below this ends servoing, radians. Default
    /// 0.2° (0.00349).
    pub done_rotation: f64,
    /// Most images per servo run. Default 10.
    pub max_images: usize,
}

impl Default for PlanarConfig {
    fn default() -> Self {
        Self {
            teach_translation: 0.006,
            teach_rotation: 15f64.to_radians(),
            teach_steps: 5,
            terms: 5,
            ridge: 1e-6,
            done_translation: 0.0002,
            done_rotation: 0.2f64.to_radians(),
            max_images: 10,
        }
    }
}

impl PlanarConfig {
    fn validate(&self) -> Result<(), ServoError> {
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ServoError::InvalidConfig {
                    name,
                    value,
                    expected: "finite and > 0",
                })
            }
        };
        positive("teach_translation", self.teach_translation)?;
        positive("teach_rotation", self.teach_rotation)?;
        positive("done_translation", self.done_translation)?;
        positive("done_rotation", self.done_rotation)?;
        if self.teach_steps < 3 || self.teach_steps.is_multiple_of(2) {
            return Err(ServoError::InvalidConfig {
                name: "teach_steps",
                value: self.teach_steps as f64,
                expected: "odd and >= 3",
            });
        }
        if self.max_images == 0 {
            return Err(ServoError::InvalidConfig {
                name: "max_images",
                value: 0.0,
                expected: ">= 1",
            });
        }
        Ok(())
    }
}

/// What one servo run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoReport {
    /// Images grabbed, the last one included.
    pub images: usize,
    /// Whether the last commanded correction was below the tolerance.
    pub converged: bool,
}

/// The taught planar (x, y, θ) fine-positioning controller.
#[derive(Debug, Clone)]
pub struct PlanarServo {
    front_end: Preprocessor,
    controller: FuzzyController,
    goal_axis: f64,
    config: PlanarConfig,
}

/// Axis angle difference reduced to [−π/2, π/2): a moment axis has no
/// direction.
fn axis_difference(a: f64) -> f64 {
    (a + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2
}

fn planar(dx: f64, dy: f64, dtheta: f64) -> ToolMotion {
    ToolMotion {
        translation: Vector3::new(dx, dy, 0.0),
        rotation: Vector3::new(0.0, 0.0, dtheta),
    }
}

/// The motion that undoes `m`, in the tool frame after it.
fn inverse(m: &ToolMotion) -> ToolMotion {
    let inv = m.to_isometry().inverse();
    ToolMotion {
        translation: inv.translation.vector,
        rotation: inv.rotation.scaled_axis(),
    }
}

fn arm_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> ServoError {
    ServoError::Arm(Box::new(e))
}

fn camera_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> ServoError {
    ServoError::Camera(Box::new(e))
}

/// Centroid and raw axis angle of the part in the camera's current image.
fn features<C: HandCamera>(
    camera: &mut C,
    front_end: &Preprocessor,
) -> Result<[f64; 3], ServoError> {
    let image = camera.grab().map_err(camera_err)?;
    let mask = front_end.silhouette(&image)?;
    let f = front_end.features(&mask).ok_or(ServoError::OutOfView)?;
    let axis = f.orientation.ok_or(ServoError::NoAxis)?;
    Ok([f.centroid.x, f.centroid.y, axis])
}

impl PlanarServo {
    /// Teaches from the current pose, which must be the goal: perturbs the
    /// tool over the grid of [`PlanarConfig`], records (features, motion
    /// back), returns to the goal after each image, and fits the
    /// controller. Takes `teach_steps³` images.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: PlanarConfig,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let goal_axis = features(robot, &front_end)?[2];
        let n = config.teach_steps;
        let level = |i: usize, max: f64| max * (2.0 * i as f64 / (n - 1) as f64 - 1.0);
        let mut set = TrainingSet::new(3, 3)?;
        for ix in 0..n {
            for iy in 0..n {
                for it in 0..n {
                    let out = planar(
                        level(ix, config.teach_translation),
                        level(iy, config.teach_translation),
                        level(it, config.teach_rotation),
                    );
                    robot.move_tool(&out).map_err(arm_err)?;
                    let mut x = features(robot, &front_end)?;
                    x[2] = axis_difference(x[2] - goal_axis);
                    let back = inverse(&out);
                    set.push(
                        &x,
                        &[back.translation.x, back.translation.y, back.rotation.z],
                    )?;
                    robot.move_tool(&back).map_err(arm_err)?;
                }
            }
        }
        let bases = (0..3)
            .map(|i| {
                let (lo, hi) = set
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (x, _)| {
                        (lo.min(x[i]), hi.max(x[i]))
                    });
                BSplineBasis::new(lo, hi, config.terms)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut controller = FuzzyController::new(bases, 3)?;
        controller.fit_least_squares(
            &set,
            &LeastSquaresConfig {
                ridge: config.ridge,
                ..LeastSquaresConfig::default()
            },
        )?;
        Ok(Self {
            front_end,
            controller,
            goal_axis,
            config,
        })
    }

    /// The learned controller (inputs: centroid x, y in pixels and the axis
    /// angle relative to the goal view's; outputs: t<sub>x</sub>,
    /// t<sub>y</sub> in metres and r<sub>z</sub> in radians).
    pub fn controller(&self) -> &FuzzyController {
        &self.controller
    }

    /// The correction motion the controller commands for `image`.
    pub fn correction(&self, image: &image::RgbImage) -> Result<ToolMotion, ServoError> {
        let mask = self.front_end.silhouette(image)?;
        let f = self
            .front_end
            .features(&mask)
            .ok_or(ServoError::OutOfView)?;
        let axis = f.orientation.ok_or(ServoError::NoAxis)?;
        let c = self.controller.evaluate(&[
            f.centroid.x,
            f.centroid.y,
            axis_difference(axis - self.goal_axis),
        ])?;
        Ok(planar(c[0], c[1], c[2]))
    }

    /// Servos to the goal: grab, correct, move, until the commanded
    /// correction is below the tolerance or `max_images` are used.
    pub fn run<R: Arm + HandCamera>(&self, robot: &mut R) -> Result<ServoReport, ServoError> {
        for images in 1..=self.config.max_images {
            let image = robot.grab().map_err(camera_err)?;
            let step = self.correction(&image)?;
            if step.translation.norm() < self.config.done_translation
                && step.rotation.norm() < self.config.done_rotation
            {
                return Ok(ServoReport {
                    images,
                    converged: true,
                });
            }
            robot.move_tool(&step).map_err(arm_err)?;
        }
        Ok(ServoReport {
            images: self.config.max_images,
            converged: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_difference_wraps_into_half_turn() {
        for (a, want) in [
            (0.1, 0.1),
            (PI - 0.1, -0.1),
            (-PI + 0.1, 0.1),
            (FRAC_PI_2, -FRAC_PI_2),
        ] {
            assert!(
                (axis_difference(a) - want).abs() < 1e-12,
                "{a} -> {}",
                axis_difference(a)
            );
        }
    }

    #[test]
    fn inverse_undoes_a_planar_motion() {
        let m = planar(0.004, -0.002, 0.2);
        let id = m.to_isometry() * inverse(&m).to_isometry();
        assert!(id.translation.vector.norm() < 1e-15);
        assert!(id.rotation.angle() < 1e-15);
    }

    #[test]
    fn bad_configs_are_refused() {
        let even = PlanarConfig {
            teach_steps: 4,
            ..PlanarConfig::default()
        };
        assert!(matches!(
            even.validate(),
            Err(ServoError::InvalidConfig {
                name: "teach_steps",
                ..
            })
        ));
        let nan = PlanarConfig {
            done_rotation: f64::NAN,
            ..PlanarConfig::default()
        };
        assert!(nan.validate().is_err());
        assert!(PlanarConfig::default().validate().is_ok());
    }
}
