//! A stable-Rust fuzz harness (proptest) over the public entry points and
//! every load / `Deserialize` path of the non-sim core: vision, eigen,
//! fuzzy and learn.
//!
//! Each property runs the API under `catch_unwind` and asserts that it does
//! not panic, that every `Ok` output is finite, and that whatever loads or
//! trains saves and loads back. Inputs mix ordinary values with extremes
//! (±0, subnormals, 1e-160, 1e100…1e308, ±∞, NaN, huge counts), and saved
//! models are fuzzed by mutating the JSON of a valid one. Memory is bounded
//! by construction: generated inputs are a few kilobytes, and the library's
//! documented limits refuse the huge sizes and counts they name before
//! anything is allocated.
//!
//! Case counts (19,968 in all) are kept small enough for the whole file to
//! run in seconds in the dev profile; `EYEINHAND_FUZZ_SCALE=N` multiplies
//! them for a longer run. The cases are drawn from the seed
//! `EYEINHAND_FUZZ_SEED` (default 0), so every run, CI's included, draws
//! the same ones; another seed explores others.

use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::fuzz_cases::cases;
use eyeinhand::eigen::{
    CodingConfig, Eigenspace, EigenspaceConfig, KeyFigures, OrientationCoding, period_count,
};
use eyeinhand::fuzzy::{
    BSplineBasis, FuzzyController, GradientDescentConfig, LeastSquaresConfig, TrainingSet,
};
use eyeinhand::image::{Rgb, RgbImage};
use eyeinhand::learn::{
    Axis, Boltzmann, Discretiser, GraspLearner, GraspLearnerCascade, Mode, MultiModeLearner,
    QLearner, QLearnerEr, QTable, QTableConfig, Selection, StepSize, TemperatureSchedule,
    Transition, VariableStep, coding_distance, greedy,
};
use eyeinhand::persist::Persist;
use eyeinhand::vision::{Mask, Moments, Preprocessor, PreprocessorConfig, Threshold};
use proptest::prelude::*;
use proptest::sample::{Index, select};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// Runs `f`, turning a panic into a test failure with `what` in it.
fn guarded<T>(what: &str, f: impl FnOnce() -> T) -> Result<T, TestCaseError> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|e| {
        let msg = e
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| e.downcast_ref::<&str>().copied())
            .unwrap_or("?");
        TestCaseError::fail(format!("{what} panicked: {msg}"))
    })
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

const EXTREMES: [f64; 22] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    f64::EPSILON,
    1e-160,
    5e-324,
    1e100,
    -1e100,
    1e150,
    -1e151,
    1e300,
    -1e300,
    1e308,
    -1e308,
    f64::MAX,
    f64::MIN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    9.2e18,
];

/// Ordinary values most of the time, extremes and arbitrary bit patterns
/// otherwise.
fn float() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -10.0..10.0f64,
        2 => select(EXTREMES.to_vec()),
        1 => any::<f64>(),
    ]
}

/// Small counts mostly, and the counts near the documented limits.
fn count() -> impl Strategy<Value = usize> {
    prop_oneof![
        4 => 0usize..8,
        1 => select(vec![
            1usize << 10,
            (1 << 10) + 1,
            1 << 16,
            (1 << 16) + 1,
            1 << 20,
            (1 << 20) + 1,
            1 << 26,
            (1 << 26) + 1,
            1 << 40,
            1 << 61,
            usize::MAX,
        ]),
    ]
}

/// Table sizes: small, or past `MAX_TABLE_ENTRIES` whatever the other
/// factor, so that no case allocates a legal but huge table.
fn table_count() -> impl Strategy<Value = usize> {
    prop_oneof![
        4 => 0usize..8,
        1 => select(vec![(1usize << 26) + 1, 1 << 40, usize::MAX]),
    ]
}

