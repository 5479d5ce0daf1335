#![doc = include_str!("../README.md")]

mod aligned;
mod art;
mod equations;
mod error;
mod float;
mod memory;
mod model;
mod params;
#[cfg(feature = "rl")]
mod rl;

pub use art::{FuzzyArt, FuzzyResonance};
pub use equations::{choice, choose_category, learning_update, match_criterion, match_value};
pub use error::{FuzzyArtError, ParamsError};
pub use float::Float;
pub use model::MODEL_FORMAT_VERSION;
pub use params::{FuzzyArtParams, FuzzyArtValidParams};
/// The rl-core crate this crate implements (feature `rl`), so users need no dependency of their own.
#[cfg(feature = "rl")]
pub use rl_core;

/// What a user of the network calls: its main types and, with the `rl` feature, the rl-core traits
/// it implements (`Clusterer`, `Persist`) and `Resonance`, so their methods are in scope.
pub mod prelude {
    pub use crate::{Float, FuzzyArt, FuzzyArtParams, FuzzyArtValidParams, FuzzyResonance};
    #[cfg(feature = "rl")]
    pub use rl_core::{Clusterer, Persist, Resonance};
}

#[cfg(test)]
mod tests;
