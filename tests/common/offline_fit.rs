//! A servo fitted offline from a recorded teaching sweep (issue 36): the
//! supervised servo taught on a cell through
//! [`Recorded`](eyeinhand::record::Recorded), then taught again from the
//! MCAP file alone ([`Replay`]), is the same model bit for bit; a
//! teaching that asks for other motions leaves the recording, typed; a
//! file cut short is refused. Shared by the planar and the rendered cell.

use eyeinhand::persist::Persist;
use eyeinhand::record::{RecordConfig, Recorded, Recorder, Replay, ReplayError};
use eyeinhand::servo::{Arm, HandCamera, ServoError, SupervisedConfig, SupervisedServo};
use eyeinhand::vision::Preprocessor;
use std::io::Cursor;

fn save(servo: &SupervisedServo) -> Vec<u8> {
    let mut file = Vec::new();
    servo.save(&mut file).unwrap();
    file
}

/// Teaches on `cell` (at the goal) through a recorder, fits again from the
/// recording, and checks the two are the same.
pub fn fitted_offline_equals_taught_online<R: Arm + HandCamera>(cell: &mut R) {
    let config = SupervisedConfig::default();
    let mut recorder = Recorder::new(Cursor::new(Vec::new()), RecordConfig::default()).unwrap();
    let online = {
        let mut recorded = Recorded::new(cell, &mut recorder, Preprocessor::default());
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
    // A file cut short is refused typed.
    assert!(Replay::from_bytes(&file[..file.len() / 2]).is_err());
}
