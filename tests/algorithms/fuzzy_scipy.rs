//! Basis values and derivatives against SciPy's `scipy.interpolate.BSpline`
//! for the same clamped knots and order (fixture made by
//! `tests/fixtures/bspline_scipy.py`; see its docstring to regenerate).

use eyeinhand::fuzzy::BSplineBasis;
use serde_json::Value;

const FIXTURE: &str = include_str!("../fixtures/bspline_scipy.json");

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("array").iter().map(numbers).collect()
}

#[test]
fn basis_equals_scipy_bspline() {
    let doc: Value = serde_json::from_str(FIXTURE).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() >= 10, "fixture too small");
    let mut compared = 0;
    for case in cases {
        let order = case["order"].as_u64().unwrap() as usize;
        let terms = case["terms"].as_u64().unwrap() as usize;
        let (lo, hi) = (case["lo"].as_f64().unwrap(), case["hi"].as_f64().unwrap());
        let basis = BSplineBasis::with_order(order, lo, hi, terms).unwrap();
        let knots = numbers(&case["knots"]);
        assert_eq!(basis.knots().len(), knots.len());
        for (a, b) in basis.knots().iter().zip(&knots) {
            assert!(
                (a - b).abs() <= 1e-15,
                "order {order}, {terms} terms: knots {:?} vs {knots:?}",
                basis.knots()
            );
        }
        let values = rows(&case["values"]);
        let derivs = rows(&case["derivatives"]);
        for ((x, want_v), want_d) in numbers(&case["x"]).iter().zip(&values).zip(&derivs) {
            let (act, der) = basis.active_with_derivatives(*x).unwrap();
            let mut got_v = vec![0.0; terms];
            let mut got_d = vec![0.0; terms];
            for ((i, v), (_, d)) in act.iter().zip(der.iter()) {
                got_v[i] = v;
                got_d[i] = d;
            }
            for i in 0..terms {
                assert!(
                    (got_v[i] - want_v[i]).abs() <= 1e-12,
                    "order {order}, {terms} terms, x = {x}: values {got_v:?} vs {want_v:?}"
                );
                assert!(
                    (got_d[i] - want_d[i]).abs() <= 1e-12,
                    "order {order}, {terms} terms, x = {x}: derivatives {got_d:?} vs {want_d:?}"
                );
            }
            let sum: f64 = got_v.iter().sum();
            assert!(
                (sum - 1.0).abs() <= 1e-14,
                "partition of unity at x = {x}: {sum}"
            );
            compared += 1;
        }
    }
    assert!(compared > 100, "only {compared} points compared");
}
