//! The fuzz harness of the saved models and entry points of `servo`,
//! `recognise`, `pick` and `record` (the sibling of `fuzz_public_api.rs`,
//! which covers vision, eigen, fuzzy and learn): truncated, random and
//! edited JSON of every saved model, and direct calls with extreme values,
//! on the toy cell of `tests/common/toy_cell.rs`.
//!
//! A file that loads must work: its entry points (a servo's run, a
//! recogniser's recognise, a pick, a recording) give typed errors or
//! finite results, and it saves and loads back as itself. A case fails on
//! a panic, a non-finite output, an accepted model whose save does not
//! load back, more than [`ALLOCATION_LIMIT`] bytes held at once, more than
//! [`CASE_LIMIT`] of wall-clock time, or a crash.
//!
//! Each family of cases runs in a child process — this test binary again,
//! with the filter of [`fuzz_child`] and `EYEINHAND_FUZZ_CHILD` naming the
//! family, its first case, the case count and the seed — under an
//! address-space limit of [`MEMORY_LIMIT`] and a processor-time limit of
//! [`CPU_LIMIT`] (`prlimit`, else `ulimit`), while the parent watches the time each case takes and
//! kills a child whose case runs past the limit. A hang or an allocation
//! that the limit refuses fails the test and names its case (the child
//! goes on from the next one); `EYEINHAND_FUZZ_CASE=<family>:<case>` runs
//! that case alone. Case counts scale with `EYEINHAND_FUZZ_SCALE` and are
//! drawn from `EYEINHAND_FUZZ_SEED` (default 0), as in the other harnesses.

use std::io::{BufRead, BufReader};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::fuzz_cases::cases;
use crate::regression_bad_input::peak_bytes;
use crate::toy_cell::{RED, Toy, coarse_map, view};
use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::{Isometry3, Point2, Translation3, UnitQuaternion, Vector2, Vector3};
use eyeinhand::persist::Persist;
use eyeinhand::pick::{Clearance, CoarseMap, CoarseSample, PartSkill, PickReport, Picker};
use eyeinhand::recognise::{Detection, Recogniser, RecogniserConfig};
use eyeinhand::servo::{
    Calibration, CameraIntrinsics, EncoderConfig, HandCamera, IbvsConfig, IbvsServo,
    ReinforceConfig, ReinforceServo, ServoReport, State, StateEncoder, SupervisedConfig,
    SupervisedServo, WarmStartConfig,
};
use eyeinhand::vision::{MAX_MEAN_RADIUS, Mask, Preprocessor, subpixel_area};
use proptest::test_runner::RngSeed;
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// Wall-clock time one case may take: 10 s.
const CASE_LIMIT: Duration = Duration::from_secs(10);

/// Bytes one case may hold at once: 1 GiB.
const ALLOCATION_LIMIT: usize = 1 << 30;

/// Address space of a child process: 4 GiB, so that an allocation far
/// beyond [`ALLOCATION_LIMIT`] fails in the child instead of taking the
/// machine's memory.
const MEMORY_LIMIT: u64 = 4 << 30;

/// Processor time of a child process, seconds: 900, so that a child whose
/// parent is gone does not spin on a hung case for ever.
const CPU_LIMIT: u64 = 900;

const CHILD_VAR: &str = "EYEINHAND_FUZZ_CHILD";
const CASE_VAR: &str = "EYEINHAND_FUZZ_CASE";
const CHILD_TEST: &str = "fuzz_saved_models::fuzz_child";
/// What starts each line of the child's reports.
const MARK: &str = "@fuzz ";

// ---------------------------------------------------------------------------
// The parent: one test per family, each watching its child.

/// What the cases of one family did.
#[derive(Debug, Default)]
struct Tally {
    refused: usize,
    accepted: usize,
    failures: Vec<String>,
}

