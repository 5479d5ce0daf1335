#![doc = include_str!("../README.md")]

mod agent;
mod cluster;
mod env;
pub mod episode;
mod error;
pub mod experiment;
pub mod io;
pub mod persist;
pub mod rng;
mod spec;
pub mod trail;

pub use agent::{Agent, ExtraLosses, Mode, Transition, UpdateMeans, UpdateStats, UpdateSums};
pub use cluster::{Clusterer, Resonance};
pub use env::{Env, Step, StepInfo, check_action};
pub use error::{
    AgentError, BoxError, ClusterError, EnvError, LengthError, NonFiniteError, PersistError, VectorError,
    check_finite, check_len,
};
pub use persist::Persist;
pub use rand::Rng;
pub use spec::{EnvSpec, SpecError};

/// The scalar of every observation, action, state and network weight.
pub type Real = f32;

#[cfg(test)]
mod tests;
