//! The `[agent.ddpg]` and `[agent.td3]` sections of an experiment, checked into agent builders
//! (a runner's registry entries); errors name the field at fault.

use std::sync::Arc;

use rl_core::experiment::{AgentBuilder, BuildError, FieldError};

use crate::{Ddpg, DdpgParams, NoiseParams, ParamsError, Td3, Td3Params};

impl ParamsError {
    /// The field at fault, relative to the agent's section (`noise` is the chosen noise's table).
    pub fn field(&self, noise: &NoiseParams) -> String {
        match self {
            Self::NoHiddenLayers => "hidden".into(),
            Self::ZeroUnits { layer } => format!("hidden[{layer}]"),
            Self::LearningRate { field, .. }
            | Self::AdamBeta { field, .. }
            | Self::TargetNoise { field, .. } => (*field).into(),
            Self::AdamEps { .. } => "adam_eps".into(),
            Self::Gamma { .. } => "gamma".into(),
            Self::Tau { .. } => "tau".into(),
            Self::ZeroBatch | Self::BatchExceedsCapacity { .. } => "batch_size".into(),
            Self::ZeroCapacity => "replay_capacity".into(),
            Self::ZeroPolicyDelay => "policy_delay".into(),
            Self::Noise { field, .. } => match noise {
                NoiseParams::Gaussian { .. } => format!("noise.gaussian.{field}"),
                NoiseParams::OrnsteinUhlenbeck { .. } => format!("noise.ornstein_uhlenbeck.{field}"),
            },
        }
    }
}

/// Checks `[agent.ddpg]` (or a flat `[agent]` table) into a builder of [`Ddpg`] agents.
///
/// # Errors
/// The first invalid parameter, named by its field.
pub fn build_ddpg(p: DdpgParams) -> Result<AgentBuilder, FieldError> {
    let v = p.clone().check().map_err(|e| FieldError::new(e.field(&p.noise), &e))?;
    Ok(Arc::new(move |s, a, rng| {
        let agent = Ddpg::new(v.clone(), s, a, rng).map_err(|e| BuildError::component("ddpg", e))?;
        Ok(Box::new(agent))
    }))
}

/// Checks `[agent.td3]` into a builder of [`Td3`] agents.
///
/// # Errors
/// The first invalid parameter, named by its field.
pub fn build_td3(p: Td3Params) -> Result<AgentBuilder, FieldError> {
    let v = p.clone().check().map_err(|e| FieldError::new(e.field(&p.noise), &e))?;
    Ok(Arc::new(move |s, a, rng| {
        let agent = Td3::new(v.clone(), s, a, rng).map_err(|e| BuildError::component("td3", e))?;
        Ok(Box::new(agent))
    }))
}
