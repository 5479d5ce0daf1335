//! The environments of an experiment, as a runner builds them from one configuration section
//! ([`EnvFactory`]), and the errors such a section's check and build report.
//!
//! An environment crate implements [`EnvFactory`] for its own checked configuration; a runner
//! registers one builder per section tag (`[env.sim2d]`) and never names the environment's types.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::memory::MemoryNeed;
use crate::rng::RlRng;
use crate::{Agent, BoxError, Env, EnvSpec};

/// Environments by layout name.
pub type NamedEnvs = Vec<(String, Box<dyn Env>)>;

/// What an environment builder may use besides its own section.
#[derive(Clone, Debug)]
pub struct EnvContext<'a> {
    /// `eval.generalization_episodes`.
    pub generalization_episodes: u32,
    /// The folder of the config file (relative paths resolve against it).
    pub base_dir: &'a Path,
    /// The experiment's output directory, `<output>/<name>`.
    pub exp_dir: PathBuf,
    /// `report.baseline`: a scripted policy of the environment (an error where it has none).
    pub baseline: Option<&'a str>,
}

/// Where one run's environments are built: the worker of the runner's pool (real TORCS gives job k
/// port 3001 + k) and the run's directory (where a server writes its log). Passed explicitly to
/// every [`EnvFactory`] method that builds an environment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunContext<'a> {
    /// 0-based worker index in the runner's pool (0 outside a pool).
    pub job: usize,
    /// The run directory, if there is one.
    pub run_dir: Option<&'a Path>,
}

/// The scripted baseline policy's mean return per layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineSpec {
    /// The policy's name (sim2d: `reactive`).
    pub name: String,
    /// Mean return per layout (the same episodes and seeds as the arms' generalization test).
    pub per_layout: BTreeMap<String, f64>,
}

/// What the report needs from the environment.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvFacts {
    /// What the environment is, as a report names it (sim2d: `sim2d`; torcs-link: `torcs`, or
    /// `torcs_simulator` for its loopback simulator). A report that does not know the label treats
    /// the environment as a user's own (the default facts say `custom`).
    pub label: String,
    /// The scripted baseline's scores per layout, if `report.baseline` names one.
    pub baseline: Option<BaselineSpec>,
}

/// The environments of one experiment: training, evaluation and generalization.
pub trait EnvFactory: Send + Sync {
    /// The training environment (every episode is reset with a seed from the run's `env` stream).
    ///
    /// # Errors
    /// The environment cannot be built.
    fn train_env(&self, run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError>;
    /// The evaluation environment (the training layout; sim2d: with the evaluation start jitter).
    ///
    /// # Errors
    /// The environment cannot be built.
    fn eval_env(&self, run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError>;
    /// Names of the generalization layouts (`FAMILY:k` groups them into report families).
    fn layouts(&self) -> Vec<String>;
    /// An environment on generalization layout `layout`.
    ///
    /// # Errors
    /// An unknown layout, or the environment cannot be built.
    fn layout_env(&self, layout: &str, run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError>;
    /// The environments `artpilot eval --layout NAME` runs (default: the one layout `name`).
    ///
    /// # Errors
    /// An unknown name.
    fn named_envs(&self, name: &str, run: &RunContext<'_>) -> Result<NamedEnvs, BuildError> {
        Ok(vec![(name.to_string(), self.layout_env(name, run)?)])
    }
    /// True when the environments share one server (real TORCS: one race per UDP port): the training
    /// episode in progress at a record is restarted after the evaluation episodes. Default false.
    fn shares_server(&self) -> bool {
        false
    }
    /// What the report needs (a label, baseline scores over `episodes` episodes seeded `seed + k`).
    ///
    /// # Errors
    /// A failing baseline.
    fn facts(&self, episodes: u32, seed: u64) -> Result<EnvFacts, BuildError> {
        let _ = (episodes, seed);
        Ok(EnvFacts { label: "custom".into(), baseline: None })
    }
    /// The environments' observation and action lengths and bounds (the same for every
    /// environment of the experiment), e.g. for a memory estimate before anything runs. Default:
    /// the training environment's, built for the purpose; an environment whose build starts
    /// something (a server, a simulator) returns it without building.
    ///
    /// # Errors
    /// The environment cannot be built.
    fn spec(&self) -> Result<EnvSpec, BuildError> {
        Ok(self.train_env(&RunContext::default())?.spec().clone())
    }
    /// What keeps this valid configuration from running on this machine (default nothing).
    fn not_runnable(&self) -> Vec<NotRunnable> {
        Vec::new()
    }
    /// The environment variables (name, value) this configuration was read with and depends on, as
    /// they are set now, so that a command continuing the experiment sets them again (torcs:
    /// `ARTPILOT_TORCS` when a launch uses `${prefix}`). Default none.
    fn env_vars(&self) -> Vec<(String, String)> {
        Vec::new()
    }
}

/// A problem that keeps a valid configuration from running on this machine.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotRunnable {
    /// Dotted key (e.g. `env.torcs.train.launch.program`).
    pub key: String,
    /// The value after expansion.
    pub value: String,
    /// Why it cannot run.
    pub reason: String,
}

impl std::fmt::Display for NotRunnable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "not runnable here: {} = {:?}: {}", self.key, self.value, self.reason)
    }
}

