//! Error types shared through the traits.

use crate::Real;

/// A boxed error of an implementing crate, kept as the source.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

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
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// What was checked.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length wanted.
        expected: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what}[{index}] is not finite: {value}")]
    NonFinite {
        /// What was checked.
        what: &'static str,
        /// Index of the value.
        index: usize,
        /// The value.
        value: Real,
    },
    /// The implementing crate's own error.
    #[error(transparent)]
    Backend(BoxError),
}

/// Failure of a [`crate::Clusterer`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ClusterError {
    /// A vector has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// What was checked.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length wanted.
        expected: usize,
    },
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