/// Runs `count` cases of `family` (times the scale) in child processes
/// and fails on any failed case.
fn family(family: &str, count: u32) {
    let config = cases(count);
    let seed = match config.rng_seed {
        RngSeed::Fixed(s) => s,
        RngSeed::Random => 0,
    };
    let (first, total) = match std::env::var(CASE_VAR) {
        Ok(spec) => match spec.split_once(':') {
            Some((f, case)) if f == family => (case.parse().expect("a case number"), 1),
            _ => return,
        },
        Err(_) => (0, config.cases as usize),
    };
    let started = Instant::now();
    let mut tally = Tally::default();
    let mut next = first;
    while next < first + total {
        next = run_child(family, next, first + total - next, seed, &mut tally);
    }
    eprintln!(
        "{family}: {total} cases ({} accepted, {} refused) in {:.1} s, {} failed",
        tally.accepted,
        tally.refused,
        started.elapsed().as_secs_f64(),
        tally.failures.len()
    );
    assert!(
        tally.failures.is_empty(),
        "{family}: {} failed cases (rerun one with {CASE_VAR}={family}:<case>):\n{}",
        tally.failures.len(),
        tally.failures.join("\n")
    );
}

/// The child command: this binary, under the memory limit.
fn child_command() -> Command {
    let exe = std::env::current_exe().expect("the test binary");
    let args = [
        CHILD_TEST,
        "--exact",
        "--ignored",
        "--nocapture",
        "--test-threads=1",
    ];
    let prlimit = Command::new("prlimit")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if prlimit {
        let mut c = Command::new("prlimit");
        c.arg(format!("--as={MEMORY_LIMIT}"))
            .arg(format!("--cpu={CPU_LIMIT}"))
            .arg(exe)
            .args(args);
        c
    } else {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(format!(
                "ulimit -v {}; ulimit -t {CPU_LIMIT}; exec \"$0\" \"$@\"",
                MEMORY_LIMIT >> 10
            ))
            .arg(exe)
            .args(args);
        c
    }
}

/// Runs cases `first..first + count` of `family` in one child until they
/// are done or one fails by time or crash; the next case to run.
fn run_child(family: &str, first: usize, count: usize, seed: u64, tally: &mut Tally) -> usize {
    let mut child = child_command()
        .env(CHILD_VAR, format!("{family}:{first}:{count}:{seed}"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("the child process starts");
    let stdout = child.stdout.take().expect("piped");
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut running: Option<usize> = None;
    let mut next = first + count;
    // Teaching the base models comes before the first case.
    let mut limit = CASE_LIMIT * 6;
    loop {
        match rx.recv_timeout(limit) {
            Ok(line) => {
                // libtest's own output may share the line.
                let Some(at) = line.find(MARK) else { continue };
                let mut words = line[at + MARK.len()..].splitn(3, ' ');
                let (what, case) = (words.next(), words.next().and_then(|c| c.parse().ok()));
                let rest = words.next().unwrap_or("");
                match (what, case) {
                    (Some("start"), Some(i)) => {
                        running = Some(i);
                        limit = CASE_LIMIT;
                    }
                    (Some("refused"), Some(_)) => {
                        tally.refused += 1;
                        running = None;
                    }
                    (Some("accepted"), Some(_)) => {
                        tally.accepted += 1;
                        running = None;
                    }
                    (Some("fail"), Some(i)) => {
                        tally.failures.push(format!("{family}:{i}: {rest}"));
                        running = None;
                    }
                    _ => {}
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let _ = child.kill();
                let _ = child.wait();
                let at = running.map_or("teaching".to_owned(), |i| i.to_string());
                tally
                    .failures
                    .push(format!("{family}:{at}: no result within {limit:?}"));
                next = running.map_or(first + count, |i| i + 1);
                break;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let status = child.wait().expect("the child ends");
                if let Some(i) = running {
                    tally.failures.push(format!(
                        "{family}:{i}: the child died ({status}): an allocation beyond the \
                         limit, an abort or a stack overflow"
                    ));
                    next = i + 1;
                } else if !status.success() {
                    tally
                        .failures
                        .push(format!("{family}: the child failed ({status})"));
                }
                break;
            }
        }
    }
    let _ = reader.join();
    next
}

/// The child's entry point: runs the cases `EYEINHAND_FUZZ_CHILD` names,
/// one line of outcome each on stdout.
#[test]
#[ignore = "the fuzz harness's child process, run by the family tests"]
fn fuzz_child() {
    let Ok(spec) = std::env::var(CHILD_VAR) else {
        return;
    };
    let parts: Vec<&str> = spec.split(':').collect();
    let [family, first, count, seed] = parts[..] else {
        panic!("{CHILD_VAR}={spec}: expected family:first:count:seed");
    };
    let (first, count, seed): (usize, usize, u64) = (
        first.parse().unwrap(),
        count.parse().unwrap(),
        seed.parse().unwrap(),
    );
    std::panic::set_hook(Box::new(|_| {}));
    let base = Base::teach();
    let salt = family.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    for case in first..first + count {
        println!("{MARK}start {case}");
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ salt ^ ((case as u64) << 24));
        let (result, peak) =
            peak_bytes(|| catch_unwind(AssertUnwindSafe(|| run_case(family, &base, &mut rng))));
        let line = match result {
            Ok(_) if peak > ALLOCATION_LIMIT => format!("fail {case} held {peak} bytes at once"),
            Ok(Ok(Verdict::Refused)) => format!("refused {case}"),
            Ok(Ok(Verdict::Accepted)) => format!("accepted {case}"),
            Ok(Err(why)) => format!("fail {case} {why}"),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| panic.downcast_ref::<&str>().copied())
                    .unwrap_or("?");
                format!("fail {case} panicked: {msg}")
            }
        };
        println!("{MARK}{}", line.replace('\n', " "));
    }
}

