#![doc = include_str!("../README.md")]

mod art;
mod error;
mod float;
mod params;
mod traits;

pub use art::{FuzzyArt, FuzzyResonance};
pub use error::{FuzzyArtError, ParamsError};
pub use float::Float;
pub use params::{FuzzyArtParams, FuzzyArtValidParams};
pub use traits::MODEL_FORMAT_VERSION;

#[cfg(test)]
mod tests;
