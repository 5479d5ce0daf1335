#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod error;
mod params;
mod shaper;

pub use error::{CuriosityError, ParamsError};
pub use params::{CuriosityParams, CuriosityValidParams, Weights};
/// The rl-core crate whose types the shaper's API uses, so users need no dependency of their own.
pub use rl_core;
pub use rl_core::{RewardShaper, ShapeInput, Shaped};
pub use shaper::{PrototypeCuriosity, curiosity_distance, match_weights, shaped_reward};

/// What a user of the shaper calls: its main types, the `RewardShaper` and `Persist` traits (so their
/// methods are in scope) and `Resonance`.
pub mod prelude {
    pub use crate::{
        CuriosityParams, CuriosityValidParams, PrototypeCuriosity, RewardShaper, ShapeInput, Shaped, Weights,
    };
    pub use rl_core::{Persist, Real, Resonance};
}

#[cfg(test)]
mod tests;