// ---------------------------------------------------------------------------
// The cases.

/// A case's input was refused with a typed error, or accepted and worked.
enum Verdict {
    Refused,
    Accepted,
}

type Outcome = Result<Verdict, String>;

/// The models the cases start from, taught once per child on the toy cell.
struct Base {
    supervised: SupervisedServo,
    supervised_json: Value,
    reinforce_json: Value,
    encoder_json: Value,
    recogniser_json: Value,
    coarse_json: Value,
    skill_json: Value,
    picker_json: Value,
    reinforce: ReinforceServo,
}

impl Base {
    fn teach() -> Self {
        let mut toy = Toy::new();
        let config = SupervisedConfig::default();
        let supervised = SupervisedServo::teach(&mut toy, Preprocessor::default(), &config)
            .expect("the toy servo");
        let reinforce = ReinforceServo::teach(
            &mut toy,
            Preprocessor::default(),
            &EncoderConfig::default(),
            ReinforceConfig::default(),
        )
        .expect("the toy Q-learning servo");
        let eigen = EncoderConfig {
            axis_anisotropy: 1.0,
            ..EncoderConfig::default()
        };
        let encoder = StateEncoder::teach(&mut toy, Preprocessor::default(), &eigen)
            .expect("the eigen-coded encoder");
        let mut recogniser = Recogniser::new(RecogniserConfig::default()).expect("defaults");
        recogniser
            .teach(
                "bar",
                &[
                    view(&[(RED, 20, 20, 40, 10)]),
                    view(&[(RED, 60, 70, 40, 10)]),
                ],
            )
            .expect("the bar");
        recogniser
            .teach("short", &[view(&[(RED, 20, 20, 20, 10)])])
            .expect("the short bar");
        let skill = PartSkill::teach(&mut toy, "bar", &config, 0.05, 0.02, 0.03)
            .and_then(|s| {
                s.with_clearance(Clearance {
                    finger: [0.004, 0.002],
                    slide: 0.004,
                    symmetry: 2,
                })
            })
            .expect("the skill");
        let picker = Picker {
            recogniser: recogniser.clone(),
            map: coarse_map(),
            skills: vec![skill.clone()],
        };
        let json = |v: &dyn erased::Save| v.json();
        Self {
            supervised_json: json(&supervised),
            reinforce_json: json(&reinforce),
            encoder_json: serde_json::to_value(&encoder).unwrap(),
            recogniser_json: json(&recogniser),
            coarse_json: json(&picker.map),
            skill_json: serde_json::to_value(&skill).unwrap(),
            picker_json: json(&picker),
            supervised,
            reinforce,
        }
    }
}

