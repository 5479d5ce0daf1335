//! Errors of the crate.

use std::path::PathBuf;

use rl_core::{AgentError, PersistError};

/// An invalid hyper-parameter: each names the field, the allowed range and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// `hidden` is empty.
    #[error("hidden must list at least one layer width, got []")]
    NoHiddenLayers,
    /// A hidden layer of 0 units.
    #[error("hidden[{layer}] = 0: every layer needs at least 1 unit")]
    ZeroUnits {
        /// Index in `hidden`.
        layer: usize,
    },
    /// A learning rate not in (0, ∞).
    #[error("{field} = {value}: a learning rate must be finite and > 0")]
    LearningRate {
        /// `actor_lr` or `critic_lr`.
        field: &'static str,
        /// The value.
        value: f32,
    },
    /// An Adam decay rate not in [0, 1).
    #[error("{field} = {value}: must be in [0, 1)")]
    AdamBeta {
        /// `adam_beta1` or `adam_beta2`.
        field: &'static str,
        /// The value.
        value: f32,
    },
    /// `adam_eps` not in (0, ∞).
    #[error("adam_eps = {value}: must be finite and > 0")]
    AdamEps {
        /// The value.
        value: f32,
    },
    /// `gamma` not in [0, 1].
    #[error("gamma = {value}: must be in [0, 1]")]
    Gamma {
        /// The value.
        value: f32,
    },
    /// `tau` not in (0, 1].
    #[error("tau = {value}: must be in (0, 1]")]
    Tau {
        /// The value.
        value: f32,
    },
    /// `batch_size` = 0.
    #[error("batch_size = 0: must be at least 1")]
    ZeroBatch,
    /// `replay_capacity` = 0.
    #[error("replay_capacity = 0: must be at least 1")]
    ZeroCapacity,
    /// `batch_size` larger than `replay_capacity`.
    #[error("batch_size = {batch_size} exceeds replay_capacity = {capacity}: must be ≤ replay_capacity")]
    BatchExceedsCapacity {
        /// The batch size.
        batch_size: usize,
        /// The replay capacity.
        capacity: usize,
    },
    /// A noise parameter out of range.
    #[error("noise.{field} = {value}: must be {allowed}")]
    Noise {
        /// `sigma`, `theta` or `dt`.
        field: &'static str,
        /// The allowed range.
        allowed: &'static str,
        /// The value.
        value: f64,
    },
    /// TD3's `policy_delay` = 0.
    #[error("policy_delay = 0: must be at least 1 (1 trains the actor at every update)")]
    ZeroPolicyDelay,
    /// TD3's target policy smoothing noise or its clip out of range.
    #[error("{field} = {value}: must be finite and ≥ 0")]
    TargetNoise {
        /// `target_noise` or `target_noise_clip`.
        field: &'static str,
        /// The value.
        value: f64,
    },
}

/// A kernel level was asked for that this CPU cannot run (see [`crate::ops::with_kernel_level`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("kernel level {requested:?} needs CPU features this CPU lacks; it supports up to {available:?}")]
pub struct UnsupportedKernelLevel {
    /// The level asked for.
    pub requested: crate::ops::KernelLevel,
    /// The best level this CPU supports.
    pub available: crate::ops::KernelLevel,
}

/// Failure of a [`crate::Ddpg`], a [`crate::Td3`] or one of their parts.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DdpgError {
    /// Invalid hyper-parameters.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// A dimension of 0 (`state_dim`, `action_dim`).
    #[error("{what} must be at least 1")]
    ZeroDim {
        /// Which dimension.
        what: &'static str,
    },
    /// A buffer's memory could not be reserved (the replay buffer reserves its full capacity when
    /// it is built, so that filling it never allocates).
    #[error("{what}: cannot reserve {bytes} ({} bytes): {source}", bytes.0)]
    OutOfMemory {
        /// Which buffer.
        what: &'static str,
        /// The bytes it needs.
        bytes: rl_core::memory::Bytes,
        /// The allocator's refusal.
        source: std::collections::TryReserveError,
    },
    /// A vector of the wrong length.
    #[error(transparent)]
    Length(#[from] rl_core::LengthError),
    /// A NaN or infinite input.
    #[error(transparent)]
    NonFinite(#[from] rl_core::NonFiniteError),
    /// A loss became NaN or infinite; the network it trains was not changed (a critic loss is
    /// checked before any parameter changes; the policy loss after the critic step of its update).
    #[error("{which} is not finite ({value}) at update {update}; the network it trains was not changed")]
    NonFiniteLoss {
        /// `q_loss`, `q2_loss` (TD3's second critic) or `policy_loss`.
        which: &'static str,
        /// The value.
        value: f64,
        /// 0-based index of the update.
        update: u64,
    },
    /// A gradient or a weight became NaN or infinite; training stops.
    #[error("{what} of {net} layer {layer} {tensor}[{index}] is not finite ({value}) at update {update}")]
    NonFiniteParam {
        /// `gradient` (found before the optimiser step: nothing changed) or `weight` (after it).
        what: &'static str,
        /// `actor` or `critic` (TD3: `actor`, `critic1` or `critic2`).
        net: &'static str,
        /// 0-based layer.
        layer: usize,
        /// `weight` or `bias`.
        tensor: &'static str,
        /// Index within the tensor (column-major out × in for weights).
        index: usize,
        /// The value.
        value: f32,
        /// 0-based index of the update.
        update: u64,
    },
    /// Reading or writing a model file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A model file is malformed or does not fit this agent.
    #[error("{}: {detail}", path.display())]
    Model {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// A model file is damaged (it does not match the checksum saved beside it): its path, what is
    /// wrong and what to do. Nothing of it was loaded.
    #[error(transparent)]
    Damaged(#[from] rl_core::io::DamagedFile),
}

impl From<DdpgError> for AgentError {
    fn from(e: DdpgError) -> Self {
        match e {
            DdpgError::Length(l) => AgentError::Length(l),
            DdpgError::NonFinite(n) => AgentError::NonFinite(n),
            other => AgentError::Backend(Box::new(other)),
        }
    }
}

pub(crate) fn format_err(what: &'static str, detail: impl Into<String>) -> PersistError {
    PersistError::Format { what, detail: detail.into() }
}

impl From<rl_core::VectorError> for DdpgError {
    fn from(e: rl_core::VectorError) -> Self {
        match e {
            rl_core::VectorError::Length(l) => Self::Length(l),
            rl_core::VectorError::NonFinite(n) => Self::NonFinite(n),
        }
    }
}
