//! Algorithm 1 as a library: the per-step state pipeline ([`Pipeline`]: observation → [0, 1] →
//! the clusterer's encoding and winning prototype → the agent's state, then the reward shaper) and
//! the training loop on top of it ([`Trainer`]), which a runner adds records and files to.

use serde::{Deserialize, Serialize};

use crate::episode::ComponentError;
use crate::rng::{RlRng, stream};
use crate::{
    Agent, AgentError, ClusterError, Clusterer, Env, EnvError, EnvSpec, Mode, Real, Resonance, RewardShaper,
    ShapeError, ShapeInput, Shaped, SpecError, Transition, UpdateSums,
};

/// A failure of one stage of the [`Pipeline`]; [`PipelineError::within`] says where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// The observation does not fit the environment's spec.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The clusterer failed.
    #[error(transparent)]
    Cluster(#[from] ClusterError),
    /// The reward shaper failed.
    #[error(transparent)]
    Shape(#[from] ShapeError),
}

impl PipelineError {
    /// The error as a [`ComponentError`] that says where (`context`, e.g. `DDPG/seed-0 at step 7: state`).
    pub fn within(self, context: impl Into<String>) -> ComponentError {
        let c = context.into();
        match self {
            Self::Spec(e) => ComponentError::Spec(c, e),
            Self::Cluster(e) => ComponentError::Cluster(c, e),
            Self::Shape(e) => ComponentError::Shape(c, e),
        }
    }
}

/// What [`Pipeline::step`] made of an observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observed {
    /// The reward the agent learns from: shaped when there is a clusterer and a shaper, else external.
    pub reward: f64,
    /// The clusterer's resonance for the observation (`None` without a clusterer).
    pub resonance: Option<Resonance>,
    /// The shaper's output, when it ran.
    pub shaped: Option<Shaped>,
    /// Features of the observation clipped to the spec's bounds.
    pub clipped: usize,
}

/// The state of Algorithm 1 for each observation: mapped to [0, 1] by the environment's spec
/// (clipped features counted), then, with a clusterer, learnt and replaced by the winning
/// category's prototype (Fuzzy ART: complement coded); the reward optionally shaped from the
/// resonance (curiosity, eq. 9–11). Owns its components and every buffer: no allocation per step.
pub struct Pipeline {
    spec: EnvSpec,
    clusterer: Option<Box<dyn Clusterer>>,
    shaper: Option<Box<dyn RewardShaper>>,
    unit: Vec<Real>,
    encoded: Vec<Real>,
    state: Vec<Real>,
    next_state: Vec<Real>,
}

impl std::fmt::Debug for Pipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pipeline")
            .field("spec", &self.spec)
            .field("clusterer", &self.clusterer.as_ref().map(|c| c.n_categories()))
            .field("shaper", &self.shaper.is_some())
            .finish_non_exhaustive()
    }
}

impl Pipeline {
    /// A pipeline for observations of `spec`; the state is the clusterer's prototype (length
    /// `clusterer.state_dim()`) or the observation in [0, 1]. The shaper is used only with a clusterer.
    ///
    /// # Errors
    /// A clusterer whose input length is not the spec's observation length.
    pub fn new(
        spec: EnvSpec,
        clusterer: Option<Box<dyn Clusterer>>,
        shaper: Option<Box<dyn RewardShaper>>,
    ) -> Result<Self, PipelineError> {
        if let Some(c) = &clusterer {
            crate::check_len("clusterer input", c.input_dim(), spec.obs_dim).map_err(ClusterError::from)?;
        }
        let sdim = clusterer.as_ref().map_or(spec.obs_dim, |c| c.state_dim());
        Ok(Self {
            unit: vec![0.0; spec.obs_dim],
            encoded: vec![0.0; sdim],
            state: vec![0.0; sdim],
            next_state: vec![0.0; sdim],
            spec,
            clusterer,
            shaper,
        })
    }

    /// Length of the agent's state.
    pub fn state_dim(&self) -> usize {
        self.state.len()
    }

    /// The environment's spec.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The clusterer, if any.
    pub fn clusterer(&self) -> Option<&dyn Clusterer> {
        self.clusterer.as_deref()
    }

    /// The clusterer, mutably (evaluation classifies with it; a checkpoint saves it).
    pub fn clusterer_mut(&mut self) -> Option<&mut (dyn Clusterer + 'static)> {
        self.clusterer.as_deref_mut()
    }

