#![doc = include_str!("../README.md")]

#[macro_use]
mod kernels;
mod adam;
mod agent;
mod checkpoint;
mod error;
mod explore;
mod mlp;
mod noise;
mod params;
mod replay;
mod td3;
mod train;

pub use adam::Adam;
pub use agent::{Ddpg, FINAL_LAYER_BOUND};
pub use checkpoint::{
    METADATA_FILE, MODEL_FORMAT_VERSION, ModelMetadata, NetMetadata, STATE_FORMAT_VERSION, WEIGHTS_FILE,
};
pub use error::{DdpgError, ParamsError};
pub use mlp::{Activation, Mlp, MlpWorkspace, THIN_OUTPUTS};
pub use noise::{GaussianNoise, Noise, OrnsteinUhlenbeck, standard_normal};
pub use params::{DdpgParams, DdpgValidParams, NoiseParams};
pub use replay::{Batch, ReplayBuffer};
pub use rl_core::Real;
pub use td3::{Td3, Td3Params, Td3ValidParams};
pub use train::{
    actor_loss_grad, bellman_targets, concat_columns, critic_loss_grad, smoothed_target_actions,
    twin_bellman_targets,
};

/// Flat-slice kernels used by the networks, exposed for tests and benches.
pub mod ops {
    pub use crate::kernels::soft_update;
}
