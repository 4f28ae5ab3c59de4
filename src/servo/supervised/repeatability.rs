//! Whether the part's orientation reading follows the taught motions: the
//! teaching views' check that the servo can judge convergence in θ.
//!
//! The perturbation design turns the tool by known angles; the encoder
//! reads each view's orientation relative to the goal (moment axis or
//! eigenspace coding, §5). On a table whose texture reaches the part's
//! outline (grain or ink of the part's hue), the silhouette takes and
//! drops pieces of the table from view to view, and the reading no longer
//! follows the tool: two poses degrees apart read alike, and a servo would
//! report `Converged` at the wrong one. The image cannot show that at run
//! time, but the teaching views can: the reading is fitted, by least
//! squares, as an affine function of the four taught motions, and a part
//! whose worst view departs from that fit by more than
//! [`MAX_ORIENTATION_RESIDUAL`] is refused at teaching with
//! [`ServoError::Unrepeatable`]. How the bound was chosen, from the grey
//! table's readings and a textured table's false success, is in
//! `docs/results/tables.md`.

use super::ServoError;
use nalgebra::DMatrix;

/// The most a teaching view's orientation reading may depart from the
/// affine fit on the taught motions, in radians: 1.5°, three times the
/// goal tolerance of 0.5° (chosen in `docs/results/tables.md`).
pub const MAX_ORIENTATION_RESIDUAL: f64 = 1.5 * std::f64::consts::PI / 180.0;

/// The worst departure, in radians, of the orientation readings
/// (`rows[i].0[2]`, the state relative to the goal, defined modulo
/// `period`) from their least-squares affine fit on the taught motions back
/// (`rows[i].1`); `None` with fewer than six rows, a non-finite entry or
/// period, or a fit without a finite solution.
///
/// A reading is only known modulo the part's symmetry: each is first taken
/// to its value nearest to ± the tool's turn (the camera looks along the
/// tool axis, so the image turns by the tool's turn one way or the other;
/// both are tried and the better kept).
pub(super) fn orientation_residual(rows: &[([f64; 4], [f64; 4])], period: f64) -> Option<f64> {
    // An SVD of non-finite entries need not end: refuse them first.
    let finite = rows
        .iter()
        .all(|(x, y)| x.iter().chain(y).all(|v| v.is_finite()));
    if rows.len() < 6 || !finite || !(period.is_finite() && period > 0.0) {
        return None;
    }
    let n = rows.len();
    let a = DMatrix::from_fn(n, 5, |r, c| if c == 4 { 1.0 } else { rows[r].1[c] });
    let svd = a.clone().svd(true, true);
    let mut best: Option<f64> = None;
    for sign in [1.0, -1.0] {
        let b = DMatrix::from_fn(n, 1, |r, _| {
            let (x, turn) = (rows[r].0[2], sign * rows[r].1[3]);
            x - period * ((x - turn) / period).round()
        });
        let Ok(coef) = svd.solve(&b, 1e-12) else {
            continue;
        };
        let fitted = &a * coef;
        let worst = (0..n)
            .map(|r| (fitted[(r, 0)] - b[(r, 0)]).abs())
            .fold(0.0f64, f64::max);
        if worst.is_finite() && best.is_none_or(|b| worst < b) {
            best = Some(worst);
        }
    }
    best
}

/// [`ServoError::Unrepeatable`] where the teaching views' orientation
/// reading departs from the taught motions by more than
/// [`MAX_ORIENTATION_RESIDUAL`].
/// `period` is the reading's (π for the moment axis, 2π/n for an n-fold
/// symmetric part).
pub(super) fn check_orientation(
    rows: &[([f64; 4], [f64; 4])],
    period: f64,
) -> Result<(), ServoError> {
    let worst = orientation_residual(rows, period).ok_or_else(|| {
        ServoError::Corrupt("orientation fit on the teaching views not finite".into())
    })?;
    if worst > MAX_ORIENTATION_RESIDUAL {
        return Err(ServoError::Unrepeatable {
            residual: worst.to_degrees(),
            bound: MAX_ORIENTATION_RESIDUAL.to_degrees(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, TAU};

    /// Rows whose reading is −θ plus `noise(i)`.
    fn rows(noise: impl Fn(usize) -> f64) -> Vec<([f64; 4], [f64; 4])> {
        (0..40)
            .map(|i| {
                let t = i as f64;
                let y = [
                    0.004 * (t * 0.7).sin(),
                    0.004 * (t * 1.3).cos(),
                    0.002 * (t * 0.4).sin(),
                    0.26 * (t * 0.9).sin(),
                ];
                let x = [30.0 * y[0], 30.0 * y[1], -y[3] + noise(i), 5.0 * y[2]];
                (x, y)
            })
            .collect()
    }

    #[test]
    fn the_bound_is_the_documented_one_and_a_half_degrees() {
        assert!((MAX_ORIENTATION_RESIDUAL.to_degrees() - 1.5).abs() < 1e-12);
    }

    #[test]
    fn a_reading_that_follows_the_motions_passes() {
        let r = rows(|i| 0.001 * ((i % 3) as f64 - 1.0));
        assert!(orientation_residual(&r, TAU).unwrap() < 0.002);
        assert!(check_orientation(&r, TAU).is_ok());
    }

    #[test]
    fn readings_a_symmetry_period_apart_are_the_same() {
        // A 4-fold part: a view read a quarter turn away is read right,
        // whichever way the image turns with the tool.
        let quarter = FRAC_PI_2;
        let mut r = rows(|i| if i % 5 == 0 { -quarter } else { 0.0 });
        assert!(orientation_residual(&r, quarter).unwrap() < 1e-9);
        for row in &mut r {
            row.0[2] = -row.0[2];
        }
        assert!(orientation_residual(&r, quarter).unwrap() < 1e-9);
        assert!(orientation_residual(&r, TAU).unwrap() > 0.5);
    }

    #[test]
    fn a_view_read_degrees_off_is_refused() {
        let r = rows(|i| if i == 17 { 0.17 } else { 0.0 });
        match check_orientation(&r, TAU) {
            Err(ServoError::Unrepeatable { residual, bound }) => {
                assert!(residual > bound && residual < 10.0, "{residual}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn too_few_or_non_finite_rows_are_a_typed_error() {
        assert!(orientation_residual(&rows(|_| 0.0)[..5], TAU).is_none());
        assert!(matches!(
            check_orientation(&[], TAU),
            Err(ServoError::Corrupt(_))
        ));
        let mut r = rows(|_| 0.0);
        r[3].0[2] = f64::NAN;
        assert!(check_orientation(&r, TAU).is_err());
        assert!(orientation_residual(&rows(|_| 0.0), f64::NAN).is_none());
        assert!(orientation_residual(&rows(|_| 0.0), 0.0).is_none());
    }
}
