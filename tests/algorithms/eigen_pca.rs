//! The eigenspace (paper §5.2) against a dense SVD of the centred data.

use crate::shapes;

use eyeinhand::eigen::{EigenError, Eigenspace, EigenspaceConfig, MAX_SAMPLE_MAGNITUDE};
use eyeinhand::vision::Mask;
use nalgebra::DMatrix;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shapes::{Camera, Shape};

fn config(components: usize) -> EigenspaceConfig {
    EigenspaceConfig {
        components,
        ..Default::default()
    }
}

/// k samples of m values with a decaying spectrum: a sum of 12 random
/// patterns with weights 1, 0.7, 0.7², … plus a little noise.
fn structured(k: usize, m: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let patterns: Vec<Vec<f64>> = (0..12)
        .map(|_| (0..m).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    (0..k)
        .map(|_| {
            let w: Vec<f64> = (0..12)
                .map(|r| 0.7f64.powi(r) * rng.random_range(-1.0..1.0))
                .collect();
            (0..m)
                .map(|p| {
                    0.5 + (0..12).map(|r| w[r] * patterns[r][p]).sum::<f64>()
                        + 1e-3 * rng.random_range(-1.0..1.0)
                })
                .collect()
        })
        .collect()
}

struct Reference {
    /// Principal axes as rows, by decreasing variance.
    axes: DMatrix<f64>,
    /// Covariance eigenvalues σ²/k.
    eigenvalues: Vec<f64>,
}

fn reference(samples: &[Vec<f64>]) -> Reference {
    let (k, m) = (samples.len(), samples[0].len());
    let mut x = DMatrix::from_fn(k, m, |i, p| samples[i][p]);
    for p in 0..m {
        let mu = x.column(p).mean();
        x.column_mut(p).add_scalar_mut(-mu);
    }
    let svd = x.svd(false, true);
    let vt = svd.v_t.unwrap();
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    Reference {
        axes: DMatrix::from_fn(order.len(), m, |r, p| vt[(order[r], p)]),
        eigenvalues: order
            .iter()
            .map(|&i| svd.singular_values[i].powi(2) / k as f64)
            .collect(),
    }
}

/// Sine of the largest principal angle between span(ours) and the first l
/// reference axes: ‖(I − WWᵀ)U‖₂, accurate for tiny angles where acos of
/// the cosines is not.
fn largest_principal_angle_sine(space: &Eigenspace, reference: &Reference) -> f64 {
    let l = space.components();
    let m = space.dim();
    let u = DMatrix::from_fn(m, l, |p, c| space.component(c).unwrap()[p]);
    let w = reference.axes.rows(0, l).transpose();
    let residual = &u - &w * (w.transpose() * &u);
    residual.svd(false, false).singular_values.max()
}

/// l in 2..=max with the largest relative spectral gap, so that the
/// reference subspace is well defined.
fn well_separated_l(reference: &Reference, max: usize) -> usize {
    let e = &reference.eigenvalues;
    (2..=max)
        .max_by(|&a, &b| ((e[a - 1] - e[a]) / e[0]).total_cmp(&((e[b - 1] - e[b]) / e[0])))
        .unwrap()
}

fn check_against_reference<S: eyeinhand::eigen::Sample>(
    samples: &[S],
    as_f64: &[Vec<f64>],
    max_l: usize,
) {
    let reference = reference(as_f64);
    let l = well_separated_l(&reference, max_l);
    let space = Eigenspace::train(samples, &config(l)).unwrap();
    let sine = largest_principal_angle_sine(&space, &reference);
    assert!(sine < 1e-8, "principal angle {sine:e} with l = {l}");
    for (i, (ours, theirs)) in space
        .eigenvalues()
        .iter()
        .zip(&reference.eigenvalues)
        .enumerate()
    {
        let rel = (ours - theirs).abs() / theirs;
        assert!(rel < 1e-8, "eigenvalue {i}: {ours} vs {theirs} ({rel:e})");
    }
    let total: f64 = reference.eigenvalues.iter().sum();
    assert!((space.total_variance() - total).abs() <= 1e-10 * total);
}

#[test]
fn grey_subspace_equals_dense_svd() {
    let samples = structured(40, 900, 1);
    check_against_reference(&samples, &samples, 8);
}

#[test]
fn grey_shape_views_equal_dense_svd() {
    let camera = Camera::new(32);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let samples: Vec<Vec<f64>> = (0..30)
        .map(|_| camera.grey(Shape::L, rng.random_range(0.0..std::f64::consts::TAU)))
        .collect();
    check_against_reference(&samples, &samples, 8);
}

#[test]
fn mask_subspace_equals_dense_svd() {
    let camera = Camera::new(32);
    // Irregular angles, at least 9° apart so that no two masks coincide.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let masks: Vec<Mask> = shapes::turn(30)
        .iter()
        .map(|a| camera.mask(Shape::L, a + rng.random_range(0.0..0.05)))
        .collect();
    let as_f64: Vec<Vec<f64>> = masks
        .iter()
        .map(|m| m.as_slice().iter().map(|&v| f64::from(v)).collect())
        .collect();
    check_against_reference(&masks, &as_f64, 8);
}

#[test]
fn packed_and_dense_routes_agree() {
    let camera = Camera::new(24);
    let masks: Vec<Mask> = shapes::turn(24)
        .iter()
        .map(|&a| camera.mask(Shape::L, a + 0.01))
        .collect();
    let dense: Vec<Vec<f64>> = masks
        .iter()
        .map(|m| m.as_slice().iter().map(|&v| f64::from(v)).collect())
        .collect();
    let a = Eigenspace::train(&masks, &config(6)).unwrap();
    let b = Eigenspace::train(&dense, &config(6)).unwrap();
    for (x, y) in a.eigenvalues().iter().zip(b.eigenvalues()) {
        assert!((x - y).abs() <= 1e-10 * x, "{x} vs {y}");
    }
    let pa = a.project(&masks[5]).unwrap();
    let pb = b.project(&dense[5]).unwrap();
    // Components may differ in sign only where degenerate pairs rotate; the
    // reconstructions agree regardless.
    let ra = a.reconstruct(&pa).unwrap();
    let rb = b.reconstruct(&pb).unwrap();
    let diff = ra
        .iter()
        .zip(&rb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-8, "{diff}");
}

#[test]
fn reconstruction_error_decreases_with_l() {
    let samples = structured(30, 400, 4);
    let mut previous = f64::INFINITY;
    for l in 1..=12 {
        let space = Eigenspace::train(&samples, &config(l)).unwrap();
        let error: f64 = samples
            .iter()
            .map(|s| space.reconstruction_error(s).unwrap())
            .sum();
        assert!(error < previous, "l = {l}: {error} not below {previous}");
        // The residual is the variance of the components left out.
        let kept: f64 = space.eigenvalues().iter().sum();
        let left = (space.total_variance() - kept) * samples.len() as f64;
        assert!((error - left).abs() <= 1e-8 * space.total_variance() * 30.0);
        previous = error;
    }
}

#[test]
fn basis_is_orthonormal() {
    let samples = structured(25, 300, 5);
    let space = Eigenspace::train(&samples, &config(10)).unwrap();
    for i in 0..10 {
        for j in 0..10 {
            let (a, b) = (space.component(i).unwrap(), space.component(j).unwrap());
            let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((dot - want).abs() < 1e-10, "a{i}·a{j} = {dot}");
        }
    }
    assert!(space.component(10).is_none());
}

#[test]
fn bad_training_input_gives_typed_errors() {
    let samples = structured(5, 50, 6);
    assert_eq!(
        Eigenspace::train(&samples, &config(5)).unwrap_err(),
        EigenError::TooFewSamples {
            given: 5,
            needed: 6
        }
    );
    assert!(matches!(
        Eigenspace::train(&samples, &config(0)),
        Err(EigenError::Empty { .. })
    ));
    let mut dup = samples.clone();
    dup[3] = dup[1].clone();
    assert_eq!(
        Eigenspace::train(&dup, &config(2)).unwrap_err(),
        EigenError::DuplicateSamples {
            first: 1,
            second: 3
        }
    );
    // Allowed duplicates still train while enough rank remains, but not
    // past it.
    let allow = EigenspaceConfig {
        components: 3,
        allow_duplicates: true,
        ..Default::default()
    };
    let space = Eigenspace::train(&dup, &allow).unwrap();
    assert!(
        space
            .eigenvalues()
            .iter()
            .all(|e| e.is_finite() && *e > 0.0)
    );
    let too_many = EigenspaceConfig {
        components: 4,
        ..allow
    };
    assert_eq!(
        Eigenspace::train(&dup, &too_many).unwrap_err(),
        EigenError::RankDeficient {
            requested: 4,
            rank: 3
        }
    );
    let same = vec![vec![0.25; 50]; 6];
    assert_eq!(
        Eigenspace::train(&same, &config(2)).unwrap_err(),
        EigenError::ZeroVariance
    );
    let same_masks = vec![Mask::from_fn(8, 8, |x, _| x < 3).unwrap(); 6];
    assert_eq!(
        Eigenspace::train(&same_masks, &config(2)).unwrap_err(),
        EigenError::ZeroVariance
    );
    let mut nan = samples.clone();
    nan[2][7] = f64::NAN;
    assert_eq!(
        Eigenspace::train(&nan, &config(2)).unwrap_err(),
        EigenError::NonFinite {
            index: 2,
            position: 7
        }
    );
    let mut short = samples.clone();
    short[4].pop();
    assert_eq!(
        Eigenspace::train(&short, &config(2)).unwrap_err(),
        EigenError::SizeMismatch {
            index: 4,
            expected: 50,
            actual: 49
        }
    );
    let empty: Vec<Vec<f64>> = vec![Vec::new(); 4];
    assert!(matches!(
        Eigenspace::train(&empty, &config(2)),
        Err(EigenError::Empty { .. })
    ));
    let bad_tol = EigenspaceConfig {
        rank_tolerance: f64::NAN,
        ..config(2)
    };
    assert!(matches!(
        Eigenspace::train(&samples, &bad_tol),
        Err(EigenError::InvalidParameter {
            name: "rank_tolerance",
            ..
        })
    ));
}

#[test]
fn bad_projection_input_gives_typed_errors() {
    let samples = structured(10, 64, 7);
    let space = Eigenspace::train(&samples, &config(3)).unwrap();
    assert!(matches!(
        space.project(&vec![0.0; 63]),
        Err(EigenError::SizeMismatch {
            expected: 64,
            actual: 63,
            ..
        })
    ));
    let mut nan = samples[0].clone();
    nan[9] = f64::INFINITY;
    assert!(matches!(
        space.project(&nan),
        Err(EigenError::NonFinite { position: 9, .. })
    ));
    assert!(matches!(
        space.reconstruct(&[1.0, 2.0]),
        Err(EigenError::SizeMismatch { .. })
    ));
    assert!(matches!(
        space.reconstruct(&[1.0, f64::NAN, 2.0]),
        Err(EigenError::NonFinite { .. })
    ));
    let mut out = [0.0; 2];
    assert!(space.project_into(&samples[0], &mut out).is_err());
    // Huge but finite input within MAX_SAMPLE_MAGNITUDE stays finite;
    // beyond it, it is a typed error.
    let big = vec![MAX_SAMPLE_MAGNITUDE; 64];
    assert!(space.project(&big).unwrap().iter().all(|v| v.is_finite()));
    assert!(matches!(
        space.project(&vec![1e150; 64]),
        Err(EigenError::OutOfRange { position: 0, .. })
    ));
}

#[test]
fn save_load_roundtrip_and_corrupt_files() {
    let samples = structured(12, 80, 8);
    let space = Eigenspace::train(&samples, &config(4)).unwrap();
    let json = space.to_json().unwrap();
    let back = Eigenspace::from_json(&json).unwrap();
    assert_eq!(back, space);
    assert_eq!(
        back.project(&samples[3]).unwrap(),
        space.project(&samples[3]).unwrap()
    );

    assert!(matches!(
        Eigenspace::from_json(&json[..json.len() / 2]),
        Err(EigenError::Corrupt(_))
    ));
    assert!(matches!(
        Eigenspace::from_json("{}"),
        Err(EigenError::Corrupt(_))
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["basis"][0] = serde_json::json!(7.5);
    assert!(matches!(
        Eigenspace::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["mean"].as_array_mut().unwrap().pop();
    assert!(matches!(
        Eigenspace::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["eigenvalues"][0] = serde_json::json!(-1.0);
    assert!(matches!(
        Eigenspace::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
}

/// Naive reference of the projection: `aᵢ·(x − μ)` one component at a time.
fn naive_projection(space: &Eigenspace, x: &[f64]) -> Vec<f64> {
    (0..space.components())
        .map(|c| {
            let a = space.component(c).unwrap();
            x.iter()
                .zip(space.mean())
                .zip(&a)
                .map(|((v, mu), a)| (v - mu) * a)
                .sum()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn projection_equals_naive(seed in any::<u64>(), query in prop::collection::vec(-2.0f64..2.0, 120)) {
        let samples = structured(10, 120, seed);
        let space = Eigenspace::train(&samples, &config(4)).unwrap();
        let fast = space.project(&query).unwrap();
        let naive = naive_projection(&space, &query);
        for (a, b) in fast.iter().zip(&naive) {
            prop_assert!((a - b).abs() <= 64.0 * f64::EPSILON * 120.0 * 4.0);
        }
    }

    #[test]
    fn mask_projection_equals_naive(
        bits in prop::collection::vec(prop::collection::vec(0u8..2, 100), 8),
        query in prop::collection::vec(0u8..2, 100),
    ) {
        let masks: Vec<Mask> = bits.into_iter().map(|b| Mask::from_vec(10, 10, b).unwrap()).collect();
        let allow = EigenspaceConfig { components: 2, allow_duplicates: true, ..Default::default() };
        // Random masks may be rank-deficient; those are typed errors.
        if let Ok(space) = Eigenspace::train(&masks, &allow) {
            let q = Mask::from_vec(10, 10, query).unwrap();
            let x: Vec<f64> = q.as_slice().iter().map(|&v| f64::from(v)).collect();
            let fast = space.project(&q).unwrap();
            let naive = naive_projection(&space, &x);
            for (a, b) in fast.iter().zip(&naive) {
                prop_assert!((a - b).abs() <= 1e-12 * 100.0);
            }
        }
    }
}
