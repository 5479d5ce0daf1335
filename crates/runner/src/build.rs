//! The only module that names concrete crates: builds envs, agents, clusterers and shapers from the
//! configuration. (Placeholder types until fuzzy-art, ddpg and sim2d land.)

use serde::{Deserialize, Serialize};

/// DDPG parameters (placeholder).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AgentParams {
    /// Hidden sizes.
    pub hidden: Vec<usize>,
}

/// Fuzzy ART parameters (placeholder).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArtParams {
    /// ρ.
    pub vigilance: f32,
}

impl Default for ArtParams {
    fn default() -> Self {
        Self { vigilance: 0.9 }
    }
}

/// sim2d configuration (placeholder).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sim2dConfig {
    /// Layout.
    pub layout: String,
}

pub(crate) fn check_agent(_p: &AgentParams) -> Result<(), String> {
    Ok(())
}

pub(crate) fn check_art(p: &ArtParams) -> Result<(), String> {
    if (0.0..=1.0).contains(&p.vigilance) {
        Ok(())
    } else {
        Err(format!("vigilance = {} is outside [0, 1]", p.vigilance))
    }
}

pub(crate) fn check_sim2d(_c: &Sim2dConfig) -> Result<(), String> {
    Ok(())
}

pub(crate) fn check_family(_c: &Sim2dConfig, _family: &str) -> Result<(), String> {
    Ok(())
}

pub(crate) fn check_baseline(_b: &str) -> Result<(), String> {
    Ok(())
}
