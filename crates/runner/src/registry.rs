//! The registries of environments and agents, keyed by their TOML tag (`[env.sim2d]`,
//! `[agent.td3]`): a new environment or agent is a new entry, from this crate or from a user's own
//! code, not an edit of the runner.

use std::collections::BTreeMap;

use serde::Serialize;
use serde::de::DeserializeOwned;

pub use rl_core::experiment::AgentBuilder;
use rl_core::experiment::{EnvContext, EnvFactory};

use crate::FieldError;

type EnvEntry = Box<
    dyn Fn(&toml::Value, &EnvContext<'_>) -> Result<(Box<dyn EnvFactory>, toml::Value), FieldError>
        + Send
        + Sync,
>;
type AgentEntry = Box<dyn Fn(&toml::Value) -> Result<(AgentBuilder, toml::Value), FieldError> + Send + Sync>;

/// Environment and agent builders by tag. [`Registry::default`] holds `sim2d`, `torcs`, `ddpg`, `td3`.
pub struct Registry {
    envs: BTreeMap<String, EnvEntry>,
    agents: BTreeMap<String, AgentEntry>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry")
            .field("envs", &self.env_tags())
            .field("agents", &self.agent_tags())
            .finish()
    }
}

impl Default for Registry {
    fn default() -> Self {
        Self::empty()
            .env("sim2d", sim2d::experiment::build)
            .env("torcs", torcs_link::experiment::build)
            .agent("ddpg", ddpg::experiment::build_ddpg)
            .agent("td3", ddpg::experiment::build_td3)
    }
}

impl Registry {
    /// No entries.
    pub fn empty() -> Self {
        Self { envs: BTreeMap::new(), agents: BTreeMap::new() }
    }

    /// Adds (or replaces) environment `tag`: `[env.<tag>]` is deserialised as `C` (its errors are
    /// located in the file) and `build` checks it and returns the experiment's environments.
    pub fn env<C, F>(mut self, tag: &str, build: F) -> Self
    where
        C: DeserializeOwned + Serialize,
        F: Fn(C, &EnvContext<'_>) -> Result<Box<dyn EnvFactory>, FieldError> + Send + Sync + 'static,
    {
        let entry = move |v: &toml::Value, ctx: &EnvContext<'_>| {
            let (c, resolved) = section::<C>(v)?;
            Ok((build(c, ctx)?, resolved))
        };
        self.envs.insert(tag.to_string(), Box::new(entry));
        self
    }

    /// Adds (or replaces) agent `tag`: `[agent.<tag>]` is deserialised as `C` and `build` checks it.
    pub fn agent<C, F>(mut self, tag: &str, build: F) -> Self
    where
        C: DeserializeOwned + Serialize,
        F: Fn(C) -> Result<AgentBuilder, FieldError> + Send + Sync + 'static,
    {
        let entry = move |v: &toml::Value| {
            let (c, resolved) = section::<C>(v)?;
            Ok((build(c)?, resolved))
        };
        self.agents.insert(tag.to_string(), Box::new(entry));
        self
    }

    /// The environment tags.
    pub fn env_tags(&self) -> Vec<&str> {
        self.envs.keys().map(String::as_str).collect()
    }

    /// The agent tags.
    pub fn agent_tags(&self) -> Vec<&str> {
        self.agents.keys().map(String::as_str).collect()
    }

    /// Checks `[env.<tag>]`; the error's key is relative to the section.
    pub(crate) fn build_env(
        &self,
        tag: &str,
        v: &toml::Value,
        ctx: &EnvContext<'_>,
    ) -> Result<(Box<dyn EnvFactory>, toml::Value), FieldError> {
        let known = self.env_tags().join(", ");
        let entry = self.envs.get(tag).ok_or_else(|| {
            FieldError::new("", format!("unknown environment `{tag}`: registered are {known}"))
        })?;
        entry(v, ctx)
    }

    /// Checks an agent table found at `key` (`agent`, `arms[2].agent`): `{ <tag> = { … } }` with a
    /// registered tag, or else a flat DDPG table (the form of configs from before `[agent.<tag>]`).
    /// Returns the builder and the resolved, tagged table.
    pub(crate) fn build_agent(
        &self,
        key: &str,
        t: &toml::Table,
    ) -> Result<(AgentBuilder, toml::Table), FieldError> {
        let tagged = t.keys().find(|k| self.agents.contains_key(*k));
        let (tag, value, key) = match tagged {
            Some(tag) if t.len() == 1 => (tag.as_str(), t[tag].clone(), format!("{key}.{tag}")),
            Some(tag) => {
                let msg = format!(
                    "`{tag}` selects the agent: its settings go inside {key}.{tag}, nothing beside it"
                );
                return Err(FieldError::root(format!("{key}.{tag}"), msg));
            }
            None => ("ddpg", toml::Value::Table(t.clone()), key.to_string()),
        };
        let (builder, resolved) = self.agents[tag](&value).map_err(|e| e.within(&key))?;
        Ok((rl_core::experiment::keyed(builder, &key), toml::Table::from_iter([(tag.to_string(), resolved)])))
    }
}

/// `[env.<tag>]` or `[agent.<tag>]` as `C`, and its resolved form; the error names the key in it.
fn section<C: DeserializeOwned + Serialize>(v: &toml::Value) -> Result<(C, toml::Value), FieldError> {
    toml_keys::parse_section(v).map_err(|e| FieldError::new(e.key, e.message))
}
