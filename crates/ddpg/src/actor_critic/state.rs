//! The shared part of an agent's files: its model files (the online actor and critics) and its
//! training state (`Persist`): counters, noise state, every network and target, the optimisers'
//! moments and step counts, and the filled part of the replay ring.

use std::io::{Read, Write};
use std::path::Path;

use rl_core::PersistError;
use rl_core::persist::{
    read_f32s_into, read_header, read_u64, read_value, write_f32s, write_header, write_u64, write_value,
};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::ActorCritic;
use crate::checkpoint::{
    ModelMetadata, STATE_FORMAT_VERSION, load_model_files, model_metadata, save_model_files,
};
use crate::error::{DdpgError, format_err};
use crate::mlp::Mlp;

/// What tells one agent's training state from another's.
pub(crate) struct StateFormat {
    /// The tag at the start.
    pub(crate) tag: &'static [u8; 8],
    /// The marker at the end.
    pub(crate) end: &'static [u8; 8],
    /// The agent's name in errors ("ddpg", "td3").
    pub(crate) name: &'static str,
    /// The counters' name in errors.
    pub(crate) counters: &'static str,
}

/// Counters and small state at the head of a training state. `E` is the agent's own counters
/// (DDPG: none, `()`, which takes no bytes; TD3: the updates that trained the actor); `S` the Adam
/// step counts, the actor's and then the critics' (postcard writes tuples and arrays without a
/// length, so the fields follow each other as in a flat struct).
#[derive(Serialize, Deserialize)]
struct StateMeta<E, S> {
    state_dim: usize,
    action_dim: usize,
    hidden: Vec<usize>,
    batch_size: usize,
    explore_steps: u64,
    updates: u64,
    extra: E,
    clipped_actions: u64,
    adam_steps: S,
    ou_state: Option<Vec<f64>>,
}

impl<const C: usize> ActorCritic<C>
where
    [u64; C]: Serialize + DeserializeOwned,
{
    /// The metadata of this agent's model files.
    pub(crate) fn model_metadata(&self, algorithm: &str, layout: &str) -> ModelMetadata {
        let dims = (self.state_dim, self.action_dim);
        model_metadata(algorithm, dims, &self.params.hidden, (&self.actor.net, &self.critics[0].net), layout)
    }

    /// Writes the online actor and critics with the metadata `meta` (see
    /// [`crate::checkpoint::save_model_files`]).
    pub(crate) fn save_model(&self, dir: &Path, meta: &ModelMetadata) -> Result<(), DdpgError> {
        let nets: Vec<(&str, &Mlp)> = self.nets().map(|t| (t.names.net, &t.net)).collect();
        save_model_files(dir, &nets, meta)
    }

    /// Loads model files written for the metadata `mine` into the online networks and sets the
    /// targets equal to them; optimisers, replay and counters are kept.
    pub(crate) fn load_model(&mut self, dir: &Path, mine: &ModelMetadata) -> Result<(), DdpgError> {
        let mut nets: Vec<(&str, &mut Mlp)> = self.nets_mut().map(|t| (t.names.net, &mut t.net)).collect();
        load_model_files(dir, mine, &mut nets)?;
        for t in self.nets_mut() {
            t.target = t.net.clone();
        }
        Ok(())
    }

    /// Writes the training state in `format`, with the agent's own counters `extra`: the header,
    /// [`StateMeta`], each network then its target (actor first), each optimiser's first and second
    /// moments, the replay ring and the end marker.
    pub(crate) fn save_state<E: Serialize>(
        &self,
        w: &mut dyn Write,
        format: &StateFormat,
        extra: E,
    ) -> Result<(), PersistError> {
        write_header(w, format.tag, STATE_FORMAT_VERSION)?;
        let meta = StateMeta {
            state_dim: self.state_dim,
            action_dim: self.action_dim,
            hidden: self.params.hidden.clone(),
            batch_size: self.params.batch_size,
            explore_steps: self.explorer.explore_steps,
            updates: self.updates,
            extra,
            clipped_actions: self.explorer.clipped_actions,
            adam_steps: (self.actor.adam.steps(), self.critics.each_ref().map(|c| c.adam.steps())),
            ou_state: self.explorer.ou_state(),
        };
        write_value(w, &meta)?;
        for t in self.nets() {
            write_f32s(w, t.net.params())?;
            write_f32s(w, t.target.params())?;
        }
        for t in self.nets() {
            write_f32s(w, t.adam.first_moments())?;
            write_f32s(w, t.adam.second_moments())?;
        }
        self.replay.save_state(w)?;
        write_u64(w, u64::from_le_bytes(*format.end))?;
        Ok(())
    }

    /// Restores a state written by [`ActorCritic::save_state`] in `format` for the same dimensions,
    /// hidden sizes, batch size, replay capacity and noise kind, and returns the agent's own
    /// counters, read after everything else (the agent may be partly overwritten on an error).
    pub(crate) fn load_state<E: DeserializeOwned>(
        &mut self,
        r: &mut dyn Read,
        format: &StateFormat,
    ) -> Result<E, PersistError> {
        let name = format.name;
        read_header(r, format.tag, STATE_FORMAT_VERSION, name)?;
        let meta: StateMeta<E, (u64, [u64; C])> = read_value(r, format.counters)?;
        let theirs = (meta.state_dim, meta.action_dim, &meta.hidden, meta.batch_size);
        let ours = (self.state_dim, self.action_dim, &self.params.hidden, self.params.batch_size);
        if theirs != ours {
            return Err(format_err(
                name,
                format!(
                    "state for dims {}/{}, hidden {:?}, batch {}; this agent has {}/{}, {:?}, {}",
                    theirs.0, theirs.1, theirs.2, theirs.3, ours.0, ours.1, ours.2, ours.3
                ),
            ));
        }
        if !self.explorer.set_ou_state(meta.ou_state.as_deref()) {
            return Err(format_err(name, "noise kind or size differs from this agent's"));
        }
        for t in self.nets_mut() {
            read_f32s_into(r, t.net.params_mut(), t.names.net)?;
            read_f32s_into(r, t.target.params_mut(), t.names.target)?;
        }
        let (actor_steps, critic_steps) = meta.adam_steps;
        for (t, steps) in self.nets_mut().zip(std::iter::once(actor_steps).chain(critic_steps)) {
            let (m, v, t_steps) = t.adam.state_mut();
            read_f32s_into(r, m, t.names.adam)?;
            read_f32s_into(r, v, t.names.adam)?;
            *t_steps = steps;
        }
        self.replay.load_state(r)?;
        if read_u64(r)? != u64::from_le_bytes(*format.end) {
            return Err(format_err(name, "missing end marker"));
        }
        self.explorer.explore_steps = meta.explore_steps;
        self.updates = meta.updates;
        self.explorer.clipped_actions = meta.clipped_actions;
        Ok(meta.extra)
    }
}
