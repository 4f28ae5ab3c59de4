//! Placing with the hand camera's second look (`pick::Placer`) on the
//! simulated cell: a part set down off its drop-off is seen there,
//! re-grasped and placed again, never pressed beyond the bound.

use eyeinhand::nalgebra::{Isometry3, Translation3};
use eyeinhand::pick::{
    ForceTorqueSensor, Gripper, HandView, PlaceConfig, Placer, PlacerConfig, Wrench, place,
};
use eyeinhand::servo::{Arm, Dof, HandCamera, ToolMotion};
use eyeinhand::sim::parts::{PartColour, PartSpec};
use eyeinhand::sim::render::{RenderConfig, RenderError, Renderer};
use eyeinhand::sim::{Cell, DEFAULT_APPROACH, Placement, Scenario, SimError, Testbed, Truth};
use eyeinhand::vision::{ColourKey, Preprocessor, Target};

/// The drop-off: where the part lies at the start (x, y, yaw).
const DROP: (f64, f64, f64) = (0.29, -0.05, 0.4);

fn cell(part: &PartSpec, renderer: Renderer) -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![part.clone()])
        .placements(vec![Placement::At {
            x: DROP.0,
            y: DROP.1,
            yaw: DROP.2,
        }])
        .seed(7)
        .build()
        .unwrap();
    Cell::new(Testbed::new(scenario).unwrap(), renderer)
}

/// The cell, with the largest true press of the table (the most the
/// fingers carried since they closed less what they carry) scored after
/// every motion.
struct Watched<'a> {
    cell: &'a mut Cell,
    holding: bool,
    carried: f64,
    press: f64,
}

impl Arm for Watched<'_> {
    type Error = SimError;
    fn move_tool(&mut self, m: &ToolMotion) -> Result<(), SimError> {
        self.cell.move_tool(m)?;
        if self.holding {
            let load = Truth::wrench(self.cell.testbed()).force.z;
            self.carried = self.carried.max(load);
            self.press = self.press.max(self.carried - load);
        }
        Ok(())
    }
}

impl ForceTorqueSensor for Watched<'_> {
    type Error = SimError;
    fn wrench(&mut self) -> Result<Wrench, SimError> {
        self.cell.wrench()
    }
}

impl HandCamera for Watched<'_> {
    type Error = RenderError;
    fn grab(&mut self) -> Result<eyeinhand::image::RgbImage, RenderError> {
        self.cell.grab()
    }
}

impl Gripper for Watched<'_> {
    type Error = SimError;
    fn close(&mut self) -> Result<bool, SimError> {
        self.holding = true;
        self.carried = f64::NEG_INFINITY;
        Gripper::close(self.cell)
    }
    fn open(&mut self, width: f64) -> Result<(), SimError> {
        self.holding = false;
        Gripper::open(self.cell, width)
    }
}

/// How far the part lies from its drop-off: across (metres) and turned
/// (radians, modulo the cube's quarter turn).
fn off_drop(cell: &Cell) -> (f64, f64) {
    let p = Truth::part_pose(cell.testbed(), 0).unwrap();
    let across =
        (p.translation.vector.xy() - eyeinhand::nalgebra::Vector2::new(DROP.0, DROP.1)).norm();
    let period = std::f64::consts::FRAC_PI_2;
    let yaw =
        (p.rotation.euler_angles().2 - DROP.2 + period / 2.0).rem_euclid(period) - period / 2.0;
    (across, yaw.abs())
}

