//! The whole simulated cell as the controllers see it: an [`Arm`] and a
//! [`HandCamera`], and nothing more.
//!
//! A [`Cell`] pairs a [`Testbed`] (arm, gripper, table, parts) with a
//! [`Renderer`] that draws the hand camera's view of it. Handing a
//! controller a `Cell` gives it exactly what the real PUMA 260 would: tool
//! motions and images. The truth about where things are stays behind
//! [`super::Truth`], reached through [`Cell::testbed`] by the code that
//! teaches and scores.
//!
//! ```no_run
//! use eyeinhand::prelude::*;
//! use eyeinhand::sim::render::{RenderConfig, Renderer};
//! use eyeinhand::sim::{parts::catalogue, Cell, Scenario, Testbed, Truth};
//!
//! let scenario = Scenario::builder()
//!     .parts(vec![catalogue()[6].clone()])
//!     .seed(3)
//!     .build()?;
//! let mut cell = Cell::new(Testbed::new(scenario)?, Renderer::new(RenderConfig::default())?);
//! let image = cell.grab()?;
//! let features = Preprocessor::default().features(&Preprocessor::default().silhouette(&image)?);
//! println!("{features:?}");
//! cell.move_tool(&Dof::Tx.motion(0.005))?;
//! println!("true error now {:?}", Truth::error(cell.testbed()));
//! # Ok::<(), eyeinhand::Error>(())
//! ```

use super::render::{RenderError, Renderer};
use super::scene::GraspFailure;
use super::{SimError, Testbed};
use crate::pick::Workcell;
use crate::servo::{Arm, HandCamera, ToolMotion};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// The survey pose of the simulated cell: the tool pointing straight down
/// 0.12 m above the table at (0.12, −0.2) m, beside the table region, so
/// that the arm hides none of the region from the overview camera.
pub fn survey_pose() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.12, -0.2, 0.12),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// A [`Testbed`] with a [`Renderer`] for its hand camera.
#[derive(Debug)]
pub struct Cell {
    testbed: Testbed,
    renderer: Renderer,
}

impl Cell {
    /// The cell of `testbed`, drawn by `renderer`.
    pub fn new(testbed: Testbed, renderer: Renderer) -> Self {
        Self { testbed, renderer }
    }

    /// The testbed, for [`super::Truth`] (teaching and scoring) and for
    /// physical grasps.
    pub fn testbed(&self) -> &Testbed {
        &self.testbed
    }

    /// The testbed, mutably: for [`super::Truth::place_tool`] and
    /// [`Testbed::grasp`].
    pub fn testbed_mut(&mut self) -> &mut Testbed {
        &mut self.testbed
    }

    /// The renderer, e.g. to ask which adapter it uses.
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// The testbed and the renderer, taken apart again.
    pub fn into_parts(self) -> (Testbed, Renderer) {
        (self.testbed, self.renderer)
    }
}

impl Arm for Cell {
    type Error = SimError;

    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), SimError> {
        self.testbed.move_tool(motion)
    }

    fn joint_positions(&self) -> Option<Vec<f64>> {
        self.testbed.joint_positions()
    }
}

impl HandCamera for Cell {
    type Error = RenderError;

    /// Renders the hand camera's view of the testbed as it stands now.
    fn grab(&mut self) -> Result<image::RgbImage, RenderError> {
        self.renderer.render(&self.testbed.hand_snapshot())
    }
}

/// Why the cell's overview camera, survey move or gripper failed.
#[derive(Debug, thiserror::Error)]
pub enum CellError {
    /// The arm could not move.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The overview image could not be drawn.
    #[error(transparent)]
    Render(#[from] RenderError),
}

impl Workcell for Cell {
    type CellError = CellError;

    /// Moves the tool to [`survey_pose`].
    fn survey(&mut self) -> Result<(), CellError> {
        Ok(self.testbed.move_tool_to_pose(&survey_pose())?)
    }

    /// Renders [`Testbed::overview_snapshot`].
    fn overview(&mut self) -> Result<image::RgbImage, CellError> {
        Ok(self.renderer.render(&self.testbed.overview_snapshot())?)
    }

    fn open_gripper(&mut self, width: f64) -> Result<(), CellError> {
        self.testbed.open_gripper(width);
        Ok(())
    }

    /// [`Testbed::grasp_here`], answering only what a real gripper knows:
    /// whether its fingers met something ([`GraspFailure::Missed`] and
    /// [`GraspFailure::FingersCollide`] are `false`). Whether the part
    /// rose — the simulator's truth — stays in [`super::Truth::held`] for
    /// scoring.
    fn grasp(&mut self) -> Result<bool, CellError> {
        let report = self.testbed.grasp_here();
        Ok(!matches!(
            report.failure,
            Some(GraspFailure::Missed | GraspFailure::FingersCollide)
        ))
    }

    /// [`Testbed::put_away`].
    fn put_away(&mut self) -> Result<(), CellError> {
        self.testbed.put_away();
        Ok(())
    }
}
