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
use super::{SimError, Testbed};
use crate::servo::{Arm, HandCamera, ToolMotion};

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

    fn joint_positions(&self) -> Vec<f64> {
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
