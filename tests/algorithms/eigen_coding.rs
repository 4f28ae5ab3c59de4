//! Orientation coding (paper §5.3–5.5) on synthetic manifolds and on
//! rotation sequences of rasterised parts.

use crate::shapes;

use eyeinhand::eigen::{
    Coding, CodingConfig, EigenError, Eigenspace, EigenspaceConfig, OrientationCoding,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shapes::{Camera, Shape};
use std::f64::consts::TAU;

/// Projections whose components are (cos hθ, sin hθ) pairs of the given
/// harmonics, in order.
fn harmonics(angles: &[f64], hs: &[f64]) -> Vec<Vec<f64>> {
    angles
        .iter()
        .map(|&a| {
            hs.iter()
                .flat_map(|&h| [(h * a).cos(), (h * a).sin()])
                .collect()
        })
        .collect()
}

fn circular_error(a: f64, b: f64, modulo: f64) -> f64 {
    let d = (a - b).rem_euclid(modulo);
    d.min(modulo - d)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn single_period_pair_is_preferred_and_lowest() {
    let angles = OrientationCoding::uniform_angles(72);
    // Pair (0,1) turns twice, pair (2,3) once, pair (4,5) once again.
    let p = harmonics(&angles, &[2.0, 1.0, 1.0]);
    let coding = OrientationCoding::search(&p, &angles, &CodingConfig::default()).unwrap();
    match coding.coding() {
        Coding::SinglePair(pair) => {
            assert_eq!((pair.first, pair.second, pair.period), (2, 3, Some(1)))
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(coding.code_len(), 1);
    assert_eq!(coding.symmetry(), 1);
    let found = coding
        .pairs()
        .iter()
        .find(|q| (q.first, q.second) == (0, 1))
        .unwrap();
    assert_eq!(found.period, Some(2));
}

#[test]
fn coprime_pairs_decode_uniquely() {
    let angles = OrientationCoding::uniform_angles(72);
    let p = harmonics(&angles, &[2.0, 3.0]);
    let coding = OrientationCoding::search(&p, &angles, &CodingConfig::default()).unwrap();
    let Coding::CoprimePairs(a, b) = *coding.coding() else {
        panic!("{:?}", coding.coding());
    };
    assert_eq!(((a.first, a.second), (b.first, b.second)), ((0, 1), (2, 3)));
    assert_eq!((a.period, b.period), (Some(2), Some(3)));
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..100 {
        let truth = rng.random_range(0.0..TAU);
        let view = harmonics(&[truth], &[2.0, 3.0]).remove(0);
        let e = coding.decode(&view).unwrap();
        assert!(
            circular_error(e.angle, truth, TAU) < 0.01,
            "{truth} -> {}",
            e.angle
        );
        assert!((0.0..TAU).contains(&e.angle));
    }
}

#[test]
fn no_circular_structure_falls_back_to_first_components() {
    let angles = OrientationCoding::uniform_angles(40);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let p: Vec<Vec<f64>> = (0..40)
        .map(|_| (0..4).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    let coding = OrientationCoding::search(&p, &angles, &CodingConfig::default()).unwrap();
    assert_eq!(*coding.coding(), Coding::FirstComponents(4));
    assert_eq!(coding.encode(&p[3]).unwrap(), p[3]);
    // The manifold's own points decode to their angles.
    for (v, a) in p.iter().zip(&angles) {
        assert!(circular_error(coding.decode(v).unwrap().angle, *a, TAU) < 1e-12);
    }
}

#[test]
fn harmonic_manifold_symmetry_is_detected() {
    let angles = OrientationCoding::uniform_angles(72);
    // Harmonics 3 and 6 only: the manifold repeats every 120°.
    let p = harmonics(&angles, &[3.0, 6.0]);
    let coding = OrientationCoding::search(&p, &angles, &CodingConfig::default()).unwrap();
    assert_eq!(coding.symmetry(), 3);
    assert!(matches!(coding.coding(), Coding::SinglePair(q) if q.period == Some(3)));
    let truth = 1.0;
    let e = coding.decode(&harmonics(&[truth], &[3.0, 6.0])[0]).unwrap();
    assert!((e.modulo - TAU / 3.0).abs() < 1e-15);
    assert!(circular_error(e.angle, truth, e.modulo) < 0.01);
}

/// Trains an eigenspace and a coding on 72 views at 5° of a part.
fn train(shape: Shape, grey: bool) -> (Camera, Eigenspace, OrientationCoding) {
    let camera = Camera::new(64);
    let angles = shapes::turn(72);
    let config = EigenspaceConfig {
        components: 8,
        allow_duplicates: true,
        ..Default::default()
    };
    let (space, projections) = if grey {
        let views: Vec<Vec<f64>> = angles.iter().map(|&a| camera.grey(shape, a)).collect();
        let space = Eigenspace::train(&views, &config).unwrap();
        let p: Vec<Vec<f64>> = views.iter().map(|v| space.project(v).unwrap()).collect();
        (space, p)
    } else {
        let views: Vec<_> = angles.iter().map(|&a| camera.mask(shape, a)).collect();
        let space = Eigenspace::train(&views, &config).unwrap();
        let p: Vec<Vec<f64>> = views.iter().map(|v| space.project(v).unwrap()).collect();
        (space, p)
    };
    let coding =
        OrientationCoding::search(&projections, &angles, &CodingConfig::default()).unwrap();
    (camera, space, coding)
}

/// Median decoding error, in degrees, of views half-way between the
/// training angles.
fn median_error_between_views(shape: Shape, grey: bool) -> f64 {
    let (camera, space, coding) = train(shape, grey);
    let errors: Vec<f64> = shapes::turn(72)
        .iter()
        .map(|&a| {
            let truth = a + 2.5f64.to_radians();
            let p = if grey {
                space.project(&camera.grey(shape, truth)).unwrap()
            } else {
                space.project(&camera.mask(shape, truth)).unwrap()
            };
            let e = coding.decode(&p).unwrap();
            circular_error(e.angle, truth, e.modulo).to_degrees()
        })
        .collect();
    median(errors)
}

#[test]
fn asymmetric_part_decodes_within_one_degree() {
    let (_, _, coding) = train(Shape::L, true);
    assert_eq!(coding.symmetry(), 1);
    assert!(
        !matches!(coding.coding(), Coding::FirstComponents(_)),
        "{:?}",
        coding.coding()
    );
    let grey = median_error_between_views(Shape::L, true);
    assert!(grey < 1.0, "grey crops: median error {grey}°");
    let mask = median_error_between_views(Shape::L, false);
    assert!(mask < 1.0, "masks: median error {mask}°");
}

#[test]
fn symmetric_parts_are_reported_as_such() {
    for shape in [Shape::SquareWithHole, Shape::ThreeHoleSlat, Shape::Bolt] {
        let (_, _, coding) = train(shape, true);
        assert_eq!(
            coding.symmetry(),
            shape.symmetry(),
            "{}: {:?}",
            shape.name(),
            coding.pairs()
        );
        assert!((coding.modulo() - TAU / f64::from(shape.symmetry())).abs() < 1e-15);
        let error = median_error_between_views(shape, true);
        assert!(
            error < 1.0,
            "{}: median error {error}° modulo {}°",
            shape.name(),
            360 / shape.symmetry()
        );
    }
}

#[test]
fn bad_input_gives_typed_errors() {
    let angles = OrientationCoding::uniform_angles(12);
    let p = harmonics(&angles, &[1.0]);
    let cfg = CodingConfig::default();
    assert!(matches!(
        OrientationCoding::search(&p[..3], &angles[..3], &cfg),
        Err(EigenError::TooFewSamples { .. })
    ));
    assert!(matches!(
        OrientationCoding::search(&p, &angles[..11], &cfg),
        Err(EigenError::SizeMismatch { .. })
    ));
    let mut backwards = angles.clone();
    backwards.swap(2, 3);
    assert!(matches!(
        OrientationCoding::search(&p, &backwards, &cfg),
        Err(EigenError::InvalidParameter { name: "angles", .. })
    ));
    let mut wide = angles.clone();
    wide[11] = TAU + 0.1;
    assert!(OrientationCoding::search(&p, &wide, &cfg).is_err());
    let mut nan = p.clone();
    nan[4][1] = f64::NAN;
    assert!(matches!(
        OrientationCoding::search(&nan, &angles, &cfg),
        Err(EigenError::NonFinite {
            index: 4,
            position: 1
        })
    ));
    let one = CodingConfig {
        components: Some(1),
        ..Default::default()
    };
    assert!(OrientationCoding::search(&p, &angles, &one).is_err());
    let coding = OrientationCoding::search(&p, &angles, &cfg).unwrap();
    assert!(matches!(
        coding.encode(&[1.0]),
        Err(EigenError::SizeMismatch { .. })
    ));
    assert!(matches!(
        coding.decode(&[f64::NAN, 0.0]),
        Err(EigenError::NonFinite { .. })
    ));
    // The origin has no angle, but decodes to a finite one rather than NaN.
    assert!(coding.decode(&[0.0, 0.0]).unwrap().angle.is_finite());
}

#[test]
fn save_load_roundtrip_and_corrupt_files() {
    let angles = OrientationCoding::uniform_angles(72);
    let p = harmonics(&angles, &[2.0, 3.0]);
    let coding = OrientationCoding::search(&p, &angles, &CodingConfig::default()).unwrap();
    let json = coding.to_json().unwrap();
    let back = OrientationCoding::from_json(&json).unwrap();
    assert_eq!(back, coding);
    assert_eq!(back.decode(&p[7]).unwrap(), coding.decode(&p[7]).unwrap());
    assert!(matches!(
        OrientationCoding::from_json(&json[..20]),
        Err(EigenError::Corrupt(_))
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["symmetry"] = serde_json::json!(0);
    assert!(matches!(
        OrientationCoding::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["table"].as_array_mut().unwrap().pop();
    assert!(matches!(
        OrientationCoding::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["angles"][3] = serde_json::json!(-5.0);
    assert!(matches!(
        OrientationCoding::from_json(&v.to_string()),
        Err(EigenError::Corrupt(_))
    ));
}
