//! How a run gets its components: an experiment's environments ([`EnvFactory`], one per
//! `[env.<tag>]` entry of the [`crate::Registry`]) and each arm's agent, clusterer and shaper
//! ([`Factory`], implemented by [`crate::ValidExperiment`] and by fakes in tests).

use std::path::{Path, PathBuf};

use curiosity::RewardShaper;
use report::{BaselineSpec, EnvKind};
use rl_core::rng::RlRng;
use rl_core::{Agent, Clusterer, Env};

use crate::RunnerError;
use crate::envs::launch::NotRunnable;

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

/// What the report needs from the environment.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvFacts {
    /// Which table of the paper the experiment has the shape of (default `Sim2d`, Table 3's).
    pub kind: EnvKind,
    /// The scripted baseline's scores per layout, if `report.baseline` names one.
    pub baseline: Option<BaselineSpec>,
}

/// The environments of one experiment: training, evaluation and generalization.
pub trait EnvFactory: Send + Sync {
    /// The training environment (every episode is reset with a seed from the run's `env` stream).
    ///
    /// # Errors
    /// The environment cannot be built.
    fn train_env(&self) -> Result<Box<dyn Env>, RunnerError>;
    /// The evaluation environment (the training layout; sim2d: with the evaluation start jitter).
    ///
    /// # Errors
    /// The environment cannot be built.
    fn eval_env(&self) -> Result<Box<dyn Env>, RunnerError>;
    /// Names of the generalization layouts (`FAMILY:k` groups them into report families).
    fn layouts(&self) -> Vec<String>;
    /// An environment on generalization layout `layout`.
    ///
    /// # Errors
    /// An unknown layout, or the environment cannot be built.
    fn layout_env(&self, layout: &str) -> Result<Box<dyn Env>, RunnerError>;
    /// The environments `artpilot eval --layout NAME` runs (default: the one layout `name`).
    ///
    /// # Errors
    /// An unknown name.
    fn named_envs(&self, name: &str) -> Result<NamedEnvs, RunnerError> {
        Ok(vec![(name.to_string(), self.layout_env(name)?)])
    }
    /// True when the environments share one server (real TORCS: one race per UDP port): the training
    /// episode in progress at a record is restarted after the evaluation episodes. Default false.
    fn shares_server(&self) -> bool {
        false
    }
    /// What the report needs (kind, baseline scores over `episodes` episodes seeded `seed + k`).
    ///
    /// # Errors
    /// A failing baseline.
    fn facts(&self, episodes: u32, seed: u64) -> Result<EnvFacts, RunnerError> {
        let _ = (episodes, seed);
        Ok(EnvFacts { kind: EnvKind::Sim2d, baseline: None })
    }
    /// What keeps this valid configuration from running on this machine (default nothing).
    fn not_runnable(&self) -> Vec<NotRunnable> {
        Vec::new()
    }
}

/// Builds the components of the runs of one experiment; `arm` indexes the experiment's arms.
pub trait Factory: Sync {
    /// The environments.
    fn env(&self) -> &dyn EnvFactory;
    /// A fresh agent of arm `arm`, initialised from `init`.
    ///
    /// # Errors
    /// The agent cannot be built.
    fn agent(
        &self,
        arm: usize,
        state_dim: usize,
        action_dim: usize,
        init: &mut RlRng,
    ) -> Result<Box<dyn Agent>, RunnerError>;
    /// The clusterer of arm `arm` (`None`: the state is the normalised observation).
    ///
    /// # Errors
    /// The clusterer cannot be built.
    fn clusterer(&self, arm: usize, input_dim: usize) -> Result<Option<Box<dyn Clusterer>>, RunnerError>;
    /// The reward shaper of arm `arm` (`None` without curiosity).
    ///
    /// # Errors
    /// The shaper cannot be built.
    fn shaper(&self, arm: usize) -> Result<Option<Box<dyn RewardShaper>>, RunnerError>;
}
