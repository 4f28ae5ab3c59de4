//! The complete task of §8 on the simulated cell: target selection in the
//! hand camera with touching and stacked slats (Fig. 15/16), recognition
//! from the overview camera, and a cluttered table from which two parts are
//! picked, with the typed errors for a part not on the table.

use crate::coarse_start::approach;
use eyeinhand::nalgebra::Point2;
use eyeinhand::pick::{
    Clearance, CoarseMap, CoarseSample, PartSkill, PickError, Picker, Workcell, teach_at_goal,
};
use eyeinhand::prelude::*;
use eyeinhand::recognise::{Label, Recogniser, RecogniserConfig};
use eyeinhand::servo::{Arm, CascadeConfig, CascadeServo, Dof, ServoError, SupervisedConfig};
use eyeinhand::sim::parts::{PartColour, PartSpec};
use eyeinhand::sim::{DEFAULT_APPROACH, Placement};
use eyeinhand::vision::Target;
use rand::{Rng, SeedableRng};

fn cell(
    parts: Vec<PartSpec>,
    placements: Option<Vec<Placement>>,
    target: usize,
    seed: u64,
) -> Cell {
    let mut b = Scenario::builder().parts(parts).target(target).seed(seed);
    if let Some(p) = placements {
        b = b.placements(p);
    }
    let testbed = Testbed::new(b.build().unwrap()).unwrap();
    Cell::new(testbed, Renderer::new(RenderConfig::default()).unwrap())
}

/// The part alone on the table (seed 100), the skill taught at its goal.
fn skill(part: &PartSpec) -> PartSkill {
    let mut c = cell(vec![part.clone()], None, 0, 100);
    Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    PartSkill::teach(
        &mut c,
        &part.name,
        &SupervisedConfig::default(),
        0.0,
        DEFAULT_APPROACH,
        part.grasp_width + 0.01,
    )
    .unwrap()
}

/// A seeded coarse start: ±4 mm across, ±10 mm in height, ±10° around the
/// goal.
fn coarse_start(rng: &mut impl Rng) -> eyeinhand::nalgebra::Isometry3<f64> {
    approach(
        rng.random_range(-4e-3..4e-3),
        rng.random_range(-4e-3..4e-3),
        rng.random_range(-10e-3..10e-3),
        rng.random_range(-10f64..10.0).to_radians(),
    )
}

/// Seeded coarse starts (±4 mm, ±10°, ±10 mm height) around the target's
/// goal; how many ended within 1.5 mm across, 2 mm in height and 1° of it
/// (well inside what the gripper's 5 mm clearance grasps). The servo was
/// taught with the part alone elsewhere on the table: shading under the
/// fixed light changes with the part's place and yaw, which alone moves the
/// converged pose by up to about 1 mm.
fn positioned(cell: &mut Cell, servo: &eyeinhand::servo::SupervisedServo, trials: usize) -> usize {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut ok = 0;
    for _ in 0..trials {
        Truth::place_tool(cell.testbed_mut(), &coarse_start(&mut rng)).unwrap();
        let report = servo.run(cell).unwrap();
        let e = Truth::error(cell.testbed());
        eprintln!("{:?} {} images, error {e:?}", report.outcome, report.images);
        ok += usize::from(
            e.translation.xy().norm() <= 1.5e-3
                && (e.translation.z + DEFAULT_APPROACH).abs() <= 2e-3
                && e.yaw.abs() <= 1f64.to_radians(),
        );
    }
    ok
}

