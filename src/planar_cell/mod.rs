//! A simulator-free test cell: a flat coloured part on a grey table, seen
//! straight down by a camera on a tool that moves in x, y, height and the
//! turn about its axis. [`PlanarCell`] is an [`Arm`] and a
//! [`HandCamera`], so every servo runs on it as on a real arm, without the
//! `sim` feature, a renderer or a physics engine.
//!
//! The image is a pinhole projection of the part's outline (a polygon
//! with holes, [`PlanarPart`]): a table length ℓ at the camera's height h
//! spans `focal_length · ℓ / h` pixels, so the part's area codes the
//! height as on the real cell. Each pixel's colour mixes the part's and
//! the table's in linear light by the exact share of the pixel the part
//! covers, so the outline can be placed to a fraction of a pixel
//! ([`crate::servo::Outline::Subpixel`] reads it); optional seeded
//! Gaussian noise is added to every channel. A frame is drawn in one pass
//! over the image.
//!
//! The camera sits on the tool by a [`CameraMount`] (a shift and a turn)
//! that no servo reads; [`PlanarCell::set_camera_mount`] bumps it, as a
//! changed hand-eye transform. What the servos must not see — the tool's
//! pose, the goal and the error between them — is the cell's truth:
//! [`PlanarCell::tool_pose`], [`PlanarCell::goal_pose`],
//! [`PlanarCell::pose_error`], and [`PlanarCell::place_tool`] and
//! [`PlanarCell::place_part`] to set a start, for tests and scoring only.
//!
//! # Example
//!
//! Teach the supervised servo at the goal (where the cell starts), move
//! off, servo back, and check the truth. The height is read from the
//! default, sub-pixel outline: at this resolution the thresholded
//! silhouette's area reads it up to 1.5 mm off (`docs/results/planar_cell.md`).
//!
//! ```
//! use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
//! use eyeinhand::servo::{SupervisedConfig, SupervisedServo};
//! use eyeinhand::vision::Preprocessor;
//!
//! let mut cell = PlanarCell::new(PlanarCellConfig::default())?;
//! let servo = SupervisedServo::teach(&mut cell, Preprocessor::default(), &SupervisedConfig::default())?;
//!
//! let goal = cell.goal_pose();
//! cell.place_tool(ToolPose { x: goal.x + 0.004, y: goal.y - 0.003, height: goal.height + 0.01, angle: 0.2 })?;
//! let report = servo.run(&mut cell)?;
//! assert!(report.converged(), "{:?}", report.outcome);
//! let error = cell.pose_error();
//! assert!(error.within(0.5e-3, 0.5e-3, 0.5f64.to_radians()), "{error:?}");
//! # Ok::<(), eyeinhand::Error>(())
//! ```

mod config;
mod coverage;
mod error;
mod part;
mod pose;

pub use config::{CameraMount, PlanarCellConfig, Workspace};
pub use error::PlanarCellError;
pub use part::{MAX_EXTENT, MAX_VERTICES, PlanarPart};
pub use pose::{PartPose, PoseError, ToolPose};

use crate::angle::wrap_upper;
use crate::servo::{Arm, HandCamera, ToolMotion};
use image::RgbImage;
use nalgebra::{Point2, Vector2};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::convert::Infallible;
use std::f64::consts::TAU;
use std::sync::OnceLock;

/// The planar test cell (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct PlanarCell {
    config: PlanarCellConfig,
    tool: ToolPose,
    part_pose: PartPose,
    mount: CameraMount,
    rng: ChaCha8Rng,
    /// The part's and the table's colours in linear light.
    part_linear: [f64; 3],
    table_linear: [f64; 3],
}