/// Values a mutated JSON leaf may take.
fn json_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        select(vec![
            json!(0),
            json!(1),
            json!(2),
            json!(-1),
            json!(0.5),
            json!(1e-160),
            json!(5e-324),
            json!(1e151),
            json!(1e308),
            json!(-1e308),
            json!(1u64 << 26),
            json!(1u64 << 40),
            json!(u64::MAX),
            json!(u32::MAX),
            Value::Null,
            json!([]),
            json!({}),
            json!("x"),
            json!(true),
        ]),
        float().prop_map(|v| json!(v)),
    ]
}

/// One edit of a JSON document.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the leaf (or container) at this index of the preorder walk.
    Replace(Index, Value),
    /// Remove the last element of the array at this index.
    Pop(Index),
    /// Duplicate the last element of the array at this index.
    Push(Index),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        4 => (any::<Index>(), json_value()).prop_map(|(i, v)| Edit::Replace(i, v)),
        1 => any::<Index>().prop_map(Edit::Pop),
        1 => any::<Index>().prop_map(Edit::Push),
    ];
    prop::collection::vec(edit, 1..=3)
}

/// JSON pointers of every node below the root, in preorder.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                pointers(item, p, out);
            }
        }
        Value::Object(map) => {
            for (k, item) in map {
                let p = format!("{at}/{k}");
                out.push(p.clone());
                pointers(item, p, out);
            }
        }
        _ => {}
    }
}

/// `model`'s file ([`Persist::save`]) as JSON, to edit.
fn saved<T: Persist>(model: &T) -> Value {
    let mut file = Vec::new();
    model.save(&mut file).unwrap();
    serde_json::from_slice(&file).unwrap()
}

fn mutate(mut doc: Value, edits: &[Edit]) -> String {
    for edit in edits {
        let mut ptrs = Vec::new();
        pointers(&doc, String::new(), &mut ptrs);
        if ptrs.is_empty() {
            break;
        }
        let (index, op) = match edit {
            Edit::Replace(i, _) | Edit::Pop(i) | Edit::Push(i) => (i.index(ptrs.len()), edit),
        };
        let Some(node) = doc.pointer_mut(&ptrs[index]) else {
            continue;
        };
        match op {
            Edit::Replace(_, v) => *node = v.clone(),
            Edit::Pop(_) => {
                if let Value::Array(a) = node {
                    a.pop();
                }
            }
            Edit::Push(_) => {
                if let Value::Array(a) = node
                    && let Some(last) = a.last().cloned()
                {
                    a.push(last);
                }
            }
        }
    }
    doc.to_string()
}

// ---------------------------------------------------------------------------
// vision

fn small_mask() -> impl Strategy<Value = Mask> {
    (1u32..12, 1u32..12).prop_flat_map(|(w, h)| {
        prop::collection::vec(prop::bool::weighted(0.6), (w * h) as usize)
            .prop_map(move |bits| Mask::from_fn(w, h, |x, y| bits[(y * w + x) as usize]).unwrap())
    })
}

/// Every mask operation on `mask`, with finite outputs.
fn exercise_mask(mask: &Mask, cx: f64, cy: f64, cw: u32, ch: u32) -> Result<(), TestCaseError> {
    let n = mask.count();
    prop_assert!(n <= mask.as_slice().len());
    let _ = mask.get(cx as u32, cy as u32);
    if let Ok(crop) = mask.crop_centred(cx, cy, cw, ch) {
        prop_assert_eq!(crop.as_slice().len(), (cw * ch) as usize);
    }
    let clean = mask.eight_neighbour_cleanup();
    prop_assert!(clean.count() <= n);
    let largest = mask.largest_component();
    prop_assert!(largest.count() <= n);
    for m in [mask, &clean, &largest] {
        let moments = Moments::of(m);
        prop_assert!(moments.area().is_finite());
        if let Some(f) = moments.features() {
            prop_assert!(f.area.is_finite() && f.elongation.is_finite());
            prop_assert!(f.centroid.x.is_finite() && f.centroid.y.is_finite());
            prop_assert!(f.orientation.is_none_or(f64::is_finite));
        }
    }
    let luma = mask.to_luma();
    prop_assert_eq!(luma.width(), mask.width());
    Ok(())
}