    /// The reward shaper, if any.
    pub fn shaper(&self) -> Option<&dyn RewardShaper> {
        self.shaper.as_deref()
    }

    /// The reward shaper, mutably (a checkpoint restores it).
    pub fn shaper_mut(&mut self) -> Option<&mut (dyn RewardShaper + 'static)> {
        self.shaper.as_deref_mut()
    }

    /// The state of the current observation.
    pub fn state(&self) -> &[Real] {
        &self.state
    }

    /// Sets the current state (a checkpoint restores a running episode's).
    ///
    /// # Errors
    /// A state of another length than [`Pipeline::state_dim`].
    pub fn set_state(&mut self, state: &[Real]) -> Result<(), crate::LengthError> {
        crate::check_len("state", state.len(), self.state.len())?;
        self.state.copy_from_slice(state);
        Ok(())
    }

    /// The state of the observation last given to [`Pipeline::step`].
    pub fn next_state(&self) -> &[Real] {
        &self.next_state
    }

    fn observe(&mut self, obs: &[Real], next: bool) -> Result<(usize, Option<Resonance>), PipelineError> {
        let clipped = self.spec.normalise_into(obs, &mut self.unit)?;
        let out = if next { &mut self.next_state } else { &mut self.state };
        let Some(c) = self.clusterer.as_deref_mut() else {
            out.copy_from_slice(&self.unit);
            return Ok((clipped, None));
        };
        let r = c.learn(&self.unit)?;
        c.write_prototype(r.category, out)?;
        c.encode(&self.unit, &mut self.encoded)?;
        Ok((clipped, Some(r)))
    }

    /// The first observation of an episode becomes [`Pipeline::state`] (the clusterer learns from
    /// it). Returns the features clipped.
    ///
    /// # Errors
    /// An observation that does not fit the spec, or the clusterer's failure.
    pub fn reset(&mut self, obs: &[Real]) -> Result<usize, PipelineError> {
        Ok(self.observe(obs, false)?.0)
    }

    /// The observation reached by a step becomes [`Pipeline::next_state`] (the clusterer learns
    /// from it), and the step's `external` reward the agent's reward (shaped from the resonance
    /// when there is a shaper).
    ///
    /// # Errors
    /// As [`Pipeline::reset`], or the shaper's failure.
    pub fn step(&mut self, obs: &[Real], external: f64) -> Result<Observed, PipelineError> {
        let (clipped, resonance) = self.observe(obs, true)?;
        let shaped = match (self.shaper.as_deref_mut(), resonance) {
            (Some(sh), Some(resonance)) => Some(sh.shape(ShapeInput {
                external,
                resonance,
                encoded: &self.encoded,
                prototype: &self.next_state,
            })?),
            _ => None,
        };
        Ok(Observed { reward: shaped.map_or(external, |s| s.reward), resonance, shaped, clipped })
    }

    /// The episode goes on: the next state becomes the current one.
    pub fn advance(&mut self) {
        std::mem::swap(&mut self.state, &mut self.next_state);
    }
}

/// The random streams a training run owns: episode seeds, exploration noise and warm-up actions,
/// replay sampling (`stream(seed, "env" | "ddpg.noise" | "ddpg.replay")`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Streams {
    /// Seeds of the training episodes.
    pub env: RlRng,
    /// Exploration noise and warm-up actions.
    pub noise: RlRng,
    /// Replay sampling.
    pub replay: RlRng,
}

impl Streams {
    /// The streams of a run seeded `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            env: stream(seed, "env"),
            noise: stream(seed, "ddpg.noise"),
            replay: stream(seed, "ddpg.replay"),
        }
    }
}

/// The counters of a training run (a runner saves them in its checkpoints).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Steps done.
    pub step: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Observation features clipped to the spec's bounds so far.
    pub obs_clipped: u64,
    /// The next step starts an episode.
    pub need_reset: bool,
    /// The losses since the caller last took them.
    pub losses: UpdateSums,
    /// Backend (server) failures, each of which cut an episode short.
    pub server_restarts: u64,
    /// Seconds of training so far (kept by the caller, which knows what it counts).
    pub wall: f64,
}

/// What the record callback of [`Trainer::train`] asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on training.
    Continue,
    /// Stop now (the trainer stays usable: calling `train` again continues).
    Stop,
}

