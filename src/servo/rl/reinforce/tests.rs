use super::*;
use crate::servo::{Cycle, LearnerEvent, TeachEvent};
use image::Rgb;
use rand::Rng;
use std::convert::Infallible;

/// A toy cell: the tool's pose (x, y, θ) relative to the goal, and a
/// camera that draws a red bar where an unknown, oblique mapping puts
/// it.
struct Toy {
    pose: [f64; 3],
}

impl Arm for Toy {
    type Error = Infallible;
    fn move_tool(&mut self, m: &ToolMotion) -> Result<(), Infallible> {
        let [x, y, t] = self.pose;
        let (s, c) = t.sin_cos();
        let (mx, my) = (m.translation.x, m.translation.y);
        self.pose = [x + c * mx - s * my, y + s * mx + c * my, t + m.rotation.z];
        Ok(())
    }
}

impl HandCamera for Toy {
    type Error = Infallible;
    fn grab(&mut self) -> Result<RgbImage, Infallible> {
        let [x, y, t] = self.pose;
        // The part seen from the tool: pixels per metre differ per axis.
        // A slanted bar, so that its pixel edges do not quantise the
        // centroid in whole rows.
        // 320 wide: one pixel is one reference pixel, and 1.2–1.6 px
        // per mm is about the simulated cell's 1.6 at 70 mm.
        let (u0, v0, a) = (160.0 + 1600.0 * y, 90.0 - 1200.0 * x, 0.37 - 1.4 * t);
        let (s, c) = a.sin_cos();
        Ok(RgbImage::from_fn(320, 240, |px, py| {
            let (du, dv) = (f64::from(px) - u0, f64::from(py) - v0);
            let (along, across) = (c * du + s * dv, -s * du + c * dv);
            if along.abs() < 22.0 && across.abs() < 5.0 {
                Rgb([200, 30, 30])
            } else {
                Rgb([110, 110, 110])
            }
        }))
    }
}

fn toy_servo(robot: &mut Toy) -> ReinforceServo {
    ReinforceServo::teach(
        robot,
        Preprocessor::default(),
        &EncoderConfig::default(),
        ReinforceConfig::default(),
    )
    .unwrap()
}

#[derive(Default)]
struct Count {
    cycles: usize,
    moved: usize,
    events: usize,
    last_without_motion: bool,
    taught: Vec<(usize, usize)>,
}

impl Observer for Count {
    fn cycle(&mut self, c: &Cycle<'_>) {
        assert_eq!(c.index, self.cycles);
        self.cycles += 1;
        self.moved += usize::from(c.motion.is_some());
        self.last_without_motion = c.motion.is_none();
    }
    fn learner(&mut self, _: &LearnerEvent) {
        self.events += 1;
    }
    fn teaching(&mut self, e: &TeachEvent) {
        self.taught.push((e.image, e.planned));
    }
}

#[test]
fn the_toy_cell_is_learned_from_a_warm_start() {
    let mut toy = Toy { pose: [0.0; 3] };
    let mut servo = toy_servo(&mut toy);
    let mut teaching = Count::default();
    let warm = servo
        .warm_start_observed(&mut toy, &WarmStartConfig::default(), &mut teaching)
        .unwrap();
    assert_eq!(warm.images, 92);
    let expected: Vec<_> = (1..=92).map(|i| (i, 92)).collect();
    assert_eq!(teaching.taught, expected);
    assert!(toy.pose.iter().all(|v| v.abs() < 1e-12), "{:?}", toy.pose);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut ok = Vec::new();
    for _ in 0..40 {
        toy.pose = [
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-12f64..12.0).to_radians(),
        ];
        let mut count = Count::default();
        let report = servo.run_observed(&mut toy, &mut count).unwrap();
        assert_eq!(count.cycles, report.images);
        assert_eq!(count.moved, report.motions);
        assert_eq!(count.events, report.motions);
        assert!(count.last_without_motion);
        let [x, y, t] = toy.pose;
        let within = x.hypot(y) <= 0.5e-3 && t.abs() <= 0.5f64.to_radians();
        if report.converged() {
            assert!(within, "converged at {:?}", toy.pose);
        }
        ok.push(within);
    }
    // The toy's unsmoothed 320 × 240 pixels quantise the centroid more
    // than the simulated camera does (tests/sim/reinforce.rs holds the
    // accuracy figures); here the loop must mostly work, and a
    // converged report must be true.
    let last = ok[20..].iter().filter(|&&v| v).count();
    assert!(last >= 15, "{ok:?}");
    assert_eq!(servo.episodes(), 40);
}