/// An sRGB-coded 8-bit value in linear light, in [0, 1].
fn to_linear(v: u8) -> f64 {
    let c = f64::from(v) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear-light value in [0, 1] coded as sRGB, in [0, 255].
fn from_linear(l: f64) -> f64 {
    let c = if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    255.0 * c
}

/// The rotation of `v` by `angle`.
fn turned(v: Vector2<f64>, angle: f64) -> Vector2<f64> {
    let (s, c) = angle.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

impl PlanarCell {
    /// The cell of `config`, the tool at the goal.
    ///
    /// Errors: a configuration outside its stated ranges
    /// ([`PlanarCellConfig::validate`]).
    pub fn new(config: PlanarCellConfig) -> Result<Self, PlanarCellError> {
        config.validate()?;
        let colour = config.part.colour();
        Ok(Self {
            tool: config.goal_on_table(),
            part_pose: config.part_pose,
            mount: config.mount,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            part_linear: colour.map(to_linear),
            table_linear: config.table.map(to_linear),
            config,
        })
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &PlanarCellConfig {
        &self.config
    }

    /// The camera's mount on the tool now.
    pub fn camera_mount(&self) -> CameraMount {
        self.mount
    }

    /// Moves the camera on the tool to `mount` (a bumped camera); the
    /// tool stays.
    ///
    /// Errors: a shift or turn not finite ([`PlanarCellError::NotFinite`]).
    pub fn set_camera_mount(&mut self, mount: CameraMount) -> Result<(), PlanarCellError> {
        if !(mount.shift.x.is_finite() && mount.shift.y.is_finite() && mount.turn.is_finite()) {
            return Err(PlanarCellError::NotFinite);
        }
        self.mount = mount;
        Ok(())
    }

    /// The test cell's truth: the tool's pose in the table frame.
    pub fn tool_pose(&self) -> ToolPose {
        self.tool
    }

    /// The test cell's truth: the part's pose in the table frame.
    pub fn part_pose(&self) -> PartPose {
        self.part_pose
    }

    /// The test cell's truth: the goal in the table frame,
    /// [`PlanarCellConfig::goal`] carried by the part's pose now.
    pub fn goal_pose(&self) -> ToolPose {
        config::on_table(&self.part_pose, &self.config.goal)
    }

    /// The test cell's truth: the tool's pose error to the goal, for
    /// scoring a servo; the servos never see it.
    pub fn pose_error(&self) -> PoseError {
        let goal = self.goal_pose();
        let d = turned(self.tool.position() - goal.position(), -goal.angle);
        PoseError {
            x: d.x,
            y: d.y,
            height: self.tool.height - goal.height,
            angle: wrap_upper(
                self.tool.angle - goal.angle,
                TAU / f64::from(self.config.part.symmetry()),
            ),
        }
    }

    /// Puts the tool at `pose` (table frame) directly, as an operator's jog
    /// or a coarse move would: for setting up tests only.
    ///
    /// Errors: a pose not finite, or outside the workspace
    /// ([`PlanarCellError::OutsideWorkspace`]); the tool then stays.
    pub fn place_tool(&mut self, pose: ToolPose) -> Result<(), PlanarCellError> {
        if !pose.is_finite() {
            return Err(PlanarCellError::NotFinite);
        }
        if !self.config.workspace.contains(&pose) {
            return Err(PlanarCellError::OutsideWorkspace { pose });
        }
        self.tool = pose;
        Ok(())
    }

    /// Moves the part to `pose` (table frame); the goal moves with it.
    ///
    /// Errors: a pose not finite ([`PlanarCellError::NotFinite`]).
    pub fn place_part(&mut self, pose: PartPose) -> Result<(), PlanarCellError> {
        if !pose.is_finite() {
            return Err(PlanarCellError::NotFinite);
        }
        self.part_pose = pose;
        Ok(())
    }

    /// The part's contours in pixel coordinates of the camera now.
    fn projected(&self) -> Vec<Vec<Point2<f64>>> {
        let (w, h) = (f64::from(self.config.width), f64::from(self.config.height));
        let centre = Vector2::new(0.5 * (w - 1.0), 0.5 * (h - 1.0));
        let camera = self.tool.position() + turned(self.mount.shift, self.tool.angle);
        let view = self.tool.angle + self.mount.turn;
        let scale = self.config.focal_length / self.tool.height;
        let part = &self.part_pose;
        let origin = Vector2::new(part.x, part.y);
        let pixel = |p: &Point2<f64>| {
            let on_table = origin + turned(p.coords, part.angle);
            Point2::from(centre + scale * turned(on_table - camera, -view))
        };
        let part = &self.config.part;
        std::iter::once(part.outline())
            .chain(part.holes().iter().map(Vec::as_slice))
            .map(|c| c.iter().map(pixel).collect())
            .collect()
    }

    /// Adds the seeded Gaussian noise to every byte of `pixels`: each
    /// value one of [`QUANTILES`] equally likely quantiles of the normal
    /// distribution, drawn by 12 random bits.
    fn add_noise(&mut self, pixels: &mut [u8]) {
        let quantiles = normal_quantiles();
        let sd = self.config.noise as f32;
        let (mut bits, mut left) = (0u64, 0);
        for v in pixels {
            if left == 0 {
                bits = self.rng.next_u64();
                left = 5;
            }
            let z = quantiles[(bits & 0xFFF) as usize];
            bits >>= 12;
            left -= 1;
            *v = ((f32::from(*v) + sd * z).clamp(0.0, 255.0) + 0.5) as u8;
        }
    }
}

/// Equally likely quantiles the noise draws from.
const QUANTILES: usize = 4096;

/// The standard normal distribution's quantiles at the midpoints of
/// [`QUANTILES`] bins of equal probability: its density integrated by the
/// trapezoid rule on a fine grid, inverted by linear interpolation.
fn normal_quantiles() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let density = |z: f64| (-0.5 * z * z).exp() / TAU.sqrt();
        let step = 1e-4;
        let (mut z, mut cdf, mut at_z) = (-8.0, 0.0, density(-8.0));
        let mut out = Vec::with_capacity(QUANTILES);
        for k in 0..QUANTILES {
            let target = (k as f64 + 0.5) / QUANTILES as f64;
            loop {
                let next_density = density(z + step);
                let next = cdf + 0.5 * step * (at_z + next_density);
                if next >= target {
                    z += step * (target - cdf) / (next - cdf);
                    cdf = target;
                    at_z = density(z);
                    break;
                }
                (z, cdf, at_z) = (z + step, next, next_density);
            }
            out.push(z as f32);
        }
        out
    })
}