/// A cube taught at its drop-off, picked up and set down 1.5 mm off it:
/// `place` alone leaves it there; the placer sees it off, re-grasps it
/// and puts it back within 1 mm and 1°, pressing no harder than
/// `max_press` (true press, from the simulator).
#[test]
fn a_part_set_down_off_its_drop_off_is_regrasped_and_placed_back() {
    let cube = PartSpec::cube(PartColour::Red);
    let open = cube.grasp_width + 0.01;
    let mut c = cell(&cube, Renderer::new(RenderConfig::default()).unwrap());
    Truth::place_tool(
        c.testbed_mut(),
        &Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH),
    )
    .unwrap();
    let image = c.grab().unwrap();
    let plain = Preprocessor::default();
    let key = ColourKey::learn(&image, &plain.silhouette(&image).unwrap()).unwrap();
    let hand = plain.with_target(Target::colour(key)).unwrap();
    Truth::place_tool(c.testbed_mut(), &Isometry3::identity()).unwrap();
    Gripper::open(&mut c, open).unwrap();
    let err = |e: SimError| eyeinhand::pick::HandError::Gripper(Box::new(e));
    let view = HandView::teach(
        &mut c,
        &hand,
        cube.symmetry,
        |c: &mut Cell| Gripper::close(c).map(|_| ()).map_err(err),
        |c: &mut Cell| Gripper::open(c, open).map_err(err),
    )
    .unwrap();
    let placer = Placer::new(view, hand, open, PlacerConfig::default()).unwrap();

    let lift = 0.01;
    // From the lifted grasp: down by `lift`, 1.5 mm across.
    let off = Isometry3::from(Translation3::new(0.0015, 0.0, lift));
    let to_grasp = Dof::Tz.motion(lift);
    let (_, renderer) = c.into_parts();
    let mut runs = Vec::new();
    let mut renderer = Some(renderer);
    for with_placer in [false, true] {
        let mut c = cell(&cube, renderer.take().unwrap());
        Truth::place_tool(c.testbed_mut(), &Isometry3::identity()).unwrap();
        let weight = Truth::part_mass(c.testbed(), 0).unwrap() * 9.81;
        let mut w = Watched {
            cell: &mut c,
            holding: false,
            carried: f64::NEG_INFINITY,
            press: 0.0,
        };
        assert!(Gripper::close(&mut w).unwrap());
        w.move_tool(&Dof::Tz.motion(-lift)).unwrap();
        // Lifted: the fingers carry the cube's weight.
        assert!((w.carried - weight).abs() < 0.01, "{} N", w.carried);
        let to_drop = ToolMotion::from_isometry(&off);
        let (touched, settled, regrasps) = if with_placer {
            let r = placer.place(&mut w, &to_drop, &to_grasp).unwrap();
            assert!(!r.overpressed(), "{r:?}");
            (r.touched(), r.settled, r.regrasps)
        } else {
            let r = place(&mut w, &to_drop, &PlaceConfig::default()).unwrap();
            (r.touched, false, 0)
        };
        let press = w.press;
        c.testbed_mut().wait(0.3);
        runs.push((touched, settled, regrasps, press, off_drop(&c)));
        renderer = Some(c.into_parts().1);
    }
    let max_press = PlaceConfig::default().max_press;
    let (touched, _, _, press, (across, _)) = runs[0];
    assert!(touched && press <= max_press, "{:?}", runs[0]);
    assert!(across > 0.001, "place alone put it back: {:?}", runs[0]);
    let (touched, _, regrasps, press, (across, turn)) = runs[1];
    assert!(touched && regrasps >= 1, "{:?}", runs[1]);
    assert!(press <= max_press, "pressed {press} N: {:?}", runs[1]);
    assert!(
        across <= 0.001 && turn <= 1f64.to_radians(),
        "not placed back: {:?}",
        runs[1]
    );
}

#[test]
fn the_placer_refuses_an_invalid_configuration() {
    let view = HandView {
        symmetry: 4,
        open: eyeinhand::pick::hand_view::ViewFeatures {
            centroid: [0.0, 0.0],
            area: 1.0,
            angle: None,
        },
        closed: eyeinhand::pick::hand_view::ViewFeatures {
            centroid: [0.0, 0.0],
            area: 1.0,
            angle: None,
        },
        jacobian: eyeinhand::nalgebra::Matrix4::identity(),
    };
    let hand = Preprocessor::default();
    assert!(Placer::new(view.clone(), hand.clone(), 0.02, PlacerConfig::default()).is_ok());
    for bad in [
        PlacerConfig {
            regrasps: 11,
            ..PlacerConfig::default()
        },
        PlacerConfig {
            within: (f64::NAN, 0.0),
            ..PlacerConfig::default()
        },
        PlacerConfig {
            look_from: 0.0,
            ..PlacerConfig::default()
        },
        PlacerConfig {
            lift: 1.0,
            ..PlacerConfig::default()
        },
        PlacerConfig {
            place: PlaceConfig {
                step: 0.0,
                ..PlaceConfig::default()
            },
            ..PlacerConfig::default()
        },
    ] {
        assert!(
            Placer::new(view.clone(), hand.clone(), 0.02, bad.clone()).is_err(),
            "{bad:?}"
        );
    }
    assert!(Placer::new(view, hand, f64::NAN, PlacerConfig::default()).is_err());
}
