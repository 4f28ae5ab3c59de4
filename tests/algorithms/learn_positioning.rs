//! The toy continuous positioning task of §6.1: a point at `(x, y, θ)`
//! relative to the tool must be brought into a goal box from random starts.
//! The learners see only a smooth nonlinear coding of the pose, seen through
//! a camera mounted at an angle they do not know, and turning the tool moves
//! the point's offset too, so the translation and rotation learners must
//! alternate (§6.1).

use eyeinhand::learn::{
    Axis, Discretiser, GraspLearner, GraspLearnerCascade, LearnError, Mode, MultiModeLearner,
    QTable, QTableConfig, RunOptions, StepSize, Task, TemperatureSchedule, VariableStep,
};
use eyeinhand::persist::{Persist, PersistError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MOUNT: f64 = 0.3; // camera rotation about the tool axis, radians
const SCALE: f64 = 0.05; // metres over which the image coding saturates
const GOAL_XY: f64 = 0.005; // metres
const GOAL_THETA: f64 = 0.02; // radians
const GOAL_Z: f64 = 0.1; // metres above the part
const GOAL_DZ: f64 = 0.002;

#[derive(Debug, Clone, Copy)]
struct Pose {
    x: f64,
    y: f64,
    theta: f64,
    z: f64,
}

impl Pose {
    fn random(rng: &mut ChaCha8Rng) -> Self {
        Self {
            x: rng.random_range(-0.1..0.1),
            y: rng.random_range(-0.1..0.1),
            theta: rng.random_range(-1.0..1.0),
            z: rng.random_range(0.06..0.15),
        }
    }
}

/// Modes: 0 translation (4 actions), 1 rotation (2 actions), 2 height (2).
impl Task for Pose {
    type Error = LearnError;
    fn observe(&mut self, mode: usize) -> Result<Vec<f64>, LearnError> {
        Ok(match mode {
            0 => {
                let (s, c) = MOUNT.sin_cos();
                let (u, v) = (c * self.x - s * self.y, s * self.x + c * self.y);
                vec![(u / SCALE).tanh(), (v / SCALE).tanh()]
            }
            1 => vec![self.theta + 0.3 * self.theta.sin()],
            // The silhouette's area falls with the square of the height.
            _ => vec![(GOAL_Z / self.z).powi(2)],
        })
    }
    fn goal_coding(&mut self, mode: usize) -> Result<Vec<f64>, LearnError> {
        Ok(match mode {
            0 => vec![0.0, 0.0],
            1 => vec![0.0],
            _ => vec![1.0],
        })
    }
    fn execute(&mut self, mode: usize, action: usize, step: f64) -> Result<(), LearnError> {
        let s = if action.is_multiple_of(2) {
            step
        } else {
            -step
        };
        match (mode, action / 2) {
            (0, 0) => self.x -= s,
            (0, _) => self.y -= s,
            (1, _) => {
                let (sin, cos) = s.sin_cos();
                (self.x, self.y) = (cos * self.x + sin * self.y, cos * self.y - sin * self.x);
                self.theta -= s;
            }
            _ => self.z += s,
        }
        Ok(())
    }
    fn goal_reached(&mut self, mode: usize) -> Result<bool, LearnError> {
        Ok(match mode {
            0 => self.x.abs().max(self.y.abs()) <= GOAL_XY,
            1 => self.theta.abs() <= GOAL_THETA,
            _ => (self.z - GOAL_Z).abs() <= GOAL_DZ,
        })
    }
}

#[derive(Clone, Copy)]
struct Setup {
    replay: bool,
}

fn config(replay: bool) -> QTableConfig {
    let defaults = QTableConfig::default();
    QTableConfig {
        replays_per_step: if replay { defaults.replays_per_step } else { 0 },
        replay_capacity: if replay { defaults.replay_capacity } else { 0 },
        ..defaults
    }
}

const VARIABLE: [StepSize; 2] = [
    StepSize::Variable(VariableStep {
        min: 0.002,
        max: 0.02,
        gain: 0.025,
    }),
    StepSize::Variable(VariableStep {
        min: 0.005,
        max: 0.2,
        gain: 0.5,
    }),
];
// The minimal steps of VARIABLE.
const FIXED_MIN: [StepSize; 2] = [StepSize::Fixed(0.002), StepSize::Fixed(0.005)];

fn two_modes(setup: Setup) -> MultiModeLearner {
    two_modes_stepping(setup, VARIABLE)
}

fn two_modes_stepping(setup: Setup, steps: [StepSize; 2]) -> MultiModeLearner {
    let t_disc = Discretiser::new(vec![Axis::new(-1.0, 1.0, 21).unwrap(); 2]).unwrap();
    let r_disc = Discretiser::new(vec![Axis::new(-1.5, 1.5, 61).unwrap()]).unwrap();
    let translation = QTable::new(t_disc, 4, config(setup.replay)).unwrap();
    let rotation = QTable::new(r_disc, 2, config(setup.replay)).unwrap();
    MultiModeLearner::new(vec![
        Mode::new(0, translation).with_step(steps[0]).unwrap(),
        Mode::new(1, rotation).with_step(steps[1]).unwrap(),
    ])
    .unwrap()
}

const SCHEDULE: TemperatureSchedule = TemperatureSchedule {
    initial: 0.5,
    decay: 0.99,
    minimum: 0.02,
};

fn train(learner: &mut MultiModeLearner, episodes: std::ops::Range<usize>, rng: &mut ChaCha8Rng) {
    for episode in episodes {
        let options = RunOptions {
            selection: SCHEDULE.selection(episode).unwrap(),
            learn: true,
            ..RunOptions::default()
        };
        learner
            .run_episode(&mut Pose::random(rng), &options, rng)
            .unwrap();
    }
}

fn trained(setup: Setup, episodes: usize) -> MultiModeLearner {
    let mut learner = two_modes(setup);
    train(
        &mut learner,
        0..episodes,
        &mut ChaCha8Rng::seed_from_u64(42),
    );
    learner
}

/// (successes, mean steps of the successful episodes) over `n` greedy runs
/// from the starts of `seed`.
fn evaluate(learner: &mut MultiModeLearner, n: usize, seed: u64) -> (usize, f64) {
    let mut starts = ChaCha8Rng::seed_from_u64(seed);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let (mut ok, mut steps) = (0, 0);
    for _ in 0..n {
        let r = learner
            .run_episode(
                &mut Pose::random(&mut starts),
                &RunOptions::default(),
                &mut rng,
            )
            .unwrap();
        if r.success {
            ok += 1;
            steps += r.steps;
        }
    }
    (ok, steps as f64 / ok.max(1) as f64)
}

/// Trains in blocks of 100 episodes until 99 % of 200 validation starts
/// succeed; the training episodes that took, or `None` within `cap`.
fn episodes_to_99(setup: Setup, cap: usize) -> Option<usize> {
    let mut learner = two_modes(setup);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    (100..=cap).step_by(100).find(|&done| {
        train(&mut learner, done - 100..done, &mut rng);
        evaluate(&mut learner, 200, 7).0 >= 198
    })
}

const TRAINING: usize = 1_500;

/// The camera is turned by `MOUNT`, so a step as long as the whole coding
/// distance along one tool axis overshoots it; a step along what the
/// action was seen to do does not.
#[test]
fn projected_steps_need_fewer_steps_than_proportional_ones() {
    let projected = VARIABLE.map(|s| match s {
        StepSize::Variable(v) => StepSize::Projected(v),
        other => other,
    });
    let mut results = Vec::new();
    for steps in [VARIABLE, projected] {
        let mut learner = two_modes_stepping(Setup { replay: true }, steps);
        train(
            &mut learner,
            0..TRAINING,
            &mut ChaCha8Rng::seed_from_u64(42),
        );
        results.push(evaluate(&mut learner, 500, 1_000));
    }
    let [(ok_v, steps_v), (ok_p, steps_p)] = results[..] else {
        unreachable!()
    };
    eprintln!(
        "proportional: {ok_v}/500, {steps_v:.2} steps; projected: {ok_p}/500, {steps_p:.2} steps"
    );
    assert!(ok_p >= 495 && ok_p >= ok_v, "{ok_p} vs {ok_v} of 500");
    assert!(
        steps_p < 0.9 * steps_v,
        "{steps_p:.2} vs {steps_v:.2} steps"
    );
}

#[test]
fn two_mode_learner_reaches_99_percent_over_1000_starts() {
    let mut learner = trained(Setup { replay: true }, TRAINING);
    let (ok, steps) = evaluate(&mut learner, 1_000, 1_000);
    eprintln!("two modes: {ok}/1000 after {TRAINING} training episodes, {steps:.1} steps each");
    assert!(ok >= 990, "{ok}/1000");
}

#[test]
fn experience_replay_needs_fewer_training_episodes() {
    let cap = 3_000;
    let with = episodes_to_99(Setup { replay: true }, cap);
    let without = episodes_to_99(Setup { replay: false }, cap);
    eprintln!("training episodes to 99 % (cap {cap}): replay {with:?}, none {without:?}");
    let with = with.expect("replay never reached 99 %");
    assert!(
        without.is_none_or(|w| with < w),
        "replay {with}, none {without:?}"
    );
}

#[test]
fn variable_steps_need_fewer_steps_than_the_fixed_minimum() {
    let mut variable = trained(Setup { replay: true }, TRAINING);
    // The same learned policy, stepping by the minimal step only.
    let mut fixed = variable.clone();
    for (mode, step) in fixed.modes_mut().iter_mut().zip(FIXED_MIN) {
        *mode = mode.clone().with_step(step).unwrap();
    }
    let (v_ok, v_steps) = evaluate(&mut variable, 1_000, 1_000);
    let (f_ok, f_steps) = evaluate(&mut fixed, 1_000, 1_000);
    eprintln!(
        "steps per episode: variable {v_steps:.1} ({v_ok}/1000), fixed minimum {f_steps:.1} ({f_ok}/1000)"
    );
    assert!(v_ok >= 990 && f_ok >= 990, "variable {v_ok}, fixed {f_ok}");
    assert!(
        v_steps * 5.0 < f_steps,
        "variable {v_steps}, fixed {f_steps}"
    );
}

#[test]
fn saved_learner_runs_exactly_like_the_trained_one() {
    let mut learner = trained(Setup { replay: true }, 300);
    let mut saved = Vec::new();
    learner.save(&mut saved).unwrap();
    let mut loaded = MultiModeLearner::load(saved.as_slice()).unwrap();
    assert_eq!(
        evaluate(&mut learner, 100, 3),
        evaluate(&mut loaded, 100, 3)
    );
    let text = String::from_utf8(saved).unwrap();
    assert!(matches!(
        MultiModeLearner::load(&b"{\"modes\":[]}"[..]),
        Err(PersistError::Invalid { .. })
    ));
    let bad_step = text.replacen("\"min\":0.002", "\"min\":-0.002", 1);
    assert_ne!(bad_step, text);
    assert!(matches!(
        MultiModeLearner::load(bad_step.as_bytes()),
        Err(PersistError::Invalid { .. })
    ));
    // `NaN` is not JSON: the file does not parse.
    let nan = text.replacen("\"q\":[", "\"q\":[NaN,", 1);
    assert!(matches!(
        MultiModeLearner::load(nan.as_bytes()),
        Err(PersistError::Malformed(_))
    ));
}

#[test]
fn cascade_of_planar_and_height_learners_reaches_the_grasp_pose() {
    let planar = GraspLearner::new("x/y, θ", two_modes(Setup { replay: true }));
    let height_table = QTable::new(
        Discretiser::new(vec![Axis::new(0.3, 3.0, 41).unwrap()]).unwrap(),
        2,
        config(true),
    )
    .unwrap();
    let height = MultiModeLearner::new(vec![
        Mode::new(2, height_table)
            .with_step(StepSize::Variable(VariableStep {
                min: 0.001,
                max: 0.01,
                gain: 0.05,
            }))
            .unwrap(),
    ])
    .unwrap();
    let mut cascade =
        GraspLearnerCascade::new(vec![planar, GraspLearner::new("height", height)]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for episode in 0..TRAINING {
        let options = RunOptions {
            selection: SCHEDULE.selection(episode).unwrap(),
            learn: true,
            ..RunOptions::default()
        };
        cascade
            .run(&mut Pose::random(&mut rng), &options, &mut rng)
            .unwrap();
    }
    let mut starts = ChaCha8Rng::seed_from_u64(99);
    let mut ok = 0;
    for _ in 0..500 {
        let mut pose = Pose::random(&mut starts);
        let r = cascade
            .run(&mut pose, &RunOptions::default(), &mut rng)
            .unwrap();
        // The final pose is checked here, not only the learners' reports.
        if r.success {
            assert!(pose.x.abs().max(pose.y.abs()) <= GOAL_XY);
            assert!(pose.theta.abs() <= GOAL_THETA && (pose.z - GOAL_Z).abs() <= GOAL_DZ);
            ok += 1;
        }
    }
    eprintln!("cascade: {ok}/500");
    let mut saved = Vec::new();
    cascade.save(&mut saved).unwrap();
    let loaded = GraspLearnerCascade::load(saved.as_slice()).unwrap();
    let tables = |c: &GraspLearnerCascade| -> Vec<Vec<f64>> {
        c.stages()
            .iter()
            .flat_map(|s| {
                s.learner()
                    .modes()
                    .iter()
                    .map(|m| m.table().values().to_vec())
            })
            .collect()
    };
    assert_eq!(
        tables(&loaded).concat().len(),
        tables(&cascade).concat().len()
    );
    // serde_json's default float parser may miss the last bit.
    for (a, b) in tables(&loaded)
        .iter()
        .flatten()
        .zip(tables(&cascade).iter().flatten())
    {
        assert!((a - b).abs() <= 2.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
    }
    assert_eq!(loaded.stages()[1].name(), "height");
    let empty = b"{\"stages\":[]}";
    assert!(matches!(
        GraspLearnerCascade::load(&empty[..]),
        Err(PersistError::Invalid { .. })
    ));
    assert!(ok >= 495, "{ok}/500");
}