/// Crop sides: small, or large enough that the crop is refused (a side of
/// 2¹⁴ with a small other side is a legal strip).
fn crop_size() -> impl Strategy<Value = u32> {
    prop_oneof![4 => 0u32..20, 1 => select(vec![1u32 << 14, u32::MAX])]
}

proptest! {
    #![proptest_config(cases(2048))]

    #[test]
    fn mask_json_loads_only_sound_masks(
        w in prop_oneof![0u64..6, select(vec![1u64 << 16, 1 << 31, u64::from(u32::MAX)])],
        h in prop_oneof![0u64..6, select(vec![1u64 << 16, u64::from(u32::MAX)])],
        data in prop::collection::vec(prop_oneof![4 => 0u8..2, 1 => any::<u8>()], 0..40),
        cx in float(), cy in float(), cw in crop_size(), ch in crop_size(),
    ) {
        let json = json!({ "width": w, "height": h, "data": data }).to_string();
        let loaded = guarded("Mask deserialise", || serde_json::from_str::<Mask>(&json))?;
        if let Ok(mask) = loaded {
            prop_assert!(mask.as_slice().iter().all(|&v| v <= 1));
            guarded("mask operations", || exercise_mask(&mask, cx, cy, cw, ch))??;
        }
    }

    #[test]
    fn mask_operations_never_panic(
        mask in small_mask(), cx in float(), cy in float(), cw in crop_size(), ch in crop_size(),
    ) {
        guarded("mask operations", || exercise_mask(&mask, cx, cy, cw, ch))??;
        let json = serde_json::to_string(&mask).unwrap();
        prop_assert_eq!(serde_json::from_str::<Mask>(&json).unwrap(), mask);
    }

    #[test]
    fn moments_json_yields_finite_features(
        exact in prop::collection::vec(prop_oneof![0u64..50, any::<u64>()], 6),
        third in prop::collection::vec(float().prop_filter("JSON has no NaN or ∞", |v| v.is_finite()), 4),
    ) {
        let json = json!({ "exact": exact, "third": third }).to_string();
        if let Ok(m) = guarded("Moments deserialise", || serde_json::from_str::<Moments>(&json))? {
            let f = guarded("features", || m.features())?;
            if let Some(f) = f {
                prop_assert!(f.area.is_finite() && f.elongation.is_finite());
                prop_assert!(f.centroid.x.is_finite() && f.centroid.y.is_finite());
                prop_assert!(f.orientation.is_none_or(f64::is_finite));
            }
            for (p, q) in [(0, 0), (1, 0), (2, 1), (0, 3)] {
                prop_assert!(m.raw(p, q).is_some_and(f64::is_finite));
            }
        }
    }
}

