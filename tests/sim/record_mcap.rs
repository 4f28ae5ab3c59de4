//! An episode of the simulated cell to MCAP and back: the file is read with
//! the `mcap` crate's reader, every channel and schema is checked against
//! what Foxglove expects, the images decode to the grabbed frames bit for
//! bit, and the transforms equal the testbed's poses.

use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::record::{self, RecordConfig, Recorder};
use eyeinhand::servo::{Cycle, LearnerEvent, Observer, Outcome, ServoReport, State};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{Cell, Scenario, Testbed, Truth, parts::catalogue};
use eyeinhand::vision::Mask;
use std::collections::{BTreeMap, HashMap};
use std::io::Cursor;

const CYCLES: usize = 6;

/// What the loop saw and where everything was, per cycle.
#[derive(Default)]
struct Seen {
    images: Vec<RgbImage>,
    masks: Vec<Mask>,
    /// World poses of every arm link, the tool, the hand camera and the
    /// parts, by frame name.
    poses: Vec<HashMap<String, Isometry3<f64>>>,
    last_tool: Option<Isometry3<f64>>,
}

fn cell() -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[6].clone(), catalogue()[0].clone()])
        .seed(3)
        .build()
        .unwrap();
    let mut cell = Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    let start = Isometry3::new(
        Vector3::new(0.003, -0.002, -0.05),
        Vector3::new(0.0, 0.0, 0.1),
    );
    Truth::place_tool(cell.testbed_mut(), &start).unwrap();
    cell
}

/// A short closed loop driven by hand: grab, silhouette, state, a bounded
/// proportional correction, move — recorded when `recorder` is given.
fn episode(recorder: Option<&mut Recorder<Cursor<Vec<u8>>>>) -> Seen {
    let mut cell = cell();
    let pre = Preprocessor::default();
    let mut seen = Seen::default();
    let mut recorder = recorder;
    if let Some(r) = recorder.as_deref_mut() {
        r.robot_description(cell.testbed()).unwrap();
    }
    let mut goal: Option<State> = None;
    for index in 0..CYCLES {
        let image = cell.grab().unwrap();
        let mask = pre.silhouette(&image).unwrap();
        let state = pre.features(&mask).map(|f| State {
            centroid: f.centroid,
            area: f.area,
            orientation: f.orientation.unwrap_or(0.0),
            touches_border: false,
        });
        let goal = *goal.get_or_insert(state.unwrap());
        let motion = (index + 1 < CYCLES).then(|| {
            let s = state.unwrap();
            let mut m = Dof::Tx.motion((s.centroid.y - goal.centroid.y) * -2e-5 + 5e-4);
            m.translation.y = (s.centroid.x - goal.centroid.x) * 2e-5 - 3e-4;
            m.rotation.z = 0.01;
            m
        });
        let t = cell.testbed();
        let mut poses = HashMap::new();
        let links = t.puma().link_poses(&t.joints(), 0.0);
        for (name, pose) in t.puma().link_names().iter().zip(&links) {
            if !name.starts_with("finger") && name != "hand_camera" {
                poses.insert(name.clone(), *pose);
            }
        }
        poses.insert("tool".into(), t.tool_pose());
        let flange = t.puma().flange_pose(&t.joints());
        poses.insert("hand_camera".into(), flange * t.scenario().camera_mount);
        for i in 0..t.scenario().parts.len() {
            poses.insert(
                record::truth_part_frame(t, i),
                Truth::part_pose(t, i).unwrap(),
            );
        }
        if let Some(r) = recorder.as_deref_mut() {
            r.cycle(&Cycle {
                index,
                image: &image,
                silhouette: &mask,
                state: state.as_ref(),
                motion: motion.as_ref(),
            });
            r.testbed(cell.testbed()).unwrap();
        }
        seen.images.push(image);
        seen.masks.push(mask);
        seen.poses.push(poses);
        if let Some(m) = motion {
            cell.move_tool(&m).unwrap();
        }
    }
    if let Some(r) = recorder {
        r.learner(&LearnerEvent {
            episode: 0,
            mode: 1,
            action: 3,
            step: 0.002,
            temperature: Some(0.5),
        });
        r.stage(
            "x/y",
            &ServoReport {
                outcome: Outcome::NotConverged,
                images: CYCLES,
                probe_images: 0,
                motions: CYCLES - 1,
                last_state: None,
                largest_translation: 1e-3,
                largest_rotation: 0.01,
                mount: None,
            },
        );
        let (testbed, mut renderer) = cell.into_parts();
        let overview = renderer.render(&testbed.overview_snapshot()).unwrap();
        r.overview(&testbed, &overview).unwrap();
        seen.last_tool = Some(testbed.tool_pose());
        return seen;
    }
    seen.last_tool = Some(cell.testbed().tool_pose());
    seen
}