#[test]
fn target_selection_reaches_a_slat_touching_another_or_lying_on_one() {
    let red3 = PartSpec::slat(3, PartColour::Red);
    let skill = skill(&red3);
    // The same servo choosing the largest component, as before selection.
    let mut largest = skill.servo.clone();
    largest.set_target(Target::default()).unwrap();
    // Side by side, touching: the red 3-hole slat and a green one.
    let beside = vec![
        Placement::At {
            x: 0.27,
            y: 0.0,
            yaw: 0.4,
        },
        Placement::Beside { of: 0, gap: 0.0 },
    ];
    let mut touching = cell(
        vec![red3.clone(), PartSpec::slat(3, PartColour::Green)],
        Some(beside),
        0,
        5,
    );
    let ok = positioned(&mut touching, &skill.servo, 5);
    assert_eq!(ok, 5, "touching: {ok}/5 positioned");
    let before = positioned(&mut touching, &largest, 5);
    assert!(before <= 1, "touching, largest component: {before}/5");
    // Fig. 15: the 3-hole slat lying across the 7-hole slat.
    let stacked = vec![
        Placement::At {
            x: 0.27,
            y: 0.0,
            yaw: -0.3,
        },
        Placement::OnTop {
            of: 0,
            dx: 0.01,
            dy: 0.0,
            yaw: 0.9,
        },
    ];
    let mut on_top = cell(
        vec![PartSpec::slat(7, PartColour::Orange), red3],
        Some(stacked),
        1,
        6,
    );
    let ok = positioned(&mut on_top, &skill.servo, 5);
    assert_eq!(ok, 5, "on top: {ok}/5 positioned");
    let before = positioned(&mut on_top, &largest, 5);
    assert!(before <= 1, "on top, largest component: {before}/5");
}

/// A cell for `scenario` drawn by `renderer`, surveyed, and its overview.
fn surveyed(scenario: Scenario, renderer: Renderer) -> (Cell, image::RgbImage) {
    let mut c = Cell::new(Testbed::new(scenario).unwrap(), renderer);
    c.survey().unwrap();
    let view = c.overview().unwrap();
    (c, view)
}

fn alone(part: &PartSpec, seed: u64) -> Scenario {
    Scenario::builder()
        .parts(vec![part.clone()])
        .seed(seed)
        .build()
        .unwrap()
}

/// The detection of `name` in `view` (the only part there).
fn pixel_of(rec: &Recogniser, view: &image::RgbImage, name: &str) -> Point2<f64> {
    let entry = rec.find(name).unwrap();
    let found = rec.recognise(view).unwrap();
    let d = found
        .iter()
        .find(|d| d.label == Label::Part(entry))
        .unwrap_or_else(|| panic!("{name} not recognised alone: {found:?}"));
    d.centre
}