impl Arm for PlanarCell {
    type Error = PlanarCellError;

    /// Applies `motion` in the tool frame: the translation's x and y on
    /// the table, its z down towards the table (lowering the tool), the
    /// rotation about z turning the tool. A tilt up to
    /// [`PlanarCellConfig::ignored_tilt`] is ignored.
    ///
    /// Errors: a motion not finite, a larger tilt, or a pose outside the
    /// workspace; the tool then stays.
    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), PlanarCellError> {
        if !motion.is_finite() {
            return Err(PlanarCellError::NotFinite);
        }
        let tilt = motion.rotation.x.hypot(motion.rotation.y);
        if tilt > self.config.ignored_tilt {
            return Err(PlanarCellError::Tilt { angle: tilt });
        }
        let step = turned(motion.translation.xy(), self.tool.angle);
        let pose = ToolPose {
            x: self.tool.x + step.x,
            y: self.tool.y + step.y,
            height: self.tool.height - motion.translation.z,
            angle: self.tool.angle + motion.rotation.z,
        };
        self.place_tool(pose)
    }
}

impl HandCamera for PlanarCell {
    type Error = Infallible;

    /// Draws the part as the camera sees it now (see the [module
    /// docs](self)); every frame draws fresh noise from the seeded stream.
    fn grab(&mut self) -> Result<RgbImage, Infallible> {
        let (w, h) = (self.config.width, self.config.height);
        let cover = coverage::coverage(&self.projected(), w, h);
        let (table, part) = (self.config.table, self.config.part.colour());
        let mut pixels = vec![0u8; 3 * cover.len()];
        for (px, &c) in pixels.chunks_exact_mut(3).zip(&cover) {
            if c <= 0.0 {
                px.copy_from_slice(&table);
            } else if c >= 1.0 {
                px.copy_from_slice(&part);
            } else {
                let c = f64::from(c);
                for (k, v) in px.iter_mut().enumerate() {
                    let l = c * self.part_linear[k] + (1.0 - c) * self.table_linear[k];
                    *v = (from_linear(l) + 0.5) as u8;
                }
            }
        }
        if self.config.noise > 0.0 {
            self.add_noise(&mut pixels);
        }
        Ok(RgbImage::from_raw(w, h, pixels).expect("three bytes per pixel"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::Dof;
    use std::f64::consts::PI;

    fn cell() -> PlanarCell {
        PlanarCell::new(PlanarCellConfig::default()).unwrap()
    }

    /// Number of pixels redder than the table, and their centre.
    fn red(image: &RgbImage) -> (f64, Point2<f64>) {
        let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for (x, y, p) in image.enumerate_pixels() {
            let share = (f64::from(p[0]) - 110.0) / 90.0;
            n += share;
            sx += share * f64::from(x);
            sy += share * f64::from(y);
        }
        (n, Point2::new(sx / n, sy / n))
    }

    #[test]
    fn the_goal_view_is_centred_and_the_area_follows_the_height() {
        let mut c = cell();
        let (area, centre) = red(&c.grab().unwrap());
        assert!((centre - Point2::new(79.5, 59.5)).norm() < 0.05, "{centre}");
        // 2.5 px/mm at 100 mm: the slat's area in pixels (linear-light
        // mixing makes the sRGB share of an edge pixel a little larger).
        let expected = c.config().part.area() * 2500.0f64.powi(2);
        assert!((area / expected - 1.0).abs() < 0.05, "{area} vs {expected}");
        c.move_tool(&Dof::Tz.motion(0.05)).unwrap();
        assert_eq!(c.tool_pose().height, 0.05);
        let (near, _) = red(&c.grab().unwrap());
        assert!((near / area - 4.0).abs() < 0.1, "{near} vs {area}");
    }

    #[test]
    fn motions_are_in_the_tool_frame_and_the_truth_follows_them() {
        let mut c = cell();
        c.move_tool(&Dof::Rz.motion(PI / 2.0)).unwrap();
        c.move_tool(&Dof::Tx.motion(0.01)).unwrap();
        let p = c.tool_pose();
        assert!(p.x.abs() < 1e-15 && (p.y - 0.01).abs() < 1e-15, "{p:?}");
        let e = c.pose_error();
        // The slat is 2-fold symmetric: a quarter turn is the most it has.
        assert!((e.angle - PI / 2.0).abs() < 1e-15 && (e.distance() - 0.01).abs() < 1e-15);
        // Seen from the camera, the slat moved by 25 px, against the motion.
        let (_, centre) = red(&c.grab().unwrap());
        assert!(
            (centre - Point2::new(79.5 - 25.0, 59.5)).norm() < 0.05,
            "{centre}"
        );
        c.place_part(PartPose {
            x: 0.0,
            y: 0.01,
            angle: PI / 2.0,
        })
        .unwrap();
        let e = c.pose_error();
        assert!(e.within(1e-12, 1e-12, 1e-12), "{e:?}");
    }

    #[test]
    fn bad_motions_are_refused_and_the_tool_stays() {
        let mut c = PlanarCell::new(PlanarCellConfig {
            ignored_tilt: 0.01,
            ..PlanarCellConfig::default()
        })
        .unwrap();
        let start = c.tool_pose();
        let tilt = |a| ToolMotion {
            rotation: nalgebra::Vector3::new(a, 0.0, 0.1),
            ..ToolMotion::default()
        };
        assert_eq!(
            c.move_tool(&tilt(0.2)),
            Err(PlanarCellError::Tilt { angle: 0.2 })
        );
        assert_eq!(
            c.move_tool(&Dof::Tx.motion(f64::NAN)),
            Err(PlanarCellError::NotFinite)
        );
        for far in [
            Dof::Tx.motion(0.2),
            Dof::Tz.motion(0.08),
            Dof::Tz.motion(-0.3),
        ] {
            assert!(matches!(
                c.move_tool(&far),
                Err(PlanarCellError::OutsideWorkspace { .. })
            ));
        }
        assert_eq!(c.tool_pose(), start);
        c.move_tool(&tilt(0.005)).unwrap();
        assert_eq!(c.tool_pose().angle, 0.1);
    }

    #[test]
    fn noise_is_seeded_and_fresh_in_every_frame() {
        let noisy = |seed| {
            PlanarCell::new(PlanarCellConfig {
                noise: 3.0,
                seed,
                ..PlanarCellConfig::default()
            })
            .unwrap()
        };
        let (mut a, mut b) = (noisy(1), noisy(1));
        let first = a.grab().unwrap();
        assert_eq!(first, b.grab().unwrap());
        assert_ne!(first, a.grab().unwrap());
        assert_ne!(first, noisy(2).grab().unwrap());
        // The table's noise has the stated spread.
        let values: Vec<f64> = first.as_raw()[..3 * 160 * 10]
            .iter()
            .map(|&v| f64::from(v))
            .collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let sd =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        assert!(
            (mean - 110.0).abs() < 0.3 && (sd - 3.0).abs() < 0.2,
            "{mean} {sd}"
        );
    }

    #[test]
    fn the_noise_quantiles_are_the_normal_distributions() {
        let q = normal_quantiles();
        assert_eq!(q.len(), QUANTILES);
        assert!(q.windows(2).all(|w| w[0] < w[1]));
        for k in 0..QUANTILES {
            assert!((q[k] + q[QUANTILES - 1 - k]).abs() < 1e-5, "{k}");
        }
        // Φ⁻¹(0.975) = 1.959964, Φ⁻¹(0.841345) = 1.
        let at = |p: f64| f64::from(q[(p * QUANTILES as f64 - 0.5).round() as usize]);
        assert!((at(0.975) - 1.959964).abs() < 2e-3, "{}", at(0.975));
        assert!((at(0.841345) - 1.0).abs() < 2e-3, "{}", at(0.841345));
        let var = q.iter().map(|&z| f64::from(z).powi(2)).sum::<f64>() / QUANTILES as f64;
        assert!((var - 1.0).abs() < 5e-3, "{var}");
    }

    #[test]
    fn bad_configs_are_refused() {
        let d = PlanarCellConfig::default;
        let cases = [
            (PlanarCellConfig { width: 4, ..d() }, "width"),
            (
                PlanarCellConfig {
                    focal_length: f64::INFINITY,
                    ..d()
                },
                "focal_length",
            ),
            (PlanarCellConfig { noise: -1.0, ..d() }, "noise"),
            (
                PlanarCellConfig {
                    ignored_tilt: f64::NAN,
                    ..d()
                },
                "ignored_tilt",
            ),
            (
                PlanarCellConfig {
                    workspace: Workspace {
                        max_height: 0.01,
                        ..Workspace::default()
                    },
                    ..d()
                },
                "workspace.max_height",
            ),
        ];
        for (config, name) in cases {
            match PlanarCell::new(config) {
                Err(PlanarCellError::InvalidConfig { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let far = PlanarCellConfig {
            goal: ToolPose {
                height: 0.5,
                ..d().goal
            },
            ..d()
        };
        assert!(matches!(
            PlanarCell::new(far),
            Err(PlanarCellError::OutsideWorkspace { .. })
        ));
    }
}
