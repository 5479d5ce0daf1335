//! Error types of the crate.

/// An invalid parameter: names the field, the allowed range and the value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// Vigilance ρ outside [0, 1].
    #[error("vigilance (rho) must be in [0, 1], got {value}")]
    Vigilance {
        /// The value given (widened exactly to f64).
        value: f64,
    },
    /// Choice α not finite and > 0.
    #[error("choice (alpha) must be finite and > 0, got {value}")]
    Choice {
        /// The value given.
        value: f64,
    },
    /// Learning rate β outside (0, 1].
    #[error("learning_rate (beta) must be in (0, 1], got {value}")]
    LearningRate {
        /// The value given.
        value: f64,
    },
    /// A parameter is NaN.
    #[error("{field} is NaN")]
    NotANumber {
        /// `vigilance`, `choice` or `learning_rate`.
        field: &'static str,
    },
}

impl ParamsError {
    /// The parameter at fault, as its field is named (`vigilance`, `choice`, `learning_rate`).
    pub fn field(&self) -> &'static str {
        match self {
            Self::Vigilance { .. } => "vigilance",
            Self::Choice { .. } => "choice",
            Self::LearningRate { .. } => "learning_rate",
            Self::NotANumber { field } => field,
        }
    }
}

/// Failure of a Fuzzy ART operation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FuzzyArtError {
    /// `input_dim` is zero.
    #[error("input_dim must be at least 1")]
    ZeroInputDim,
    /// A slice has the wrong length (`what`: `input`, `output` or `weight`). Its own variant, not
    /// rl-core's `LengthError`, so that clustering without the `rl` feature needs no rl-core.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// What was checked.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length wanted (d for an input, 2d for an output or a weight vector).
        expected: usize,
    },
    /// An input component is NaN, infinite or outside [0, 1].
    #[error("input[{index}] = {value} is not a finite value in [0, 1]")]
    InputOutOfRange {
        /// Component index.
        index: usize,
        /// The value (widened exactly to f64).
        value: f64,
    },
    /// A component of a row of a data set is NaN, infinite or outside [0, 1].
    #[error("row {row}: input[{index}] = {value} is not a finite value in [0, 1]")]
    RowOutOfRange {
        /// Row index (0-based).
        row: usize,
        /// Component index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A row-major data set whose length is not a multiple of `input_dim`.
    #[error("data set has {len} values, not a multiple of input_dim = {input_dim}")]
    RowsLength {
        /// Values given.
        len: usize,
        /// The model's `input_dim`.
        input_dim: usize,
    },
    /// `fit` was asked for zero epochs.
    #[error("epochs must be at least 1")]
    ZeroEpochs,
    /// `classify` was called before any category was committed.
    #[error("no categories: learn at least one input before classify")]
    Empty,
    /// A category index past the number of categories.
    #[error("category {category} does not exist ({count} committed)")]
    UnknownCategory {
        /// Index asked for.
        category: usize,
        /// Categories committed.
        count: usize,
    },
    /// A weight component given to an equation function is NaN, infinite or outside [0, 1].
    #[error("weight[{index}] = {value} is not a finite value in [0, 1]")]
    WeightOutOfRange {
        /// Component index (0..2d).
        index: usize,
        /// The value (widened exactly to f64).
        value: f64,
    },
    /// Invalid parameters (in a saved model).
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// Storage for more categories could not be reserved (committing a category grows it to
    /// `categories`); nothing changed. Set `max_categories` to bound it.
    #[error("cannot reserve storage for {categories} categories: {source}")]
    OutOfMemory {
        /// The capacity asked for.
        categories: usize,
        /// The allocator's refusal.
        source: std::collections::TryReserveError,
    },
    /// A saved model that is not valid (wrong format version, dimensions or weights).
    #[error("invalid saved model: {detail}")]
    Model {
        /// What is wrong.
        detail: String,
    },
}
