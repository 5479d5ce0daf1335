//! Error types shared through the traits.

use crate::Real;

/// A boxed error of an implementing crate, kept as the source.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A slice of the wrong length (the one shape every crate's `Length` error has).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{what} has length {got}, expected {expected}")]
pub struct LengthError {
    /// What was checked.
    pub what: &'static str,
    /// Length given.
    pub got: usize,
    /// Length wanted.
    pub expected: usize,
}

/// A NaN or infinite value (the one shape every crate's `NonFinite` error has).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{what}[{index}] is not finite: {value}")]
pub struct NonFiniteError {
    /// What was checked.
    pub what: &'static str,
    /// Index of the value (0 for a scalar).
    pub index: usize,
    /// The value (widened exactly from f32 where it was one).
    pub value: f64,
}

/// Checks that `got == expected`.
///
/// # Errors
/// [`LengthError`] naming `what`.
pub fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), LengthError> {
    if got == expected { Ok(()) } else { Err(LengthError { what, got, expected }) }
}

/// Checks that `xs` has length `expected` and holds only finite values.
///
/// # Errors
/// The length, or the first NaN or infinite value, named by `what` and its index.
pub fn check_finite(what: &'static str, xs: &[Real], expected: usize) -> Result<(), VectorError> {
    check_len(what, xs.len(), expected)?;
    match xs.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(NonFiniteError { what, index, value: f64::from(xs[index]) }.into()),
        None => Ok(()),
    }
}

/// A vector that is the wrong length or holds a NaN or infinite value.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum VectorError {
    /// The wrong length.
    #[error(transparent)]
    Length(#[from] LengthError),
    /// A NaN or infinite value.
    #[error(transparent)]
    NonFinite(#[from] NonFiniteError),
}

/// Failure of an [`crate::Env`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// The action has the wrong number of components.
    #[error("action has length {got}, expected {expected}")]
    ActionLength {
        /// Length given.
        got: usize,
        /// The spec's `act_dim`.
        expected: usize,
    },
    /// An action component is NaN.
    #[error("action[{index}] is NaN")]
    ActionNan {
        /// Component index.
        index: usize,
    },
    /// `step` was called with no episode running (before `reset` or after the end).
    #[error("step called with no episode running: call reset first")]
    NotRunning,
    /// The implementing crate's own error.
    #[error(transparent)]
    Backend(BoxError),
}

/// Failure of an [`crate::Agent`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AgentError {
    /// A vector has the wrong length.
    #[error(transparent)]
    Length(#[from] LengthError),
    /// A value is NaN or infinite.
    #[error(transparent)]
    NonFinite(#[from] NonFiniteError),
    /// The implementing crate's own error.
    #[error(transparent)]
    Backend(BoxError),
}

/// Failure of a [`crate::Clusterer`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ClusterError {
    /// A vector has the wrong length.
    #[error(transparent)]
    Length(#[from] LengthError),
    /// An input component is NaN, infinite or outside [0, 1].
    #[error("input[{index}] = {value} is not a finite value in [0, 1]")]
    InputOutOfRange {
        /// Component index.
        index: usize,
        /// The value (as f64, so f64 inputs are reported exactly).
        value: f64,
    },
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
    /// The implementing crate's own error.
    #[error(transparent)]
    Backend(BoxError),
}

/// Failure to save or restore training state.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PersistError {
    /// Reading or writing failed.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// The bytes are not a state this implementation wrote.
    #[error("bad state for {what}: {detail}")]
    Format {
        /// Which component.
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// The component cannot be checkpointed now (a live TORCS race, say).
    #[error("{what} is not resumable mid-episode")]
    NotResumable {
        /// Which component.
        what: &'static str,
    },
}

impl From<VectorError> for AgentError {
    fn from(e: VectorError) -> Self {
        match e {
            VectorError::Length(l) => Self::Length(l),
            VectorError::NonFinite(n) => Self::NonFinite(n),
        }
    }
}
