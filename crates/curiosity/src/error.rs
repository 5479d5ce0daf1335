//! Errors of the curiosity crate.

/// A [`crate::CuriosityParams`] value is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// A fixed weight is not a finite number.
    #[error("curiosity.weights.fixed.{field} = {value}: must be a finite number")]
    NonFiniteWeight {
        /// `eta` or `xi`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The normaliser's epsilon is not a finite number > 0.
    #[error("curiosity.epsilon = {value}: must be a finite number > 0")]
    Epsilon {
        /// The value given.
        value: f64,
    },
}

impl ParamsError {
    /// The field at fault, relative to the `curiosity` table (`weights.fixed.eta`, `epsilon`).
    pub fn field(&self) -> String {
        match self {
            Self::NonFiniteWeight { field, .. } => format!("weights.fixed.{field}"),
            Self::Epsilon { .. } => "epsilon".into(),
        }
    }
}

/// Failure to shape a reward.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CuriosityError {
    /// The prototype w_J's length is not the encoded input I's (`expected`).
    #[error(transparent)]
    Length(#[from] rl_core::LengthError),
    /// The external reward (`external reward[0]`) or a component of I or w_J is NaN or infinite.
    #[error(transparent)]
    NonFinite(#[from] rl_core::NonFiniteError),
    /// The match value P_J is outside [0, 1] or NaN (no tolerance: a clusterer reports P_J in [0, 1]).
    #[error("match value P_J = {value} is outside [0, 1]")]
    MatchOutOfRange {
        /// The value.
        value: f64,
    },
}