/// Algorithm 1: one agent learning in one environment through a [`Pipeline`], with its streams
/// and counters. `label` names the run in errors (`label at step N: phase`).
#[derive(Debug)]
pub struct Trainer {
    /// The state pipeline (clusterer and shaper included).
    pub pipeline: Pipeline,
    /// The run's random streams.
    pub streams: Streams,
    /// The run's counters.
    pub counters: Counters,
    label: String,
}

impl Trainer {
    /// A trainer at step 0 whose streams come from `seed`.
    pub fn new(pipeline: Pipeline, seed: u64, label: impl Into<String>) -> Self {
        let counters = Counters { need_reset: true, ..Counters::default() };
        Self { pipeline, streams: Streams::new(seed), counters, label: label.into() }
    }

    /// `label at step N: phase`, the context of an error.
    pub fn context(&self, phase: &str) -> String {
        format!("{} at step {}: {phase}", self.label, self.counters.step)
    }

    fn env_err(&self, phase: &'static str) -> impl FnOnce(EnvError) -> ComponentError + '_ {
        move |source| ComponentError::Env(self.context(phase), source)
    }

    fn agent_err(&self, phase: &'static str) -> impl FnOnce(AgentError) -> ComponentError + '_ {
        move |source| ComponentError::Agent(self.context(phase), source)
    }

    /// One step of Algorithm 1: a new episode if one is due (reset seeded from the `env` stream),
    /// act with exploration, step the environment, map the observation and shape the reward, store
    /// the transition, update the agent (losses summed in the counters).
    ///
    /// # Errors
    /// Any component's failure, saying where.
    pub fn step(&mut self, env: &mut dyn Env, agent: &mut dyn Agent) -> Result<(), ComponentError> {
        if self.counters.need_reset {
            let seed = rand::RngExt::random::<u64>(&mut self.streams.env);
            let obs = env.reset(Some(seed)).map_err(self.env_err("reset"))?;
            agent.begin_episode();
            let clipped = self.pipeline.reset(&obs).map_err(|e| e.within(self.context("state")))?;
            self.counters.obs_clipped += clipped as u64;
            self.counters.need_reset = false;
        }
        let action = agent
            .act(self.pipeline.state(), Mode::Explore, &mut self.streams.noise)
            .map_err(self.agent_err("act"))?;
        let st = env.step(&action).map_err(self.env_err("step"))?;
        let seen = match self.pipeline.step(&st.obs, st.reward) {
            Ok(seen) => seen,
            Err(e @ PipelineError::Shape(_)) => return Err(e.within(self.context("shape"))),
            Err(e) => return Err(e.within(self.context("next state"))),
        };
        self.counters.obs_clipped += seen.clipped as u64;
        self.counters.server_restarts += u64::from(st.info.backend_restart);
        let t = Transition {
            state: self.pipeline.state(),
            action: &action,
            reward: seen.reward,
            next_state: self.pipeline.next_state(),
            terminated: st.terminated,
        };
        agent.observe(t).map_err(self.agent_err("observe"))?;
        if let Some(u) = agent.update(&mut self.streams.replay).map_err(self.agent_err("update"))? {
            self.counters.losses.add(&u);
        }
        self.counters.step += 1;
        if st.terminated || st.truncated {
            self.counters.episodes += 1;
            self.counters.need_reset = true;
        } else {
            self.pipeline.advance();
        }
        Ok(())
    }

    /// Trains until `steps` steps are done, calling `on_record` every `every` steps and after the
    /// last one (the place for an evaluation, a log line, a checkpoint; it may stop the loop).
    ///
    /// # Errors
    /// A step's failure, or the callback's.
    pub fn train<E: From<ComponentError>>(
        &mut self,
        env: &mut dyn Env,
        agent: &mut dyn Agent,
        steps: u64,
        every: u64,
        on_record: &mut dyn FnMut(&mut Self, &mut dyn Agent) -> Result<Flow, E>,
    ) -> Result<(), E> {
        let every = every.max(1);
        while self.counters.step < steps {
            self.step(env, agent)?;
            if (self.counters.step.is_multiple_of(every) || self.counters.step == steps)
                && on_record(self, agent)? == Flow::Stop
            {
                break;
            }
        }
        Ok(())
    }
}
