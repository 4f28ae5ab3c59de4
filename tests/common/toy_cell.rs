//! A toy cell without the simulator, for the bad-input tests and the fuzz
//! harness of the saved models (`tests/algorithms`): an arm that moves a
//! pose, a hand camera that draws one red part where an unknown mapping
//! puts it, and an overview camera that shows it on a grey table.

use eyeinhand::image::{Rgb, RgbImage};
use eyeinhand::nalgebra::{Point2, Vector2};
use eyeinhand::pick::{CoarseMap, CoarseSample, ForceTorqueSensor, Workcell, Wrench};
use eyeinhand::servo::{Arm, HandCamera, ToolMotion};
use std::convert::Infallible;

/// The tool's offset (x, y, height, θ) from the goal, and a hand camera
/// that draws a red L (a bar with a stub at one end, so that no turn but a
/// whole one repeats it), smaller as the tool rises.
#[derive(Debug, Clone)]
pub struct Toy {
    pub pose: [f64; 4],
}

/// Where [`Workcell::survey`] puts the tool: the coarse map of
/// [`coarse_map`] brings it back to the goal above the overview's part.
pub const SURVEY: [f64; 4] = [-0.025, 0.04, -0.05, 0.0];

/// Red of the parts.
pub const RED: [u8; 3] = [190, 25, 20];

impl Toy {
    /// At the goal.
    pub fn new() -> Self {
        Self { pose: [0.0; 4] }
    }
}

impl Arm for Toy {
    type Error = Infallible;
    fn move_tool(&mut self, m: &ToolMotion) -> Result<(), Infallible> {
        let [x, y, z, t] = self.pose;
        let (s, c) = t.sin_cos();
        let (mx, my) = (m.translation.x, m.translation.y);
        self.pose = [
            x + c * mx - s * my,
            y + s * mx + c * my,
            z + m.translation.z,
            t + m.rotation.z,
        ];
        Ok(())
    }
}

impl HandCamera for Toy {
    type Error = Infallible;
    fn grab(&mut self) -> Result<RgbImage, Infallible> {
        let [x, y, z, t] = self.pose;
        let scale = 0.07 / (0.07 + z).max(0.02);
        let (u0, v0, a) = (160.0 + 1600.0 * y, 120.0 - 1200.0 * x, 0.37 - t);
        let (s, c) = a.sin_cos();
        Ok(RgbImage::from_fn(320, 240, |px, py| {
            let (du, dv) = (f64::from(px) - u0, f64::from(py) - v0);
            let (along, across) = ((c * du + s * dv) / scale, (-s * du + c * dv) / scale);
            let bar = along.abs() < 22.0 && across.abs() < 5.0;
            let stub = (12.0..22.0).contains(&along) && (5.0..12.0).contains(&across);
            if bar || stub {
                Rgb([200, 30, 30])
            } else {
                Rgb([110, 110, 110])
            }
        }))
    }
}

/// A wrist sensor that feels nothing: the toy's grasp lifts no load, so
/// its picks end as the hand camera alone judges them.
impl ForceTorqueSensor for Toy {
    type Error = Infallible;
    fn wrench(&mut self) -> Result<Wrench, Infallible> {
        Ok(Wrench::default())
    }
}

impl Workcell for Toy {
    type CellError = Infallible;
    fn survey(&mut self) -> Result<(), Infallible> {
        self.pose = SURVEY;
        Ok(())
    }
    fn overview(&mut self) -> Result<RgbImage, Infallible> {
        Ok(view(&[(RED, 20, 20, 40, 10)]))
    }
    fn open_gripper(&mut self, _: f64) -> Result<(), Infallible> {
        Ok(())
    }
    fn grasp(&mut self) -> Result<bool, Infallible> {
        Ok(true)
    }
    fn put_away(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

/// An overview of the table: bars of colour `c` at (x, y), `len` × `wid`
/// pixels, on grey.
pub fn view(bars: &[([u8; 3], u32, u32, u32, u32)]) -> RgbImage {
    RgbImage::from_fn(160, 120, |x, y| {
        for &(c, bx, by, len, wid) in bars {
            if (bx..bx + len).contains(&x) && (by..by + wid).contains(&y) {
                return Rgb(c);
            }
        }
        Rgb([110, 110, 110])
    })
}

/// Three samples of the overview → motion map: the motion from
/// [`SURVEY`] to above the part at an overview pixel.
pub fn coarse_samples() -> Vec<CoarseSample> {
    // The part of the overview (a bar from (20, 20), 40 × 10) is centred
    // at (39.5, 24.5) where the motion is −SURVEY's x and y.
    let motion =
        |u: f64, v: f64| Vector2::new(0.025 + 1e-3 * (v - 24.5), -0.04 - 1e-3 * (u - 39.5));
    [(10.0, 20.0), (150.0, 30.0), (80.0, 110.0)]
        .iter()
        .map(|&(u, v)| CoarseSample {
            pixel: Point2::new(u, v),
            motion: motion(u, v),
        })
        .collect()
}

/// The map fitted to [`coarse_samples`].
pub fn coarse_map() -> CoarseMap {
    CoarseMap::fit(&coarse_samples()).expect("three samples not on a line")
}