/// The saved JSON of each model through its own `save`.
mod erased {
    use super::*;

    pub trait Save {
        fn bytes(&self) -> Vec<u8>;
        fn json(&self) -> Value {
            serde_json::from_slice(&self.bytes()).expect("a save is JSON")
        }
    }

    macro_rules! save {
        ($($t:ty),*) => {$(
            impl Save for $t {
                fn bytes(&self) -> Vec<u8> {
                    let mut out = Vec::new();
                    self.save(&mut out).expect("saves");
                    out
                }
            }
        )*};
    }

    save!(
        SupervisedServo,
        ReinforceServo,
        Recogniser,
        CoarseMap,
        Picker
    );
}

fn run_case(family: &str, base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    match family {
        "supervised" => supervised_case(base, rng),
        "reinforce" => reinforce_case(base, rng),
        "encoder" => encoder_case(base, rng),
        "recogniser" => recogniser_case(base, rng),
        "coarse" => coarse_case(base, rng),
        "skill" => skill_case(base, rng),
        "picker" => picker_case(base, rng),
        "direct" => direct_case(base, rng),
        #[cfg(feature = "record")]
        "record" => record_case(base, rng),
        other => Err(format!("no family {other:?}")),
    }
}

/// A start near the goal, a few millimetres and degrees off.
fn start(rng: &mut ChaCha8Rng) -> Toy {
    let mut toy = Toy::new();
    toy.pose = [
        rng.random_range(-3e-3..3e-3),
        rng.random_range(-3e-3..3e-3),
        rng.random_range(-5e-3..5e-3),
        rng.random_range(-0.15..0.15),
    ];
    toy
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn check_state(s: &State) -> Result<(), String> {
    if finite(&[s.centroid.x, s.centroid.y, s.area, s.orientation]) {
        Ok(())
    } else {
        Err(format!("non-finite state {s:?}"))
    }
}

fn check_report(r: &ServoReport) -> Result<(), String> {
    if let Some(s) = &r.last_state {
        check_state(s)?;
    }
    if finite(&[r.largest_translation, r.largest_rotation]) && r.motions <= r.images {
        Ok(())
    } else {
        Err(format!("report {r:?}"))
    }
}

fn same<T: PartialEq + std::fmt::Debug>(
    loaded: &T,
    back: Result<T, impl std::fmt::Debug>,
) -> Result<(), String> {
    match back {
        Ok(b) if &b == loaded => Ok(()),
        Ok(_) => Err("its save loads as another model".into()),
        Err(e) => Err(format!("its save does not load: {e:?}")),
    }
}

fn supervised_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let bytes = mutate(&base.supervised_json, rng);
    let Ok(servo) = SupervisedServo::load(bytes.as_slice()) else {
        return Ok(Verdict::Refused);
    };
    use erased::Save;
    same(&servo, SupervisedServo::load(servo.bytes().as_slice()))?;
    let mut toy = start(rng);
    if let Ok(report) = servo.run(&mut toy) {
        check_report(&report)?;
        if let Some(s) = report.last_state
            && let Ok(r) = servo.remaining(&s)
            && !finite(&r)
        {
            return Err(format!("remaining {r:?}"));
        }
    }
    Ok(Verdict::Accepted)
}

fn reinforce_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let bytes = mutate(&base.reinforce_json, rng);
    let Ok(mut servo) = ReinforceServo::load(bytes.as_slice()) else {
        return Ok(Verdict::Refused);
    };
    use erased::Save;
    same(&servo, ReinforceServo::load(servo.bytes().as_slice()))?;
    let mut toy = start(rng);
    if let Ok(report) = servo.run(&mut toy) {
        check_report(&report)?;
    }
    // What it learned saves and loads back too.
    same(&servo, ReinforceServo::load(servo.bytes().as_slice()))?;
    Ok(Verdict::Accepted)
}

