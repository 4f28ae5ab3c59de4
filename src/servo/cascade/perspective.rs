//! The taught perspective stage: goal features, standardisation,
//! projection and fuzzy controller, fitted to the teaching design.

use super::*;

/// The taught perspective stage: goal features, standardisation,
/// projection and fuzzy controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Perspective {
    pub(super) goal: Vec<f64>,
    pub(super) scale: Vec<f64>,
    /// 2 × FEATURES, row-major: projection of the standardised feature
    /// difference onto the tilt estimate (radians).
    pub(super) projection: Vec<f64>,
    pub(super) controller: FuzzyController,
    pub(super) bias: [f64; 2],
    pub(super) range: [(f64, f64); 2],
}

/// A tilt reading (the remaining correction about the tool's x and y
/// axes, radians) and the model that gave it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TiltReading {
    /// The fine model's, near the goal.
    Fine([f64; 2]),
    /// The coarse model's, elsewhere.
    Coarse([f64; 2]),
}

/// Why a view gives no tilt reading.
pub(super) enum Reading {
    Tilt([f64; 2]),
    Refused(Outcome),
}

impl Perspective {
    pub(super) fn project(&self, f: &PerspectiveFeatures) -> [f64; 2] {
        std::array::from_fn(|k| {
            (0..FEATURES)
                .map(|j| {
                    self.projection[k * FEATURES + j] * (f.values[j] - self.goal[j]) / self.scale[j]
                })
                .sum()
        })
    }

    /// The remaining tilt correction of a view (radians), or the outcome
    /// that forbids reading one.
    pub(super) fn read(&self, f: &PerspectiveFeatures, margin: f64) -> Result<Reading, ServoError> {
        let p = self.project(f);
        let mut x = [0.0; 2];
        for i in 0..2 {
            let (lo, hi) = self.range[i];
            let m = margin * (hi - lo);
            if !(p[i] >= lo - m && p[i] <= hi + m) {
                return Ok(Reading::Refused(Outcome::OutOfRange));
            }
            x[i] = p[i].clamp(lo, hi);
        }
        let mut u = [0.0; 2];
        self.controller.evaluate_into(&x, &mut u)?;
        Ok(Reading::Tilt([u[0] - self.bias[0], u[1] - self.bias[1]]))
    }

    /// Fits the stage to (features, tilt correction) pairs.
    pub(super) fn fit(
        goal: PerspectiveFeatures,
        rows: &[(PerspectiveFeatures, [f64; 2])],
        config: &CascadeConfig,
    ) -> Result<Self, ServoError> {
        let n = rows.len();
        if n < 16 {
            return Err(ServoError::OutOfView);
        }
        let goal = goal.values;
        let scale: Vec<f64> = (0..FEATURES)
            .map(|j| {
                let ss: f64 = rows
                    .iter()
                    .map(|(f, _)| (f.values[j] - goal[j]).powi(2))
                    .sum();
                let s = (ss / n as f64).sqrt();
                if s > 1e-12 { s } else { 1.0 }
            })
            .collect();
        // Ridge least squares with an intercept (dropped afterwards, so
        // the goal view projects to zero).
        let d = FEATURES + 1;
        let a = DMatrix::from_fn(n, d, |r, c| {
            if c == FEATURES {
                1.0
            } else {
                (rows[r].0.values[c] - goal[c]) / scale[c]
            }
        });
        let b = DMatrix::from_fn(n, 2, |r, c| rows[r].1[c]);
        let mut ata = a.transpose() * &a;
        let mean_diag = (0..d).map(|i| ata[(i, i)]).sum::<f64>() / d as f64;
        for i in 0..FEATURES {
            ata[(i, i)] += config.ridge * mean_diag;
        }
        let atb = a.transpose() * &b;
        let sol = ata
            .cholesky()
            .ok_or_else(|| ServoError::Corrupt("perspective projection is singular".into()))?
            .solve(&atb);
        let projection: Vec<f64> = (0..2)
            .flat_map(|k| (0..FEATURES).map(move |j| (k, j)))
            .map(|(k, j)| sol[(j, k)])
            .collect();
        if !projection.iter().all(|v| v.is_finite()) {
            return Err(ServoError::Corrupt(
                "perspective projection not finite".into(),
            ));
        }
        let project = |f: &PerspectiveFeatures| -> [f64; 2] {
            std::array::from_fn(|k| {
                (0..FEATURES)
                    .map(|j| projection[k * FEATURES + j] * (f.values[j] - goal[j]) / scale[j])
                    .sum()
            })
        };
        let projected: Vec<[f64; 2]> = rows.iter().map(|(f, _)| project(f)).collect();
        let range: [(f64, f64); 2] = std::array::from_fn(|i| {
            let (lo, hi) = projected
                .iter()
                .fold((0.0f64, 0.0f64), |(lo, hi), p| (lo.min(p[i]), hi.max(p[i])));
            if hi - lo > f64::EPSILON {
                (lo, hi)
            } else {
                (lo - 0.5, hi + 0.5)
            }
        });
        let bases = range
            .iter()
            .map(|&(lo, hi)| BSplineBasis::with_order(config.order, lo, hi, config.terms))
            .collect::<Result<Vec<_>, _>>()?;
        let mut controller = FuzzyController::new(bases, 2)?;
        let mut set = TrainingSet::new(2, 2)?;
        for (p, (_, y)) in projected.iter().zip(rows) {
            set.push(p, y)?;
        }
        controller.fit_least_squares(
            &set,
            &LeastSquaresConfig {
                ridge: 1e-6,
                ..LeastSquaresConfig::default()
            },
        )?;
        let mut bias = [0.0; 2];
        controller.evaluate_into(&[0.0; 2], &mut bias)?;
        Ok(Self {
            goal,
            scale,
            projection,
            controller,
            bias,
            range,
        })
    }

    pub(super) fn validate(&self) -> Result<(), ServoError> {
        let corrupt = |why: &str| Err(ServoError::Corrupt(why.to_owned()));
        if self.goal.len() != FEATURES
            || self.scale.len() != FEATURES
            || self.projection.len() != 2 * FEATURES
        {
            return corrupt("perspective stage: wrong number of features");
        }
        if self.controller.input_count() != 2 || self.controller.output_count() != 2 {
            return corrupt("perspective controller must have 2 inputs and 2 outputs");
        }
        let finite = self
            .goal
            .iter()
            .chain(&self.projection)
            .chain(&self.bias)
            .all(|v| v.is_finite());
        let scales = self.scale.iter().all(|s| s.is_finite() && *s > 0.0);
        let ranges = self
            .range
            .iter()
            .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi);
        if !(finite && scales && ranges) {
            return corrupt("perspective stage not finite or ranges not ordered");
        }
        Ok(())
    }
}