#[test]
fn two_parts_are_picked_from_a_cluttered_table_and_a_missing_one_is_an_error() {
    let red3 = PartSpec::slat(3, PartColour::Red);
    let green3 = PartSpec::slat(3, PartColour::Green);
    let orange7 = PartSpec::slat(7, PartColour::Orange);
    let cube = PartSpec::cube(PartColour::Blue);
    let nut = PartSpec::nut(PartColour::Yellow);
    let blue5 = PartSpec::slat(5, PartColour::Blue);
    let parts = [&red3, &green3, &orange7, &cube, &nut, &blue5];
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();

    // The catalogue: each part alone at three seeded places.
    let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
    for p in parts {
        let mut views = Vec::new();
        for seed in [1, 2, 3] {
            let (c, view) = surveyed(alone(p, seed), renderer);
            renderer = c.into_parts().1;
            views.push(view);
        }
        rec.teach(&p.name, &views).unwrap();
    }

    // Skills for the two parts to pick, and coarse samples: the operator
    // jogs the arm from the survey pose to a part's goal at several places.
    let mut samples = Vec::new();
    let mut skills = Vec::new();
    for (p, seed) in [(&red3, 100), (&cube, 101)] {
        let (mut c, view) = surveyed(alone(p, seed), renderer);
        let pixel = pixel_of(&rec, &view, &p.name);
        let jog = Truth::jog_to(c.testbed(), 0, &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
        let (sample, skill) = teach_at_goal(
            &mut c,
            &p.name,
            pixel,
            &jog,
            &SupervisedConfig::default(),
            DEFAULT_APPROACH,
            p.grasp_width + 0.01,
        )
        .unwrap();
        samples.push(sample);
        skills.push(skill);
        renderer = c.into_parts().1;
    }
    for (p, seed) in [(&green3, 102), (&orange7, 103), (&blue5, 104)] {
        let (c, view) = surveyed(alone(p, seed), renderer);
        let pixel = pixel_of(&rec, &view, &p.name);
        let jog = Truth::jog_to(c.testbed(), 0, &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
        samples.push(CoarseSample {
            pixel,
            motion: jog.translation.xy(),
        });
        renderer = c.into_parts().1;
    }
    let map = CoarseMap::fit(&samples).unwrap();
    eprintln!("coarse map residual {:.2} mm", map.residual() * 1e3);
    assert!(map.residual() < 2e-3, "{}", map.residual());
    let picker = Picker {
        recogniser: rec,
        map,
        skills,
    };

    // Fig. 15: the red 3-hole slat across the orange 7-hole slat, the
    // others at random.
    let table = Scenario::builder()
        .parts(vec![
            orange7.clone(),
            red3.clone(),
            green3.clone(),
            cube.clone(),
            nut.clone(),
            blue5.clone(),
        ])
        .placements(vec![
            Placement::At {
                x: 0.25,
                y: 0.04,
                yaw: 0.3,
            },
            Placement::OnTop {
                of: 0,
                dx: 0.0,
                dy: 0.0,
                yaw: 1.2,
            },
            Placement::Random,
            Placement::Random,
            Placement::Random,
            Placement::Random,
        ])
        .seed(21)
        .build()
        .unwrap();
    let mut c = Cell::new(Testbed::new(table).unwrap(), renderer);
    for (name, index) in [(&red3.name, 1), (&cube.name, 3)] {
        let report = picker.pick(&mut c, name).unwrap();
        eprintln!(
            "{name}: {:?}, turn {:.1}°, servo {:?}",
            report.outcome,
            report.turn.to_degrees(),
            report.servo.as_ref().map(|s| (s.outcome, s.images))
        );
        assert!(
            report.picked(),
            "{name}: {:?}, error at the end {:?}",
            report.outcome,
            Truth::error(c.testbed())
        );
        assert_eq!(
            Truth::held(c.testbed()),
            Some(index),
            "{name}: the wrong part"
        );
        c.put_away().unwrap();
    }
    // Picked and put away: no longer on the table.
    match picker.pick(&mut c, &red3.name) {
        Err(PickError::NotFound(n)) => assert_eq!(n, red3.name),
        other => panic!("{other:?}"),
    }
    // Never taught as a skill.
    assert!(matches!(
        picker.pick(&mut c, &nut.name),
        Err(PickError::NotTaught(_))
    ));
}

/// Regression (the example's table 0): a nut beside one end of a 3-hole
/// slat, 27 mm from its axis, where the nominal grasp's finger came down on
/// it (`FingersCollide`). The hand image at the goal shows the nut in the
/// finger's footprint; the grasp slides along the slat to where both
/// footprints are clear, and lifts it.
#[test]
fn a_grasp_slides_along_a_slat_clear_of_a_nut_beside_it() {
    let red3 = PartSpec::slat(3, PartColour::Red);
    let mut skill = skill(&red3);
    let (x, y, yaw) = (0.27, 0.0, 0.4f64);
    let (dx, dy) = (-0.0135, 0.027);
    let table = || {
        cell(
            vec![red3.clone(), PartSpec::nut(PartColour::Orange)],
            Some(vec![
                Placement::At { x, y, yaw },
                Placement::At {
                    x: x + dx * yaw.cos() - dy * yaw.sin(),
                    y: y + dx * yaw.sin() + dy * yaw.cos(),
                    yaw: 0.3,
                },
            ]),
            0,
            7,
        )
    };
    let at_goal = |c: &mut Cell, open: f64| {
        Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
        c.open_gripper(open).unwrap();
    };
    let grasp = |c: &mut Cell| {
        c.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).unwrap();
        c.testbed_mut().grasp_here()
    };
    // The nominal grasp comes down on the nut.
    let mut c = table();
    at_goal(&mut c, skill.open_width);
    let r = grasp(&mut c);
    assert_eq!(
        r.failure,
        Some(eyeinhand::sim::scene::GraspFailure::FingersCollide),
        "{r:?}"
    );

    let h = c.testbed().puma().fingers()[0].half_extents;
    let clearance = Clearance {
        finger: [2.0 * h[0], 2.0 * h[1]],
        slide: 0.01,
        symmetry: 2,
    };
    skill = skill.with_clearance(clearance).unwrap();
    let mut c = table();
    at_goal(&mut c, skill.open_width);
    let image = c.grab().unwrap();
    let choice = clearance
        .free_grasp(&skill.servo, &image, skill.open_width)
        .unwrap()
        .expect("a free grasp along the slat");
    assert!(choice.slide.abs() > 0.0, "{choice:?}");
    c.move_tool(&Dof::Rz.motion(choice.turn)).unwrap();
    c.move_tool(&Dof::Tx.motion(choice.slide)).unwrap();
    let r = grasp(&mut c);
    assert!(r.success, "{choice:?}: {r:?}");
    assert_eq!(Truth::held(c.testbed()), Some(0));
}

/// Regression (the example's table 7): a nut 32 mm from a 25 mm cube, a
/// 3-hole slat and a bolt around it. Seen from the pose the servo ended at
/// (60° from the taught yaw, alike for a nut), the cube's top leans in
/// perspective over a finger footprint of every grasp; a grasp is blocked
/// only where the views from the nut's other alike turns agree, and the
/// one chosen lifts the nut.
#[test]
fn a_nut_is_grasped_where_a_tall_neighbour_only_leans_over_the_fingers() {
    let nut = PartSpec::nut(PartColour::Yellow);
    let skill = skill(&nut);
    let at = |x, y, yaw| Placement::At { x, y, yaw };
    let mut c = cell(
        vec![
            nut.clone(),
            PartSpec::cube(PartColour::Orange),
            PartSpec::slat(3, PartColour::Red),
            PartSpec::bolt(0.05, PartColour::Red),
        ],
        Some(vec![
            at(0.20092, -0.04792, 1.39447),
            at(0.23225, -0.05582, 2.77290),
            at(0.24142, -0.01483, -0.64227),
            at(0.20572, -0.09165, -1.66050),
        ]),
        0,
        7,
    );
    Truth::place_tool(
        c.testbed_mut(),
        &approach(0.0, 0.0, 0.0, 60f64.to_radians()),
    )
    .unwrap();
    c.open_gripper(skill.open_width).unwrap();
    let h = c.testbed().puma().fingers()[0].half_extents;
    let clearance = Clearance {
        finger: [2.0 * h[0], 2.0 * h[1]],
        slide: 0.0,
        symmetry: nut.symmetry,
    };
    let here = c.grab().unwrap();
    assert_eq!(
        clearance
            .free_grasp(&skill.servo, &here, skill.open_width)
            .unwrap(),
        None,
        "one view: every grasp looks blocked"
    );
    let mut turned = Vec::new();
    for a in clearance.alike_turns() {
        c.move_tool(&Dof::Rz.motion(a)).unwrap();
        turned.push((a, c.grab().unwrap()));
        c.move_tool(&Dof::Rz.motion(-a)).unwrap();
    }
    let mut views = vec![(0.0, &here)];
    views.extend(turned.iter().map(|(a, i)| (*a, i)));
    let choice = clearance
        .free_grasp_seen(&skill.servo, &views, skill.open_width)
        .unwrap()
        .expect("a grasp clear in some view");
    c.move_tool(&Dof::Rz.motion(choice.turn)).unwrap();
    c.move_tool(&Dof::Tz.motion(DEFAULT_APPROACH)).unwrap();
    let r = c.testbed_mut().grasp_here();
    assert!(r.success, "{choice:?}: {r:?}");
    assert_eq!(Truth::held(c.testbed()), Some(0));
}

/// A skill whose orientation code does not repeat as the part does is
/// refused, at teaching (`ServoError::Unrepeatable`): the orange cube taught alone at seed 104 (the example's first
/// teaching place for it) shows no 4-fold symmetry in its sweep under the
/// cell's fixed light, and converged 3.7° off a grasp on a table; taught at
/// seed 204 it codes the cube's four alike views as one.
#[test]
fn a_skill_whose_code_misses_the_parts_symmetry_is_refused() {
    let cube = PartSpec::cube(PartColour::Orange);
    let config = SupervisedConfig::default();
    let teach = |seed| {
        let mut c = cell(vec![cube.clone()], None, 0, seed);
        Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
        PartSkill::teach(
            &mut c,
            &cube.name,
            &config,
            0.0,
            DEFAULT_APPROACH,
            cube.grasp_width + 0.01,
        )
        .map(|skill| (skill, c))
    };
    let taught = |seed| {
        let (skill, c) = teach(seed).unwrap();
        let h = c.testbed().puma().fingers()[0].half_extents;
        let clearance = Clearance {
            finger: [2.0 * h[0], 2.0 * h[1]],
            slide: 0.0,
            symmetry: cube.symmetry,
        };
        (skill, clearance)
    };
    // Where the code misses the symmetry, its reading does not follow the
    // taught turns either: teaching refuses it before the clearance can.
    match teach(104) {
        Err(PickError::Servo(ServoError::Unrepeatable { residual, bound })) => {
            assert!(residual > bound)
        }
        other => panic!("{:?}", other.map(|(s, _)| s.servo.encoder().source())),
    }
    let (skill, clearance) = taught(204);
    let skill = skill.with_clearance(clearance).unwrap();
    assert_eq!(Clearance::coded_symmetry(&skill.servo), Some(4));
}

/// A skill runs any servo that reads x, y, θ and height as the supervised
/// one does (`SkillServo`): here the six-DOF cascade, taught at the goal of
/// the 3-hole slat alone, picks it where it was taught, from the survey
/// pose and the coarse move of a map fitted from three jogs. (Elsewhere on
/// the table the fixed light shades the slat otherwise, and the cascade's
/// tilt reading, which reads the shading, is off by degrees: it ends
/// `NotConverged` with the tool tilted, and the grasp fails.)
#[test]
fn a_skill_with_the_cascade_servo_picks_a_part() {
    let red3 = PartSpec::slat(3, PartColour::Red);
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
    let mut views = Vec::new();
    for seed in [1, 2, 3] {
        let (c, view) = surveyed(alone(&red3, seed), renderer);
        renderer = c.into_parts().1;
        views.push(view);
    }
    rec.teach(&red3.name, &views).unwrap();
    let (mut samples, mut skills) = (Vec::new(), Vec::new());
    for seed in [100, 102, 103] {
        let (mut c, view) = surveyed(alone(&red3, seed), renderer);
        let pixel = pixel_of(&rec, &view, &red3.name);
        let jog = Truth::jog_to(c.testbed(), 0, &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
        samples.push(CoarseSample {
            pixel,
            motion: jog.translation.xy(),
        });
        if skills.is_empty() {
            c.move_tool(&jog).unwrap();
            let skill = PartSkill::teach_with(
                &mut c,
                &red3.name,
                jog.translation.z,
                DEFAULT_APPROACH,
                red3.grasp_width + 0.01,
                |r, f| CascadeServo::teach(r, f, &CascadeConfig::default()),
            )
            .unwrap();
            skills.push(skill);
        }
        renderer = c.into_parts().1;
    }
    let picker = Picker {
        recogniser: rec,
        map: CoarseMap::fit(&samples).unwrap(),
        skills,
    };
    let mut c = Cell::new(Testbed::new(alone(&red3, 100)).unwrap(), renderer);
    let report = picker.pick(&mut c, &red3.name).unwrap();
    eprintln!(
        "cascade skill: {:?}, servo {:?}",
        report.outcome,
        report.servo.as_ref().map(|s| (s.outcome, s.images))
    );
    assert!(
        report.picked(),
        "{:?}, error at the end {:?}",
        report.outcome,
        Truth::error(c.testbed())
    );
    assert_eq!(Truth::held(c.testbed()), Some(0));
}

/// Issue 39, small: a red 3-hole slat lying across a red 7-hole slat and
/// another red pair touching end to end, a red cube beside. Recognition
/// by shape names every slat (none as another part), and both 3-hole
/// slats are picked — the hand images clipped by the overview's positions
/// — without lifting a 7-hole one.
#[test]
fn same_coloured_slats_stacked_and_touching_are_named_and_picked() {
    let red3 = PartSpec::slat(3, PartColour::Red);
    let red7 = PartSpec::slat(7, PartColour::Red);
    let cube = PartSpec::cube(PartColour::Red);
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
    for p in [&red3, &red7, &cube] {
        let mut views = Vec::new();
        for seed in [1, 2, 3] {
            let (c, view) = surveyed(alone(p, seed), renderer);
            renderer = c.into_parts().1;
            views.push(view);
        }
        rec.teach(&p.name, &views).unwrap();
    }
    let mut samples = Vec::new();
    let (mut c, view) = surveyed(alone(&red3, 100), renderer);
    let pixel = pixel_of(&rec, &view, &red3.name);
    let jog = Truth::jog_to(c.testbed(), 0, &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let (sample, skill) = teach_at_goal(
        &mut c,
        &red3.name,
        pixel,
        &jog,
        &SupervisedConfig::default(),
        DEFAULT_APPROACH,
        red3.grasp_width + 0.01,
    )
    .unwrap();
    samples.push(sample);
    renderer = c.into_parts().1;
    for (p, seed) in [(&red7, 103), (&cube, 101), (&red7, 104)] {
        let (c, view) = surveyed(alone(p, seed), renderer);
        let pixel = pixel_of(&rec, &view, &p.name);
        let jog = Truth::jog_to(c.testbed(), 0, &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
        samples.push(CoarseSample {
            pixel,
            motion: jog.translation.xy(),
        });
        renderer = c.into_parts().1;
    }
    let picker = Picker {
        recogniser: rec,
        map: CoarseMap::fit(&samples).unwrap(),
        skills: vec![skill],
    };
    // The pair: centres 100 mm apart (half of 140 mm and of 60 mm).
    let (x, y, yaw) = (0.25, -0.05, -0.4f64);
    let table = Scenario::builder()
        .parts(vec![
            red7.clone(),
            red3.clone(),
            red7.clone(),
            red3.clone(),
            cube.clone(),
        ])
        .placements(vec![
            Placement::At {
                x: 0.29,
                y: 0.07,
                yaw: 0.2,
            },
            Placement::OnTop {
                of: 0,
                dx: 0.005,
                dy: 0.0,
                yaw: 1.1,
            },
            Placement::At {
                x: x - 0.05 * yaw.cos(),
                y: y - 0.05 * yaw.sin(),
                yaw,
            },
            Placement::At {
                x: x + 0.05 * yaw.cos(),
                y: y + 0.05 * yaw.sin(),
                yaw,
            },
            Placement::Random,
        ])
        .seed(39)
        .build()
        .unwrap();
    let (mut c, view) = surveyed(table, renderer);
    let found = picker.recogniser.recognise(&view).unwrap();
    let camera = c.testbed().overview_snapshot().camera;
    // Every slat named right where it lies, or its region reported
    // ambiguous: none named as another part.
    for (i, p) in [&red7, &red3, &red7, &red3].iter().enumerate() {
        let pose = Truth::part_pose(c.testbed(), i).unwrap() * p.grasp;
        let at = eyeinhand::sim::render::project(
            &camera,
            &eyeinhand::nalgebra::Point3::from(pose.translation.vector),
        )
        .unwrap();
        let d = found
            .iter()
            .min_by(|a, b| (a.centre - at).norm().total_cmp(&(b.centre - at).norm()))
            .unwrap();
        let name = picker.recogniser.label_name(&d.label);
        assert!(
            matches!(d.label, Label::Ambiguous(_))
                || (name == p.name && (d.centre - at).norm() < 8.0),
            "part {i} ({}) at {at:?}: {name} at {:?}",
            p.name,
            d.centre
        );
    }
    // The stack's top is named and on top.
    let top = found
        .iter()
        .find(|d| picker.recogniser.label_name(&d.label) == red3.name && d.hidden < 0.1)
        .expect("the 3-hole slat on top");
    assert!(top.touching, "{top:?}");
    let report = picker.pick(&mut c, &red3.name).unwrap();
    let held = Truth::held(c.testbed());
    eprintln!("{:?}, held {held:?}", report.outcome);
    assert!(report.picked(), "{:?}", report.outcome);
    assert!(matches!(held, Some(1 | 3)), "the wrong part: {held:?}");
    c.put_away().unwrap();
    // The other: picked, or refused as ambiguous — never the 7-hole slat.
    match picker.pick(&mut c, &red3.name) {
        Ok(report) => {
            let held = Truth::held(c.testbed());
            eprintln!("{:?}, held {held:?}", report.outcome);
            assert!(held.is_none() || matches!(held, Some(1 | 3)), "{held:?}");
        }
        Err(e) => assert!(matches!(e, PickError::Ambiguous { .. }), "{e}"),
    }
}

/// `PartSkill::teach_probed` keeps the servo's parallax check, bounded for
/// pick skills: its servo still confirms positionings of the part alone,
/// and where a same-coloured cube touching it merges into the silhouette
/// (no clip here) no run ends `Converged` with the truth more than
/// 0.5 mm / 0.5° off.
#[test]
fn a_probed_skill_confirms_a_part_alone_and_never_converges_off_beside_a_same_coloured_part() {
    let red3 = PartSpec::slat(3, PartColour::Red);
    let mut c = cell(vec![red3.clone()], None, 0, 100);
    Truth::place_tool(c.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let skill = PartSkill::teach_probed(
        &mut c,
        &red3.name,
        &SupervisedConfig::default(),
        0.0,
        DEFAULT_APPROACH,
        red3.grasp_width + 0.01,
    )
    .unwrap();
    // A red cube touching the slat's side: one silhouette in the hand
    // camera, which reads a height millimetres off.
    let beside = vec![
        Placement::At {
            x: 0.27,
            y: 0.0,
            yaw: 0.4,
        },
        Placement::Beside { of: 0, gap: 0.0 },
    ];
    let mut on_red = cell(
        vec![red3.clone(), PartSpec::cube(PartColour::Red)],
        Some(beside),
        0,
        5,
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let mut confirmed = 0;
    for (name, cell) in [("alone", &mut c), ("beside a red cube", &mut on_red)] {
        for _ in 0..3 {
            Truth::place_tool(cell.testbed_mut(), &coarse_start(&mut rng)).unwrap();
            let report = skill.servo.run(cell).unwrap();
            let e = Truth::error(cell.testbed());
            let within = e.translation.xy().norm() <= 0.5e-3
                && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
                && e.yaw.abs() <= 0.5f64.to_radians();
            eprintln!("{name}: {:?}, error {e:?}", report.outcome);
            if report.outcome == Outcome::Converged {
                assert!(within, "{name}: Converged while off: {e:?}");
                confirmed += usize::from(name == "alone");
            }
        }
    }
    assert!(confirmed >= 2, "alone: {confirmed}/3 confirmed");
}

/// The cell, with the truth's pose error taken at every hand image until
/// the gripper closes: the last one is the view the grasp starts from.
struct Scored<'a> {
    cell: &'a mut Cell,
    errors: Vec<eyeinhand::sim::PoseError>,
    closed: bool,
}

impl Arm for Scored<'_> {
    type Error = <Cell as Arm>::Error;
    fn move_tool(&mut self, m: &eyeinhand::servo::ToolMotion) -> Result<(), Self::Error> {
        self.cell.move_tool(m)
    }
}

impl eyeinhand::servo::HandCamera for Scored<'_> {
    type Error = <Cell as eyeinhand::servo::HandCamera>::Error;
    fn grab(&mut self) -> Result<image::RgbImage, Self::Error> {
        if !self.closed {
            self.errors.push(Truth::error(self.cell.testbed()));
        }
        self.cell.grab()
    }
}

impl eyeinhand::pick::ForceTorqueSensor for Scored<'_> {
    type Error = <Cell as eyeinhand::pick::ForceTorqueSensor>::Error;
    fn wrench(&mut self) -> Result<eyeinhand::pick::Wrench, Self::Error> {
        self.cell.wrench()
    }
}

impl Workcell for Scored<'_> {
    type CellError = <Cell as Workcell>::CellError;
    fn survey(&mut self) -> Result<(), Self::CellError> {
        self.cell.survey()
    }
    fn overview(&mut self) -> Result<image::RgbImage, Self::CellError> {
        self.cell.overview()
    }
    fn open_gripper(&mut self, width: f64) -> Result<(), Self::CellError> {
        self.cell.open_gripper(width)
    }
    fn grasp(&mut self) -> Result<bool, Self::CellError> {
        self.closed = true;
        self.cell.grasp()
    }
    fn put_away(&mut self) -> Result<(), Self::CellError> {
        self.cell.put_away()
    }
}

/// Issues 39 and 37: a 7-hole slat lying turned from where its skill was
/// taught, where the fixed light's shadows fall elsewhere on it (taught at
/// seed 100, the servo's misreading there is 0.14–0.34 mm across and up to
/// 0.25 mm in height; on the example's tables up to 0.8 mm). With the
/// skill's turn bias (`PartSkill::with_turns`, goal views at 24 turns)
/// every pick that positions ends within 0.5 mm / 0.5° of the truth, and
/// within 0.15 mm across and in height, which the misreading alone is not
/// at 90° and 135°; the part is picked.
#[test]
fn a_skill_shown_its_turned_goals_positions_a_turned_slat_within_tolerance() {
    let slat = PartSpec::slat(7, PartColour::Orange);
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
    let mut views = Vec::new();
    for seed in [1, 2, 3] {
        let (c, view) = surveyed(alone(&slat, seed), renderer);
        renderer = c.into_parts().1;
        views.push(view);
    }
    rec.teach(&slat.name, &views).unwrap();
    let goal = approach(0.0, 0.0, 0.0, 0.0);
    let mut samples = Vec::new();
    let mut skill = None;
    let mut taught_at = (0.0, 0.0, 0.0);
    for seed in [100, 101, 102] {
        let (mut c, view) = surveyed(alone(&slat, seed), renderer);
        let pixel = pixel_of(&rec, &view, &slat.name);
        let jog = Truth::jog_to(c.testbed(), 0, &goal).unwrap();
        if skill.is_none() {
            let (sample, taught) = teach_at_goal(
                &mut c,
                &slat.name,
                pixel,
                &jog,
                &SupervisedConfig::default(),
                DEFAULT_APPROACH,
                slat.grasp_width + 0.01,
            )
            .unwrap();
            samples.push(sample);
            // The operator turns the part where it lay, and brings the
            // tool to its goal each time.
            let pose = Truth::part_pose(c.testbed(), 0).unwrap();
            let yaw = pose.rotation.euler_angles().2;
            taught_at = (pose.translation.x, pose.translation.y, yaw);
            let mut turned = Vec::new();
            for k in 0..24 {
                let turn = std::f64::consts::TAU * f64::from(k) / 24.0;
                let at = vec![Placement::At {
                    x: pose.translation.x,
                    y: pose.translation.y,
                    yaw: yaw + turn,
                }];
                let scenario = Scenario::builder()
                    .parts(vec![slat.clone()])
                    .placements(at)
                    .seed(seed)
                    .build()
                    .unwrap();
                let mut t = Cell::new(Testbed::new(scenario).unwrap(), c.into_parts().1);
                if Truth::place_tool(t.testbed_mut(), &goal).is_ok() {
                    turned.push((jog.rotation.z - turn, t.grab().unwrap()));
                }
                c = t;
            }
            let views: Vec<(f64, &image::RgbImage)> = turned.iter().map(|(y, v)| (*y, v)).collect();
            skill = Some(taught.with_turns(&views).unwrap());
        } else {
            samples.push(CoarseSample {
                pixel,
                motion: jog.translation.xy(),
            });
        }
        renderer = c.into_parts().1;
    }
    let skill = skill.unwrap();
    let reached = skill.turns.as_ref().map_or(0, |t| t.samples().len());
    assert!(reached >= 12, "{reached} turns reached");
    let picker = Picker {
        recogniser: rec,
        map: CoarseMap::fit(&samples).unwrap(),
        skills: vec![skill],
    };
    let mut picked = 0;
    // Where it was taught, turned by 45°, 90° and 135° (the servo alone
    // converged 0.5–0.8 mm high there).
    let (x, y, taught_yaw) = taught_at;
    for (k, turn) in [45.0f64, 90.0, 135.0].into_iter().enumerate() {
        let yaw = taught_yaw + turn.to_radians();
        let table = Scenario::builder()
            .parts(vec![slat.clone()])
            .placements(vec![Placement::At { x, y, yaw }])
            .seed(30 + k as u64)
            .build()
            .unwrap();
        let mut c = Cell::new(Testbed::new(table).unwrap(), renderer);
        let mut scored = Scored {
            cell: &mut c,
            errors: Vec::new(),
            closed: false,
        };
        let report = picker.pick(&mut scored, &slat.name).unwrap();
        let e = scored.errors.last().copied().unwrap();
        let servo = report.servo.as_ref().map(|s| s.outcome);
        eprintln!(
            "turned {turn}°: {:?}, servo {servo:?}, taken back {:?}, error {e:?}",
            report.outcome, report.taken_back
        );
        if servo == Some(Outcome::Converged) {
            assert!(
                e.translation.xy().norm() <= 0.5e-3
                    && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
                    && e.yaw.abs() <= 0.5f64.to_radians(),
                "turned {turn}°: Converged while off: {e:?}"
            );
            assert!(
                e.translation.xy().norm() <= 0.15e-3
                    && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.15e-3,
                "turned {turn}°: the misreading not taken back: {e:?}"
            );
        }
        picked += usize::from(report.picked());
        renderer = c.into_parts().1;
    }
    assert!(picked >= 2, "{picked}/3 picked");
}
