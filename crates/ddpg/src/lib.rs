#![doc = include_str!("../README.md")]

#[macro_use]
mod kernels;
mod actor_critic;
mod adam;
mod agent;
mod checkpoint;
mod error;
pub mod experiment;
mod explore;
pub mod memory;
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
pub use error::{DdpgError, ParamsError, UnsupportedKernelLevel};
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

/// The rl-core crate whose traits the agents implement, so users need no dependency of their own.
pub use rl_core;

/// What a user of the agents calls: DDPG and TD3 with their parameters and noise, and the rl-core
/// traits and types their API uses (so `act`, `observe`, `update` are in scope).
pub mod prelude {
    pub use crate::{Ddpg, DdpgParams, DdpgValidParams, NoiseParams, Td3, Td3Params, Td3ValidParams};
    pub use rl_core::{Agent, Mode, Persist, Real, Transition, UpdateStats};
}

/// Flat-slice kernels used by the networks and the choice of their instruction-set level, exposed
/// for tests and benches.
pub mod ops {
    pub use crate::kernels::{KernelLevel, detected_kernel_level, kernel_level, with_kernel_level};

    /// Soft target update θ' ← τθ + (1 − τ)θ' (Lillicrap et al. 2015) of a whole parameter vector:
    /// the formula training runs fused into the Adam pass ([`crate::Adam::step_and_soft_update`]),
    /// on its own.
    pub fn soft_update(target: &mut [f32], online: &[f32], tau: f32) {
        crate::kernels::soft_update_params(target, online, tau);
    }
}