fn recorded() -> (Seen, Vec<u8>) {
    let mut r = Recorder::new(Cursor::new(Vec::new()), RecordConfig::default()).unwrap();
    let seen = episode(Some(&mut r));
    let (summary, out) = r.finish_into().unwrap();
    assert_eq!(summary.cycles, CYCLES as u64);
    (seen, out.into_inner())
}

/// A protobuf field's value.
#[derive(Debug, Clone, Copy)]
enum Field<'a> {
    Varint(u64),
    Fixed64(u64),
    Fixed32(u32),
    Bytes(&'a [u8]),
}

/// The fields of one protobuf message, by number (a naive reader, written
/// apart from the recorder's encoder).
fn fields(mut b: &[u8]) -> Vec<(u64, Field<'_>)> {
    fn varint(b: &mut &[u8]) -> u64 {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = b[0];
            *b = &b[1..];
            v |= u64::from(byte & 0x7f) << shift;
            if byte < 0x80 {
                break;
            }
        }
        v
    }
    let mut out = Vec::new();
    while !b.is_empty() {
        let key = varint(&mut b);
        let value = match key & 7 {
            0 => Field::Varint(varint(&mut b)),
            1 => {
                let v = u64::from_le_bytes(b[..8].try_into().unwrap());
                b = &b[8..];
                Field::Fixed64(v)
            }
            2 => {
                let n = varint(&mut b) as usize;
                let v = &b[..n];
                b = &b[n..];
                Field::Bytes(v)
            }
            5 => {
                let v = u32::from_le_bytes(b[..4].try_into().unwrap());
                b = &b[4..];
                Field::Fixed32(v)
            }
            w => panic!("wire type {w}"),
        };
        out.push((key >> 3, value));
    }
    out
}

fn one<'a>(f: &[(u64, Field<'a>)], n: u64) -> Field<'a> {
    f.iter()
        .find(|(k, _)| *k == n)
        .map(|(_, v)| *v)
        .unwrap_or_else(|| panic!("field {n} missing"))
}

fn bytes<'a>(f: &[(u64, Field<'a>)], n: u64) -> &'a [u8] {
    match one(f, n) {
        Field::Bytes(b) => b,
        v => panic!("field {n} is {v:?}"),
    }
}

fn text<'a>(f: &[(u64, Field<'a>)], n: u64) -> &'a str {
    std::str::from_utf8(bytes(f, n)).unwrap()
}