proptest! {
    #![proptest_config(cases(512))]

    #[test]
    fn preprocessor_never_panics(
        w in 0u32..14, h in 0u32..14, seed in any::<u64>(),
        radius in prop_oneof![0u32..4, Just(u32::MAX)],
        threshold in prop_oneof![any::<u8>().prop_map(Threshold::Fixed), any::<u8>().prop_map(|min| Threshold::Otsu { min })],
        cleanup in any::<bool>(), largest_component in any::<bool>(), round_tolerance in float(),
    ) {
        let config = PreprocessorConfig { radius, threshold, cleanup, largest_component, round_tolerance, target: Default::default(), background: Default::default(), hysteresis: true };
        let Ok(pre) = guarded("Preprocessor::new", || Preprocessor::new(config))? else {
            return Ok(());
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let image = RgbImage::from_fn(w, h, |_, _| Rgb(rand::Rng::random(&mut rng)));
        if let Ok(mask) = guarded("silhouette", || pre.silhouette(&image))? {
            let stages = guarded("stages", || pre.stages(&image))?.unwrap();
            prop_assert_eq!(&stages.silhouette, &mask);
            if let Some(f) = guarded("features", || pre.features(&mask))? {
                prop_assert!(f.area.is_finite() && f.elongation.is_finite());
            }
        }
    }
}

// ---------------------------------------------------------------------------
// fuzzy

fn check_basis(b: &BSplineBasis, xs: &[f64]) -> Result<(), TestCaseError> {
    if b.terms() <= 64 {
        prop_assert!(all_finite(&b.knots()));
    }
    for &x in xs {
        match b.active(x) {
            Ok(a) => {
                prop_assert!(all_finite(a.values()), "x = {}: {:?}", x, a.values());
                let sum: f64 = a.values().iter().sum();
                prop_assert!((sum - 1.0).abs() < 1e-9, "x = {}: sum {}", x, sum);
                let (_, d) = b.active_with_derivatives(x).unwrap();
                prop_assert!(all_finite(d.values()));
                prop_assert!(b.clamp(x).unwrap().is_finite());
            }
            Err(_) => prop_assert!(x.is_nan()),
        }
    }
    Ok(())
}

fn controller(dims: usize, outputs: usize, terms: &[usize]) -> FuzzyController {
    let inputs = (0..dims)
        .map(|d| BSplineBasis::with_order(1 + d % 3, -1.0, 1.0, terms[d].max(1 + d % 3)).unwrap())
        .collect();
    FuzzyController::new(inputs, outputs).unwrap()
}

proptest! {
    #![proptest_config(cases(2048))]

    #[test]
    fn basis_is_finite_or_refused(
        order in prop_oneof![0usize..10, Just(usize::MAX)], lo in float(), hi in float(), terms in count(),
        xs in prop::collection::vec(float(), 1..6),
    ) {
        let made = guarded("with_order", || BSplineBasis::with_order(order, lo, hi, terms))?;
        if let Ok(b) = made {
            guarded("basis evaluation", || check_basis(&b, &xs))??;
            let json = serde_json::to_string(&b).unwrap();
            prop_assert_eq!(serde_json::from_str::<BSplineBasis>(&json).unwrap(), b);
        }
        let json = json!({ "order": order, "terms": terms, "lo": lo, "hi": hi }).to_string();
        if let Ok(b) = guarded("basis deserialise", || serde_json::from_str::<BSplineBasis>(&json))? {
            guarded("basis evaluation", || check_basis(&b, &xs))??;
        }
    }
}

proptest! {
    #![proptest_config(cases(1024))]

    #[test]
    fn controller_training_is_finite_or_refused(
        dims in 1usize..=3, outputs in 1usize..=2, terms in prop::collection::vec(1usize..5, 3),
        samples in prop::collection::vec((prop::collection::vec(float(), 3), prop::collection::vec(float(), 2), float()), 1..8),
        epochs in 1usize..4, ridge in float(), points in prop::collection::vec(float(), 0..4),
    ) {
        let mut c = controller(dims, outputs, &terms);
        let mut set = TrainingSet::new(dims, outputs).unwrap();
        for (x, y, rate) in &samples {
            let (x, y) = (&x[..dims], &y[..outputs]);
            let before = c.clone();
            match guarded("train_step", || c.train_step(x, y, *rate))? {
                Ok(rms) => prop_assert!(rms.is_finite()),
                Err(_) => prop_assert_eq!(&c, &before),
            }
            let _ = guarded("push", || set.push(x, y))?;
            if let Ok(out) = guarded("evaluate", || c.evaluate(x))? {
                prop_assert!(all_finite(&out));
            }
        }
        if !set.is_empty() {
            let config = GradientDescentConfig { epochs, ..GradientDescentConfig::default() };
            if let Ok(report) = guarded("gradient descent", || c.train_gradient_descent(&set, &config))? {
                prop_assert!(all_finite(&report.epoch_rms));
            }
            let mut ls = c.clone();
            let config = LeastSquaresConfig { ridge, ..LeastSquaresConfig::default() };
            if let Ok(report) = guarded("least squares", || ls.fit_least_squares(&set, &config))? {
                prop_assert!(all_finite(&report.epoch_rms));
                prop_assert!(all_finite(ls.de_boor_points()));
            }
            if let Ok(rms) = guarded("rms", || c.rms_error(&set))? {
                prop_assert!(rms.is_finite());
            }
        }
        let mut p = c.de_boor_points().to_vec();
        for (slot, v) in p.iter_mut().zip(&points) {
            *slot = *v;
        }
        let _ = guarded("set_de_boor_points", || c.set_de_boor_points(&p))?;
        prop_assert!(all_finite(c.de_boor_points()));
        let back = FuzzyController::from_json(&c.to_json().unwrap());
        prop_assert_eq!(back.as_ref().ok(), Some(&c), "{:?}", back);
    }

    #[test]
    fn controller_json_loads_only_sound_controllers(
        dims in 1usize..=3, outputs in 1usize..=2, terms in prop::collection::vec(1usize..5, 3),
        edits in edits(), xs in prop::collection::vec(float(), 3),
    ) {
        let c = controller(dims, outputs, &terms);
        let doc: Value = serde_json::from_str(&c.to_json().unwrap()).unwrap();
        let json = mutate(doc, &edits);
        if let Ok(c) = guarded("controller load", || FuzzyController::from_json(&json))? {
            let x: Vec<f64> = xs.iter().copied().take(c.input_count()).collect();
            if let Ok(out) = guarded("evaluate", || c.evaluate(&x))? {
                prop_assert!(all_finite(&out));
            }
            prop_assert!(FuzzyController::from_json(&c.to_json().unwrap()).is_ok());
        }
        // The same edits on the file, envelope and all.
        let json = mutate(saved(&c), &edits);
        if let Ok(c) = guarded("FuzzyController::load", || FuzzyController::load(json.as_bytes()))? {
            prop_assert!(FuzzyController::load(saved(&c).to_string().as_bytes()).is_ok());
        }
    }
}

// ---------------------------------------------------------------------------
// learn

fn small_table(bins: usize, actions: usize) -> QTable {
    let d = Discretiser::new(vec![
        Axis::new(-1.0, 1.0, bins).unwrap(),
        Axis::new(0.0, 1.0, 2).unwrap(),
    ])
    .unwrap();
    QTable::new(d, actions, QTableConfig::default()).unwrap()
}

fn transition() -> impl Strategy<Value = Transition> {
    (
        prop::collection::vec(float(), 0..4),
        prop_oneof![0usize..4, Just(usize::MAX)],
        float(),
        prop::collection::vec(float(), 0..4),
        any::<bool>(),
    )
        .prop_map(|(s, a, r, n, t)| Transition::new(s, a, r, n, t))
}

/// Learning, replay and selection on `table`: finite results, and a save
/// that loads back.
fn exercise_table(
    table: &mut QTable,
    transitions: &[Transition],
    seed: u64,
) -> Result<(), TestCaseError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for t in transitions {
        if let Ok(td) = table.learn(t) {
            prop_assert!(td.is_finite());
        }
        if let Ok(td) = table.experience(t.clone()) {
            prop_assert!(td.is_finite());
        }
        let _ = table.replay(4, &mut rng);
        if let Ok(q) = table.q_values(&t.state) {
            prop_assert!(all_finite(&q));
            let a = table
                .choose(&t.state, Selection::explore(0.5).unwrap(), &mut rng)
                .unwrap();
            prop_assert!(a < table.action_count());
        }
    }
    prop_assert!(all_finite(table.values()));
    let mut saved = Vec::new();
    table.save(&mut saved).unwrap();
    let back = QTable::load(saved.as_slice());
    prop_assert!(back.is_ok(), "{:?}", back);
    Ok(())
}

