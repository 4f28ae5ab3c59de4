use thiserror::Error;

/// Why the fuzzy controller rejected a configuration or sample.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FuzzyError {
    /// An input vector of the wrong length.
    #[error("{given} inputs given, the controller has {expected}")]
    InputSize {
        /// Inputs expected.
        expected: usize,
        /// Inputs given.
        given: usize,
    },
    /// An output (target) vector of the wrong length.
    #[error("{given} outputs given, the controller has {expected}")]
    OutputSize {
        /// Outputs expected.
        expected: usize,
        /// Outputs given.
        given: usize,
    },
    /// A NaN where a number is needed (an input, a target or a de Boor
    /// point), or an infinity where only a finite number makes sense.
    #[error("{what} is not a finite number")]
    NotFinite {
        /// Which value it was.
        what: &'static str,
    },
    /// A spline order outside `1..=MAX_ORDER`.
    #[error("order {order} is outside 1..={max}")]
    Order {
        /// Order asked for.
        order: usize,
        /// Largest order supported.
        max: usize,
    },
    /// Fewer linguistic terms than the order: a clamped B-spline basis of
    /// order k needs at least k functions.
    #[error("{terms} linguistic terms given, order {order} needs at least {order}")]
    TooFewTerms {
        /// Terms asked for.
        terms: usize,
        /// Order of the basis.
        order: usize,
    },
    /// More linguistic terms than [`MAX_TERMS`](super::MAX_TERMS).
    #[error("{terms} linguistic terms given, at most {max} are supported")]
    TooManyTerms {
        /// Terms asked for.
        terms: usize,
        /// Most terms supported.
        max: usize,
    },
    /// An input interval that is empty, reversed, not finite, or too narrow
    /// for its terms to have distinct knots (see
    /// [`MIN_RELATIVE_SPACING`](super::MIN_RELATIVE_SPACING)).
    #[error("input interval [{lo}, {hi}] is not a finite interval with lo < hi and distinct knots")]
    Interval {
        /// Lower end given.
        lo: f64,
        /// Upper end given.
        hi: f64,
    },
    /// A controller with no inputs.
    #[error("a controller needs at least one input")]
    NoInputs,
    /// A controller (or training set) with no outputs.
    #[error("a controller needs at least one output")]
    NoOutputs,
    /// More inputs than the controller supports.
    #[error("{given} inputs, at most {max} are supported")]
    TooManyInputs {
        /// Inputs asked for.
        given: usize,
        /// Most inputs supported.
        max: usize,
    },
    /// The tensor product of the inputs' terms has more rules than the
    /// configured limit (the curse of dimensionality, paper §3).
    #[error("{rules} rules requested, the limit is {limit}")]
    TooManyRules {
        /// Rules the configuration would need (saturated at `usize::MAX`).
        rules: usize,
        /// The limit in force.
        limit: usize,
    },
    /// A value past the magnitude limit where it enters (a target or a de
    /// Boor point beyond [`MAX_MAGNITUDE`](super::MAX_MAGNITUDE)), or a
    /// training step or fit that would leave it: the result would not stay
    /// finite through evaluation and training.
    #[error("{what} exceeds the magnitude limit {max:e}")]
    OutOfRange {
        /// Which value it was.
        what: &'static str,
        /// The limit.
        max: f64,
    },
    /// Input rows and target rows of a training set differ in number.
    #[error("{inputs} input rows but {targets} target rows")]
    SampleCount {
        /// Input rows given.
        inputs: usize,
        /// Target rows given.
        targets: usize,
    },
    /// Training on a set without samples.
    #[error("the training set is empty")]
    EmptyTrainingSet,
    /// A training parameter out of its documented range.
    #[error("training parameter {name} = {value} is out of range: {expected}")]
    Parameter {
        /// Name of the parameter.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What the parameter must be.
        expected: &'static str,
    },
    /// The least-squares normal equations could not be factorised (only
    /// possible with a zero ridge and rules that no sample excites).
    #[error("the least-squares system is singular; use a positive ridge")]
    Singular,
    /// A saved controller that does not parse or is inconsistent.
    #[error("corrupt saved controller: {message}")]
    Corrupt {
        /// What is wrong with it.
        message: String,
    },
}
