//! The grasp test of §9 on the simulated cell: the wrist sensor reads the
//! held part's weight, and the verdict tells a good grasp from a poor one
//! without the truth.

use eyeinhand::nalgebra::Isometry3;
use eyeinhand::pick::{
    ForceTorqueSensor, GraspTestConfig, GraspTester, GraspVerdict, Gripper, PlaceConfig, Wrench,
    place,
};
use eyeinhand::servo::{Arm, Dof, HandCamera, ToolMotion};
use eyeinhand::sim::parts::{PartColour, PartSpec};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{
    Cell, DEFAULT_APPROACH, Placement, Scenario, SimError, Testbed, Truth, WristConfig,
};
use eyeinhand::vision::{ColourKey, Preprocessor, Target};

fn testbed(part: &PartSpec, seed: u64) -> Testbed {
    let scenario = Scenario::builder()
        .parts(vec![part.clone()])
        .placements(vec![Placement::At {
            x: 0.29,
            y: -0.05,
            yaw: 0.4,
        }])
        .seed(seed)
        .build()
        .unwrap();
    Testbed::new(scenario).unwrap()
}

#[test]
fn the_wrist_reads_the_weight_of_a_lifted_part_and_nothing_of_one_left_behind() {
    let cube = PartSpec::cube(PartColour::Red);
    let mut tb = testbed(&cube, 3);
    let weight = Truth::part_mass(&tb, 0).unwrap() * 9.81;
    Truth::place_tool(&mut tb, &Isometry3::identity()).unwrap();
    assert!(Gripper::close(&mut tb).unwrap());
    tb.move_tool(&Dof::Tz.motion(-0.01)).unwrap();
    let w = Truth::wrench(&tb);
    // The part hangs from the fingers: its weight pulls along tool +z.
    assert!(
        (w.force.z - weight).abs() < 0.02 * weight,
        "{w:?} weight {weight}"
    );
    assert!(w.force.xy().norm() < 0.01 * weight, "{w:?}");
    // The sensor adds its offset and noise, within their documented size.
    let c = WristConfig::default();
    let read = tb.wrench().unwrap();
    let bound = c.force_offset + 5.0 * c.force_noise;
    assert!((read.force - w.force).amax() < bound, "{read:?} {w:?}");

    // Grasped 3 mm too high, a slat is left on the table: no load.
    let slat = PartSpec::slat(5, PartColour::Blue);
    let mut tb = testbed(&slat, 3);
    Truth::place_tool(&mut tb, &Isometry3::translation(0.0, 0.0, -0.003)).unwrap();
    Gripper::close(&mut tb).unwrap();
    tb.move_tool(&Dof::Tz.motion(-0.01)).unwrap();
    assert!(Truth::wrench(&tb).force.norm() < 1e-3);
}

/// The part's colour from the approach view, as a pick skill learns it.
fn front_end(cell: &mut Cell) -> Preprocessor {
    let approach = Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH);
    Truth::place_tool(cell.testbed_mut(), &approach).unwrap();
    let image = cell.grab().unwrap();
    let plain = Preprocessor::default();
    let key = ColourKey::learn(&image, &plain.silhouette(&image).unwrap()).unwrap();
    plain.with_target(Target::colour(key)).unwrap()
}

#[test]
fn a_good_and_a_poor_grasp_are_told_apart() {
    let slat = PartSpec::slat(5, PartColour::Blue);
    let renderer = Renderer::new(RenderConfig::default()).unwrap();
    let mut cell = Cell::new(testbed(&slat, 5), renderer);
    let tester = GraspTester::new(GraspTestConfig::default(), front_end(&mut cell)).unwrap();

    Truth::place_tool(cell.testbed_mut(), &Isometry3::identity()).unwrap();
    let good = tester.grasp_and_check(&mut cell).unwrap();
    assert_eq!(good.verdict, GraspVerdict::HeldFirmly, "{good:?}");
    let rise = Truth::part_pose(cell.testbed(), 0).unwrap().translation.z;
    assert!(rise > 0.009, "the part judged held is not lifted: {rise}");

    // 2.5 mm too high and 1.5 mm off: the fingers close on the slat's top
    // edge and lift nothing.
    let (_, renderer) = cell.into_parts();
    let mut cell = Cell::new(testbed(&slat, 5), renderer);
    let poor = Isometry3::translation(0.0015, 0.0, -0.0025);
    Truth::place_tool(cell.testbed_mut(), &poor).unwrap();
    let bad = tester.grasp_and_check(&mut cell).unwrap();
    assert_ne!(bad.verdict, GraspVerdict::HeldFirmly, "{bad:?}");
    let rise = Truth::part_pose(cell.testbed(), 0).unwrap().translation.z;
    assert!(rise < 0.005, "the poor grasp lifted the part: {rise}");
}

#[test]
fn the_grasp_test_refuses_an_invalid_configuration() {
    let bad = GraspTestConfig {
        lift: f64::NAN,
        ..GraspTestConfig::default()
    };
    assert!(GraspTester::new(bad, Preprocessor::default()).is_err());
    let bad = GraspTestConfig {
        readings: 0,
        ..GraspTestConfig::default()
    };
    assert!(GraspTester::new(bad, Preprocessor::default()).is_err());
}

