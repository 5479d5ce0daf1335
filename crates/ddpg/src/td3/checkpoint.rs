//! TD3's model files (safetensors + JSON metadata, as DDPG's) and training state (`Persist`).

use std::io::{Read, Write};

use rl_core::{Persist, PersistError};

use crate::actor_critic::StateFormat;
use crate::td3::Td3;

/// The `layout` of TD3's model files.
pub(crate) const LAYOUT: &str = "{net}.{i}.weight: f32 [out, in] row-major (torch.nn.Linear), {net}.{i}.bias: f32 [out]; \
                      i = 0-based linear layer; net = actor | critic1 | critic2 (both critics of shape `critic`)";

/// TD3's training state: tag `TD3STATE`; its own counter is `actor_updates`.
const STATE: StateFormat =
    StateFormat { tag: b"TD3STATE", end: b"TD3--END", name: "td3", counters: "td3 counters" };

impl Persist for Td3 {
    /// Writes everything needed to continue bit-identically: counters, noise state, the six
    /// networks, the three optimisers' moments and step counts, and the filled part of the replay
    /// buffer (tag `TD3STATE`, version [`crate::STATE_FORMAT_VERSION`]).
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        self.core.save_state(w, &STATE, self.actor_updates)
    }

    /// Restores a state written by [`Persist::save_state`] of a TD3 agent with the same dimensions,
    /// hidden sizes, batch size, replay capacity and noise kind (learning rates, γ, τ, σ, σ̃, c and
    /// `policy_delay` may differ: the new values apply from then on). After an error the agent may be
    /// partly overwritten: build a new one.
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        self.actor_updates = self.core.load_state(r, &STATE)?;
        Ok(())
    }
}
