//! The environment trait.

use crate::{EnvError, EnvSpec, Persist, Real};

/// What happened in one step, beyond the observation and reward.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// The step ended in a collision (or, for TORCS, a crash, leaving the track or turning round).
    pub collision: bool,
    /// Action components that were outside [-1, 1] and were clipped by the environment.
    pub action_clipped: u32,
    /// The environment's backend (a simulator server) failed during this step: the episode was cut
    /// short (`truncated`), and the next `reset` restarts the backend. Counted by the runner.
    pub backend_restart: bool,
}

/// The result of one environment step.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Observation after the step (raw, in the units bounded by [`EnvSpec`]).
    pub obs: Vec<Real>,
    /// External reward of the step.
    pub reward: f64,
    /// A true end of the episode (collision): no bootstrapping past it.
    pub terminated: bool,
    /// A time limit or an external stop: the agent still bootstraps through it.
    pub truncated: bool,
    /// Extra facts about the step.
    pub info: StepInfo,
}

/// A continuous-control environment with actions in [-1, 1]^act_dim.
pub trait Env: Persist + Send {
    /// Shape and bounds of observations and actions.
    fn spec(&self) -> &EnvSpec;
    /// Starts an episode; `Some(seed)` draws the episode's randomness from `seed`, `None` continues
    /// the environment's own stream.
    ///
    /// # Errors
    /// The environment could not start an episode.
    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError>;
    /// Applies `action` for one step.
    ///
    /// # Errors
    /// A malformed action (wrong length, NaN), no episode running, or a backend failure.
    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError>;
    /// Where the agent is in the world's own units (sim2d: pixels), for trajectory metrics such as
    /// path length; `None` (the default) where the environment has no such plane.
    fn position(&self) -> Option<[f64; 2]> {
        None
    }
}

/// Checks an action's length and that it has no NaN, clipping other values into [-1, 1]; returns
/// the number of clipped components. Shared by every environment so the rules are one.
///
/// # Errors
/// [`EnvError::ActionLength`] or [`EnvError::ActionNan`].
pub fn check_action(action: &[Real], act_dim: usize, out: &mut [Real]) -> Result<u32, EnvError> {
    if action.len() != act_dim {
        return Err(EnvError::ActionLength { got: action.len(), expected: act_dim });
    }
    let mut clipped = 0;
    for (index, (o, &a)) in out.iter_mut().zip(action).enumerate() {
        if a.is_nan() {
            return Err(EnvError::ActionNan { index });
        }
        *o = if a > 1.0 {
            clipped += 1;
            1.0
        } else if a < -1.0 {
            clipped += 1;
            -1.0
        } else {
            a
        };
    }
    Ok(clipped)
}