fn encoder_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let bytes = mutate(&base.encoder_json, rng);
    let Ok(encoder) = serde_json::from_slice::<StateEncoder>(&bytes) else {
        return Ok(Verdict::Refused);
    };
    same(
        &encoder,
        serde_json::from_value::<StateEncoder>(serde_json::to_value(&encoder).unwrap()),
    )?;
    let image = start(rng).grab().unwrap();
    if let Ok(state) = encoder.encode(&image) {
        check_state(&state)?;
    }
    Ok(Verdict::Accepted)
}

fn check_detection(d: &Detection) -> Result<(), String> {
    let s = &d.shape;
    let ok = finite(&[d.centre.x, d.centre.y, s.length, s.width, s.fill, s.holes])
        && (0.0..=1.0).contains(&d.confidence)
        && d.orientation.is_none_or(f64::is_finite);
    if ok {
        Ok(())
    } else {
        Err(format!("detection {d:?}"))
    }
}

/// A busy table: parts of the taught colour touching, apart and cut.
fn table() -> RgbImage {
    view(&[
        (RED, 10, 10, 40, 10),
        (RED, 50, 10, 20, 10),
        (RED, 90, 40, 40, 10),
        (RED, 100, 50, 10, 30),
        ([25, 40, 180], 30, 70, 30, 30),
    ])
}

fn recogniser_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let bytes = mutate(&base.recogniser_json, rng);
    let Ok(rec) = Recogniser::load(bytes.as_slice()) else {
        return Ok(Verdict::Refused);
    };
    use erased::Save;
    same(&rec, Recogniser::load(rec.bytes().as_slice()))?;
    for image in [table(), view(&[(RED, 20, 20, 40, 10)])] {
        if let Ok(found) = rec.recognise(&image) {
            found.iter().try_for_each(check_detection)?;
        }
    }
    Ok(Verdict::Accepted)
}

fn coarse_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let bytes = mutate(&base.coarse_json, rng);
    let Ok(map) = CoarseMap::load(bytes.as_slice()) else {
        return Ok(Verdict::Refused);
    };
    use erased::Save;
    same(&map, CoarseMap::load(map.bytes().as_slice()))?;
    for _ in 0..8 {
        let p = Point2::new(float(rng), float(rng));
        if let Some(m) = map.motion(p)
            && !finite(m.as_slice())
        {
            return Err(format!("motion {m:?} at {p:?}"));
        }
    }
    let sample = CoarseSample {
        pixel: Point2::new(float(rng), float(rng)),
        motion: Vector2::new(float(rng), float(rng)),
    };
    if let Ok(more) = map.with_sample(sample)
        && !finite(&[more.residual()])
    {
        return Err(format!("residual {}", more.residual()));
    }
    if !map.residual().is_finite() {
        return Err(format!("residual {}", map.residual()));
    }
    Ok(Verdict::Accepted)
}

fn skill_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let bytes = mutate(&base.skill_json, rng);
    let Ok(skill) = serde_json::from_slice::<PartSkill>(&bytes) else {
        return Ok(Verdict::Refused);
    };
    same(
        &skill,
        serde_json::from_value::<PartSkill>(serde_json::to_value(&skill).unwrap()),
    )?;
    if let Some(c) = &skill.clearance {
        let image = Toy::new().grab().unwrap();
        if let Ok(Some(g)) = c.free_grasp(&skill.servo, &image, skill.open_width)
            && !finite(&[g.turn, g.slide])
        {
            return Err(format!("grasp {g:?}"));
        }
    }
    Ok(Verdict::Accepted)
}

fn check_pick(r: &PickReport) -> Result<(), String> {
    r.detections.iter().try_for_each(check_detection)?;
    if let Some(s) = &r.servo {
        check_report(s)?;
    }
    let grasp = r.grasp.map_or([0.0; 2], |g| [g.turn, g.slide]);
    let ok = r.coarse.is_finite() && r.turn.is_finite() && finite(&grasp);
    if ok {
        Ok(())
    } else {
        Err(format!("pick report {r:?}"))
    }
}

