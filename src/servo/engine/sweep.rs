//! The one teaching sweep of the servos that teach by perturbation: the
//! arm visits poses around the goal, one image at each, and comes back.
//!
//! The supervised servo's design (x, y, z, θ), the cascade's six-DOF design
//! and the Q-learner's warm-start grid are all visited here: poses of a
//! design from one straight to the next ([`Sweep::visit`]), grid points out
//! from the goal and back ([`Sweep::out_and_back`]), each image told to
//! the observer as a teaching image ([`Observer::teaching`]). No camera
//! model enters: the servo pairs each image with the perturbation it came
//! from.

use crate::servo::{
    Arm, HandCamera, Observer, ServoError, TeachEvent, ToolMotion, arm_err, camera_err,
};
use image::RgbImage;
use nalgebra::Isometry3;

/// A sweep under way from the goal pose.
pub(crate) struct Sweep<'a, R> {
    robot: &'a mut R,
    observer: &'a mut dyn Observer,
    /// Where the tool is, in the goal's tool frame.
    at: Isometry3<f64>,
    /// Teaching images grabbed, those before the sweep included.
    images: usize,
    /// Teaching images planned in all.
    planned: usize,
}

impl<'a, R: Arm + HandCamera> Sweep<'a, R> {
    /// A sweep from the goal pose, after `before` teaching images of
    /// `planned` in all.
    pub(crate) fn new(
        robot: &'a mut R,
        observer: &'a mut dyn Observer,
        before: usize,
        planned: usize,
    ) -> Self {
        Self {
            robot,
            observer,
            at: Isometry3::identity(),
            images: before,
            planned,
        }
    }

    /// Moves the tool straight from the last pose visited to `pose` (in
    /// the goal's tool frame) and grabs its image.
    pub(crate) fn visit(&mut self, pose: Isometry3<f64>) -> Result<RgbImage, ServoError> {
        let step = ToolMotion::from_isometry(&(self.at.inverse() * pose));
        self.robot.move_tool(&step).map_err(arm_err)?;
        self.at = pose;
        self.grab()
    }

    /// Moves the tool by `motion` from the goal (where the sweep must be),
    /// grabs the image there and moves back.
    pub(crate) fn out_and_back(&mut self, motion: &ToolMotion) -> Result<RgbImage, ServoError> {
        self.robot.move_tool(motion).map_err(arm_err)?;
        let image = self.grab()?;
        let back = ToolMotion::from_isometry(&motion.to_isometry().inverse());
        self.robot.move_tool(&back).map_err(arm_err)?;
        Ok(image)
    }

    fn grab(&mut self) -> Result<RgbImage, ServoError> {
        let image = self.robot.grab().map_err(camera_err)?;
        self.images += 1;
        self.observer.teaching(&TeachEvent {
            image: self.images,
            planned: self.planned,
        });
        Ok(image)
    }

    /// Moves the tool back to the goal from the last pose visited.
    pub(crate) fn finish(self) -> Result<(), ServoError> {
        let back = ToolMotion::from_isometry(&self.at.inverse());
        self.robot.move_tool(&back).map_err(arm_err)
    }
}
