//! Every saved model (the servos, the picker, its recogniser and coarse
//! map, and the building blocks with a save of their own: Q table,
//! learners, fuzzy controller, eigenspace, orientation coding) carries the envelope (format, kind, version); a file written before
//! the envelope (a committed fixture of each) still loads, saves again in the envelope and loads back equal; a version
//! newer than this crate reads and a file of another kind are refused,
//! typed.

use eyeinhand::eigen::{Eigenspace, OrientationCoding};
use eyeinhand::fuzzy::FuzzyController;
use eyeinhand::learn::{GraspLearnerCascade, MultiModeLearner, QTable};
use eyeinhand::persist::{Persist, PersistError};
use eyeinhand::pick::{CoarseMap, Picker};
use eyeinhand::recognise::Recogniser;
use eyeinhand::servo::{CascadeServo, ReinforceCascadeServo, ReinforceServo, SupervisedServo};
use std::fmt::Debug;

fn fixture(name: &str) -> Vec<u8> {
    let path = format!(
        "{}/tests/fixtures/legacy/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Loads the legacy fixture `name` as a `T`, then checks the envelope of
/// its new file and the refusals.
fn migrates<T: Persist + PartialEq + Debug>(name: &str) {
    let old = T::load(fixture(name).as_slice()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut file = Vec::new();
    old.save(&mut file).unwrap();
    let text = String::from_utf8(file).unwrap();
    let head = format!(
        r#"{{"format":"eyeinhand","kind":"{}","version":{},"model":"#,
        T::KIND,
        T::VERSION
    );
    assert!(text.starts_with(&head), "{name}: {}", &text[..80]);
    assert_eq!(T::load(text.as_bytes()).unwrap(), old, "{name}");

    let newer = text.replacen(
        &format!("\"version\":{}", T::VERSION),
        &format!("\"version\":{}", T::VERSION + 1),
        1,
    );
    assert!(
        matches!(T::load(newer.as_bytes()), Err(PersistError::FutureVersion { found, supported, .. })
            if found == u64::from(T::VERSION) + 1 && supported == T::VERSION),
        "{name}"
    );
    let other = text.replacen(T::KIND, "some-other-model", 1);
    assert!(
        matches!(
            T::load(other.as_bytes()),
            Err(PersistError::WrongKind { .. })
        ),
        "{name}"
    );
}

#[test]
fn every_servo_of_before_the_envelope_loads_and_saves_in_it() {
    migrates::<SupervisedServo>("supervised.json");
    migrates::<CascadeServo>("cascade.json");
    migrates::<ReinforceServo>("reinforce.json");
    migrates::<ReinforceCascadeServo>("reinforce_cascade.json");
}

#[test]
fn the_picker_and_its_parts_of_before_the_envelope_load_and_save_in_it() {
    migrates::<Picker>("picker.json");
    migrates::<Recogniser>("recogniser.json");
    migrates::<CoarseMap>("coarse_map.json");
    // The picker's parts are the ones saved alone beside it.
    let picker = Picker::load(fixture("picker.json").as_slice()).unwrap();
    assert_eq!(
        picker.recogniser,
        Recogniser::load(fixture("recogniser.json").as_slice()).unwrap()
    );
    assert_eq!(
        picker.map,
        CoarseMap::load(fixture("coarse_map.json").as_slice()).unwrap()
    );
    assert_eq!(picker.skills.len(), 1);
    // A bare recogniser is not a picker.
    assert!(matches!(
        Picker::load(fixture("recogniser.json").as_slice()),
        Err(PersistError::Invalid { .. })
    ));
}

#[test]
fn a_legacy_file_of_one_servo_is_not_read_as_another() {
    // The tagged formats name their kind: a reinforce file is foreign to
    // the cascade, and an untagged supervised file fails the RL servo.
    assert!(matches!(
        ReinforceCascadeServo::load(fixture("reinforce.json").as_slice()),
        Err(PersistError::Foreign { found: Some(f) }) if f == "eyeinhand.reinforce.v1"
    ));
    assert!(matches!(
        ReinforceServo::load(fixture("supervised.json").as_slice()),
        Err(PersistError::Foreign { found: None })
    ));
    assert!(matches!(
        SupervisedServo::load(fixture("cascade.json").as_slice()),
        Err(PersistError::Invalid { .. })
    ));
}

#[test]
fn the_building_blocks_of_before_the_envelope_load_and_save_in_it() {
    migrates::<QTable>("q_table.json");
    migrates::<MultiModeLearner>("multi_mode_learner.json");
    migrates::<GraspLearnerCascade>("grasp_learner_cascade.json");
    migrates::<FuzzyController>("fuzzy_controller.json");
    migrates::<Eigenspace>("eigenspace.json");
    migrates::<OrientationCoding>("orientation_coding.json");
    // The cascade's one stage is the learner saved alone, whose modes hold
    // the table saved alone.
    let cascade = GraspLearnerCascade::load(fixture("grasp_learner_cascade.json").as_slice());
    let learner = MultiModeLearner::load(fixture("multi_mode_learner.json").as_slice()).unwrap();
    assert_eq!(cascade.unwrap().stages()[0].learner(), &learner);
    let table = QTable::load(fixture("q_table.json").as_slice()).unwrap();
    assert!(learner.modes().iter().all(|m| m.table() == &table));
    // A bare table is not a learner, nor a controller an eigenspace.
    assert!(matches!(
        MultiModeLearner::load(fixture("q_table.json").as_slice()),
        Err(PersistError::Invalid { .. })
    ));
    assert!(matches!(
        Eigenspace::load(fixture("fuzzy_controller.json").as_slice()),
        Err(PersistError::Invalid { .. })
    ));
}
