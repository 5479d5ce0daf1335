//! How a run gets its components: the [`Factory`] trait (implemented for real crates in `build`,
//! and by fakes in tests).

use curiosity::RewardShaper;
use rl_core::rng::RlRng;
use rl_core::{Agent, Clusterer, Env};

use crate::RunnerError;

/// Builds the components of the runs of one experiment; `arm` indexes the experiment's arms.
pub trait Factory: Sync {
    /// The training environment (training layout, training start pose).
    ///
    /// # Errors
    /// The environment cannot be built.
    fn train_env(&self) -> Result<Box<dyn Env>, RunnerError>;
    /// The evaluation environment: training layout with the evaluation start jitter.
    ///
    /// # Errors
    /// The environment cannot be built.
    fn eval_env(&self) -> Result<Box<dyn Env>, RunnerError>;
    /// Names of the generalization layouts (e.g. `generalization:0` … `generalization:9`).
    fn layouts(&self) -> Vec<String>;
    /// An environment on generalization layout `layout` with the evaluation jitter.
    ///
    /// # Errors
    /// An unknown layout, or the environment cannot be built.
    fn layout_env(&self, layout: &str) -> Result<Box<dyn Env>, RunnerError>;
    /// A fresh agent of arm `arm`, initialised from `init`.
    ///
    /// # Errors
    /// Invalid parameters.
    fn agent(
        &self,
        arm: usize,
        state_dim: usize,
        action_dim: usize,
        init: &mut RlRng,
    ) -> Result<Box<dyn Agent>, RunnerError>;
    /// The clusterer of arm `arm` (`None` for a DDPG arm).
    ///
    /// # Errors
    /// Invalid parameters.
    fn clusterer(&self, arm: usize, input_dim: usize) -> Result<Option<Box<dyn Clusterer>>, RunnerError>;
    /// The reward shaper of arm `arm` (`None` without curiosity).
    ///
    /// # Errors
    /// Invalid parameters.
    fn shaper(&self, arm: usize) -> Result<Option<Box<dyn RewardShaper>>, RunnerError>;
    /// Returns of the configured baseline policy on `layout`, episodes seeded `seed + k`
    /// (`None` when no baseline is configured).
    ///
    /// # Errors
    /// The baseline cannot be run.
    fn baseline(&self, layout: &str, episodes: u32, seed: u64) -> Result<Option<Vec<f64>>, RunnerError>;
    /// True when the training, evaluation and test environments share one server (real TORCS: one
    /// race per UDP port): the training episode in progress at a record is then restarted after the
    /// evaluation episodes. Default false.
    fn shares_server(&self) -> bool {
        false
    }
}
