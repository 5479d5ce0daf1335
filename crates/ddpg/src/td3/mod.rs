//! TD3 (Fujimoto et al. 2018): clipped double-Q learning, target policy smoothing and delayed
//! actor and target updates, on the same MLP, Adam, replay ring and noise as DDPG.

mod agent;
mod checkpoint;
mod params;

pub use agent::Td3;
pub use params::{Td3Params, Td3ValidParams};
