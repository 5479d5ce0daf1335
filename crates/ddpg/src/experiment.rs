//! The `[agent.ddpg]` and `[agent.td3]` sections of an experiment, checked into agent builders
//! (a runner's registry entries); errors name the field at fault.

use std::sync::Arc;

use rl_core::Agent;
use rl_core::experiment::{AgentBuilder, AgentFactory, BuildError, FieldError};
use rl_core::memory::MemoryNeed;
use rl_core::rng::RlRng;

use crate::memory::{Shape, agent_memory};
use crate::{Ddpg, DdpgParams, DdpgValidParams, NoiseParams, ParamsError, Td3, Td3Params, Td3ValidParams};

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
    Ok(Arc::new(DdpgBuilder(v)))
}

/// Checks `[agent.td3]` into a builder of [`Td3`] agents.
///
/// # Errors
/// The first invalid parameter, named by its field.
pub fn build_td3(p: Td3Params) -> Result<AgentBuilder, FieldError> {
    let v = p.clone().check().map_err(|e| FieldError::new(e.field(&p.noise), &e))?;
    Ok(Arc::new(Td3Builder(v)))
}

struct DdpgBuilder(DdpgValidParams);

impl AgentFactory for DdpgBuilder {
    fn build(&self, s: usize, a: usize, rng: &mut RlRng) -> Result<Box<dyn Agent>, BuildError> {
        let agent = Ddpg::new(self.0.clone(), s, a, rng).map_err(|e| BuildError::component("ddpg", e))?;
        Ok(Box::new(agent))
    }

    fn memory(&self, s: usize, a: usize) -> Vec<MemoryNeed> {
        let p = &self.0;
        let shape = Shape { hidden: &p.hidden, batch_size: p.batch_size, replay_capacity: p.replay_capacity };
        agent_memory(shape, 1, s, a)
    }
}

struct Td3Builder(Td3ValidParams);

impl AgentFactory for Td3Builder {
    fn build(&self, s: usize, a: usize, rng: &mut RlRng) -> Result<Box<dyn Agent>, BuildError> {
        let agent = Td3::new(self.0.clone(), s, a, rng).map_err(|e| BuildError::component("td3", e))?;
        Ok(Box::new(agent))
    }

    fn memory(&self, s: usize, a: usize) -> Vec<MemoryNeed> {
        let p = &self.0;
        let shape = Shape { hidden: &p.hidden, batch_size: p.batch_size, replay_capacity: p.replay_capacity };
        agent_memory(shape, 2, s, a)
    }
}