fn fixed32(f: &[(u64, Field<'_>)], n: u64) -> u32 {
    match one(f, n) {
        Field::Fixed32(v) => v,
        v => panic!("field {n} is {v:?}"),
    }
}

fn double(f: &[(u64, Field<'_>)], n: u64) -> f64 {
    match f.iter().find(|(k, _)| *k == n) {
        Some((_, Field::Fixed64(v))) => f64::from_bits(*v),
        None => 0.0,
        Some((_, v)) => panic!("field {n} is {v:?}"),
    }
}

/// The timestamp of a message (field 1), nanoseconds.
fn stamp(f: &[(u64, Field<'_>)]) -> u64 {
    let t = fields(bytes(f, 1));
    let get = |n| match t.iter().find(|(k, _)| *k == n) {
        Some((_, Field::Varint(v))) => *v,
        _ => 0,
    };
    get(1) * 1_000_000_000 + get(2)
}

fn decode_transforms(data: &[u8]) -> Vec<(String, String, Isometry3<f64>, u64)> {
    fields(data)
        .into_iter()
        .map(|(n, v)| {
            assert_eq!(n, 1);
            let Field::Bytes(t) = v else { panic!() };
            let t = fields(t);
            let tr = fields(bytes(&t, 4));
            let ro = fields(bytes(&t, 5));
            let pose = Isometry3::from_parts(
                Translation3::new(double(&tr, 1), double(&tr, 2), double(&tr, 3)),
                UnitQuaternion::new_unchecked(Quaternion::new(
                    double(&ro, 4),
                    double(&ro, 1),
                    double(&ro, 2),
                    double(&ro, 3),
                )),
            );
            (text(&t, 2).into(), text(&t, 3).into(), pose, stamp(&t))
        })
        .collect()
}

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < 1e-12
        && a.rotation.angle_to(&b.rotation) < 1e-9
}

#[test]
fn an_episode_reads_back_as_foxglove_expects() {
    let (seen, bytes_a) = recorded();
    // For tests/fixtures/read_mcap.py (the Python reader).
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("record_mcap.mcap");
    std::fs::write(&path, &bytes_a).unwrap();
    println!("episode written to {}", path.display());
    let summary = mcap::Summary::read(&bytes_a).unwrap().unwrap();

    // Every channel, with the schema Foxglove expects.
    let expected = [
        (
            record::HAND_IMAGE,
            "foxglove.RawImage",
            "protobuf",
            "protobuf",
        ),
        (
            record::SILHOUETTE,
            "foxglove.RawImage",
            "protobuf",
            "protobuf",
        ),
        (
            record::TF,
            "foxglove.FrameTransforms",
            "protobuf",
            "protobuf",
        ),
        (
            record::TRUTH_PARTS,
            "foxglove.FrameTransforms",
            "protobuf",
            "protobuf",
        ),
        (
            record::OVERVIEW_IMAGE,
            "foxglove.CompressedImage",
            "protobuf",
            "protobuf",
        ),
        (record::STATE, "eyeinhand.State", "jsonschema", "json"),
        (record::MOTION, "eyeinhand.ToolMotion", "jsonschema", "json"),
        (
            record::LEARNER,
            "eyeinhand.LearnerEvent",
            "jsonschema",
            "json",
        ),
        (record::STAGE, "eyeinhand.StageReport", "jsonschema", "json"),
        (
            record::ROBOT_DESCRIPTION,
            "std_msgs/String",
            "jsonschema",
            "json",
        ),
    ];
    let mut ids = BTreeMap::new();
    for (topic, schema, schema_encoding, encoding) in expected {
        let ch = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap_or_else(|| panic!("no channel {topic}"));
        let s = ch.schema.as_ref().unwrap();
        assert_eq!(s.name, schema, "{topic}");
        assert_eq!(s.encoding, schema_encoding, "{topic}");
        assert_eq!(ch.message_encoding, encoding, "{topic}");
        ids.insert(ch.id, topic);
    }
    assert_eq!(summary.channels.len(), expected.len());

    // Chunked and compressed.
    assert!(!summary.chunk_indexes.is_empty());
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "lz4"));
    // The attachment: the URDF with the actual mount.
    assert!(
        summary
            .attachment_indexes
            .iter()
            .any(|a| a.name == "robot.urdf")
    );

    // Message counts: one per cycle on the per-cycle channels.
    let stats = summary.stats.as_ref().unwrap();
    let count = |topic: &str| {
        let id = ids.iter().find(|(_, t)| **t == topic).unwrap().0;
        stats.channel_message_counts.get(id).copied().unwrap_or(0)
    };
    for topic in [
        record::HAND_IMAGE,
        record::SILHOUETTE,
        record::STATE,
        record::TRUTH_PARTS,
    ] {
        assert_eq!(count(topic), CYCLES as u64, "{topic}");
    }
    assert_eq!(count(record::MOTION), CYCLES as u64 - 1);
    assert_eq!(
        count(record::TF),
        CYCLES as u64 + 1,
        "cycles + overview camera"
    );
    assert_eq!(count(record::LEARNER), 1);
    assert_eq!(count(record::STAGE), 1);

    // Content, message by message.
    let mut per_topic: BTreeMap<&str, usize> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes_a).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.as_str();
        let k = *per_topic.entry(ids[&m.channel.id]).or_default();
        *per_topic.get_mut(ids[&m.channel.id]).unwrap() += 1;
        let period = 100_000_000;
        match topic {
            record::HAND_IMAGE | record::SILHOUETTE => {
                let f = fields(&m.data);
                assert_eq!(m.log_time, k as u64 * period);
                assert_eq!(stamp(&f), m.log_time);
                assert_eq!(text(&f, 7), record::HAND_CAMERA_FRAME);
                let (w, h) = (fixed32(&f, 2), fixed32(&f, 3));
                if topic == record::HAND_IMAGE {
                    let img = &seen.images[k];
                    assert_eq!((w, h), img.dimensions());
                    assert_eq!(text(&f, 4), "rgb8");
                    assert_eq!(fixed32(&f, 5), 3 * w);
                    assert_eq!(
                        bytes(&f, 6),
                        img.as_raw().as_slice(),
                        "image {k} bit for bit"
                    );
                } else {
                    let mask = &seen.masks[k];
                    assert_eq!(text(&f, 4), "mono8");
                    assert_eq!(fixed32(&f, 5), w);
                    let want: Vec<u8> = mask
                        .as_slice()
                        .iter()
                        .map(|&v| 255 * (v != 0) as u8)
                        .collect();
                    assert_eq!(bytes(&f, 6), want.as_slice(), "mask {k}");
                }
            }
            record::TF | record::TRUTH_PARTS => {
                let tfs = decode_transforms(&m.data);
                if tfs.iter().any(|t| t.1 == eyeinhand::record::OVERVIEW_FRAME) {
                    continue;
                }
                let poses = &seen.poses[k];
                // Compose every frame from the world.
                let mut world: HashMap<String, Isometry3<f64>> = HashMap::new();
                world.insert("world".into(), Isometry3::identity());
                for (parent, child, pose, t) in &tfs {
                    assert_eq!(*t, m.log_time);
                    let p = *world
                        .get(parent)
                        .unwrap_or_else(|| panic!("{child}'s parent {parent} before it"));
                    world.insert(child.clone(), p * pose);
                }
                let mut checked = 0;
                for (name, want) in poses {
                    if let Some(got) = world.get(name) {
                        assert!(
                            close(got, want),
                            "{topic} {name} at cycle {k}: {got} vs {want}"
                        );
                        checked += 1;
                    }
                }
                if topic == record::TF {
                    assert!(world.contains_key("tool") && world.contains_key("hand_camera"));
                    assert!(checked >= 10, "{checked} frames checked");
                } else {
                    assert_eq!(checked, 2, "both parts' truth");
                    assert!(tfs.iter().all(|t| t.1.starts_with("truth/")));
                }
            }
            record::STATE => {
                let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                assert_eq!(v["cycle"], k as u64);
                assert_eq!(v["seen"], true);
            }
            record::MOTION | record::LEARNER | record::STAGE => {
                let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                assert!(v.is_object());
            }
            record::OVERVIEW_IMAGE => {
                let f = fields(&m.data);
                assert_eq!(text(&f, 3), "png");
                let img = eyeinhand::image::load_from_memory(bytes(&f, 2)).unwrap();
                assert_eq!((img.width(), img.height()), (640, 480));
            }
            record::ROBOT_DESCRIPTION => {
                let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                let urdf = v["data"].as_str().unwrap();
                assert!(urdf.contains("hand_camera_mount"));
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(per_topic[record::HAND_IMAGE], CYCLES);

    // Deterministic: the same episode gives the same bytes; and the
    // recorder changes nothing about the run.
    let (_, bytes_b) = recorded();
    assert!(bytes_a == bytes_b, "the same seed gives the same file");
    let plain = episode(None);
    assert_eq!(plain.images, seen.images);
    assert_eq!(plain.last_tool, seen.last_tool);
}

#[test]
fn the_exported_urdf_puts_the_camera_at_the_mount() {
    use eyeinhand::sim::puma::{DhTable, Puma};
    let scenario = Scenario::builder()
        .camera_mount(eyeinhand::sim::random_camera_mount(5, 0.01, 0.1))
        .build()
        .unwrap();
    let testbed = Testbed::new(scenario).unwrap();
    let urdf = testbed.urdf();
    let puma = Puma::from_urdf_str(&urdf, DhTable::PUMA260).unwrap();
    let q = testbed.joints();
    let cam = puma
        .link_names()
        .iter()
        .position(|n| n == "hand_camera")
        .unwrap();
    let got = puma.link_poses(&q, 0.0)[cam];
    let want = puma.flange_pose(&q) * testbed.scenario().camera_mount;
    assert!((got.translation.vector - want.translation.vector).norm() < 1e-12);
    assert!(got.rotation.angle_to(&want.rotation) < 1e-9);
}

/// A pick from a small seeded table, recorded through [`Recorded`] as the
/// pick example does, reads back with the whole transform tree at every
/// hand image: the arm's links, flange, tool, fingers and hand camera, and
/// the truth of every part on the table; the recording changes nothing
/// about the pick.
#[test]
fn a_recorded_pick_holds_the_arm_and_the_parts() {
    use crate::coarse_start::approach;
    use eyeinhand::pick::{CoarseMap, CoarseSample, Picker, Workcell, teach_at_goal};
    use eyeinhand::recognise::{Label, Recogniser, RecogniserConfig};
    use eyeinhand::record::Recorded;
    use eyeinhand::servo::SupervisedConfig;
    use eyeinhand::sim::DEFAULT_APPROACH;
    use eyeinhand::sim::parts::{PartColour, PartSpec};
    use std::collections::BTreeSet;

    let cube = PartSpec::cube(PartColour::Blue);
    let slat = PartSpec::slat(3, PartColour::Red);
    let surveyed = |parts: Vec<PartSpec>, seed: u64, renderer: Renderer| {
        let scenario = Scenario::builder().parts(parts).seed(seed).build().unwrap();
        let mut c = Cell::new(Testbed::new(scenario).unwrap(), renderer);
        c.survey().unwrap();
        let view = c.overview().unwrap();
        (c, view)
    };
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    // The cube alone at three seeded places: the recogniser's views, and
    // the operator's jogs from the survey pose as the coarse samples; the
    // skill taught at the first.
    let mut views = Vec::new();
    let mut jogs = Vec::new();
    let mut cells = Vec::new();
    for seed in [1, 2, 3] {
        let (c, view) = surveyed(vec![cube.clone()], seed, renderer);
        jogs.push(Truth::jog_to(c.testbed(), 0, &approach(0.0, 0.0, 0.0, 0.0)).unwrap());
        views.push(view);
        let testbed;
        (testbed, renderer) = c.into_parts();
        cells.push(testbed);
    }
    let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
    rec.teach(&cube.name, &views).unwrap();
    let entry = Label::Part(rec.find(&cube.name).unwrap());
    let pixels: Vec<_> = views
        .iter()
        .map(|v| {
            let found = rec.recognise(v).unwrap();
            found.iter().find(|d| d.label == entry).unwrap().centre
        })
        .collect();
    let mut first = Cell::new(cells.swap_remove(0), renderer);
    let (sample, skill) = teach_at_goal(
        &mut first,
        &cube.name,
        pixels[0],
        &jogs[0],
        &SupervisedConfig::default(),
        DEFAULT_APPROACH,
        cube.grasp_width + 0.01,
    )
    .unwrap();
    renderer = first.into_parts().1;
    let mut samples = vec![sample];
    for (pixel, jog) in pixels.iter().zip(&jogs).skip(1) {
        samples.push(CoarseSample {
            pixel: *pixel,
            motion: jog.translation.xy(),
        });
    }
    let picker = Picker {
        recogniser: rec,
        map: CoarseMap::fit(&samples).unwrap(),
        skills: vec![skill],
    };

    // The table: the cube and a slat; picked once recorded, once not.
    let table = vec![cube.clone(), slat];
    let mut r = Recorder::new(Cursor::new(Vec::new()), RecordConfig::default()).unwrap();
    let (mut c, _) = surveyed(table.clone(), 7, renderer);
    r.robot_description(c.testbed()).unwrap();
    r.testbed(c.testbed()).unwrap();
    let front_end = picker.skills[0].servo.encoder().front_end().clone();
    let mut seen = Recorded::new(&mut c, &mut r, front_end)
        .after_grab(|cell: &Cell, r| r.testbed(cell.testbed()));
    let report = picker.pick(&mut seen, &cube.name).unwrap();
    drop(seen);
    let frames: BTreeSet<String> = c.testbed().frames().into_iter().map(|f| f.child).collect();
    let truth: BTreeSet<String> = (0..table.len())
        .map(|i| record::truth_part_frame(c.testbed(), i))
        .collect();
    let (tool, held) = (c.testbed().tool_pose(), Truth::held(c.testbed()));
    let (mut plain, _) = surveyed(table, 7, c.into_parts().1);
    let unrecorded = picker.pick(&mut plain, &cube.name).unwrap();
    assert_eq!(unrecorded.outcome, report.outcome);
    assert_eq!(plain.testbed().tool_pose(), tool);
    assert_eq!(Truth::held(plain.testbed()), held);
    let servo = report.servo.as_ref().expect("the servo ran");
    eprintln!("{:?}: {} servo images", report.outcome, servo.images);

    let (summary, out) = r.finish_into().unwrap();
    let bytes = out.into_inner();
    // Per message on /tf and /truth/parts, the frames it holds.
    let (mut tf, mut parts) = (Vec::new(), Vec::new());
    let mut images = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let children = || -> BTreeSet<String> {
            decode_transforms(&m.data)
                .into_iter()
                .map(|t| t.1)
                .collect()
        };
        match m.channel.topic.as_str() {
            record::TF => tf.push(children()),
            record::TRUTH_PARTS => parts.push(children()),
            record::HAND_IMAGE => images += 1,
            _ => {}
        }
    }
    // The first image after the coarse motion, the servo's, the clearance
    // view: each with the arm's and the parts' frames, and the survey
    // pose's before them.
    assert_eq!(images as u64, summary.cycles);
    assert!(
        images > servo.images,
        "{images} images, {} servo",
        servo.images
    );
    assert_eq!(tf.len(), images + 1);
    assert_eq!(parts.len(), images + 1);
    for names in &tf {
        assert_eq!(names, &frames, "the arm's whole tree");
    }
    for arm in ["tool", "flange", "hand_camera"] {
        assert!(frames.contains(arm), "{arm} in {frames:?}");
    }
    assert!(frames.iter().filter(|f| f.starts_with("finger")).count() >= 2);
    for names in &parts {
        assert_eq!(names, &truth, "every part's truth");
    }
}
