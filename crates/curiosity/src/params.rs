//! Parameters of the prototype-distance shaper (unchecked serde struct → checked).

use serde::{Deserialize, Serialize};

use crate::ParamsError;

/// The weights η (external reward) and ξ (curiosity) of eq. 10.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Weights {
    /// η = P_J, ξ = 1 − P_J (eq. 11, the paper's choice). TOML: `weights = "match"`.
    #[default]
    Match,
    /// Fixed η and ξ. TOML: `weights = { fixed = { eta = 1.0, xi = 0.1 } }`.
    Fixed {
        /// Weight of the external reward.
        eta: f64,
        /// Weight of the curiosity C.
        xi: f64,
    },
}

/// Unchecked parameters (the `curiosity = { … }` table of an arm). Defaults are the paper's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CuriosityParams {
    /// How η and ξ are chosen (default [`Weights::Match`], eq. 11).
    pub weights: Weights,
    /// Divide C by the running root mean square of every C seen so far (default false: the paper's raw C).
    pub normalise: bool,
    /// Added to the running RMS before dividing (default 1e-8); only used with `normalise`.
    pub epsilon: f64,
}

impl Default for CuriosityParams {
    fn default() -> Self {
        Self { weights: Weights::Match, normalise: false, epsilon: 1e-8 }
    }
}

/// Checked parameters, built only by [`CuriosityParams::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct CuriosityValidParams(CuriosityParams);

impl CuriosityValidParams {
    /// The checked values.
    pub fn params(&self) -> &CuriosityParams {
        &self.0
    }
}

impl CuriosityParams {
    /// Sets the weights.
    pub fn weights(mut self, weights: Weights) -> Self {
        self.weights = weights;
        self
    }
    /// Turns the running normaliser on or off.
    pub fn normalise(mut self, on: bool) -> Self {
        self.normalise = on;
        self
    }
    /// Sets the normaliser's epsilon.
    pub fn epsilon(mut self, epsilon: f64) -> Self {
        self.epsilon = epsilon;
        self
    }

    /// Checks every field.
    ///
    /// # Errors
    /// A [`ParamsError`] naming the field, what is allowed and the value.
    pub fn check(self) -> Result<CuriosityValidParams, ParamsError> {
        if let Weights::Fixed { eta, xi } = self.weights {
            for (field, value) in [("eta", eta), ("xi", xi)] {
                if !value.is_finite() {
                    return Err(ParamsError::NonFiniteWeight { field, value });
                }
            }
        }
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return Err(ParamsError::Epsilon { value: self.epsilon });
        }
        Ok(CuriosityValidParams(self))
    }
}
