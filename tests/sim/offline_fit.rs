//! A servo fitted offline from a recorded teaching sweep (issue 36): the
//! supervised servo taught on the simulated cell through
//! [`Recorded`](eyeinhand::record::Recorded), then taught again from the
//! MCAP file alone ([`Replay`]), is the same model bit for bit; a
//! teaching that asks for other motions leaves the recording, typed.

use crate::six_dof_starts::approach;
use eyeinhand::prelude::*;
use eyeinhand::record::{RecordConfig, Recorded, Recorder, Replay, ReplayError};
use eyeinhand::servo::ServoError;
use eyeinhand::sim::parts::catalogue;
use std::io::Cursor;

fn save(servo: &SupervisedServo) -> Vec<u8> {
    let mut file = Vec::new();
    servo.save(&mut file).unwrap();
    file
}

/// The 3-hole slat's cell of the six-DOF tests.
fn slat_cell() -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(100)
        .build()
        .unwrap();
    Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    )
}

#[test]
fn a_servo_fitted_from_its_recorded_teaching_equals_the_one_taught_online() {
    let mut cell = slat_cell();
    Truth::place_tool(cell.testbed_mut(), &approach([0.0; 6])).unwrap();
    let config = SupervisedConfig::default();
    let mut recorder = Recorder::new(Cursor::new(Vec::new()), RecordConfig::default()).unwrap();
    let online = {
        let mut recorded = Recorded::new(&mut cell, &mut recorder, Preprocessor::default());
        SupervisedServo::teach(&mut recorded, Preprocessor::default(), &config).unwrap()
    };
    let (_, file) = recorder.finish_into().unwrap();
    let file = file.into_inner();

    let mut replay = Replay::from_bytes(&file).unwrap();
    let offline = SupervisedServo::teach(&mut replay, Preprocessor::default(), &config).unwrap();
    assert_eq!(offline, online);
    assert_eq!(
        save(&offline),
        save(&online),
        "the saved files byte for byte"
    );
    assert_eq!(
        replay.remaining(),
        0,
        "every recorded image and motion used"
    );

    // Another design asks for other motions: the recording refuses it.
    let other = SupervisedConfig {
        seed: config.seed + 1,
        ..config
    };
    let mut replay = Replay::from_bytes(&file).unwrap();
    match SupervisedServo::teach(&mut replay, Preprocessor::default(), &other) {
        Err(ServoError::Arm(e)) => assert!(
            matches!(
                e.downcast_ref::<ReplayError>(),
                Some(ReplayError::Diverged { .. })
            ),
            "{e}"
        ),
        other => panic!("{other:?}"),
    }
}
