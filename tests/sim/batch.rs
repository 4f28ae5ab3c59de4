//! Many cells at once (`sim::run_batch`): seeded fine-positionings of the
//! slat give bit-for-bit the same results on one thread and on two, in
//! trial order; bad thread counts and failing trials are typed errors.

use crate::coarse_start::approach;
use eyeinhand::prelude::*;
use eyeinhand::servo::{Outcome, ServoError, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::{BatchError, SimError, run_batch};
use rand::{Rng, SeedableRng};

fn scenario() -> Scenario {
    Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(100)
        .build()
        .unwrap()
}

#[derive(Debug, thiserror::Error)]
enum TrialError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Servo(#[from] ServoError),
}

/// Final tool pose (as bits), images and outcome of one seeded trial.
type Trial = ([u64; 7], usize, Outcome);

#[test]
fn a_batch_gives_the_same_trials_on_one_thread_and_on_two() {
    let mut cell = Cell::new(
        Testbed::new(scenario()).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    let servo = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    let run = |threads| {
        run_batch(
            6,
            threads,
            &RenderConfig::default(),
            |_| Testbed::new(scenario()),
            |i, cell| -> Result<Trial, TrialError> {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(i as u64);
                let start = approach(
                    rng.random_range(-5e-3..5e-3),
                    rng.random_range(-5e-3..5e-3),
                    0.0,
                    rng.random_range(-12f64..12.0).to_radians(),
                );
                Truth::place_tool(cell.testbed_mut(), &start)?;
                let report = servo.run(cell)?;
                let pose = cell.testbed().tool_pose();
                let (t, q) = (pose.translation.vector, pose.rotation.coords);
                let bits = [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits);
                Ok((bits, report.images, report.outcome))
            },
        )
        .unwrap()
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.len(), 6);
    assert_eq!(one, two);
    // The trials differ from each other: each got its own start.
    assert!(one.windows(2).all(|w| w[0].0 != w[1].0));
    assert!(one.iter().all(|t| t.2 == Outcome::Converged), "{one:?}");
}

#[test]
fn bad_thread_counts_and_failing_trials_are_typed_errors() {
    let config = RenderConfig::default();
    for threads in [0, 100_000] {
        let r = run_batch(
            2,
            threads,
            &config,
            |_| Testbed::new(scenario()),
            |_, _| Ok::<_, TrialError>(()),
        );
        assert!(matches!(r, Err(BatchError::Threads(t)) if t == threads));
    }
    // Trials 1 and 3 fail; the lowest is reported, whatever the threads.
    for threads in [1, 2] {
        let r = run_batch(
            4,
            threads,
            &config,
            |_| Testbed::new(scenario()),
            |i, _| {
                if i % 2 == 1 {
                    Err(TrialError::Sim(SimError::InvalidInput {
                        what: "odd trial".into(),
                    }))
                } else {
                    Ok(i)
                }
            },
        );
        assert!(
            matches!(r, Err(BatchError::Trial { trial: 1, .. })),
            "{r:?}"
        );
    }
    let none = run_batch(
        0,
        2,
        &config,
        |_| Testbed::new(scenario()),
        |i, _| Ok::<_, TrialError>(i),
    );
    assert!(none.unwrap().is_empty());
}
