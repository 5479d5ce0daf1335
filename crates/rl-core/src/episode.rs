//! The state of Algorithm 1 (an observation mapped to [0, 1], then to the winning prototype when
//! there is a clusterer) and greedy evaluation episodes built on it.

use crate::rng::stream;
use crate::trail::{Trail, TrailMetrics};
use crate::{
    Agent, AgentError, ClusterError, Clusterer, Env, EnvError, EnvSpec, Mode, Real, Resonance, SpecError,
};

/// A component failed (environment, agent, clusterer, or an observation against its spec), with
/// where (run and phase).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ComponentError {
    /// The environment failed.
    #[error("{0}: environment: {1}")]
    Env(String, EnvError),
    /// The agent failed.
    #[error("{0}: agent: {1}")]
    Agent(String, AgentError),
    /// The clusterer failed.
    #[error("{0}: clusterer: {1}")]
    Cluster(String, ClusterError),
    /// An observation did not fit the environment's spec.
    #[error("{0}: observation: {1}")]
    Spec(String, SpecError),
    /// The reward shaper failed.
    #[error("{0}: reward shaping: {1}")]
    Shape(String, crate::ShapeError),
    /// A greedy episode that never ends (the environment never terminates nor truncates).
    #[error("{context}: the episode did not end in {steps} steps")]
    EndlessEpisode {
        /// Where.
        context: String,
        /// Steps taken.
        steps: u64,
    },
}

/// Maps a raw observation to the agent's state: to [0, 1] by `spec` (clipped features counted),
/// then, with a clusterer, to the winning category's prototype (learning from the input if `learn`,
/// else classifying it). Writes `out`, and `encoded` (the clusterer's encoding of the input) when
/// learning; `unit` is scratch of length `obs_dim`. Returns (clipped features, resonance).
///
/// # Errors
/// An observation that does not fit `spec`, or the clusterer's failure; `context` says where.
#[allow(clippy::too_many_arguments)] // the buffers are the caller's, to avoid allocating per step
pub fn observe_state(
    spec: &EnvSpec,
    clusterer: Option<&mut (dyn Clusterer + '_)>,
    learn: bool,
    obs: &[Real],
    unit: &mut [Real],
    encoded: &mut [Real],
    out: &mut [Real],
    context: &str,
) -> Result<(usize, Option<Resonance>), ComponentError> {
    let clipped =
        spec.normalise_into(obs, unit).map_err(|source| ComponentError::Spec(context.to_string(), source))?;
    let cl = |source| ComponentError::Cluster(context.to_string(), source);
    let Some(c) = clusterer else {
        out.copy_from_slice(unit);
        return Ok((clipped, None));
    };
    let r = if learn { c.learn(unit) } else { c.classify(unit) }.map_err(cl)?;
    c.write_prototype(r.category, out).map_err(cl)?;
    if learn {
        c.encode(unit, encoded).map_err(cl)?;
    }
    Ok((clipped, Some(r)))
}

/// One greedy episode's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeOutcome {
    /// External return.
    pub reward: f64,
    /// Steps.
    pub steps: u64,
    /// Ended in a collision.
    pub collided: bool,
    /// The environment's backend failed during the episode (cut short; restarted at the next reset).
    pub backend_restart: bool,
    /// Path length, distance and cells, where the environment reports a position.
    pub trail: Option<TrailMetrics>,
}

/// A greedy episode longer than this is an error (an environment that never ends).
pub const MAX_EPISODE_STEPS: u64 = 10_000_000;

/// Runs one greedy episode: reset with `seed`, actions in [`Mode::Greedy`] with any randomness
/// from `stream(seed, "eval")`, the clusterer classifying (not learning); external reward only.
/// `watch` sees the environment after the reset and after every step.
///
/// # Errors
/// Any component's failure (`context` says where), or an episode that does not end in
/// [`MAX_EPISODE_STEPS`] steps.
pub fn greedy_episode<E: Env + ?Sized>(
    env: &mut E,
    agent: &mut dyn Agent,
    mut clusterer: Option<&mut (dyn Clusterer + '_)>,
    seed: u64,
    context: &str,
    watch: &mut dyn FnMut(&E),
) -> Result<EpisodeOutcome, ComponentError> {
    let spec = env.spec().clone();
    let sdim = agent.state_dim();
    let (mut unit, mut enc, mut s) = (vec![0.0; spec.obs_dim], vec![0.0; sdim], vec![0.0; sdim]);
    let mut rng = stream(seed, "eval");
    let env_err = |source| ComponentError::Env(context.to_string(), source);
    let mut obs = env.reset(Some(seed)).map_err(env_err)?;
    let mut trail = Trail::default();
    trail.push(env.position());
    watch(env);
    let (mut reward, mut steps) = (0.0, 0u64);
    loop {
        let cl = clusterer.as_deref_mut();
        observe_state(&spec, cl, false, &obs, &mut unit, &mut enc, &mut s, context)?;
        let a = agent
            .act(&s, Mode::Greedy, &mut rng)
            .map_err(|source| ComponentError::Agent(context.to_string(), source))?;
        let st = env.step(&a).map_err(env_err)?;
        trail.push(env.position());
        watch(env);
        reward += st.reward;
        steps += 1;
        if st.terminated || st.truncated {
            let (collided, backend_restart) = (st.info.collision, st.info.backend_restart);
            let trail = trail.metrics();
            return Ok(EpisodeOutcome { reward, steps, collided, backend_restart, trail });
        }
        if steps >= MAX_EPISODE_STEPS {
            return Err(ComponentError::EndlessEpisode { context: context.to_string(), steps });
        }
        obs = st.obs;
    }
}

/// `n` greedy episodes, episode k reset with seed `seed + k` ([`greedy_episode`] without a watcher).
///
/// # Errors
/// As [`greedy_episode`].
pub fn greedy_episodes<E: Env + ?Sized>(
    env: &mut E,
    agent: &mut dyn Agent,
    mut clusterer: Option<&mut (dyn Clusterer + '_)>,
    n: u32,
    seed: u64,
    context: &str,
) -> Result<Vec<EpisodeOutcome>, ComponentError> {
    (0..n)
        .map(|k| {
            let cl = clusterer.as_deref_mut();
            greedy_episode(env, agent, cl, seed + u64::from(k), context, &mut |_| {})
        })
        .collect()
}
