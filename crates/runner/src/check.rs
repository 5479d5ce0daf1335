//! Validation, once: [`Experiment::check`] checks every section (each crate's own `check()`, through
//! the [`Registry`] for the environment and the agents) and returns the [`ValidExperiment`] that the
//! runs are built from.

use std::collections::BTreeSet;

use curiosity::{CuriosityValidParams, PrototypeCuriosity, RewardShaper};
use fuzzy_art::{FuzzyArt, FuzzyArtValidParams};
use rl_core::memory::RunMemory;
use rl_core::rng::RlRng;
use rl_core::{Agent, Clusterer};

use crate::config::{ClustererConfig, Experiment};
use crate::factory::Factory;
use crate::registry::AgentBuilder;
use crate::{BuildError, FieldError, Registry, RunnerError};
use rl_core::experiment::{EnvContext, EnvFactory};

/// An experiment whose every section passed its check, with the builders of its components.
pub struct ValidExperiment {
    exp: Experiment,
    resolved: Experiment,
    env: Box<dyn EnvFactory>,
    arms: Vec<ValidArm>,
}

struct ValidArm {
    agent: AgentBuilder,
    art: Option<FuzzyArtValidParams<f32>>,
    curiosity: Option<CuriosityValidParams>,
}

impl std::fmt::Debug for ValidExperiment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ValidExperiment").field("experiment", &self.exp).finish_non_exhaustive()
    }
}

impl ValidExperiment {
    /// The experiment as written (after overrides).
    pub fn experiment(&self) -> &Experiment {
        &self.exp
    }

    /// The experiment with every section's defaults filled in and agents tagged (`[agent.ddpg]`):
    /// what `experiment.toml` and each `run.json` hold.
    pub fn resolved(&self) -> &Experiment {
        &self.resolved
    }

    /// The environments.
    pub fn envs(&self) -> &dyn EnvFactory {
        self.env.as_ref()
    }

