#![doc = include_str!("../README.md")]

mod error;
mod params;
mod shaper;

pub use error::{CuriosityError, ParamsError};
pub use params::{CuriosityParams, CuriosityValidParams, Weights};
pub use shaper::{MATCH_ROUNDING, PrototypeCuriosity, RewardShaper, ShapeInput, Shaped, curiosity_distance};

#[cfg(test)]
mod tests;
