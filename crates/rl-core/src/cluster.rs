//! The clusterer trait.

use crate::{ClusterError, Persist, Real};

/// The outcome of presenting one input to a clusterer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resonance {
    /// Winning category (0-based).
    pub category: usize,
    /// Match value P_J of the winner (Fuzzy ART: |I ∧ w_J| / |I|), before learning; always in
    /// [0, 1] (implementations guarantee the range, rounding included).
    pub match_value: Real,
    /// The category was committed by this input.
    pub created: bool,
    /// `false` when no category passed vigilance and the best-choice category was used instead.
    pub resonant: bool,
}

/// An online clusterer whose prototypes serve as the agent's state.
pub trait Clusterer: Persist + Send {
    /// Length of the raw inputs, each component in [0, 1].
    fn input_dim(&self) -> usize;
    /// Length of encoded inputs and prototypes (2 × input_dim for complement coding).
    fn state_dim(&self) -> usize;
    /// Writes `x` in prototype space (complement coding for Fuzzy ART) into `out`.
    ///
    /// # Errors
    /// Wrong lengths, or a component outside [0, 1] or not finite.
    fn encode(&self, x: &[Real], out: &mut [Real]) -> Result<(), ClusterError>;
    /// Presents `x` and learns from it.
    ///
    /// # Errors
    /// An invalid input.
    fn learn(&mut self, x: &[Real]) -> Result<Resonance, ClusterError>;
    /// Finds the category of `x` without learning.
    ///
    /// # Errors
    /// An invalid input, or no categories at all.
    fn classify(&self, x: &[Real]) -> Result<Resonance, ClusterError>;
    /// Copies the prototype of `category` into `out`.
    ///
    /// # Errors
    /// An unknown category or an `out` of the wrong length.
    fn write_prototype(&self, category: usize, out: &mut [Real]) -> Result<(), ClusterError>;
    /// Number of committed categories.
    fn n_categories(&self) -> usize;
}