    /// Each arm's runs and the memory one takes: its agent's and its clusterer's estimates, keyed
    /// as in the file.
    ///
    /// # Errors
    /// The environments' spec or a clusterer cannot be built.
    pub fn memory(&self) -> Result<Vec<RunMemory>, RunnerError> {
        let (s, runs) = (self.env.spec()?, self.exp.seeds.len());
        let arm = |(i, a): (usize, &ValidArm)| {
            let art = a.art.map(|p| p.memory(s.obs_dim).within(&format!("arms[{i}].clusterer.fuzzy_art")));
            let state = self.clusterer(i, s.obs_dim)?.map_or(s.obs_dim, |c| c.state_dim());
            Ok(RunMemory { needs: a.agent.memory(state, s.act_dim).into_iter().chain(art).collect(), runs })
        };
        self.arms.iter().enumerate().map(arm).collect()
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s != "."
        && s != ".."
        && s.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

fn bad<T>(key: impl Into<String>, message: impl std::fmt::Display) -> Result<T, FieldError> {
    Err(FieldError::root(key, message))
}

fn name_problem(s: &str) -> String {
    format!("{s:?} is not allowed: use 1–64 letters, digits, '-', '_' or '.'")
}

impl Experiment {
    /// Checks every section and builds the checked experiment; the first problem as the dotted key
    /// at fault (see [`crate::config::load`] for its line and column) and what is allowed.
    ///
    /// # Errors
    /// The first invalid value, unknown tag or inconsistency.
    pub fn check(&self, registry: &Registry) -> Result<ValidExperiment, FieldError> {
        if !valid_name(&self.name) {
            return bad("name", name_problem(&self.name));
        }
        if let Some(e) = self.slurm.as_ref().and_then(|s| s.check().err()) {
            return bad(format!("slurm.{}", e.field), format!("{:?}: {}", e.value, e.reason));
        }
        if self.sweep.is_some() {
            return bad(
                "sweep",
                "this file is a sweep: load it with runner::study::load (as `artpilot run` does)",
            );
        }
        if self.seeds.is_empty() {
            return bad("seeds", "must list at least one seed");
        }
        let mut seen = BTreeSet::new();
        if let Some((i, s)) = self.seeds.iter().enumerate().find(|(_, s)| !seen.insert(*s)) {
            return bad(format!("seeds[{i}]"), format!("seed {s} is listed twice"));
        }
        let e = &self.eval;
        for (key, v) in [
            ("train.steps", self.train.steps),
            ("eval.every", e.every),
            ("eval.episodes", e.episodes.into()),
            ("eval.generalization_episodes", e.generalization_episodes.into()),
        ] {
            if v == 0 {
                return bad(key, "must be at least 1, got 0");
            }
        }
        let (agent, agent_resolved) = registry.build_agent("agent", &self.agent)?;
        let mut tags = self.env.keys();
        let (Some(tag), None) = (tags.next(), tags.next()) else {
            let known = registry.env_tags().join("], [env.");
            return bad("env", format!("name exactly one environment: [env.{known}]"));
        };
        let ctx = EnvContext {
            generalization_episodes: e.generalization_episodes,
            base_dir: &self.base_dir,
            exp_dir: self.dir(),
            baseline: self.report.baseline.as_deref(),
        };
        let (env, env_resolved) =
            registry.build_env(tag, &self.env[tag], &ctx).map_err(|e| e.within(&format!("env.{tag}")))?;
        if self.arms.is_empty() {
            return bad("arms", "must list at least one [[arms]] table");
        }
        let mut resolved = Experiment { agent: agent_resolved, ..self.clone() };
        resolved.env = toml::Table::from_iter([(tag.clone(), env_resolved)]);
        let (mut names, mut arms) = (BTreeSet::new(), Vec::new());
        for (i, arm) in self.arms.iter().enumerate() {
            let key = |k: &str| format!("arms[{i}].{k}");
            if !valid_name(&arm.name) {
                return bad(key("name"), name_problem(&arm.name));
            }
            if !names.insert(arm.name.as_str()) {
                return bad(key("name"), format!("arm name {:?} is used twice", arm.name));
            }
            let agent = match &arm.agent {
                Some(t) => {
                    let (a, r) = registry.build_agent(&key("agent"), t)?;
                    resolved.arms[i].agent = Some(r);
                    a
                }
                None => agent.clone(),
            };
            let art = match &arm.clusterer {
                Some(ClustererConfig::FuzzyArt(p)) => Some(
                    p.check()
                        .map_err(|e| FieldError::new(e.field(), e).within(&key("clusterer.fuzzy_art")))?,
                ),
                None => None,
            };
            let curiosity = match &arm.curiosity {
                Some(_) if art.is_none() => {
                    let msg =
                        "curiosity needs a clusterer: add clusterer = { fuzzy_art = { … } } to this arm";
                    return bad(key("curiosity"), msg);
                }
                Some(c) => Some(
                    c.clone().check().map_err(|e| FieldError::new(e.field(), e).within(&key("curiosity")))?,
                ),
                None => None,
            };
            arms.push(ValidArm { agent, art, curiosity });
        }
        Ok(ValidExperiment { exp: self.clone(), resolved, env, arms })
    }
}

impl Factory for ValidExperiment {
    fn env(&self) -> &dyn EnvFactory {
        self.env.as_ref()
    }

    fn agent(
        &self,
        arm: usize,
        state_dim: usize,
        action_dim: usize,
        init: &mut RlRng,
    ) -> Result<Box<dyn Agent>, RunnerError> {
        Ok(self.arms[arm].agent.build(state_dim, action_dim, init)?)
    }

    fn clusterer(&self, arm: usize, input_dim: usize) -> Result<Option<Box<dyn Clusterer>>, RunnerError> {
        let Some(p) = self.arms[arm].art else { return Ok(None) };
        let art = FuzzyArt::<f32>::new(p, input_dim)
            .map_err(|e| BuildError::component(format!("arms[{arm}].clusterer"), e))?;
        Ok(Some(Box::new(art)))
    }

    fn shaper(&self, arm: usize) -> Result<Option<Box<dyn RewardShaper>>, RunnerError> {
        Ok(self.arms[arm]
            .curiosity
            .clone()
            .map(|p| Box::new(PrototypeCuriosity::new(p)) as Box<dyn RewardShaper>))
    }
}