proptest! {
    #![proptest_config(cases(1024))]

    #[test]
    fn qtable_construction_and_learning_are_finite_or_refused(
        min in float(), max in float(), bins in table_count(), actions in table_count(),
        learning_rate in float(), discount in float(), initial_q in float(),
        replay_capacity in count(), replays_per_step in count(),
        transitions in prop::collection::vec(transition(), 0..6), seed in any::<u64>(),
    ) {
        let made = guarded("QTable::new", || -> Result<QTable, eyeinhand::learn::LearnError> {
            let axis = Axis::new(min, max, bins)?;
            let config = QTableConfig {
                learning_rate, discount, initial_q, replay_capacity, replays_per_step,
                ..QTableConfig::default()
            };
            QTable::new(Discretiser::new(vec![axis])?, actions, config)
        })?;
        if let Ok(mut table) = made {
            guarded("table use", || exercise_table(&mut table, &transitions, seed))??;
        }
    }

    #[test]
    fn qtable_json_loads_only_sound_tables(
        edits in edits(), transitions in prop::collection::vec(transition(), 0..4), seed in any::<u64>(),
    ) {
        let mut saved = Vec::new();
        small_table(3, 2).save(&mut saved).unwrap();
        let json = mutate(serde_json::from_slice(&saved).unwrap(), &edits);
        if let Ok(mut table) = guarded("QTable::load", || QTable::load(json.as_bytes()))? {
            guarded("table use", || exercise_table(&mut table, &transitions, seed))??;
        }
    }

    #[test]
    fn learner_json_loads_only_sound_learners(edits in edits()) {
        let mode = |m| Mode::new(m, small_table(2, 2)).with_max_steps(20).unwrap();
        let learner = MultiModeLearner::new(vec![mode(0), mode(1)]).unwrap();
        let cascade = GraspLearnerCascade::new(vec![GraspLearner::new("fine", learner.clone())]).unwrap();
        let mut saved = Vec::new();
        learner.save(&mut saved).unwrap();
        let json = mutate(serde_json::from_slice(&saved).unwrap(), &edits);
        if let Ok(l) = guarded("MultiModeLearner::load", || MultiModeLearner::load(json.as_bytes()))? {
            let mut again = Vec::new();
            l.save(&mut again).unwrap();
            prop_assert!(MultiModeLearner::load(again.as_slice()).is_ok());
        }
        let mut saved = Vec::new();
        cascade.save(&mut saved).unwrap();
        let json = mutate(serde_json::from_slice(&saved).unwrap(), &edits);
        if let Ok(c) = guarded("GraspLearnerCascade::load", || GraspLearnerCascade::load(json.as_bytes()))? {
            let mut again = Vec::new();
            c.save(&mut again).unwrap();
            prop_assert!(GraspLearnerCascade::load(again.as_slice()).is_ok());
        }
    }

    #[test]
    fn policies_and_steps_are_finite_or_refused(
        temperature in float(), q in prop::collection::vec(float(), 0..6), seed in any::<u64>(),
        initial in float(), decay in float(), minimum in float(), episode in count(),
        step_min in float(), step_max in float(), gain in float(), fixed in float(), distance in float(),
        state in prop::collection::vec(float(), 0..4), goal in prop::collection::vec(float(), 0..4),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let json = json!({ "temperature": temperature }).to_string();
        let loaded = guarded("Boltzmann deserialise", || serde_json::from_str::<Boltzmann>(&json))?;
        for b in [Boltzmann::new(temperature).ok(), loaded.ok()].into_iter().flatten() {
            let mut p = vec![0.0; q.len()];
            if guarded("probabilities", || b.probabilities(&q, &mut p))?.is_ok() {
                prop_assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0));
                prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
                let a = guarded("sample", || b.sample(&q, &mut rng))?.unwrap();
                prop_assert!(a < q.len());
            }
        }
        if let Ok(a) = guarded("greedy", || greedy(&q))? {
            prop_assert!(a < q.len());
        }
        let schedule = TemperatureSchedule { initial, decay, minimum };
        if let Ok(t) = guarded("schedule", || schedule.temperature(episode))? {
            prop_assert!(t.is_finite() && t > 0.0);
            prop_assert!(schedule.selection(episode).is_ok());
        }
        for step in [StepSize::Fixed(fixed), StepSize::Variable(VariableStep { min: step_min, max: step_max, gain })] {
            if guarded("step validate", || step.validate())?.is_ok()
                && let Ok(s) = guarded("step size", || step.size(distance))?
            {
                prop_assert!(s.is_finite() && s > 0.0, "{:?} at {}: {}", step, distance, s);
            }
        }
        if let Ok(d) = guarded("coding_distance", || coding_distance(&state, &goal))? {
            prop_assert!(d.is_finite() && d >= 0.0);
        }
    }
}