fn picker_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let bytes = mutate(&base.picker_json, rng);
    let Ok(picker) = Picker::load(bytes.as_slice()) else {
        return Ok(Verdict::Refused);
    };
    use erased::Save;
    same(&picker, Picker::load(picker.bytes().as_slice()))?;
    let mut names = vec!["bar".to_owned(), "short".to_owned()];
    names.extend(picker.skills.iter().map(|s| s.name.clone()));
    for name in names.iter().take(3) {
        let mut toy = Toy::new();
        if let Ok(report) = picker.pick(&mut toy, name) {
            check_pick(&report)?;
        }
    }
    Ok(Verdict::Accepted)
}

/// Direct calls with extreme values: clearances, warm starts, the
/// sub-pixel area and the IBVS baseline.
fn direct_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    let image = Toy::new().grab().unwrap();
    // The gripper's fingers and a slat's slide, and now and then (by the
    // excursions of `size` and `count`) beyond the limits.
    let clearance = Clearance {
        finger: [size(rng, 0.004), size(rng, 0.002)],
        slide: size(rng, 0.01),
        symmetry: count(rng, 6),
    };
    let mut accepted = false;
    if let Ok(g) = clearance.free_grasp(&base.supervised, &image, size(rng, 0.2)) {
        accepted = true;
        if let Some(g) = g
            && !finite(&[g.turn, g.slide])
        {
            return Err(format!("grasp {g:?}"));
        }
    }
    let mask = Preprocessor::default().silhouette(&image).unwrap();
    if let Ok(area) = subpixel_area(&image, &mask, count(rng, MAX_MEAN_RADIUS)) {
        accepted = true;
        if !area.is_finite() {
            return Err(format!("sub-pixel area {area}"));
        }
    }
    let offsets = |rng: &mut ChaCha8Rng, unit: f64| -> Vec<f64> {
        let n = rng.random_range(0..4usize);
        let mut v: Vec<f64> = (1..=n).map(|i| unit * i as f64 * size(rng, 2.0)).collect();
        if rng.random_bool(0.1) {
            v = (1..=200).map(|i| unit * f64::from(i)).collect();
        }
        v
    };
    let design = WarmStartConfig {
        translations: offsets(rng, 1e-3),
        rotations: offsets(rng, 0.02),
        sweeps: count(rng, 40) as usize,
    };
    let mut servo = base.reinforce.clone();
    if let Ok(report) = servo.warm_start(&mut Toy::new(), &design) {
        accepted = true;
        if report.images > 33 * 33 + 33 {
            return Err(format!("warm start of {} images", report.images));
        }
        let mut toy = start(rng);
        if let Ok(r) = servo.run(&mut toy) {
            check_report(&r)?;
        }
    }
    let calibration = Calibration {
        intrinsics: CameraIntrinsics {
            fx: size(rng, 400.0),
            fy: size(rng, 400.0),
            cx: size(rng, 160.0),
            cy: size(rng, 120.0),
        },
        hand_eye: Isometry3::from_parts(
            Translation3::new(size(rng, 0.01), size(rng, 0.01), 0.0),
            UnitQuaternion::from_scaled_axis(Vector3::new(size(rng, 0.1), 0.0, 0.0)),
        ),
        goal_depth: size(rng, 0.07),
    };
    let config = IbvsConfig {
        gain: size(rng, 0.8),
        max_images: count(rng, 20) as usize,
        position_tolerance: size(rng, 5e-5),
        ..IbvsConfig::default()
    };
    if let Ok(ibvs) = IbvsServo::from_goal_mask(Preprocessor::default(), calibration, config, &mask)
    {
        accepted = true;
        let mut toy = start(rng);
        if let Ok(r) = ibvs.run(&mut toy) {
            check_report(&r)?;
        }
        let probe = Mask::from_fn(320, 240, |x, y| (x + y) % 7 < 3 && x > 100 && x < 140).unwrap();
        if let Ok(Some(m)) = ibvs.correction(&probe)
            && !m.is_finite()
        {
            return Err(format!("IBVS correction {m:?}"));
        }
    }
    Ok(if accepted {
        Verdict::Accepted
    } else {
        Verdict::Refused
    })
}

