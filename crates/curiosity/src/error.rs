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

/// Failure to shape a reward (rl-core's [`rl_core::ShapeError`], which every [`rl_core::RewardShaper`] returns).
pub type CuriosityError = rl_core::ShapeError;
