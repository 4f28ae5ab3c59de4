//! Regression tests for issue 17: every case of bad input it lists, each
//! now a typed error or a finite result. A counting allocator measures the
//! peak memory of the cases where a small file claimed a huge size.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use eyeinhand::eigen::{
    CodingConfig, EigenError, Eigenspace, EigenspaceConfig, MAX_COMPONENTS, OrientationCoding,
};
use eyeinhand::fuzzy::{
    BSplineBasis, FuzzyController, FuzzyError, GradientDescentConfig, MAX_MAGNITUDE, MAX_TERMS,
    TrainingSet,
};
use eyeinhand::learn::{
    Axis, Boltzmann, Discretiser, Mode, MultiModeLearner, QLearner, QTable, QTableConfig,
    Selection, Transition,
};
use eyeinhand::persist::{Persist, PersistError};
use eyeinhand::vision::{MAX_MASK_PIXELS, Mask, Moments, VisionError};
use serde_json::{Value, json};

// ---------------------------------------------------------------------------
// Peak memory of one call, on this thread.

struct Counting;

thread_local! {
    // Bytes allocated minus bytes freed on this thread (a block freed on
    // another thread than its own makes it drift, hence signed).
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn track(delta: isize) {
    // `try_with`: the allocator also runs while thread locals are torn down.
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            track(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        track(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            track(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The result of `f` and the most bytes it held at once beyond what was
/// live when it started.
pub(crate) fn peak_bytes<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let start = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(start));
    let out = f();
    let peak = PEAK.with(Cell::get) - start;
    (out, peak.max(0) as usize)
}

const MIB: usize = 1 << 20;

// ---------------------------------------------------------------------------
// vision

fn mask_json(width: u64, height: u64, data: &[u8]) -> String {
    json!({ "width": width, "height": height, "data": data }).to_string()
}

#[test]
fn mask_json_of_zero_size_is_refused() {
    // Was accepted, and Moments::of, features, eight_neighbour_cleanup and
    // largest_component then panicked ("chunk size must be non-zero").
    let err = serde_json::from_str::<Mask>(&mask_json(0, 0, &[])).unwrap_err();
    assert!(err.to_string().contains("empty image"), "{err}");
    assert!(serde_json::from_str::<Mask>(&mask_json(0, 3, &[])).is_err());
}

#[test]
fn mask_json_with_too_little_data_is_refused() {
    // Was accepted, and get, crop_centred and to_luma indexed out of bounds.
    let err = serde_json::from_str::<Mask>(&mask_json(4, 4, &[1])).unwrap_err();
    assert!(err.to_string().contains("expected 16"), "{err}");
    assert!(serde_json::from_str::<Mask>(&mask_json(2, 2, &[0; 5])).is_err());
}

#[test]
fn mask_json_with_bytes_above_one_is_refused() {
    // Bytes of 2 or more made Moments::of and largest_component never
    // return (an empty run forever; 9 GiB in 20 s).
    let err = serde_json::from_str::<Mask>(&mask_json(2, 2, &[0, 1, 2, 1])).unwrap_err();
    assert!(err.to_string().contains("mask byte 2 is 2"), "{err}");
    assert!(serde_json::from_str::<Mask>(&mask_json(1, 1, &[255])).is_err());
}

#[test]
fn mask_json_claiming_a_huge_size_is_refused_before_allocating() {
    let json = mask_json(1 << 31, 1 << 31, &[]);
    let (result, peak) = peak_bytes(|| serde_json::from_str::<Mask>(&json));
    assert!(
        result
            .unwrap_err()
            .to_string()
            .contains("exceeds the limit")
    );
    assert!(peak < MIB, "{peak} bytes");
}

#[test]
fn mask_constructors_refuse_more_than_the_pixel_limit() {
    let side = 1u32 << 14; // 2²⁸ pixels
    assert!(u64::from(side) * u64::from(side) > MAX_MASK_PIXELS);
    let (result, peak) = peak_bytes(|| Mask::new(side, side));
    assert!(matches!(result, Err(VisionError::TooLarge { .. })));
    assert!(peak < MIB);
    assert!(matches!(
        Mask::new(u32::MAX, u32::MAX),
        Err(VisionError::TooLarge { .. })
    ));
    let mask = Mask::new(4, 4).unwrap();
    assert!(matches!(
        mask.crop_centred(0.0, 0.0, u32::MAX, 2),
        Err(VisionError::TooLarge { .. })
    ));
}

#[test]
fn crop_centered_at_an_absurd_centre_is_an_empty_crop() {
    // (1e300, −1e300) overflowed the index arithmetic in the dev profile.
    let mask = Mask::from_fn(8, 8, |_, _| true).unwrap();
    for (cx, cy) in [
        (1e300, -1e300),
        (-1e300, 1e300),
        (f64::MAX, f64::MIN),
        (9.2e18, 9.2e18),
        (f64::INFINITY, 0.0),
        (f64::NAN, 3.0),
    ] {
        let crop = mask.crop_centred(cx, cy, 5, 5).unwrap();
        assert_eq!(crop.count(), 0, "centre ({cx}, {cy})");
    }
    assert_eq!(mask.crop_centred(3.5, 3.5, 5, 5).unwrap().count(), 25);
}

#[test]
fn moments_json_with_impossible_sums_is_refused() {
    // One pixel whose Σx is 5 but whose Σx² is 0 has a negative variance:
    // its anisotropy and elongation were NaN.
    for exact in [
        [1u64, 5, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0],
        [4, 2, 2, 0, 9, 0],
    ] {
        let bad = json!({ "exact": exact, "third": [0.0, 0.0, 0.0, 0.0] });
        assert!(serde_json::from_value::<Moments>(bad).is_err(), "{exact:?}");
    }
    let real = Moments::of(&Mask::from_fn(5, 3, |x, y| x > 0 && y < 2).unwrap());
    let back: Moments = serde_json::from_str(&serde_json::to_string(&real).unwrap()).unwrap();
    assert_eq!(back, real);
    let empty: Moments =
        serde_json::from_str(&serde_json::to_string(&Moments::default()).unwrap()).unwrap();
    assert!(empty.features().is_none());
}

// ---------------------------------------------------------------------------
// fuzzy

#[test]
fn basis_with_an_astronomical_term_count_is_refused() {
    // 1 << 61 terms was Ok and values/knots then panicked (capacity
    // overflow); 1 << 40 aborted the process on an 8 TiB allocation.
    for terms in [1usize << 61, 1 << 40, usize::MAX, MAX_TERMS + 1] {
        let (result, peak) = peak_bytes(|| BSplineBasis::with_order(3, 0.0, 1.0, terms));
        assert_eq!(
            result,
            Err(FuzzyError::TooManyTerms {
                terms,
                max: MAX_TERMS
            })
        );
        assert!(peak < MIB);
    }
}

#[test]
fn basis_at_the_term_limit_evaluates_without_overflow() {
    // active() and knots() overflowed on additions in the dev profile.
    let basis = BSplineBasis::with_order(8, -1.0, 1.0, MAX_TERMS).unwrap();
    assert_eq!(basis.knots().len(), MAX_TERMS + 8);
    for x in [-1.0, -0.3, 0.0, 0.999_999, 1.0, 1e300, f64::NEG_INFINITY] {
        let active = basis.active(x).unwrap();
        let sum: f64 = active.values().iter().sum();
        assert!((sum - 1.0).abs() < 1e-12, "x = {x}: {sum}");
        let (_, d) = basis.active_with_derivatives(x).unwrap();
        assert!(d.values().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn basis_over_an_interval_too_narrow_for_distinct_knots_is_refused() {
    // [1, 1 + ε] gave NaN values.
    let hi = 1.0 + f64::EPSILON;
    assert!(matches!(
        BSplineBasis::new(1.0, hi, 5),
        Err(FuzzyError::Interval { .. })
    ));
    assert!(BSplineBasis::new(0.0, 5e-324, 3).is_err());
    assert!(BSplineBasis::new(1e300, 1e300 * (1.0 + 1e-12), 4).is_err());
    // A narrow but resolvable interval is fine, and its values finite.
    let narrow = BSplineBasis::new(1.0, 1.0 + 1e-6, 5).unwrap();
    let values = narrow.values(1.0 + 3e-7).unwrap();
    assert!((values.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    let json = r#"{"order":3,"terms":5,"lo":1.0,"hi":1.0000000000000002}"#;
    assert!(serde_json::from_str::<BSplineBasis>(json).is_err());
}

fn small_controller() -> FuzzyController {
    FuzzyController::new(
        vec![
            BSplineBasis::new(-1.0, 1.0, 4).unwrap(),
            BSplineBasis::new(0.0, 2.0, 3).unwrap(),
        ],
        2,
    )
    .unwrap()
}

#[test]
fn gradient_descent_on_targets_of_1e308_is_refused() {
    // Returned Ok with non-finite de Boor points, whose save did not load.
    let mut set = TrainingSet::new(2, 2).unwrap();
    assert!(matches!(
        set.push(&[0.0, 1.0], &[1e308, -1e308]),
        Err(FuzzyError::OutOfRange { .. })
    ));
    assert!(set.is_empty());
    // Targets at the limit train to finite points that load back.
    for (i, x) in [-1.0, -0.4, 0.2, 0.9].iter().enumerate() {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        set.push(
            &[*x, 1.0 + x],
            &[sign * MAX_MAGNITUDE, -sign * MAX_MAGNITUDE],
        )
        .unwrap();
    }
    let mut c = small_controller();
    let config = GradientDescentConfig {
        epochs: 50,
        ..GradientDescentConfig::default()
    };
    match c.train_gradient_descent(&set, &config) {
        Ok(report) => assert!(report.epoch_rms.iter().all(|r| r.is_finite())),
        Err(e) => assert!(matches!(e, FuzzyError::OutOfRange { .. }), "{e}"),
    }
    assert!(c.de_boor_points().iter().all(|p| p.abs() <= MAX_MAGNITUDE));
    assert_eq!(
        FuzzyController::from_json(&c.to_json().unwrap()).unwrap(),
        c
    );
}

#[test]
fn train_step_with_targets_of_f64_max_is_refused() {
    // Returned Ok(inf) and Ok(NaN).
    let mut c = small_controller();
    let before = c.de_boor_points().to_vec();
    for y in [[f64::MAX, 0.0], [-f64::MAX, f64::MAX], [0.0, 1e151]] {
        assert!(matches!(
            c.train_step(&[0.1, 0.5], &y, 1.0),
            Err(FuzzyError::OutOfRange { .. })
        ));
    }
    assert_eq!(c.de_boor_points(), &before[..]);
    let rms = c.train_step(&[0.1, 0.5], &[1e150, -1e150], 1.9).unwrap();
    assert!(rms.is_finite());
    assert!(
        c.evaluate(&[0.1, 0.5])
            .unwrap()
            .iter()
            .all(|v| v.is_finite())
    );
}

#[test]
fn controller_json_with_points_of_1e308_is_refused() {
    let c = small_controller();
    let mut v: Value = serde_json::from_str(&c.to_json().unwrap()).unwrap();
    v["de_boor_points"][0] = json!(1e308);
    assert!(matches!(
        FuzzyController::from_json(&v.to_string()),
        Err(FuzzyError::Corrupt { .. })
    ));
}

// ---------------------------------------------------------------------------
// learn

fn table() -> QTable {
    let d = Discretiser::new(vec![Axis::new(0.0, 1.0, 3).unwrap()]).unwrap();
    QTable::new(d, 2, QTableConfig::default()).unwrap()
}

/// The table's payload, to edit.
fn table_json() -> Value {
    serde_json::to_value(table()).unwrap()
}

/// A file of the current version holding the payload `model`.
fn enveloped<T: Persist>(model: &Value) -> String {
    json!({ "format": "eyeinhand", "kind": T::KIND, "version": T::VERSION, "model": model })
        .to_string()
}

fn load_table(v: &Value) -> Result<QTable, PersistError> {
    QTable::load(enveloped::<QTable>(v).as_bytes())
}

#[test]
fn axis_json_with_zero_bins_is_refused() {
    // Was accepted by Discretiser::new and QTable::new; q_values and learn
    // then panicked (slice out of range).
    let axis = json!({ "min": 0.0, "max": 1.0, "bins": 0 });
    assert!(serde_json::from_value::<Axis>(axis.clone()).is_err());
    let mut v = table_json();
    v["discretiser"]["axes"][0] = axis;
    assert!(matches!(load_table(&v), Err(PersistError::Invalid { .. })));
}

#[test]
fn axis_json_with_reversed_or_empty_range_is_refused() {
    // Such a table's own save did not load back.
    for (min, max) in [(1.0, 0.0), (0.5, 0.5), (-1e308, 1e308)] {
        let axis = json!({ "min": min, "max": max, "bins": 2 });
        assert!(
            serde_json::from_value::<Axis>(axis).is_err(),
            "[{min}, {max}]"
        );
    }
    let good: Axis = serde_json::from_value(json!({ "min": 0.0, "max": 1.0, "bins": 2 })).unwrap();
    assert_eq!(good, Axis::new(0.0, 1.0, 2).unwrap());
}

#[test]
fn boltzmann_json_with_zero_or_negative_temperature_is_refused() {
    // 0 gave NaN probabilities, −1 an inverted distribution.
    for t in [0.0, -1.0, -0.0] {
        assert!(serde_json::from_value::<Boltzmann>(json!({ "temperature": t })).is_err());
        let selection = json!({ "Boltzmann": { "temperature": t } });
        assert!(serde_json::from_value::<Selection>(selection).is_err());
    }
    let b: Boltzmann = serde_json::from_value(json!({ "temperature": 0.5 })).unwrap();
    let mut p = [0.0; 3];
    b.probabilities(&[1.0, 0.0, -1e308], &mut p).unwrap();
    assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert!(p[0] > p[1] && p[1] > p[2]);
}

#[test]
fn qtable_json_claiming_2_pow_26_bins_is_refused_before_allocating() {
    // A 284-byte file peaked at 515 MiB before it was rejected.
    let mut v = table_json();
    v["discretiser"]["axes"][0]["bins"] = json!(1u64 << 26);
    v["actions"] = json!(1);
    let json = enveloped::<QTable>(&v);
    assert!(json.len() < 400);
    let (result, peak) = peak_bytes(|| QTable::load(json.as_bytes()));
    assert!(matches!(result, Err(PersistError::Invalid { .. })));
    assert!(peak < MIB, "{peak} bytes");
}

#[test]
fn qtable_json_with_absurd_replay_counts_is_refused() {
    for field in ["replays_per_step", "replay_capacity"] {
        let mut v = table_json();
        v["config"][field] = json!(u64::MAX);
        assert!(
            matches!(load_table(&v), Err(PersistError::Invalid { .. })),
            "{field}"
        );
    }
}

#[test]
fn qtable_json_with_a_value_of_1e308_is_refused() {
    let mut v = table_json();
    v["q"][0] = json!(1e308);
    assert!(load_table(&v).is_err());
    let mut v = table_json();
    v["config"]["initial_q"] = json!(-1e308);
    assert!(load_table(&v).is_err());
}

#[test]
fn learner_json_with_absurd_max_steps_is_refused() {
    let learner = MultiModeLearner::new(vec![Mode::new(0, table())]).unwrap();
    let mut saved = Vec::new();
    learner.save(&mut saved).unwrap();
    let mut v: Value = serde_json::from_slice(&saved).unwrap();
    assert!(MultiModeLearner::load(v.to_string().as_bytes()).is_ok());
    v["model"]["modes"][0]["max_steps"] = json!(u64::MAX);
    assert!(matches!(
        MultiModeLearner::load(v.to_string().as_bytes()),
        Err(PersistError::Invalid { .. })
    ));
    assert!(Mode::new(0, table()).with_max_steps(usize::MAX).is_err());
}

#[test]
fn learning_from_huge_rewards_is_refused_and_keeps_the_table_loadable() {
    let mut t = table();
    for reward in [f64::MAX, -1e300, 1e200] {
        assert!(
            t.learn(&Transition::new(vec![0.5], 1, reward, vec![0.5], false))
                .is_err()
        );
    }
    let mut saved = Vec::new();
    t.save(&mut saved).unwrap();
    assert_eq!(QTable::load(saved.as_slice()).unwrap(), t);
}

// ---------------------------------------------------------------------------
// eigen

fn bar_views(n: usize) -> (Vec<Mask>, Vec<f64>) {
    let angles = OrientationCoding::uniform_angles(n);
    let views = angles
        .iter()
        .map(|&a| {
            Mask::from_fn(17, 17, |x, y| {
                let (dx, dy) = (f64::from(x) - 8.0, f64::from(y) - 8.0);
                let u = a.cos() * dx + a.sin() * dy;
                let w = -a.sin() * dx + a.cos() * dy;
                u.abs() < 7.0 && w.abs() < 2.5 && !(u > 3.0 && w > 0.0)
            })
            .unwrap()
        })
        .collect();
    (views, angles)
}

fn trained() -> (Eigenspace, OrientationCoding) {
    let (views, angles) = bar_views(24);
    let config = EigenspaceConfig {
        components: 4,
        ..EigenspaceConfig::default()
    };
    let space = Eigenspace::train(&views, &config).unwrap();
    let projections: Vec<Vec<f64>> = views.iter().map(|v| space.project(v).unwrap()).collect();
    let coding =
        OrientationCoding::search(&projections, &angles, &CodingConfig::default()).unwrap();
    (space, coding)
}

#[test]
fn eigenspace_train_with_usize_max_components_is_a_typed_error() {
    // `components + 1` overflowed in the dev profile.
    let (views, _) = bar_views(8);
    for components in [usize::MAX, MAX_COMPONENTS + 1] {
        let config = EigenspaceConfig {
            components,
            ..EigenspaceConfig::default()
        };
        assert!(matches!(
            Eigenspace::train(&views, &config),
            Err(EigenError::TooMany { .. })
        ));
    }
}

#[test]
fn eigenspace_trained_on_samples_near_1e_minus_160_loads_back_or_is_refused() {
    // Returned a basis that its own load rejected as not orthonormal.
    let samples: Vec<Vec<f64>> = (0..12)
        .map(|i| {
            (0..20)
                .map(|j| 1e-160 * (((i * 7 + j * 13) % 17) as f64 - 8.0))
                .collect()
        })
        .collect();
    let config = EigenspaceConfig {
        components: 3,
        ..EigenspaceConfig::default()
    };
    match Eigenspace::train(&samples, &config) {
        Ok(space) => {
            let back = Eigenspace::from_json(&space.to_json().unwrap()).unwrap();
            assert!(
                back.project(&samples[0])
                    .unwrap()
                    .iter()
                    .all(|v| v.is_finite())
            );
        }
        Err(e) => assert!(
            matches!(
                e,
                EigenError::Unresolvable { .. } | EigenError::RankDeficient { .. }
            ),
            "{e}"
        ),
    }
    // The same samples scaled up train and load back.
    let scaled: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| s.iter().map(|v| v * 1e160).collect())
        .collect();
    let space = Eigenspace::train(&scaled, &config).unwrap();
    assert!(Eigenspace::from_json(&space.to_json().unwrap()).is_ok());
}

#[test]
fn eigenspace_json_with_u64_max_samples_is_refused() {
    let (space, _) = trained();
    let mut v: Value = serde_json::from_str(&space.to_json().unwrap()).unwrap();
    v["samples"] = json!(u64::MAX);
    assert!(matches!(
        Eigenspace::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
}

#[test]
fn eigenspace_json_with_a_mean_of_1e308_is_refused() {
    let (space, _) = trained();
    for mean in [1e308, -1e308] {
        let mut v: Value = serde_json::from_str(&space.to_json().unwrap()).unwrap();
        v["mean"][3] = json!(mean);
        assert!(matches!(
            Eigenspace::from_json(&v.to_string()),
            Err(EigenError::Corrupt(_))
        ));
    }
}

#[test]
fn eigenspace_json_with_10000_eigenvalues_is_refused_before_allocating() {
    // A 109 KB file with 10,000 eigenvalues peaked at 766 MiB.
    let n = 10_000;
    let eigenvalues: Vec<f64> = (0..n).map(|i| (n - i) as f64).collect();
    let json = json!({
        "dim": 1,
        "samples": n + 1,
        "mean": [0.0],
        "basis": vec![0.0; n],
        "eigenvalues": eigenvalues,
        "total_variance": 1e12,
    })
    .to_string();
    assert!(json.len() < 200_000);
    let (result, peak) = peak_bytes(|| Eigenspace::from_json(&json));
    assert!(matches!(result, Err(EigenError::Corrupt(_))));
    assert!(peak < 4 * MIB, "{peak} bytes");
}

#[test]
fn orientation_coding_json_with_u64_max_components_is_refused() {
    let (_, coding) = trained();
    let mut v: Value = serde_json::from_str(&coding.to_json().unwrap()).unwrap();
    v["components"] = json!(u64::MAX);
    if v["coding"].get("FirstComponents").is_some() {
        v["coding"]["FirstComponents"] = json!(u64::MAX);
    }
    assert!(matches!(
        OrientationCoding::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
}

#[test]
fn orientation_coding_json_with_a_table_entry_of_1e308_is_refused() {
    let (_, coding) = trained();
    let mut v: Value = serde_json::from_str(&coding.to_json().unwrap()).unwrap();
    v["table"][2][0] = json!(1e308);
    assert!(matches!(
        OrientationCoding::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
}

#[test]
fn orientation_coding_json_with_its_pairs_emptied_is_refused() {
    let (space, coding) = trained();
    let mut v: Value = serde_json::from_str(&coding.to_json().unwrap()).unwrap();
    v["pairs"] = json!([]);
    assert!(OrientationCoding::from_json(&v.to_string()).is_err());
    // The untouched coding loads back and decodes finitely.
    let back = OrientationCoding::from_json(&coding.to_json().unwrap()).unwrap();
    let (views, _) = bar_views(24);
    let p = space.project(&views[5]).unwrap();
    assert!(back.decode(&p).unwrap().angle.is_finite());
}

#[test]
fn orientation_coding_json_with_its_views_emptied_is_refused() {
    // An empty table made decode index out of bounds.
    let (_, coding) = trained();
    let mut v: Value = serde_json::from_str(&coding.to_json().unwrap()).unwrap();
    v["angles"] = json!([]);
    v["table"] = json!([]);
    assert!(OrientationCoding::from_json(&v.to_string()).is_err());
}

#[test]
fn projections_beyond_the_magnitude_limit_are_refused() {
    let (space, coding) = trained();
    let mut p = vec![0.5; space.components()];
    p[1] = 1e300;
    assert!(matches!(
        coding.encode(&p),
        Err(EigenError::OutOfRange { .. })
    ));
    assert!(matches!(
        space.reconstruct(&p),
        Err(EigenError::OutOfRange { .. })
    ));
    let huge = vec![1e200; space.dim()];
    assert!(matches!(
        space.project(&huge),
        Err(EigenError::OutOfRange { .. })
    ));
}

#[test]
fn orientation_search_with_u32_max_symmetry_returns_promptly() {
    // Found by the fuzz harness: the symmetry search counted down from
    // `max_symmetry`, about 4·10⁹ steps for u32::MAX.
    let (space, _) = trained();
    let (views, angles) = bar_views(24);
    let projections: Vec<Vec<f64>> = views.iter().map(|v| space.project(v).unwrap()).collect();
    let config = CodingConfig {
        max_symmetry: u32::MAX,
        ..CodingConfig::default()
    };
    let start = std::time::Instant::now();
    let coding = OrientationCoding::search(&projections, &angles, &config).unwrap();
    assert_eq!(coding.symmetry(), 1);
    assert!(start.elapsed().as_secs() < 5, "{:?}", start.elapsed());
}

// ---------------------------------------------------------------------------
// Issue 41: the saved models and entry points of servo, recognise and pick.

mod issue_41 {
    use super::{MIB, peak_bytes};
    use crate::toy_cell::{RED, Toy, coarse_samples, view};
    use eyeinhand::eigen::{EigenError, Eigenspace, EigenspaceConfig};
    use eyeinhand::image::{Rgb, RgbImage};
    use eyeinhand::nalgebra::{Isometry3, Point2, Vector2};
    use eyeinhand::persist::{Persist, PersistError};
    use eyeinhand::pick::{
        Clearance, CoarseMap, CoarseSample, MAX_COARSE_PIXEL, MAX_FINGER, MAX_OPEN_WIDTH,
        MAX_SLIDE, MAX_SYMMETRY, PartSkill, PickError, Picker,
    };
    use eyeinhand::recognise::{MAX_ENTRIES, RecogniseError, Recogniser, RecogniserConfig};
    use eyeinhand::servo::ibvs::GOAL_DEPTH_RANGE;
    use eyeinhand::servo::reinforce::{
        MAX_WARM_START_OFFSETS, MAX_WARM_START_SWEEPS, MIN_TOLERANCE_ANGLE, MIN_TOLERANCE_PX,
    };
    use eyeinhand::servo::{
        Calibration, CameraIntrinsics, EncoderConfig, HandCamera, IbvsConfig, IbvsServo,
        MAX_EPISODES, MAX_RUN_IMAGES, ReinforceConfig, ReinforceServo, ServoError, ServoLimits,
        State, StateEncoder, SupervisedConfig, SupervisedServo, WarmStartConfig,
    };
    use eyeinhand::vision::{MAX_MEAN_RADIUS, Mask, Preprocessor, VisionError, subpixel_area};
    use serde_json::{Value, json};
    use std::time::{Duration, Instant};

    fn supervised() -> (SupervisedServo, Toy) {
        let mut toy = Toy::new();
        let servo = SupervisedServo::teach(
            &mut toy,
            Preprocessor::default(),
            &SupervisedConfig::default(),
        )
        .unwrap();
        (servo, toy)
    }

    fn to_json<T: serde::Serialize>(value: &T) -> Value {
        serde_json::to_value(value).unwrap()
    }

    /// `payload` in the envelope that `T`'s `save` writes around it.
    fn enveloped<T: Persist>(payload: &Value) -> String {
        json!({ "format": "eyeinhand", "kind": T::KIND, "version": T::VERSION, "model": payload })
            .to_string()
    }

    /// Runs `f`, failing if it takes more than `seconds`.
    fn within<T>(seconds: u64, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        let took = start.elapsed();
        assert!(took < Duration::from_secs(seconds), "took {took:?}");
        out
    }

    fn invalid(e: &PickError) -> bool {
        matches!(e, PickError::Servo(ServoError::InvalidConfig { .. }))
    }

    #[test]
    fn clearance_beyond_its_limits_is_refused_before_any_work() {
        // A finger of 1e300 (or 1 km) passed validation and free_grasp never
        // returned; a slide of 1e300 panicked ("capacity overflow"); a
        // symmetry of u32::MAX asked for about 32 GiB.
        let (servo, mut toy) = supervised();
        let image = toy.grab().unwrap();
        let good = Clearance {
            finger: [0.004, 0.002],
            slide: 0.01,
            symmetry: 2,
        };
        assert!(good.free_grasp(&servo, &image, 0.03).unwrap().is_some());
        let bad = [
            Clearance {
                finger: [1e300, 0.002],
                ..good
            },
            Clearance {
                finger: [1e3, 0.002],
                ..good
            },
            Clearance {
                finger: [0.004, MAX_FINGER * 1.01],
                ..good
            },
            Clearance {
                slide: 1e300,
                ..good
            },
            Clearance {
                slide: MAX_SLIDE * 1.01,
                ..good
            },
            Clearance {
                symmetry: u32::MAX,
                ..good
            },
            Clearance {
                symmetry: MAX_SYMMETRY + 1,
                ..good
            },
            Clearance {
                symmetry: 0,
                ..good
            },
        ];
        for c in bad {
            let (result, peak) = peak_bytes(|| within(2, || c.free_grasp(&servo, &image, 0.03)));
            assert!(result.as_ref().is_err_and(invalid), "{c:?}: {result:?}");
            assert!(peak < MIB, "{c:?}: {peak} bytes");
            assert!(c.validate().is_err());
            assert!(serde_json::from_value::<Clearance>(to_json(&c)).is_err());
        }
        // At every limit at once the choice is bounded in time.
        let widest = Clearance {
            finger: [MAX_FINGER; 2],
            slide: MAX_SLIDE,
            symmetry: MAX_SYMMETRY,
        };
        within(10, || widest.free_grasp(&servo, &image, MAX_OPEN_WIDTH)).unwrap();
        assert_eq!(
            serde_json::from_value::<Clearance>(to_json(&good)).unwrap(),
            good
        );
    }

    #[test]
    fn free_grasp_with_an_opening_out_of_range_is_refused() {
        // `open_width: NaN` was accepted.
        let (servo, mut toy) = supervised();
        let image = toy.grab().unwrap();
        let c = Clearance {
            finger: [0.004, 0.002],
            slide: 0.0,
            symmetry: 2,
        };
        for w in [
            f64::NAN,
            f64::INFINITY,
            0.0,
            -0.03,
            MAX_OPEN_WIDTH * 1.01,
            1e300,
        ] {
            let result = c.free_grasp(&servo, &image, w);
            assert!(result.as_ref().is_err_and(invalid), "{w}: {result:?}");
        }
    }

    #[test]
    fn remaining_of_a_non_finite_state_is_an_error() {
        // Returned NaN for a State holding NaN.
        let (servo, _) = supervised();
        let goal = *servo.encoder().goal();
        assert_eq!(servo.remaining(&goal).unwrap(), [0.0; 4]);
        for (x, area, orientation) in [
            (f64::NAN, goal.area, 0.0),
            (goal.centroid.x, f64::NAN, 0.0),
            (goal.centroid.x, goal.area, f64::INFINITY),
            (f64::NEG_INFINITY, goal.area, 0.0),
        ] {
            let state = State {
                centroid: Point2::new(x, goal.centroid.y),
                area,
                orientation,
                ..goal
            };
            assert!(
                matches!(
                    servo.remaining(&state),
                    Err(ServoError::InvalidConfig { .. })
                ),
                "{state:?}"
            );
            assert!(!servo.at_goal(&state));
        }
    }

    #[test]
    fn supervised_servo_json_with_a_jacobian_entry_of_1e308_is_refused() {
        // Loaded, and then yielded ±inf.
        let (servo, _) = supervised();
        let mut saved = Vec::new();
        servo.save(&mut saved).unwrap();
        let v: Value = serde_json::from_slice(&saved).unwrap();
        assert_eq!(
            SupervisedServo::load(v.to_string().as_bytes()).unwrap(),
            servo
        );
        for (field, value) in [("jacobian", 1e308), ("jacobian", -1e308), ("bias", 1e308)] {
            let mut v = v.clone();
            v["model"][field][0] = json!(value);
            assert!(
                matches!(
                    SupervisedServo::load(v.to_string().as_bytes()),
                    Err(PersistError::Invalid { .. })
                ),
                "{field} {value}"
            );
        }
        let mut v = v.clone();
        v["model"]["limits"]["max_images"] = json!(MAX_RUN_IMAGES + 1);
        assert!(SupervisedServo::load(v.to_string().as_bytes()).is_err());
        let limits = ServoLimits {
            max_images: MAX_RUN_IMAGES + 1,
            ..*servo.limits()
        };
        assert!(servo.clone().set_limits(limits).is_err());
    }

    #[test]
    fn eigen_coded_encoder_json_with_a_grid_spacing_of_1e308_is_refused() {
        // Loaded, and then `encode` overflowed (dev).
        let mut toy = Toy::new();
        let config = EncoderConfig {
            axis_anisotropy: 1.0,
            ..EncoderConfig::default()
        };
        let encoder = StateEncoder::teach(&mut toy, Preprocessor::default(), &config).unwrap();
        let v = to_json(&encoder);
        assert!(v["model"].get("Eigen").is_some(), "not eigen-coded");
        assert_eq!(
            serde_json::from_value::<StateEncoder>(v.clone()).unwrap(),
            encoder
        );
        for spacing in [1e308, 1e30, f64::from(u32::MAX), 321.0, 0.0, -1.0] {
            let mut v = v.clone();
            v["model"]["Eigen"]["grid"]["spacing"] = json!(spacing);
            assert!(
                serde_json::from_value::<StateEncoder>(v).is_err(),
                "{spacing}"
            );
        }
        let mut v = v.clone();
        v["image_size"] = json!([1u32 << 16, 1u32 << 16]);
        assert!(serde_json::from_value::<StateEncoder>(v).is_err());
    }

    fn reinforce() -> (ReinforceServo, Toy) {
        let mut toy = Toy::new();
        let servo = ReinforceServo::teach(
            &mut toy,
            Preprocessor::default(),
            &EncoderConfig::default(),
            ReinforceConfig::default(),
        )
        .unwrap();
        (servo, toy)
    }

    #[test]
    fn warm_start_with_usize_max_sweeps_is_refused() {
        // Hung (dev: multiply overflow).
        let (mut servo, mut toy) = reinforce();
        // Teaching's mount-check sweep went out and back (the toy sums its
        // motions: up to 1e-18 left over); the refused warm starts must not
        // move from there.
        let taught = toy.pose;
        let bad = [
            WarmStartConfig {
                sweeps: usize::MAX,
                ..WarmStartConfig::default()
            },
            WarmStartConfig {
                sweeps: MAX_WARM_START_SWEEPS + 1,
                ..WarmStartConfig::default()
            },
            WarmStartConfig {
                translations: (1..=MAX_WARM_START_OFFSETS + 1)
                    .map(|i| 1e-4 * i as f64)
                    .collect(),
                ..WarmStartConfig::default()
            },
        ];
        for design in bad {
            assert!(design.validate().is_err());
            let result = within(2, || servo.warm_start(&mut toy, &design));
            assert!(
                matches!(result, Err(ServoError::InvalidConfig { .. })),
                "{result:?}"
            );
        }
        assert_eq!(toy.pose, taught, "nothing moved");
        assert!(WarmStartConfig::default().validate().is_ok());
    }

    #[test]
    fn reinforce_servo_json_with_absurd_tolerances_and_budgets_is_refused() {
        // Tolerances of 1e-300 and u64::MAX image and round budgets
        // loaded, and `run` was still going after 3,000 motions;
        // `episodes: u64::MAX` overflowed (dev).
        let (servo, _) = reinforce();
        let mut saved = Vec::new();
        servo.save(&mut saved).unwrap();
        let v: Value = serde_json::from_slice(&saved).unwrap();
        assert!(ReinforceServo::load(v.to_string().as_bytes()).is_ok());
        let edits: [(&str, Value); 9] = [
            ("tolerance_px", json!(1e-300)),
            ("tolerance_px", json!(MIN_TOLERANCE_PX / 2.0)),
            ("tolerance_angle", json!(1e-300)),
            ("tolerance_angle", json!(MIN_TOLERANCE_ANGLE / 2.0)),
            ("max_images", json!(u64::MAX)),
            ("max_images", json!(MAX_RUN_IMAGES + 1)),
            ("max_rounds", json!(u64::MAX)),
            ("max_steps", json!(u64::MAX)),
            ("max_steps", json!(MAX_RUN_IMAGES + 1)),
        ];
        for (field, value) in edits {
            let mut v = v.clone();
            v["model"]["config"][field] = value.clone();
            assert!(
                matches!(
                    ReinforceServo::load(v.to_string().as_bytes()),
                    Err(PersistError::Invalid { .. })
                ),
                "{field} = {value}"
            );
        }
        for episodes in [json!(u64::MAX), json!(MAX_EPISODES + 1)] {
            let mut v = v.clone();
            v["model"]["episodes"] = episodes;
            assert!(ReinforceServo::load(v.to_string().as_bytes()).is_err());
        }
        let mut v = v.clone();
        v["model"]["episodes"] = json!(MAX_EPISODES);
        assert!(ReinforceServo::load(v.to_string().as_bytes()).is_ok());
    }

    #[test]
    fn subpixel_area_refuses_a_radius_beyond_the_mean_filter_limit() {
        let image = RgbImage::from_fn(16, 16, |x, y| {
            if (4..12).contains(&x) && (4..12).contains(&y) {
                Rgb([200, 30, 30])
            } else {
                Rgb([110, 110, 110])
            }
        });
        let mask =
            Mask::from_fn(16, 16, |x, y| (5..11).contains(&x) && (5..11).contains(&y)).unwrap();
        assert!(subpixel_area(&image, &mask, 1).unwrap() > 30.0);
        for radius in [u32::MAX, MAX_MEAN_RADIUS + 1] {
            assert!(matches!(
                subpixel_area(&image, &mask, radius),
                Err(VisionError::InvalidParameter { name: "radius", .. })
            ));
        }
        // At the limit the work is two passes over the silhouette's window,
        // not (2r + 1)² taps a pixel (about 10¹⁰ here).
        let image = RgbImage::from_fn(640, 480, |x, y| {
            if (40..600).contains(&x) && (40..440).contains(&y) {
                Rgb([200, 30, 30])
            } else {
                Rgb([110, 110, 110])
            }
        });
        let mask = Mask::from_fn(640, 480, |x, y| {
            (42..598).contains(&x) && (42..438).contains(&y)
        })
        .unwrap();
        let area = within(5, || subpixel_area(&image, &mask, MAX_MEAN_RADIUS)).unwrap();
        assert!(area.is_finite() && area > 0.0, "{area}");
    }

    #[test]
    fn ibvs_with_a_goal_depth_outside_its_range_is_refused() {
        // `goal_depth: 1e-300` was accepted, and `run` never returned (the
        // pseudo-inverse of a non-finite matrix).
        let mask = Mask::from_fn(64, 48, |x, y| {
            (20..40).contains(&x) && (20..28).contains(&y)
        })
        .unwrap();
        let calibration = |goal_depth| Calibration {
            intrinsics: CameraIntrinsics {
                fx: 80.0,
                fy: 80.0,
                cx: 31.5,
                cy: 23.5,
            },
            hand_eye: Isometry3::identity(),
            goal_depth,
        };
        let make = |depth| {
            IbvsServo::from_goal_mask(
                Preprocessor::default(),
                calibration(depth),
                IbvsConfig::default(),
                &mask,
            )
        };
        assert!(make(0.07).is_ok());
        assert!(make(GOAL_DEPTH_RANGE.0).is_ok() && make(GOAL_DEPTH_RANGE.1).is_ok());
        for depth in [
            1e-300,
            1e300,
            GOAL_DEPTH_RANGE.0 / 2.0,
            GOAL_DEPTH_RANGE.1 * 2.0,
        ] {
            assert!(
                matches!(make(depth), Err(ServoError::InvalidConfig { .. })),
                "{depth}"
            );
        }
        let config = IbvsConfig {
            max_images: MAX_RUN_IMAGES + 1,
            ..IbvsConfig::default()
        };
        assert!(
            IbvsServo::from_goal_mask(Preprocessor::default(), calibration(0.07), config, &mask)
                .is_err()
        );
    }

    fn recogniser() -> Recogniser {
        let mut rec = Recogniser::new(RecogniserConfig::default()).unwrap();
        rec.teach(
            "bar",
            &[
                view(&[(RED, 20, 20, 40, 10)]),
                view(&[(RED, 60, 70, 40, 10)]),
            ],
        )
        .unwrap();
        rec
    }

    /// The payload of the saved recogniser.
    fn recogniser_json() -> Value {
        let mut saved = Vec::new();
        recogniser().save(&mut saved).unwrap();
        let v: Value = serde_json::from_slice(&saved).unwrap();
        v["model"].clone()
    }

    /// The saved recogniser with `n` entries, all of one colour.
    fn with_entries(n: usize) -> Value {
        let mut v = recogniser_json();
        let entry = v["entries"][0].clone();
        v["entries"] = (0..n)
            .map(|i| {
                let mut e = entry.clone();
                e["name"] = json!(format!("bar {i}"));
                e["mean"]["length"] = json!(10.0 + i as f64 * 0.25);
                e
            })
            .collect();
        v
    }

    #[test]
    fn recogniser_json_with_6000_entries_of_one_colour_is_refused() {
        // Loaded (1.5 MB), then each `recognise` took over 10 s.
        let json = with_entries(6000).to_string();
        let file = enveloped::<Recogniser>(&with_entries(6000));
        let result = within(2, || Recogniser::load(file.as_bytes()));
        assert!(
            matches!(result, Err(PersistError::Invalid { .. })),
            "{result:?}"
        );
        assert!(serde_json::from_str::<Recogniser>(&json).is_err());
        // At the limit, one recognise of a busy table is bounded in time.
        let file = enveloped::<Recogniser>(&with_entries(MAX_ENTRIES));
        let rec = Recogniser::load(file.as_bytes()).unwrap();
        let table = view(&[
            (RED, 10, 10, 60, 10),
            (RED, 10, 20, 60, 10),
            (RED, 80, 40, 50, 12),
            (RED, 30, 80, 40, 10),
        ]);
        within(10, || rec.recognise(&table)).unwrap();
        // Teaching stops there too.
        let mut rec = rec;
        assert!(matches!(
            rec.teach("one more", &[view(&[(RED, 20, 20, 40, 10)])]),
            Err(RecogniseError::BadTeaching { .. })
        ));
    }

    #[test]
    fn deserialising_a_recogniser_checks_what_load_checks() {
        // serde skipped the checks of `Recogniser::load`: `ratio_floor: 0`
        // gave NaN confidences.
        let v = recogniser_json();
        assert_eq!(
            serde_json::from_value::<Recogniser>(v.clone()).unwrap(),
            recogniser()
        );
        let edits: [(&[&str], Value); 6] = [
            (&["config", "ratio_floor"], json!(0.0)),
            (&["config", "accept"], json!(-1.0)),
            (&["entries", "0", "colour", "tolerance"], json!(0.0)),
            (&["entries", "0", "mean", "length"], json!(-3.0)),
            (&["entries", "0", "spread", "fill"], json!(-0.5)),
            (&["entries", "0", "views"], json!(0)),
        ];
        for (path, value) in edits {
            let mut v = v.clone();
            let mut at = &mut v;
            for key in path {
                at = match key.parse::<usize>() {
                    Ok(i) => &mut at[i],
                    Err(_) => &mut at[*key],
                };
            }
            *at = value;
            assert!(
                serde_json::from_value::<Recogniser>(v.clone()).is_err(),
                "{path:?}"
            );
            assert!(Recogniser::load(enveloped::<Recogniser>(&v).as_bytes()).is_err());
        }
        let mut v = v.clone();
        let entry = v["entries"][0].clone();
        v["entries"] = json!([entry.clone(), entry]);
        assert!(
            serde_json::from_value::<Recogniser>(v).is_err(),
            "a name twice"
        );
    }

    #[test]
    fn coarse_map_samples_of_1e308_are_refused_and_far_pixels_map_to_none() {
        // A sample of 1e308 loaded and then yielded ±inf.
        let good = coarse_samples();
        let map = CoarseMap::fit(&good).unwrap();
        for (pixel, motion) in [
            (Point2::new(1e308, 20.0), Vector2::new(0.02, -0.01)),
            (Point2::new(10.0, -1e308), Vector2::new(0.02, -0.01)),
            (Point2::new(10.0, 20.0), Vector2::new(1e308, 0.0)),
            (Point2::new(MAX_COARSE_PIXEL * 2.0, 20.0), Vector2::zeros()),
        ] {
            let mut s = good.clone();
            s[0] = CoarseSample { pixel, motion };
            assert!(matches!(CoarseMap::fit(&s), Err(PickError::CoarseMap(_))));
            let mut v = to_json(&map);
            v["samples"] = to_json(&s);
            assert!(CoarseMap::load(enveloped::<CoarseMap>(&v).as_bytes()).is_err());
        }
        for p in [1e300, -1e308, MAX_COARSE_PIXEL * 1.5, f64::NAN] {
            assert_eq!(map.motion(Point2::new(p, 0.0)), None, "{p}");
        }
        let far = map
            .motion(Point2::new(MAX_COARSE_PIXEL, -MAX_COARSE_PIXEL))
            .unwrap();
        assert!(far.iter().all(|v| v.is_finite()));
    }

    fn skill() -> PartSkill {
        let mut toy = Toy::new();
        PartSkill::teach(
            &mut toy,
            "bar",
            &SupervisedConfig::default(),
            0.05,
            0.02,
            0.03,
        )
        .unwrap()
    }

    #[test]
    fn part_skill_and_picker_json_check_what_teach_and_with_clearance_check() {
        // `PartSkill`'s deserialisation skipped the checks `teach` makes, a
        // `PartSkill` or `Picker` file carrying a 1e300 finger loaded and
        // then `pick` never returned; `Picker` had no load of its own.
        let skill = skill();
        let clearance = Clearance {
            finger: [0.004, 0.002],
            slide: 0.0,
            symmetry: 2,
        };
        let skill = skill.with_clearance(clearance).unwrap();
        let picker = Picker {
            recogniser: recogniser(),
            map: CoarseMap::fit(&coarse_samples()).unwrap(),
            skills: vec![skill.clone()],
        };
        let mut saved = Vec::new();
        picker.save(&mut saved).unwrap();
        assert_eq!(Picker::load(saved.as_slice()).unwrap(), picker);
        let file: Value = serde_json::from_slice(&saved).unwrap();
        let v = file["model"].clone();
        let edits: [(&str, Value); 9] = [
            ("open_width", json!(f64::NAN)),
            ("open_width", json!(0.0)),
            ("open_width", json!(MAX_OPEN_WIDTH * 2.0)),
            ("descend", json!(1e300)),
            ("approach_height", json!(-1e300)),
            (
                "clearance",
                json!({ "finger": [1e300, 0.002], "slide": 0.0, "symmetry": 2 }),
            ),
            (
                "clearance",
                json!({ "finger": [0.004, 0.002], "slide": 1e300, "symmetry": 2 }),
            ),
            (
                "clearance",
                json!({ "finger": [0.004, 0.002], "slide": 0.0, "symmetry": u32::MAX }),
            ),
            // The axis coding repeats twice a turn, not four times.
            (
                "clearance",
                json!({ "finger": [0.004, 0.002], "slide": 0.0, "symmetry": 4 }),
            ),
        ];
        for (field, value) in edits {
            let mut v = v.clone();
            v["skills"][0][field] = value.clone();
            assert!(
                matches!(
                    Picker::load(enveloped::<Picker>(&v).as_bytes()),
                    Err(PersistError::Invalid { .. })
                ),
                "{field} = {value}"
            );
            assert!(
                serde_json::from_value::<PartSkill>(v["skills"][0].clone()).is_err(),
                "{field} = {value}"
            );
        }
        let mut v = v.clone();
        v["recogniser"]["config"]["ratio_floor"] = json!(0.0);
        assert!(Picker::load(enveloped::<Picker>(&v).as_bytes()).is_err());
        let mut toy = Toy::new();
        for (approach, descend, open) in [
            (f64::NAN, 0.02, 0.03),
            (0.05, 1e300, 0.03),
            (0.05, 0.02, f64::NAN),
            (0.05, 0.02, -0.03),
        ] {
            let taught = PartSkill::teach(
                &mut toy,
                "bar",
                &SupervisedConfig::default(),
                approach,
                descend,
                open,
            );
            assert!(taught.as_ref().is_err_and(invalid), "{taught:?}");
        }
    }

    #[test]
    fn nine_identical_dense_samples_have_zero_variance_as_masks_do() {
        // With `allow_duplicates` they trained to an eigenvalue of 3.9e-31
        // (rounding noise), where the same samples as masks were refused.
        let sample: Vec<f64> = (0..25).map(|j| 0.1 * j as f64 + 0.7 / 3.0).collect();
        let config = EigenspaceConfig {
            components: 2,
            allow_duplicates: true,
            ..EigenspaceConfig::default()
        };
        let dense = vec![sample.clone(); 9];
        assert!(matches!(
            Eigenspace::train(&dense, &config),
            Err(EigenError::ZeroVariance)
        ));
        let mask = Mask::from_fn(5, 5, |x, y| (x + 2 * y) % 3 == 0).unwrap();
        assert!(matches!(
            Eigenspace::train(&vec![mask; 9], &config),
            Err(EigenError::ZeroVariance)
        ));
        // A real variance far below the samples' size still trains.
        let varied: Vec<Vec<f64>> = (0..9)
            .map(|i| {
                let mut s = sample.clone();
                s[i] += 1e-6;
                s[(i + 3) % 25] -= 1e-6 * i as f64;
                s
            })
            .collect();
        assert!(Eigenspace::train(&varied, &config).is_ok());
    }
}