/// A recording of a fuzzed configuration: the toy servo's run through
/// [`Recorded`](eyeinhand::record::Recorded), text and attachments.
#[cfg(feature = "record")]
fn record_case(base: &Base, rng: &mut ChaCha8Rng) -> Outcome {
    use eyeinhand::record::{RecordConfig, Recorded, Recorder};
    use std::io::Cursor;
    let config = RecordConfig {
        cycle_period: size(rng, 0.1),
        compress: rng.random_bool(0.5),
        chunk_size: match rng.random_range(0..6) {
            0 => 0,
            1 => 1023,
            2 => u64::MAX,
            3 => 1 << 40,
            _ => rng.random_range(1024..1 << 22),
        },
        images: rng.random_bool(0.7),
        silhouettes: rng.random_bool(0.7),
    };
    let Ok(mut recorder) = Recorder::new(Cursor::new(Vec::new()), config) else {
        return Ok(Verdict::Refused);
    };
    let mut toy = start(rng);
    {
        let mut recorded = Recorded::new(&mut toy, &mut recorder, Preprocessor::default());
        if let Ok(r) = base.supervised.run(&mut recorded) {
            check_report(&r)?;
        }
    }
    let topic: String = (0..rng.random_range(0..40))
        .map(|_| char::from_u32(rng.random_range(0..0x3000)).unwrap_or('?'))
        .collect();
    let _ = recorder.text(&topic, &topic);
    let mut data = vec![0u8; rng.random_range(0..4096)];
    rng.fill_bytes(&mut data);
    let _ = recorder.attach(&topic, &topic, &data);
    match recorder.finish_into() {
        Ok((summary, out)) if summary.messages > 0 && out.get_ref().is_empty() => {
            Err(format!("{summary:?} but nothing written"))
        }
        _ => Ok(Verdict::Accepted),
    }
}

// ---------------------------------------------------------------------------
// Inputs.

/// A size around `nominal`: mostly near it, else zero, negative, tiny,
/// huge or not finite.
fn size(rng: &mut ChaCha8Rng, nominal: f64) -> f64 {
    match rng.random_range(0..12) {
        0..=5 => nominal * rng.random_range(0.5..1.5),
        6 => nominal * rng.random_range(1.5..50.0),
        7 => [0.0, -0.0, -nominal, 5e-324, 1e-300][rng.random_range(0..5)],
        8 => [1e300, 1e308, f64::MAX, 9.2e18][rng.random_range(0..4)],
        9 => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.random_range(0..3)],
        10 => f64::from_bits(rng.next_u64()),
        _ => nominal * 1e3,
    }
}

/// A count around `nominal`: mostly up to it, else 0, just past it or huge.
fn count(rng: &mut ChaCha8Rng, nominal: u32) -> u32 {
    match rng.random_range(0..8) {
        0..=4 => rng.random_range(1..=nominal.max(1)),
        5 => 0,
        6 => nominal + 1,
        _ => [u32::MAX, 1 << 20, 1 << 31][rng.random_range(0..3)],
    }
}

/// A coordinate: ordinary mostly, else extreme.
fn float(rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..4) {
        0 | 1 => rng.random_range(-500.0..500.0),
        _ => size(rng, 100.0),
    }
}

/// A replacement for a leaf of a saved model.
fn extreme(rng: &mut ChaCha8Rng, old: &Value) -> Value {
    if let Some(x) = old.as_f64()
        && rng.random_bool(0.4)
    {
        // A nudge: plausible values pass the checks and reach the use.
        let factor = [-1.0, 0.0, 0.5, 2.0, 10.0, 1e3, 1e-3, 1e6][rng.random_range(0..8)];
        let v = x * factor + if rng.random_bool(0.3) { 1.0 } else { 0.0 };
        if old.is_u64() && v >= 0.0 && v.fract() == 0.0 && v < 1.8e19 {
            return json!(v as u64);
        }
        return json!(v);
    }
    let choices = [
        json!(0),
        json!(-0.0),
        json!(1),
        json!(-1),
        json!(2),
        json!(0.5),
        json!(1e-300),
        json!(5e-324),
        json!(1e300),
        json!(-1e300),
        json!(1e308),
        json!(-1e308),
        json!(9.2e18),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(1u64 << 32),
        json!((1u64 << 53) + 1),
        json!(255),
        json!(65536),
        json!(1_000_000),
        Value::Null,
        json!(true),
        json!(""),
        json!("x"),
        json!([]),
        json!({}),
    ];
    choices[rng.random_range(0..choices.len())].clone()
}