// ---------------------------------------------------------------------------
// eigen

fn check_space(space: &Eigenspace, probes: &[Vec<f64>]) -> Result<(), TestCaseError> {
    for probe in probes {
        if let Ok(p) = space.project(probe) {
            prop_assert!(all_finite(&p));
            let r = space.reconstruct(&p).unwrap();
            prop_assert!(all_finite(&r));
            prop_assert!(space.reconstruction_error(probe).unwrap().is_finite());
        }
    }
    prop_assert!(all_finite(&space.explained_variance_ratio()));
    let back = Eigenspace::from_json(&space.to_json().unwrap());
    prop_assert!(
        back.is_ok(),
        "a trained or loaded eigenspace must load back: {:?}",
        back
    );
    Ok(())
}

fn check_coding(coding: &OrientationCoding, probes: &[Vec<f64>]) -> Result<(), TestCaseError> {
    for probe in probes {
        if let Ok(code) = coding.encode(probe) {
            prop_assert!(all_finite(&code));
            let a = coding.decode(probe).unwrap();
            prop_assert!(a.angle.is_finite() && a.modulo.is_finite() && a.angle >= 0.0);
        }
    }
    let back = OrientationCoding::from_json(&coding.to_json().unwrap());
    prop_assert!(back.is_ok(), "{:?}", back);
    Ok(())
}

