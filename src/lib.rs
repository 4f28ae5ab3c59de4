//! # eyeinhand
//!
//! Calibration-free, learned visual fine-positioning of robot arms with an
//! eye-in-hand camera, after the paper *A General Learning Approach to
//! Visually Guided 3D-Positioning and Pose Control of Robot Arms*.
//!
//! A robot arm has coarsely reached a part on a table. From the hand
//! camera's image alone, the controllers of this crate bring the gripper to
//! the exact grasp pose. They never know where the camera is: no hand-eye
//! transform, no camera intrinsics, no object model. They learn the mapping
//! *image → correction motion* from the arm's own perturbation motions
//! around the goal.
//!
//! ## 1. From a camera image to a state: the front end
//!
//! Every control cycle starts in [`vision`] (paper §4.1, §4.2, Fig. 4): the
//! RGB image is smoothed with a mean filter against the table's granular
//! texture, each pixel's colourfulness is measured by MaxDiff
//! (`max |x − y|` over its channel pairs, eq. 1), the MaxDiff image is
//! thresholded (fixed, or Otsu's threshold for varying lighting), pixels
//! without eight foreground neighbours are dropped, and the largest
//! 8-connected component is the object in focus. Its moments give the
//! geometric part of the robot state: the area M₀₀ codes the height, the
//! centre of gravity (eq. 3) the planar position, and for a long part the
//! axis angle θ = ½·atan2(b, a − c) (eq. 10) the orientation.
//!
//! ```
//! use eyeinhand::prelude::*;
//! use eyeinhand::vision::SyntheticScene;
//!
//! // A hand-camera-like image (seeded): a coloured slat with a specular
//! // highlight and a cube, on a grey granular table. A real program would
//! // take `HandCamera::grab()` here.
//! let scene = SyntheticScene::hand_camera(640, 480, 11);
//! let image = scene.render();
//!
//! // The paper's chain with its defaults: 3×3 mean filter, MaxDiff, Otsu's
//! // threshold (never below 30), 8-neighbour cleanup, largest component.
//! let front_end = Preprocessor::new(PreprocessorConfig::default())?;
//! let mask: Mask = front_end.silhouette(&image)?;
//! let features: GeometricFeatures = front_end.features(&mask).expect("a part is in view");
//!
//! println!(
//!     "area {} px, centroid ({:.2}, {:.2}), axis {:?} rad, elongation {:.2}",
//!     features.area, features.centroid.x, features.centroid.y,
//!     features.orientation, features.elongation,
//! );
//!
//! // The slat's true pose is known for a synthetic scene: compare.
//! let slat = &scene.parts[0];
//! assert!((features.centroid - slat.centre).norm() < 1.0); // pixels
//! let axis = features.orientation.expect("a slat is long, not round");
//! assert!((axis - slat.angle).abs() < 1f64.to_radians());
//!
//! // The same through the moments, and for a part that is "too round".
//! let moments = Moments::of(&mask);
//! assert_eq!(moments.area(), features.area);
//! let disc = Mask::from_fn(64, 64, |x, y| (x as f64 - 30.0).hypot(y as f64 - 33.0) < 20.0)?;
//! assert_eq!(Moments::of(&disc).features().unwrap().orientation, None);
//! # Ok::<(), eyeinhand::Error>(())
//! ```
//!
//! Bad input is a typed error, never a panic and never a NaN: a zero-sized
//! image or a pixel buffer of the wrong length is a
//! [`vision::VisionError`], and an image with no part in view gives an
//! empty mask and `None` features.
//!
//! ```
//! use eyeinhand::prelude::*;
//! use eyeinhand::vision::VisionError;
//! use eyeinhand::image::RgbImage;
//!
//! let front_end = Preprocessor::default();
//! assert!(matches!(
//!     front_end.silhouette(&RgbImage::new(0, 480)),
//!     Err(VisionError::EmptyImage { .. })
//! ));
//! let grey = RgbImage::from_pixel(64, 48, eyeinhand::image::Rgb([128, 128, 128]));
//! let mask = front_end.silhouette(&grey)?;
//! assert_eq!(mask.count(), 0);
//! assert_eq!(front_end.features(&mask), None);
//! # Ok::<(), eyeinhand::Error>(())
//! ```
//!
//! ## 2. The rest of a control cycle
//!
//! ```text
//! HandCamera::grab()                         -> image::RgbImage
//!   vision::Preprocessor::silhouette(&img)   -> Mask
//!   vision::Moments::of(&mask)               -> GeometricFeatures { area, centroid, orientation }
//!   eigen: project the crop centred on the centroid into the eigenspace (§5)
//!          and code the orientation from principal-component pairs
//!   servo: hybrid state = geometric features + orientation code
//!   controller: fuzzy (B-spline, supervised, §6) or Q-learner cascade (§7)
//! Arm::move_tool(ToolMotion)
//! ```
//!
//! - [`eigen`]: appearance-based orientation coding for parts without a
//!   long axis (§5): snapshot PCA, the period count of Fig. 7, the pair
//!   search of §5.5.
//! - [`fuzzy`]: the B-spline fuzzy controller (§7.1, §7.2).
//! - [`learn`]: the Q-learner hierarchy of Fig. 13 with experience replay,
//!   learner modes and cascades (§6, §7.3, §7.4).
//! - [`servo`]: the [`Arm`](servo::Arm) and [`HandCamera`](servo::HandCamera)
//!   traits and the closed loops, such as
//!   [`SupervisedServo`](servo::SupervisedServo) for x, y, θ and height,
//!   taught by perturbation (§7.2), over the hybrid state of
//!   [`StateEncoder`](servo::StateEncoder) (centroid, area, moment axis or
//!   eigenspace coding).
//! - `sim` (feature `sim`): a simulated PUMA 260 cell — URDF arm, rapier
//!   physics, wgpu hand camera — standing in for the real arm.
//!
//! ## 3. The whole loop, on the simulated cell
//!
//! Teach a controller from the arm's own perturbation motions around the
//! goal, then bring the gripper back from an offset with images alone. The
//! truth about poses is used only to put the gripper at the goal once (as
//! an operator would) and to score.
//!
#![cfg_attr(feature = "sim", doc = "```")]
#![cfg_attr(not(feature = "sim"), doc = "```ignore")]
//! use eyeinhand::nalgebra::Isometry3;
//! use eyeinhand::prelude::*;
//! use eyeinhand::servo::{SupervisedConfig, SupervisedServo};
//! use eyeinhand::sim::render::{RenderConfig, Renderer};
//! use eyeinhand::sim::{parts::catalogue, Cell, Scenario, Testbed, Truth, DEFAULT_APPROACH};
//!
//! let scenario = Scenario::builder().parts(vec![catalogue()[6].clone()]).seed(100).build()?;
//! let mut cell = Cell::new(Testbed::new(scenario)?, Renderer::new(RenderConfig::default())?);
//!
//! // The goal: 70 mm above the grasp pose (the tool's z points down).
//! let goal = Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH);
//! Truth::place_tool(cell.testbed_mut(), &goal)?;
//! let config = SupervisedConfig { teach_samples: 30, ..SupervisedConfig::default() };
//! let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &config)?;
//!
//! // Off by 4 mm, −3 mm, 8 mm in height and 8°, then servo back.
//! let offset = Isometry3::new([0.004, -0.003, 0.008].into(), [0.0, 0.0, 0.14].into());
//! Truth::place_tool(cell.testbed_mut(), &(goal * offset))?;
//! let report = servo.run(&mut cell)?;
//! let error = Truth::error(cell.testbed());
//! assert!(report.converged(), "{:?}", report.outcome);
//! assert!(error.translation.xy().norm() < 1e-3 && error.yaw.abs() < 1f64.to_radians());
//! # Ok::<(), eyeinhand::Error>(())
//! ```
//!
//! Units are metres and radians in every API; image quantities are in
//! pixels, with the centre of pixel column i at x = i.
#![deny(missing_docs)]

