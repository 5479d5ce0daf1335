//! The reward-shaper trait: what turns an environment's reward into the one an agent learns from,
//! given the clusterer's view of the step (the curiosity of Ye & Zhou eq. 9–11 is one).

use crate::{LengthError, NonFiniteError, Persist, Real, Resonance};

/// What a shaper sees of one step: the external reward and the resonance of the state reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeInput<'a> {
    /// The environment's reward r_ext of the step.
    pub external: f64,
    /// The clusterer's resonance for the observation reached (its `match_value` is P_J).
    pub resonance: Resonance,
    /// The encoded observation I (complement coded for Fuzzy ART).
    pub encoded: &'a [Real],
    /// The winning prototype w_J after learning (the state the agent sees).
    pub prototype: &'a [Real],
}

/// The shaped reward and its parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaped {
    /// r = η·r_ext + ξ·C (eq. 10), what the agent learns from.
    pub reward: f64,
    /// The intrinsic term as used (curiosity: C, or C divided by its running RMS when normalising).
    pub curiosity: f64,
    /// The raw intrinsic term (curiosity: C = ‖I − w_J‖₂, eq. 9).
    pub raw_curiosity: f64,
    /// η, the weight of the external reward.
    pub eta: f64,
    /// ξ, the weight of the intrinsic term.
    pub xi: f64,
}

/// Failure to shape a reward.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShapeError {
    /// The prototype w_J's length is not the encoded input I's (`expected`).
    #[error(transparent)]
    Length(#[from] LengthError),
    /// The external reward (`external reward[0]`) or a component of I or w_J is NaN or infinite.
    #[error(transparent)]
    NonFinite(#[from] NonFiniteError),
    /// The match value P_J is outside [0, 1] or NaN (no tolerance: a clusterer reports P_J in [0, 1]).
    #[error("match value P_J = {value} is outside [0, 1]")]
    MatchOutOfRange {
        /// The value.
        value: f64,
    },
}

/// Turns an external reward into the reward an agent learns from, given the clusterer's view.
pub trait RewardShaper: Persist + Send {
    /// Shapes one step's reward (and updates any running statistics).
    ///
    /// # Errors
    /// Inputs of different lengths, non-finite values, or a match value outside [0, 1] or NaN
    /// ([`ShapeError::MatchOutOfRange`]).
    fn shape(&mut self, input: ShapeInput<'_>) -> Result<Shaped, ShapeError>;
}