/// Every JSON pointer into `v`.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        _ => {}
    }
}

/// One fuzzed file from a model's saved JSON: truncated, bytes
/// overwritten, replaced by random JSON, or (mostly) edited in one to
/// three places (a leaf replaced or nudged, a key removed, an array
/// emptied or repeated up to a thousand times).
fn mutate(doc: &Value, rng: &mut ChaCha8Rng) -> Vec<u8> {
    let text = doc.to_string().into_bytes();
    match rng.random_range(0..10) {
        0 => text[..rng.random_range(0..text.len())].to_vec(),
        1 => {
            let mut t = text;
            for _ in 0..rng.random_range(1..8) {
                let i = rng.random_range(0..t.len());
                t[i] = rng.random();
            }
            t
        }
        2 => random_json(rng, 3).to_string().into_bytes(),
        _ => {
            let mut doc = doc.clone();
            for _ in 0..rng.random_range(1..=3) {
                let mut all = Vec::new();
                pointers(&doc, String::new(), &mut all);
                if all.is_empty() {
                    break;
                }
                let p = all[rng.random_range(0..all.len())].clone();
                let (parent, key) = p.rsplit_once('/').expect("a pointer has a slash");
                match rng.random_range(0..8) {
                    0 => {
                        if let Some(Value::Object(m)) = doc.pointer_mut(parent) {
                            m.remove(&key.replace("~1", "/").replace("~0", "~"));
                        }
                    }
                    1 => {
                        if let Some(Value::Array(a)) = doc.pointer_mut(&p) {
                            let times = [0, 2, 10, 1000][rng.random_range(0..4)];
                            let one = a.clone();
                            *a = (0..times).flat_map(|_| one.iter().cloned()).collect();
                        }
                    }
                    _ => {
                        if let Some(v) = doc.pointer_mut(&p) {
                            *v = extreme(rng, v);
                        }
                    }
                }
            }
            doc.to_string().into_bytes()
        }
    }
}

fn random_json(rng: &mut ChaCha8Rng, depth: u32) -> Value {
    match rng.random_range(0..if depth == 0 { 4 } else { 6 }) {
        0 => Value::Null,
        1 => json!(rng.random_bool(0.5)),
        2 => extreme(rng, &Value::Null),
        3 => json!(["a", "b"][rng.random_range(0..2)]),
        4 => Value::Array(
            (0..rng.random_range(0..4))
                .map(|_| random_json(rng, depth - 1))
                .collect(),
        ),
        _ => Value::Object(
            (0..rng.random_range(0..4))
                .map(|i| (format!("k{i}"), random_json(rng, depth - 1)))
                .collect(),
        ),
    }
}

// ---------------------------------------------------------------------------
// The families: case counts for a CI run of a couple of minutes.

#[test]
fn fuzzed_supervised_servo_files_are_refused_or_work() {
    family("supervised", 200);
}

#[test]
fn fuzzed_reinforce_servo_files_are_refused_or_work() {
    family("reinforce", 120);
}

#[test]
fn fuzzed_state_encoder_files_are_refused_or_work() {
    family("encoder", 200);
}

#[test]
fn fuzzed_recogniser_files_are_refused_or_work() {
    family("recogniser", 200);
}

#[test]
fn fuzzed_coarse_map_files_are_refused_or_work() {
    family("coarse", 300);
}

#[test]
fn fuzzed_part_skill_files_are_refused_or_work() {
    family("skill", 150);
}

#[test]
fn fuzzed_picker_files_are_refused_or_pick() {
    family("picker", 100);
}

#[test]
fn direct_calls_with_extreme_values_are_refused_or_work() {
    family("direct", 150);
}

#[cfg(feature = "record")]
#[test]
fn fuzzed_recordings_are_refused_or_written() {
    family("record", 60);
}
