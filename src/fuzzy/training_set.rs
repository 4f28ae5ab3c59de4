//! Training samples: pairs (state vector x<sup>i</sup>, correction motion)
//! as recorded in the off-line phase of supervised learning (paper §7.2,
//! Fig. 12).

use super::FuzzyError;

/// Samples of a mapping ℝ<sup>inputs</sup> → ℝ<sup>outputs</sup>, stored
/// row-major. Every value is checked once, on [`TrainingSet::push`]: a set
/// holds only finite numbers of the right sizes, so training needs no
/// further checks per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    inputs: usize,
    outputs: usize,
    x: Vec<f64>,
    y: Vec<f64>,
}

impl TrainingSet {
    /// An empty set for `inputs` inputs and `outputs` outputs.
    ///
    /// # Errors
    /// [`FuzzyError::NoInputs`] or [`FuzzyError::NoOutputs`] for a zero size.
    pub fn new(inputs: usize, outputs: usize) -> Result<Self, FuzzyError> {
        if inputs == 0 {
            return Err(FuzzyError::NoInputs);
        }
        if outputs == 0 {
            return Err(FuzzyError::NoOutputs);
        }
        Ok(Self {
            inputs,
            outputs,
            x: Vec::new(),
            y: Vec::new(),
        })
    }

    /// A set from matching rows of inputs and targets; sizes are taken from
    /// the first row.
    ///
    /// # Errors
    /// [`FuzzyError::SampleCount`] if the row counts differ,
    /// [`FuzzyError::EmptyTrainingSet`] if there are no rows, and the errors
    /// of [`TrainingSet::new`] and [`TrainingSet::push`].
    pub fn from_rows<X: AsRef<[f64]>, Y: AsRef<[f64]>>(
        inputs: &[X],
        targets: &[Y],
    ) -> Result<Self, FuzzyError> {
        if inputs.len() != targets.len() {
            return Err(FuzzyError::SampleCount {
                inputs: inputs.len(),
                targets: targets.len(),
            });
        }
        let (Some(x0), Some(y0)) = (inputs.first(), targets.first()) else {
            return Err(FuzzyError::EmptyTrainingSet);
        };
        let mut set = Self::new(x0.as_ref().len(), y0.as_ref().len())?;
        for (x, y) in inputs.iter().zip(targets) {
            set.push(x.as_ref(), y.as_ref())?;
        }
        Ok(set)
    }

    /// Appends one sample.
    ///
    /// # Errors
    /// [`FuzzyError::InputSize`] / [`FuzzyError::OutputSize`] for a row of
    /// the wrong length, [`FuzzyError::NotFinite`] for a NaN or infinite
    /// value (an input beyond the basis interval is fine: it is clamped,
    /// but an infinite one carries no information worth training on), and
    /// [`FuzzyError::OutOfRange`] for a target beyond
    /// [`MAX_MAGNITUDE`](super::MAX_MAGNITUDE). Nothing is appended on error.
    pub fn push(&mut self, x: &[f64], y: &[f64]) -> Result<(), FuzzyError> {
        if x.len() != self.inputs {
            return Err(FuzzyError::InputSize {
                expected: self.inputs,
                given: x.len(),
            });
        }
        if y.len() != self.outputs {
            return Err(FuzzyError::OutputSize {
                expected: self.outputs,
                given: y.len(),
            });
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(FuzzyError::NotFinite {
                what: "training input",
            });
        }
        if !y.iter().all(|v| v.is_finite()) {
            return Err(FuzzyError::NotFinite {
                what: "training target",
            });
        }
        check_targets(y)?;
        self.x.extend_from_slice(x);
        self.y.extend_from_slice(y);
        Ok(())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.x.len() / self.inputs
    }

    /// Whether the set has no samples.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Length of every input row.
    pub fn input_count(&self) -> usize {
        self.inputs
    }

    /// Length of every target row.
    pub fn output_count(&self) -> usize {
        self.outputs
    }

    /// Input row `i`, or `None` past the end.
    pub fn input(&self, i: usize) -> Option<&[f64]> {
        self.x.get(i * self.inputs..(i + 1) * self.inputs)
    }

    /// Target row `i`, or `None` past the end.
    pub fn target(&self, i: usize) -> Option<&[f64]> {
        self.y.get(i * self.outputs..(i + 1) * self.outputs)
    }

    /// `(input, target)` rows in order.
    pub fn iter(&self) -> impl Iterator<Item = (&[f64], &[f64])> + '_ {
        self.x
            .chunks_exact(self.inputs)
            .zip(self.y.chunks_exact(self.outputs))
    }
}

/// Refuses targets beyond [`MAX_MAGNITUDE`](super::MAX_MAGNITUDE), whose
/// training errors could overflow.
pub(super) fn check_targets(y: &[f64]) -> Result<(), FuzzyError> {
    if y.iter().any(|v| v.abs() > super::MAX_MAGNITUDE) {
        return Err(FuzzyError::OutOfRange {
            what: "training target",
            max: super::MAX_MAGNITUDE,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_checked_and_kept_in_order() {
        let mut s = TrainingSet::new(2, 1).unwrap();
        assert!(s.is_empty());
        s.push(&[1.0, 2.0], &[3.0]).unwrap();
        s.push(&[4.0, 5.0], &[6.0]).unwrap();
        assert_eq!(
            s.push(&[1.0], &[3.0]),
            Err(FuzzyError::InputSize {
                expected: 2,
                given: 1
            })
        );
        assert_eq!(
            s.push(&[1.0, 2.0], &[]),
            Err(FuzzyError::OutputSize {
                expected: 1,
                given: 0
            })
        );
        assert!(matches!(
            s.push(&[f64::NAN, 2.0], &[3.0]),
            Err(FuzzyError::NotFinite { .. })
        ));
        assert!(matches!(
            s.push(&[1.0, 2.0], &[f64::INFINITY]),
            Err(FuzzyError::NotFinite { .. })
        ));
        assert_eq!(s.len(), 2);
        assert_eq!(s.input(1), Some(&[4.0, 5.0][..]));
        assert_eq!(s.target(1), Some(&[6.0][..]));
        assert_eq!(s.input(2), None);
        let rows: Vec<_> = s.iter().collect();
        assert_eq!(rows[0], (&[1.0, 2.0][..], &[3.0][..]));
    }

    #[test]
    fn from_rows_checks_counts() {
        let x = [[0.0], [1.0]];
        let y = [[1.0]];
        assert_eq!(
            TrainingSet::from_rows(&x, &y),
            Err(FuzzyError::SampleCount {
                inputs: 2,
                targets: 1
            })
        );
        let none: [[f64; 1]; 0] = [];
        assert_eq!(
            TrainingSet::from_rows(&none, &none),
            Err(FuzzyError::EmptyTrainingSet)
        );
        assert_eq!(TrainingSet::new(0, 1), Err(FuzzyError::NoInputs));
        assert_eq!(TrainingSet::new(1, 0), Err(FuzzyError::NoOutputs));
        let s = TrainingSet::from_rows(&x, &[[1.0, 2.0], [3.0, 4.0]]).unwrap();
        assert_eq!((s.len(), s.input_count(), s.output_count()), (2, 1, 2));
    }
}
