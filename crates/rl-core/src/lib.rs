#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod agent;
mod cluster;
mod env;
pub mod episode;
mod error;
pub mod experiment;
pub mod io;
pub mod memory;
pub mod persist;
pub mod rng;
mod shape;
mod spec;
pub mod trail;
pub mod train;

pub use agent::{Agent, ExtraLosses, Mode, Transition, UpdateMeans, UpdateStats, UpdateSums};
pub use cluster::{Clusterer, Resonance};
pub use env::{Env, Step, StepInfo, check_action};
pub use error::{
    AgentError, BoxError, ClusterError, EnvError, LengthError, NonFiniteError, PersistError, VectorError,
    check_finite, check_len,
};
pub use persist::Persist;
pub use rand::{Rng, RngExt};
pub use shape::{RewardShaper, ShapeError, ShapeInput, Shaped};
pub use spec::{EnvSpec, SpecError};

/// The scalar of every observation, action, state and network weight.
pub type Real = f32;

#[cfg(test)]
mod tests;
