//! How a run gets its components: the experiment's environments (an [`EnvFactory`] from the
//! `[env.<tag>]` entry of the [`crate::Registry`]) and each arm's agent, clusterer and shaper
//! ([`Factory`], implemented by [`crate::ValidExperiment`] and by fakes in tests).

use curiosity::RewardShaper;
use rl_core::experiment::EnvFactory;
use rl_core::rng::RlRng;
use rl_core::{Agent, Clusterer};

use crate::RunnerError;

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
