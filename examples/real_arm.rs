//! A real cell's path through the API, with no simulator and no truth:
//! the servos get the arm and its hand camera through [`Arm`] and
//! [`HandCamera`], implemented here over two small interfaces that stand
//! for your controller's and your camera's SDKs.
//!
//! 1. The operator jogs the tool to the goal: the gripper above the part
//!    as it should grasp it.
//! 2. The servo is taught there from the arm's own perturbation motions,
//!    and saved to a file.
//! 3. Later (another run of your program), the servo is loaded, the arm
//!    makes its coarse move to near the part, and the servo brings it to
//!    the goal from the hand camera's images alone.
//! 4. The outcome says whether to grasp, re-teach or give up.
//!
//! Here both interfaces are served by the simulator-free planar test cell
//! (`eyeinhand::planar_cell`), which starts at the goal, so the operator's
//! jog is already done. Run with
//! `cargo run --example real_arm [-- MODEL.json]`.

use anyhow::{Context, Result, bail};
use eyeinhand::image::RgbImage;
use eyeinhand::persist::Persist;
use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig, PlanarCellError};
use eyeinhand::servo::{Arm, HandCamera, Outcome, SupervisedConfig, SupervisedServo, ToolMotion};
use eyeinhand::vision::Preprocessor;
use std::cell::RefCell;
use std::convert::Infallible;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::PathBuf;
use std::rc::Rc;

/// Your arm controller, as far as the servos need it. Replace the
/// stand-in below by your controller SDK's relative tool motion.
trait RobotController {
    /// Why a motion failed (your SDK's error).
    type Error: std::error::Error + Send + Sync + 'static;

    /// Moves the tool by `translation` (metres) and the rotation vector
    /// `rotation` (axis times angle, radians), both in the current tool
    /// frame (z along the approach), and returns once the arm has settled.
    fn move_relative(
        &mut self,
        translation: [f64; 3],
        rotation: [f64; 3],
    ) -> Result<(), Self::Error>;
}

/// Your hand camera. Replace the stand-in below by your camera SDK's
/// frame grab, converted to 8-bit RGB.
trait FrameSource {
    /// Why no frame came (your SDK's error).
    type Error: std::error::Error + Send + Sync + 'static;

    /// One frame, taken after the arm has settled.
    fn frame(&mut self) -> Result<RgbImage, Self::Error>;
}

/// The arm and its hand camera as the servos see them.
struct Robot<C, F> {
    controller: C,
    camera: F,
}

impl<C: RobotController, F> Arm for Robot<C, F> {
    type Error = C::Error;

    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), C::Error> {
        self.controller
            .move_relative(motion.translation.into(), motion.rotation.into())
    }
}

impl<C, F: FrameSource> HandCamera for Robot<C, F> {
    type Error = F::Error;

    fn grab(&mut self) -> Result<RgbImage, F::Error> {
        self.camera.frame()
    }
}

/// The stand-in controller: the planar test cell's tool. The controller
/// and the camera share the cell as a real arm and the camera on it share
/// the world.
struct CellController(Rc<RefCell<PlanarCell>>);

impl RobotController for CellController {
    type Error = PlanarCellError;

    fn move_relative(
        &mut self,
        translation: [f64; 3],
        rotation: [f64; 3],
    ) -> Result<(), PlanarCellError> {
        self.0.borrow_mut().move_tool(&ToolMotion {
            translation: translation.into(),
            rotation: rotation.into(),
        })
    }
}

/// The stand-in camera: the planar test cell's hand camera.
struct CellCamera(Rc<RefCell<PlanarCell>>);

impl FrameSource for CellCamera {
    type Error = Infallible;

    fn frame(&mut self) -> Result<RgbImage, Infallible> {
        self.0.borrow_mut().grab()
    }
}

fn main() -> Result<()> {
    let model: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("eyeinhand_real_arm_servo.json"));
    let cell = Rc::new(RefCell::new(PlanarCell::new(PlanarCellConfig::default())?));
    let mut robot = Robot {
        controller: CellController(Rc::clone(&cell)),
        camera: CellCamera(Rc::clone(&cell)),
    };

    // 1. The operator has jogged the tool to the goal (the planar cell
    //    starts there).
    println!("operator: the tool is at the goal, teaching");

    // 2. Teach at the goal: the arm visits perturbations around it and
    //    comes back.
    let servo = SupervisedServo::teach(
        &mut robot,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )?;
    println!(
        "taught from {} images, orientation by {}",
        servo.teaching_images(),
        servo.encoder().source()
    );
    let mut file = BufWriter::new(
        File::create(&model).with_context(|| format!("creating {}", model.display()))?,
    );
    servo.save(&mut file)?;
    file.flush()?;
    println!("saved to {}", model.display());

    // 3. Later: load the servo, make the coarse move (from an overview
    //    camera or a stored pose; here 4 mm, -3 mm, 10 mm up and 8° off),
    //    and servo.
    let servo = SupervisedServo::load(BufReader::new(
        File::open(&model).with_context(|| format!("opening {}", model.display()))?,
    ))?;
    println!("loaded {}", model.display());
    robot
        .controller
        .move_relative([0.004, -0.003, -0.01], [0.0, 0.0, 8f64.to_radians()])?;
    println!("coarse move done, fine-positioning");
    let report = servo.run(&mut robot)?;
    println!(
        "{} after {} images and {} motions (largest step {:.2} mm, {:.2}°)",
        report.outcome,
        report.images,
        report.motions,
        report.largest_translation * 1e3,
        report.largest_rotation.to_degrees()
    );

    // 4. Act on the outcome.
    match report.outcome {
        Outcome::Converged => println!("at the goal view: close the gripper (your gripper's SDK)"),
        Outcome::OutOfRange | Outcome::AtBorder => {
            bail!(
                "the view is not one the servo was taught around: a better coarse move, or re-teach"
            )
        }
        Outcome::Lost => bail!("no part in view: check the coarse move"),
        other => bail!("{other}: retry from a new coarse move, or re-teach"),
    }

    // Only the stand-in knows where its tool is; a real cell has no such
    // truth, and nothing above used it.
    let error = cell.borrow().pose_error();
    println!(
        "(the test cell's truth: {:.3} mm off in x-y, {:.3} mm in height, {:.3}°)",
        error.distance() * 1e3,
        error.height * 1e3,
        error.angle.to_degrees()
    );
    Ok(())
}