#[test]
fn configs_out_of_range_are_refused() {
    assert!(ReinforceConfig::default().validate().is_ok());
    let d = ReinforceConfig::default();
    for bad in [
        ReinforceConfig {
            tolerance_px: 0.0,
            ..d
        },
        ReinforceConfig {
            translation_bins: 1,
            ..d
        },
        ReinforceConfig {
            rotation_scale: f64::NAN,
            ..d
        },
        ReinforceConfig { max_images: 1, ..d },
        ReinforceConfig {
            rotation_step: VariableStep {
                min: 1.0,
                ..d.rotation_step
            },
            ..d
        },
        ReinforceConfig {
            out_of_range: 0.5,
            ..d
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
        assert!(bad.learner().is_err());
    }
}

#[test]
fn actions_move_one_dof_and_bad_ones_are_errors() {
    let m = action_motion(TRANSLATION, 3, 0.002).unwrap();
    assert_eq!(m.translation, Vector3::new(0.0, -0.002, 0.0));
    let m = action_motion(ROTATION, 0, 0.1).unwrap();
    assert_eq!(m.rotation, Vector3::new(0.0, 0.0, 0.1));
    assert!(action_motion(TRANSLATION, 4, 0.1).is_err());
    assert!(action_motion(ROTATION, 2, 0.1).is_err());
    assert!(action_motion(2, 0, 0.1).is_err());
}

#[test]
fn a_saved_servo_loads_back_and_tampering_is_caught() {
    let mut toy = Toy { pose: [0.0; 3] };
    let mut servo = toy_servo(&mut toy);
    toy.pose = [0.002, -0.001, 0.05];
    servo.run(&mut toy).unwrap();
    let mut saved = Vec::new();
    servo.save(&mut saved).unwrap();
    assert_eq!(ReinforceServo::load(saved.as_slice()).unwrap(), servo);
    let text = String::from_utf8(saved).unwrap();
    for (from, to) in [
        ("\"bins\":16", "\"bins\":15"),
        ("\"actions\":4", "\"actions\":3"),
        ("\"tolerance_px\":0.5", "\"tolerance_px\":-0.5"),
    ] {
        let bad = text.replacen(from, to, 1);
        assert_ne!(bad, text, "{from}");
        assert!(
            matches!(
                ReinforceServo::load(bad.as_bytes()),
                Err(PersistError::Invalid { .. })
            ),
            "{to}"
        );
    }
    let foreign = text.replacen("\"format\":\"eyeinhand", "\"format\":\"other", 1);
    assert!(matches!(
        ReinforceServo::load(foreign.as_bytes()),
        Err(PersistError::Foreign { .. })
    ));
    assert!(ReinforceServo::load(&text.as_bytes()[..text.len() / 2]).is_err());
}

#[test]
fn a_part_out_of_view_stops_the_run_as_lost() {
    let mut toy = Toy { pose: [0.0; 3] };
    let mut servo = toy_servo(&mut toy);
    toy.pose = [0.0, 0.2, 0.0];
    let report = servo.run(&mut toy).unwrap();
    assert_eq!(report.outcome, Outcome::Lost);
    assert_eq!((report.images, report.motions), (1, 0));
    assert!(servo.set_goal_view(&mut toy).is_err());
}
