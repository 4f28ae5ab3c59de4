//! A deterministic grid world: the greedy policy of a `QTable` trained
//! through the `Task` interface equals the optimal policy of value iteration
//! in every state, and its Q values equal the optimal ones (shifted by the
//! potential of reward distance reduction).

use eyeinhand::learn::{
    Axis, Discretiser, LearnError, Mode, MultiModeLearner, QLearner, QTable, QTableConfig,
    RewardShaping, RunOptions, StepSize, Task, TemperatureSchedule, greedy,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const W: usize = 7;
const H: usize = 5;
const GOAL: (usize, usize) = (6, 4);
// '#' is a wall; the walls force detours, so the optimal policy is not just
// "towards the goal".
const MAP: [&str; H] = [".......", ".####..", ".....#.", "####.#.", "......."];
const STEP_COST: f64 = 0.1;
const GOAL_REWARD: f64 = 1.0;
const GAMMA: f64 = 0.9;
const DISTANCE_GAIN: f64 = 0.5;

fn free(x: usize, y: usize) -> bool {
    MAP[y].as_bytes()[x] == b'.'
}

// Actions in the pairs of the Task convention: +x, −x, +y, −y. A move into a
// wall or off the grid leaves the agent where it is.
fn next(x: usize, y: usize, a: usize) -> (usize, usize) {
    let (nx, ny) = match a {
        0 => (x + 1, y),
        1 => (x.wrapping_sub(1), y),
        2 => (x, y + 1),
        _ => (x, y.wrapping_sub(1)),
    };
    if nx < W && ny < H && free(nx, ny) {
        (nx, ny)
    } else {
        (x, y)
    }
}

struct Grid {
    at: (usize, usize),
}

impl Task for Grid {
    type Error = LearnError;
    fn observe(&mut self, _: usize) -> Result<Vec<f64>, LearnError> {
        Ok(vec![self.at.0 as f64, self.at.1 as f64])
    }
    fn goal_coding(&mut self, _: usize) -> Result<Vec<f64>, LearnError> {
        Ok(vec![GOAL.0 as f64, GOAL.1 as f64])
    }
    // One cell a step: the grid has no step length.
    fn execute(&mut self, _: usize, action: usize, _step: f64) -> Result<(), LearnError> {
        self.at = next(self.at.0, self.at.1, action);
        Ok(())
    }
    fn goal_reached(&mut self, _: usize) -> Result<bool, LearnError> {
        Ok(self.at == GOAL)
    }
}

/// Q* of the unshaped task (step cost, goal reward, goal terminal).
fn value_iteration() -> Vec<[f64; 4]> {
    let mut v = vec![0.0; W * H];
    let q_of = |v: &[f64], x, y, a| {
        let (nx, ny) = next(x, y, a);
        if (nx, ny) == GOAL {
            GOAL_REWARD - STEP_COST
        } else {
            -STEP_COST + GAMMA * v[ny * W + nx]
        }
    };
    for _ in 0..1000 {
        let mut nv = v.clone();
        for y in 0..H {
            for x in 0..W {
                if free(x, y) && (x, y) != GOAL {
                    nv[y * W + x] = (0..4).map(|a| q_of(&v, x, y, a)).fold(f64::MIN, f64::max);
                }
            }
        }
        v = nv;
    }
    (0..W * H)
        .map(|i| std::array::from_fn(|a| q_of(&v, i % W, i / W, a)))
        .collect()
}

fn distance(x: usize, y: usize) -> f64 {
    (x as f64 - GOAL.0 as f64).hypot(y as f64 - GOAL.1 as f64)
}

#[test]
fn greedy_policy_equals_value_iteration_in_every_state() {
    let config = QTableConfig {
        // Deterministic transitions: α = 1 learns each backup exactly.
        learning_rate: 1.0,
        discount: GAMMA,
        initial_q: 0.0,
        shaping: RewardShaping {
            goal_reward: GOAL_REWARD,
            step_cost: STEP_COST,
            distance_gain: DISTANCE_GAIN,
            // Value iteration's MDP has no memory of the previous action.
            backstep_punishment: 0.0,
            distance_discount: None,
        },
        replay_capacity: 5_000,
        replays_per_step: 16,
    };
    let disc = Discretiser::new(vec![
        Axis::new(-0.5, W as f64 - 0.5, W).unwrap(),
        Axis::new(-0.5, H as f64 - 0.5, H).unwrap(),
    ])
    .unwrap();
    let table = QTable::new(disc, 4, config).unwrap();
    let mode = Mode::new(0, table)
        .with_step(StepSize::Fixed(1.0))
        .unwrap()
        .with_max_steps(200)
        .unwrap();
    let mut learner = MultiModeLearner::new(vec![mode]).unwrap();
    let starts: Vec<(usize, usize)> = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| free(x, y) && (x, y) != GOAL)
        .collect();
    let schedule = TemperatureSchedule {
        initial: 1.0,
        decay: 0.995,
        minimum: 0.3,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let episodes = 400;
    for episode in 0..episodes {
        let at = starts[rng.random_range(0..starts.len())];
        let options = RunOptions {
            selection: schedule.selection(episode).unwrap(),
            learn: true,
            max_rounds: 1,
            ..RunOptions::default()
        };
        learner
            .run_episode(&mut Grid { at }, &options, &mut rng)
            .unwrap();
    }

    let q_star = value_iteration();
    let table = learner.modes()[0].table();
    for &(x, y) in &starts {
        let q = table.q_values(&[x as f64, y as f64]).unwrap();
        let best = greedy(&q).unwrap();
        let optimal = q_star[y * W + x];
        let v_star = optimal.iter().cloned().fold(f64::MIN, f64::max);
        assert!(
            (optimal[best] - v_star).abs() < 1e-9,
            "state ({x}, {y}): greedy {best}, Q* {optimal:?}"
        );
        // Potential-based shaping shifts Q by k·d(s), nothing else.
        for a in 0..4 {
            let expected = optimal[a] + DISTANCE_GAIN * distance(x, y);
            assert!(
                (q[a] - expected).abs() < 1e-6,
                "state ({x}, {y}) action {a}: {} vs {expected}",
                q[a]
            );
        }
    }
}