/// The testbed, with the largest true press of the table (the load it
/// took off the fingers since they closed) scored after every motion.
struct Pressed<'a> {
    tb: &'a mut Testbed,
    carried: f64,
    press: f64,
}

impl Arm for Pressed<'_> {
    type Error = SimError;
    fn move_tool(&mut self, m: &ToolMotion) -> Result<(), SimError> {
        self.tb.move_tool(m)?;
        self.press = self
            .press
            .max(self.carried - Truth::wrench(self.tb).force.z);
        Ok(())
    }
}

impl ForceTorqueSensor for Pressed<'_> {
    type Error = SimError;
    fn wrench(&mut self) -> Result<Wrench, SimError> {
        self.tb.wrench()
    }
}

impl Gripper for Pressed<'_> {
    type Error = SimError;
    fn close(&mut self) -> Result<bool, SimError> {
        Gripper::close(self.tb)
    }
    fn open(&mut self, width: f64) -> Result<(), SimError> {
        // Nothing held presses once open.
        self.carried = f64::NEG_INFINITY;
        Gripper::open(self.tb, width)
    }
}

/// A steel cube (the stiffest contact of the cell's parts, 1.2 N) put
/// down from 2 mm: the default placing feels the table and never presses
/// it beyond `max_press`; with a step ten times coarser the same descent
/// presses harder than the bound, and says so.
#[test]
fn placing_presses_the_table_no_harder_than_max_press() {
    let mut cube = PartSpec::cube(PartColour::Red);
    cube.density = 7800.0;
    let run = |config: &PlaceConfig| {
        let mut tb = testbed(&cube, 3);
        Truth::place_tool(&mut tb, &Isometry3::identity()).unwrap();
        assert!(Gripper::close(&mut tb).unwrap());
        tb.move_tool(&Dof::Tz.motion(-0.002)).unwrap();
        let carried = Truth::wrench(&tb).force.z;
        assert!(carried > 1.0, "the steel cube is not held: {carried}");
        let mut p = Pressed {
            tb: &mut tb,
            carried,
            press: 0.0,
        };
        let report = place(&mut p, &Dof::Tz.motion(0.002), config).unwrap();
        let press = p.press;
        (
            report,
            press,
            Truth::part_pose(&tb, 0).unwrap().translation.z,
        )
    };
    let config = PlaceConfig::default();
    let (report, press, z) = run(&config);
    assert!(
        report.touched && !report.overpressed && !report.early,
        "{report:?}"
    );
    assert!(press <= config.max_press, "pressed {press} N: {report:?}");
    assert!(press >= config.contact, "the table was not felt: {press} N");
    assert!(press <= report.press + SENSED, "{press} N: {report:?}");
    assert!(z.abs() < 5e-4, "the cube is not on the table: {z}");

    // Coarser steps press harder, beyond the bound; the report says so
    // whenever the sensed stop is beyond it.
    let mut beyond = 0;
    for times in [10.0, 30.0, 100.0] {
        let coarse = PlaceConfig {
            step: times * config.step,
            ..config.clone()
        };
        let (report, press, _) = run(&coarse);
        assert!(report.touched, "{report:?}");
        assert_eq!(
            report.overpressed,
            report.press > coarse.max_press,
            "{report:?}"
        );
        beyond += usize::from(report.overpressed && press > coarse.max_press);
    }
    assert!(beyond > 0, "no coarse step pressed beyond the bound");
}

/// How far the wrist sensor's press may read below the true one: twice
/// its noise (3 mN per reading; its offset cancels in a press).
const SENSED: f64 = 0.006;

/// A steel cube that hangs 2 mm lower than the caller expects: the one
/// move towards the table presses it hard; the report says so, its press
/// bounds the true one, and the part is still let go unpressed.
#[test]
fn a_part_hanging_lower_than_expected_is_reported_overpressed() {
    let mut cube = PartSpec::cube(PartColour::Red);
    cube.density = 7800.0;
    let mut tb = testbed(&cube, 3);
    Truth::place_tool(&mut tb, &Isometry3::identity()).unwrap();
    assert!(Gripper::close(&mut tb).unwrap());
    tb.move_tool(&Dof::Tz.motion(-0.002)).unwrap();
    let carried = Truth::wrench(&tb).force.z;
    let mut p = Pressed {
        tb: &mut tb,
        carried,
        press: 0.0,
    };
    let config = PlaceConfig::default();
    let report = place(&mut p, &Dof::Tz.motion(0.004), &config).unwrap();
    let press = p.press;
    assert!(
        report.touched && report.overpressed && report.early,
        "{report:?}"
    );
    assert!(press > config.max_press, "{press} N: {report:?}");
    assert!(press <= report.press + SENSED, "{press} N: {report:?}");
    let z = Truth::part_pose(&tb, 0).unwrap().translation.z;
    assert!(z.abs() < 5e-4, "the cube is not on the table: {z}");
}
