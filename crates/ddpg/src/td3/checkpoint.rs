//! TD3's model files (safetensors + JSON metadata, as DDPG's) and training state (`Persist`).

use std::io::{Read, Write};
use std::path::Path;

use rl_core::persist::{
    read_f32s_into, read_header, read_u64, read_value, write_f32s, write_header, write_u64, write_value,
};
use rl_core::{Persist, PersistError};
use serde::{Deserialize, Serialize};

use crate::checkpoint::{ModelMetadata, STATE_FORMAT_VERSION, load_model_files, save_model_files};
use crate::error::{DdpgError, format_err};
use crate::td3::Td3;

const STATE_TAG: &[u8; 8] = b"TD3STATE";
const END_MARKER: &[u8; 8] = b"TD3--END";

const LAYOUT: &str = "{net}.{i}.weight: f32 [out, in] row-major (torch.nn.Linear), {net}.{i}.bias: f32 [out]; \
                      i = 0-based linear layer; net = actor | critic1 | critic2 (both critics of shape `critic`)";

/// The network names in model files and checkpoints, in order.
const NETS: [&str; 3] = ["actor", "critic1", "critic2"];

impl Td3 {
    /// The metadata [`Td3::save_model`] writes (`algorithm` "td3"; `critic` is the shape of each
    /// of the two critics).
    pub fn model_metadata(&self) -> ModelMetadata {
        let dims = (self.state_dim, self.action_dim);
        crate::checkpoint::model_metadata(
            "td3",
            dims,
            &self.params.hidden,
            (&self.actor, &self.critic1),
            LAYOUT,
        )
    }

    /// Writes the online actor and both critics to `dir/model.safetensors` (tensors
    /// `actor.{i}.weight` `[out, in]` row-major as `torch.nn.Linear` stores them, `actor.{i}.bias`
    /// `[out]`, the same for `critic1` and `critic2`) and `dir/model.json` ([`ModelMetadata`]), each
    /// atomically, weights first.
    ///
    /// # Errors
    /// I/O failures.
    pub fn save_model(&self, dir: &Path) -> Result<(), DdpgError> {
        let nets = [(NETS[0], &self.actor), (NETS[1], &self.critic1), (NETS[2], &self.critic2)];
        save_model_files(dir, &nets, &self.model_metadata())
    }

    /// Loads a model written by [`Td3::save_model`] into the online and target networks (the
    /// targets are set equal to the loaded networks; optimisers, replay and counters are kept).
    ///
    /// # Errors
    /// I/O failures, another format version or algorithm, or shapes that differ from this agent's.
    pub fn load_model(&mut self, dir: &Path) -> Result<(), DdpgError> {
        let mine = self.model_metadata();
        load_model_files(
            dir,
            &mine,
            &mut [(NETS[0], &mut self.actor), (NETS[1], &mut self.critic1), (NETS[2], &mut self.critic2)],
        )?;
        self.actor_target = self.actor.clone();
        self.critic1_target = self.critic1.clone();
        self.critic2_target = self.critic2.clone();
        Ok(())
    }
}

/// Counters and small state of a TD3 checkpoint.
#[derive(Serialize, Deserialize)]
struct StateMeta {
    state_dim: usize,
    action_dim: usize,
    hidden: Vec<usize>,
    batch_size: usize,
    explore_steps: u64,
    updates: u64,
    actor_updates: u64,
    clipped_actions: u64,
    adam_steps: [u64; 3],
    ou_state: Option<Vec<f64>>,
}

impl Persist for Td3 {
    /// Writes everything needed to continue bit-identically: counters, noise state, the six
    /// networks, the three optimisers' moments and step counts, and the filled part of the replay
    /// buffer (tag `TD3STATE`, version [`STATE_FORMAT_VERSION`]).
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_header(w, STATE_TAG, STATE_FORMAT_VERSION)?;
        let meta = StateMeta {
            state_dim: self.state_dim,
            action_dim: self.action_dim,
            hidden: self.params.hidden.clone(),
            batch_size: self.params.batch_size,
            explore_steps: self.explorer.explore_steps,
            updates: self.updates,
            actor_updates: self.actor_updates,
            clipped_actions: self.explorer.clipped_actions,
            adam_steps: [self.actor_adam.steps(), self.critic1_adam.steps(), self.critic2_adam.steps()],
            ou_state: self.explorer.ou_state(),
        };
        write_value(w, &meta)?;
        for net in [
            &self.actor,
            &self.actor_target,
            &self.critic1,
            &self.critic1_target,
            &self.critic2,
            &self.critic2_target,
        ] {
            write_f32s(w, net.params())?;
        }
        for adam in [&self.actor_adam, &self.critic1_adam, &self.critic2_adam] {
            write_f32s(w, adam.first_moments())?;
            write_f32s(w, adam.second_moments())?;
        }
        self.replay.save_state(w)?;
        write_u64(w, u64::from_le_bytes(*END_MARKER))?;
        Ok(())
    }

    /// Restores a state written by [`Persist::save_state`] of a TD3 agent with the same dimensions,
    /// hidden sizes, batch size, replay capacity and noise kind (learning rates, γ, τ, σ, σ̃, c and
    /// `policy_delay` may differ: the new values apply from then on). After an error the agent may be
    /// partly overwritten: build a new one.
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        read_header(r, STATE_TAG, STATE_FORMAT_VERSION, "td3")?;
        let meta: StateMeta = read_value(r, "td3 counters")?;
        let theirs = (meta.state_dim, meta.action_dim, &meta.hidden, meta.batch_size);
        let ours = (self.state_dim, self.action_dim, &self.params.hidden, self.params.batch_size);
        if theirs != ours {
            return Err(format_err(
                "td3",
                format!(
                    "state for dims {}/{}, hidden {:?}, batch {}; this agent has {}/{}, {:?}, {}",
                    theirs.0, theirs.1, theirs.2, theirs.3, ours.0, ours.1, ours.2, ours.3
                ),
            ));
        }
        if !self.explorer.set_ou_state(meta.ou_state.as_deref()) {
            return Err(format_err("td3", "noise kind or size differs from this agent's"));
        }
        for (net, what) in [
            (&mut self.actor, "actor"),
            (&mut self.actor_target, "actor_target"),
            (&mut self.critic1, "critic1"),
            (&mut self.critic1_target, "critic1_target"),
            (&mut self.critic2, "critic2"),
            (&mut self.critic2_target, "critic2_target"),
        ] {
            read_f32s_into(r, net.params_mut(), what)?;
        }
        for ((adam, steps), what) in [&mut self.actor_adam, &mut self.critic1_adam, &mut self.critic2_adam]
            .into_iter()
            .zip(meta.adam_steps)
            .zip(["actor adam", "critic1 adam", "critic2 adam"])
        {
            let (m, v, t) = adam.state_mut();
            read_f32s_into(r, m, what)?;
            read_f32s_into(r, v, what)?;
            *t = steps;
        }
        self.replay.load_state(r)?;
        if read_u64(r)? != u64::from_le_bytes(*END_MARKER) {
            return Err(format_err("td3", "missing end marker"));
        }
        self.explorer.explore_steps = meta.explore_steps;
        self.updates = meta.updates;
        self.actor_updates = meta.actor_updates;
        self.explorer.clipped_actions = meta.clipped_actions;
        Ok(())
    }
}
