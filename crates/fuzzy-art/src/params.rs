//! Parameters: the unchecked serde section [`FuzzyArtParams`] and its checked form.

use std::num::NonZeroUsize;

use serde::{Deserialize, Serialize};

use crate::error::ParamsError;
use crate::float::{Float, deserialize_float};

/// Fuzzy ART parameters as written in a config (TOML section, JSON, …); check them with
/// [`FuzzyArtParams::check`].
///
/// Floats are parsed from the text straight into `F` (for `f32`, `0.9` becomes the `f32` nearest
/// 0.9). Unknown keys are an error; missing keys take the defaults of docs/DESIGN.md §3:
///
/// ```toml
/// vigilance = 0.9        # ρ ∈ [0, 1]
/// choice = 0.001         # α > 0
/// learning_rate = 1.0    # β ∈ (0, 1]; 1 = fast learning
/// # max_categories = 500 # optional, ≥ 1; absent = unbounded
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default, bound(serialize = "F: Float", deserialize = "F: Float"))]
pub struct FuzzyArtParams<F> {
    /// Vigilance ρ ∈ [0, 1] (match criterion M_J ≥ ρ, eq. 3).
    #[serde(deserialize_with = "deserialize_float")]
    pub vigilance: F,
    /// Choice parameter α > 0 (eq. 1).
    #[serde(deserialize_with = "deserialize_float")]
    pub choice: F,
    /// Learning rate β ∈ (0, 1] (learning rule, eq. 4 corrected).
    #[serde(deserialize_with = "deserialize_float")]
    pub learning_rate: F,
    /// Most categories to commit; at the limit the best-choice category learns instead.
    pub max_categories: Option<NonZeroUsize>,
}

impl<F: Float> Default for FuzzyArtParams<F> {
    fn default() -> Self {
        Self {
            vigilance: F::parse_decimal("0.9"),
            choice: F::parse_decimal("0.001"),
            learning_rate: F::ONE,
            max_categories: None,
        }
    }
}

impl<F: Float> FuzzyArtParams<F> {
    /// Sets the vigilance ρ.
    #[must_use]
    pub fn vigilance(mut self, rho: F) -> Self {
        self.vigilance = rho;
        self
    }

    /// Sets the choice parameter α.
    #[must_use]
    pub fn choice(mut self, alpha: F) -> Self {
        self.choice = alpha;
        self
    }

    /// Sets the learning rate β.
    #[must_use]
    pub fn learning_rate(mut self, beta: F) -> Self {
        self.learning_rate = beta;
        self
    }

    /// Sets (or clears) the category limit.
    #[must_use]
    pub fn max_categories(mut self, max: Option<NonZeroUsize>) -> Self {
        self.max_categories = max;
        self
    }

    /// Checks every value (NaN-proof).
    ///
    /// # Errors
    /// The first invalid field, in the order vigilance, choice, learning rate.
    pub fn check(self) -> Result<FuzzyArtValidParams<F>, ParamsError> {
        for (field, v) in
            [("vigilance", self.vigilance), ("choice", self.choice), ("learning_rate", self.learning_rate)]
        {
            if v.to_f64().is_nan() {
                return Err(ParamsError::NotANumber { field });
            }
        }
        check_vigilance(self.vigilance)?;
        check_choice(self.choice)?;
        check_learning_rate(self.learning_rate)?;
        Ok(FuzzyArtValidParams(self))
    }
}

/// Checks a vigilance ρ ∈ [0, 1].
pub(crate) fn check_vigilance<F: Float>(rho: F) -> Result<(), ParamsError> {
    let rho = rho.to_f64();
    if rho.is_nan() {
        return Err(ParamsError::NotANumber { field: "vigilance" });
    }
    if !(0.0..=1.0).contains(&rho) {
        return Err(ParamsError::Vigilance { value: rho });
    }
    Ok(())
}

/// Checks a choice parameter α > 0, finite (also used by [`crate::choice`]).
pub(crate) fn check_choice<F: Float>(alpha: F) -> Result<(), ParamsError> {
    let alpha = alpha.to_f64();
    if alpha.is_nan() {
        return Err(ParamsError::NotANumber { field: "choice" });
    }
    if !(alpha > 0.0 && alpha.is_finite()) {
        return Err(ParamsError::Choice { value: alpha });
    }
    Ok(())
}

/// Checks a learning rate β ∈ (0, 1] (also used by [`crate::learning_update`]).
pub(crate) fn check_learning_rate<F: Float>(beta: F) -> Result<(), ParamsError> {
    let beta = beta.to_f64();
    if beta.is_nan() {
        return Err(ParamsError::NotANumber { field: "learning_rate" });
    }
    if !(beta > 0.0 && beta <= 1.0) {
        return Err(ParamsError::LearningRate { value: beta });
    }
    Ok(())
}

/// Parameters that passed [`FuzzyArtParams::check`]; the only way to build a [`crate::FuzzyArt`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzyArtValidParams<F>(FuzzyArtParams<F>);

impl<F: Float> FuzzyArtValidParams<F> {
    /// Vigilance ρ.
    pub fn vigilance(&self) -> F {
        self.0.vigilance
    }

    /// Choice parameter α.
    pub fn choice(&self) -> F {
        self.0.choice
    }

    /// Learning rate β.
    pub fn learning_rate(&self) -> F {
        self.0.learning_rate
    }

    /// Category limit.
    pub fn max_categories(&self) -> Option<NonZeroUsize> {
        self.0.max_categories
    }

    /// The checked values as the unchecked struct (e.g. to write them back to a config).
    pub fn params(&self) -> FuzzyArtParams<F> {
        self.0
    }
}