fn key_prefix(key: &str) -> String {
    if key.is_empty() { String::new() } else { format!("key `{key}`: ") }
}

/// A problem found while checking a configuration: the dotted key at fault and what is wrong.
///
/// Section builders name keys relative to their section (`max_steps` in `[env.sim2d]`); the runner
/// prefixes the section's path. [`FieldError::root`] names a key of the whole document instead.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", key_prefix(key))]
pub struct FieldError {
    /// Dotted key (`arms[1].clusterer.fuzzy_art.vigilance`); empty for the section itself.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
    root: bool,
}

impl FieldError {
    /// A problem at `key`, relative to the section being checked.
    pub fn new(key: impl Into<String>, message: impl std::fmt::Display) -> Self {
        Self { key: key.into(), message: message.to_string(), root: false }
    }

    /// A problem at `key`, a key of the whole document.
    pub fn root(key: impl Into<String>, message: impl std::fmt::Display) -> Self {
        Self { root: true, ..Self::new(key, message) }
    }

    /// The error with its key placed under `section` (unless it is a document key).
    pub fn within(self, section: &str) -> Self {
        if self.root {
            return self;
        }
        let key = match self.key.as_str() {
            "" => section.to_string(),
            k if k.starts_with('[') => format!("{section}{k}"),
            k => format!("{section}.{k}"),
        };
        Self { key, ..self }
    }
}

/// A checked agent section (what a runner's `[agent.<tag>]` entry returns): builds fresh agents of
/// given state and action lengths, and says how much memory one takes.
pub trait AgentFactory: Send + Sync {
    /// A fresh agent for states of `state_dim` and actions of `action_dim` values, initialised from
    /// `init`.
    ///
    /// # Errors
    /// The agent cannot be built.
    fn build(
        &self,
        state_dim: usize,
        action_dim: usize,
        init: &mut RlRng,
    ) -> Result<Box<dyn Agent>, BuildError>;
    /// The most memory one such agent takes over a run, by part (keys relative to the section:
    /// `replay_capacity`, `hidden`, …), without building it.
    fn memory(&self, state_dim: usize, action_dim: usize) -> Vec<MemoryNeed>;
}

/// A shared [`AgentFactory`].
pub type AgentBuilder = std::sync::Arc<dyn AgentFactory>;

/// `builder` with its memory keys placed under `section` (the section's key in the document:
/// `agent.ddpg`, `arms[1].agent.td3`), as a runner's registry hands it out.
pub fn keyed(builder: AgentBuilder, section: &str) -> AgentBuilder {
    struct Keyed(AgentBuilder, String);
    impl AgentFactory for Keyed {
        fn build(&self, s: usize, a: usize, init: &mut RlRng) -> Result<Box<dyn Agent>, BuildError> {
            self.0.build(s, a, init)
        }
        fn memory(&self, s: usize, a: usize) -> Vec<MemoryNeed> {
            self.0.memory(s, a).into_iter().map(|n| n.within(&self.1)).collect()
        }
    }
    std::sync::Arc::new(Keyed(builder, section.to_string()))
}

/// A component of a run could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A constructor failed (`what`: the component, e.g. `agent`, `env.torcs`).
    #[error("{what}: {source}")]
    Component {
        /// The component (a config key where there is one).
        what: String,
        /// The constructor's error.
        source: BoxError,
    },
    /// A layout the environment does not have.
    #[error("unknown layout {layout:?}: this experiment has {}", known.join(", "))]
    UnknownLayout {
        /// The name asked for.
        layout: String,
        /// The names it has.
        known: Vec<String>,
    },
    /// A command that needs another environment (e.g. `render` draws sim2d runs only).
    #[error("{command} needs an [env.{needs}] experiment, this one is [env.{found}]")]
    WrongEnv {
        /// The command.
        command: &'static str,
        /// The environment it needs.
        needs: &'static str,
        /// The experiment's environment.
        found: String,
    },
    /// An agent whose dimensions do not fit the run.
    #[error("arm {arm}: the agent takes (state, action) lengths {got:?}, the run needs {needs:?}")]
    Dimensions {
        /// Index of the arm.
        arm: usize,
        /// The agent's (state, action) lengths.
        got: (usize, usize),
        /// The run's.
        needs: (usize, usize),
    },
}

impl BuildError {
    /// A failed constructor of `what`.
    pub fn component(what: impl Into<String>, e: impl Into<BoxError>) -> Self {
        Self::Component { what: what.into(), source: e.into() }
    }
}