mod angle;
mod checked_serde;
pub mod eigen;
pub mod error;
pub mod fuzzy;
pub mod learn;
pub mod persist;
pub mod pick;
pub mod planar_cell;
#[cfg(test)]
mod proptest_cases;
pub mod recognise;
#[cfg(feature = "record")]
pub mod record;
pub mod servo;
#[cfg(feature = "sim")]
pub mod sim;
pub mod vision;

pub use error::{Error, Result};
pub use image;
pub use nalgebra;

/// The types most programs need.
pub mod prelude {
    pub use crate::eigen::{Eigenspace, EigenspaceConfig, OrientationCoding};
    pub use crate::error::{Error, Result};
    pub use crate::fuzzy::{BSplineBasis, FuzzyController, TrainingSet};
    pub use crate::learn::{GraspLearnerCascade, MultiModeLearner, QLearner, QTable, Task};
    pub use crate::persist::Persist;
    pub use crate::servo::{
        Arm, Dof, HandCamera, Outcome, Servo, ServoReport, SupervisedConfig, SupervisedServo,
        ToolMotion,
    };
    #[cfg(feature = "sim")]
    pub use crate::sim::render::{RenderConfig, Renderer};
    #[cfg(feature = "sim")]
    pub use crate::sim::{Cell, Scenario, Testbed, Truth};
    pub use crate::vision::{
        GeometricFeatures, Mask, Moments, Preprocessor, PreprocessorConfig, Threshold,
    };
}

/// The README's examples, compiled as doctests so that the guide stays true.
#[cfg(all(doctest, feature = "sim"))]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