fn bar_views(n: usize) -> Vec<Mask> {
    OrientationCoding::uniform_angles(n)
        .iter()
        .map(|&a| {
            Mask::from_fn(13, 13, |x, y| {
                let (dx, dy) = (f64::from(x) - 6.0, f64::from(y) - 6.0);
                let u = a.cos() * dx + a.sin() * dy;
                let w = -a.sin() * dx + a.cos() * dy;
                u.abs() < 5.0 && w.abs() < 2.0 && !(u > 2.0 && w > 0.0)
            })
            .unwrap()
        })
        .collect()
}

fn trained_models() -> (Eigenspace, OrientationCoding, Vec<Vec<f64>>) {
    let views = bar_views(16);
    let config = EigenspaceConfig {
        components: 3,
        ..EigenspaceConfig::default()
    };
    let space = Eigenspace::train(&views, &config).unwrap();
    let projections: Vec<Vec<f64>> = views.iter().map(|v| space.project(v).unwrap()).collect();
    let angles = OrientationCoding::uniform_angles(16);
    let coding =
        OrientationCoding::search(&projections, &angles, &CodingConfig::default()).unwrap();
    (space, coding, projections)
}

proptest! {
    #![proptest_config(cases(1024))]

    #[test]
    fn eigenspace_training_is_finite_or_refused(
        k in 0usize..9, m in 0usize..7, scale in select(vec![1.0, 1e-160, 1e-300, 1e90, 1e100, 1e101, 1e200]),
        values in prop::collection::vec(float(), 63), components in count(),
        allow_duplicates in any::<bool>(), rank_tolerance in float(),
        iterations in prop_oneof![0usize..40, Just(usize::MAX)],
    ) {
        let samples: Vec<Vec<f64>> = (0..k)
            .map(|i| (0..m).map(|j| values[(i * 7 + j) % values.len()] * scale).collect())
            .collect();
        let config = EigenspaceConfig { components, allow_duplicates, rank_tolerance, iterations_per_order: iterations };
        if let Ok(space) = guarded("Eigenspace::train", || Eigenspace::train(&samples, &config))? {
            guarded("eigenspace use", || check_space(&space, &samples))??;
        }
    }

    #[test]
    fn eigenspace_json_loads_only_sound_spaces(edits in edits(), probe in prop::collection::vec(float(), 169)) {
        let (space, _, _) = trained_models();
        let file = saved(&space);
        let doc: Value = serde_json::from_str(&space.to_json().unwrap()).unwrap();
        let json = mutate(doc, &edits);
        if let Ok(space) = guarded("Eigenspace::from_json", || Eigenspace::from_json(&json))? {
            let probe: Vec<f64> = probe.iter().copied().take(space.dim()).collect();
            guarded("eigenspace use", || check_space(&space, &[probe]))??;
        }
        // The same edits on the file, envelope and all.
        let json = mutate(file, &edits);
        if let Ok(space) = guarded("Eigenspace::load", || Eigenspace::load(json.as_bytes()))? {
            prop_assert!(Eigenspace::load(saved(&space).to_string().as_bytes()).is_ok());
        }
    }

    #[test]
    fn orientation_search_is_finite_or_refused(
        k in 0usize..10, l in 0usize..5, values in prop::collection::vec(float(), 50),
        angles in prop::collection::vec(float(), 0..10), uniform in any::<bool>(),
        components in prop_oneof![Just(None), count().prop_map(Some)],
        max_symmetry in prop_oneof![0u32..13, Just(u32::MAX)], symmetry_tolerance in float(),
    ) {
        let projections: Vec<Vec<f64>> =
            (0..k).map(|i| (0..l).map(|j| values[(i * 5 + j) % values.len()]).collect()).collect();
        let angles = if uniform { OrientationCoding::uniform_angles(k) } else { angles };
        let config = CodingConfig { components, max_symmetry, symmetry_tolerance };
        if let Ok(c) = guarded("OrientationCoding::search", || OrientationCoding::search(&projections, &angles, &config))? {
            guarded("coding use", || check_coding(&c, &projections))??;
        }
    }

    #[test]
    fn orientation_coding_json_loads_only_sound_codings(
        edits in edits(), probe in prop::collection::vec(float(), 3),
    ) {
        let (_, coding, projections) = trained_models();
        let doc: Value = serde_json::from_str(&coding.to_json().unwrap()).unwrap();
        let json = mutate(doc, &edits);
        if let Ok(c) = guarded("OrientationCoding::from_json", || OrientationCoding::from_json(&json))? {
            let mut probes = projections;
            probes.push(probe);
            guarded("coding use", || check_coding(&c, &probes))??;
        }
        // The same edits on the file, envelope and all.
        let json = mutate(saved(&coding), &edits);
        if let Ok(c) = guarded("OrientationCoding::load", || OrientationCoding::load(json.as_bytes()))? {
            prop_assert!(OrientationCoding::load(saved(&c).to_string().as_bytes()).is_ok());
        }
    }

    #[test]
    fn period_count_never_panics(graph in prop::collection::vec(float(), 0..40)) {
        let period = guarded("period_count", || period_count(&graph))?;
        let figures = guarded("KeyFigures::of", || KeyFigures::of(&graph))?;
        prop_assert_eq!(period, figures.and_then(|f| f.period()));
    }
}
