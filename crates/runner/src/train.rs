//! One run (arm × seed) and its training loop, Algorithm 1; records, models and checkpoints are in
//! [`crate::record`], the greedy episodes in [`crate::evaluate`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use curiosity::{RewardShaper, ShapeInput};
use rand::RngExt;
use rl_core::episode::{ComponentError, observe_state};
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, Clusterer, Env, EnvSpec, Mode, PersistError, Real, Resonance, Transition, UpdateSums};
use serde::{Deserialize, Serialize};

use crate::metrics::MetricsRow;
use crate::record::LossRow;
use crate::{BuildError, Factory, RunnerError};
pub use report::run_dir::{Best, RunPlan};

/// How a call to [`Run::train`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// All steps done.
    Finished,
    /// Stopped at a step boundary after a stop request; a checkpoint was written.
    Interrupted,
}

/// The random streams a run owns (saved in checkpoints).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Streams {
    /// Seeds of the training episodes.
    pub env: RlRng,
    /// Exploration noise and warm-up actions.
    pub noise: RlRng,
    /// Replay sampling.
    pub replay: RlRng,
}

/// Counters and sums saved in checkpoints.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Counters {
    pub step: u64,
    pub episodes: u64,
    pub obs_clipped: u64,
    pub need_reset: bool,
    /// The losses since the last record.
    pub losses: UpdateSums,
    /// Backend (server) failures since the run started, each of which cut an episode short.
    pub server_restarts: u64,
    pub wall: f64,
}

/// Every component and counter of a run in progress.
pub struct Run {
    pub(crate) plan: RunPlan,
    pub(crate) env: Box<dyn Env>,
    pub(crate) eval_env: Box<dyn Env>,
    pub(crate) agent: Box<dyn Agent>,
    pub(crate) clusterer: Option<Box<dyn Clusterer>>,
    pub(crate) shaper: Option<Box<dyn RewardShaper>>,
    pub(crate) rng: Streams,
    pub(crate) c: Counters,
    pub(crate) rows: Vec<MetricsRow>,
    pub(crate) losses: Vec<LossRow>,
    pub(crate) best: Option<Best>,
    /// Evaluation takes the training env's server over (real TORCS): restart the episode after it.
    pub(crate) shares_server: bool,
    spec: EnvSpec,
    unit: Vec<Real>,
    encoded: Vec<Real>,
    pub(crate) state: Vec<Real>,
    next_state: Vec<Real>,
}

impl Run {
    /// Builds a fresh run (step 0) from the factory, with streams derived from the plan's seed.
    ///
    /// # Errors
    /// A component cannot be built, or their dimensions disagree.
    pub fn new(plan: RunPlan, factory: &dyn Factory) -> Result<Self, RunnerError> {
        let (env, eval_env) = (factory.env().train_env()?, factory.env().eval_env()?);
        let spec = env.spec().clone();
        let clusterer = factory.clusterer(plan.arm, spec.obs_dim)?;
        let state_dim = clusterer.as_ref().map_or(spec.obs_dim, |c| c.state_dim());
        let agent = factory.agent(plan.arm, state_dim, spec.act_dim, &mut stream(plan.seed, "ddpg.init"))?;
        let (got, needs) = ((agent.state_dim(), agent.action_dim()), (state_dim, spec.act_dim));
        if got != needs {
            return Err(BuildError::Dimensions { arm: plan.arm, got, needs }.into());
        }
        let rng = Streams {
            env: stream(plan.seed, "env"),
            noise: stream(plan.seed, "ddpg.noise"),
            replay: stream(plan.seed, "ddpg.replay"),
        };
        Ok(Self {
            unit: vec![0.0; spec.obs_dim],
            encoded: vec![0.0; state_dim],
            state: vec![0.0; state_dim],
            next_state: vec![0.0; state_dim],
            spec,
            shaper: factory.shaper(plan.arm)?,
            plan,
            env,
            eval_env,
            agent,
            clusterer,
            rng,
            c: Counters { need_reset: true, ..Counters::default() },
            rows: Vec::new(),
            losses: Vec::new(),
            best: None,
            shares_server: factory.env().shares_server(),
        })
    }

    /// The plan.
    pub fn plan(&self) -> &RunPlan {
        &self.plan
    }

    /// Steps done.
    pub fn step(&self) -> u64 {
        self.c.step
    }

    /// The records so far.
    pub fn rows(&self) -> &[MetricsRow] {
        &self.rows
    }

    /// The agent's extra losses per record so far (`extra_losses.csv`).
    pub fn losses(&self) -> &[LossRow] {
        &self.losses
    }

    /// The best record so far.
    pub fn best(&self) -> Option<Best> {
        self.best
    }

    pub(crate) fn ctx(&self, phase: &str) -> String {
        format!("{} at step {}: {phase}", self.plan.label(), self.c.step)
    }

    /// Trains until `plan.steps`, recording every `plan.every` steps (and at the last step) and
    /// checkpointing at each record. Stops early at a step boundary (an episode boundary if the
    /// environment cannot save a running episode), with a checkpoint, when `stop` is set or when
    /// `stop_at` steps are reached. `progress` gets the step count now and then.
    ///
    /// # Errors
    /// Any component's failure, or I/O.
    pub fn train(
        &mut self,
        stop: &AtomicBool,
        stop_at: Option<u64>,
        progress: &dyn Fn(u64),
    ) -> Result<Outcome, RunnerError> {
        let (started, wall0) = (Instant::now(), self.c.wall);
        let wall = |c: &mut Counters| c.wall = wall0 + started.elapsed().as_secs_f64();
        while self.c.step < self.plan.steps {
            if (stop.load(Ordering::Relaxed) || stop_at.is_some_and(|s| self.c.step >= s))
                && self.can_stop_here()
            {
                wall(&mut self.c);
                self.checkpoint()?;
                return Ok(Outcome::Interrupted);
            }
            if let Err(e) = self.one_step() {
                if matches!(e, RunnerError::Component(ComponentError::Env(..))) && self.c.step > 0 {
                    // The environment gave up (e.g. a server that cannot be relaunched): the episode
                    // is lost, the run so far is not. Resuming starts a new episode at this step.
                    self.c.need_reset = true;
                    wall(&mut self.c);
                    if let Err(ck) = self.checkpoint() {
                        return Err(RunnerError::CheckpointAfter {
                            error: Box::new(e),
                            checkpoint: Box::new(ck),
                        });
                    }
                }
                return Err(e);
            }
            if self.c.step.is_multiple_of(self.plan.every) || self.c.step == self.plan.steps {
                wall(&mut self.c);
                self.record()?;
                // The evaluation episodes took the server (real TORCS): the training race is gone.
                self.c.need_reset |= self.shares_server;
                self.checkpoint()?;
            }
            if self.c.step.is_multiple_of(1000) {
                progress(self.c.step);
            }
        }
        progress(self.c.step);
        Ok(Outcome::Finished)
    }

    /// A stop request is honoured between episodes, or mid-episode when the environment can save a
    /// running episode (sim2d). TORCS cannot (`PersistError::NotResumable`): its run goes on to the
    /// end of the episode, so that a stopped and resumed run equals an uninterrupted one.
    fn can_stop_here(&self) -> bool {
        self.c.need_reset
            || !matches!(self.env.save_state(&mut std::io::sink()), Err(PersistError::NotResumable { .. }))
    }

    /// Observation → state with the clusterer learning; counts clipped features.
    fn set_state(&mut self, obs: &[Real], next: bool, phase: &str) -> Result<Option<Resonance>, RunnerError> {
        let ctx = self.ctx(phase);
        let out = if next { &mut self.next_state } else { &mut self.state };
        let cl = self.clusterer.as_deref_mut();
        let (clipped, r) =
            observe_state(&self.spec, cl, true, obs, &mut self.unit, &mut self.encoded, out, &ctx)?;
        self.c.obs_clipped += clipped as u64;
        Ok(r)
    }

    fn agent_err(&self, phase: &'static str) -> impl FnOnce(rl_core::AgentError) -> RunnerError + '_ {
        move |source| ComponentError::Agent(self.ctx(phase), source).into()
    }

    fn env_err(&self, phase: &'static str) -> impl FnOnce(rl_core::EnvError) -> RunnerError + '_ {
        move |source| ComponentError::Env(self.ctx(phase), source).into()
    }

    /// One step of Algorithm 1.
    fn one_step(&mut self) -> Result<(), RunnerError> {
        if self.c.need_reset {
            let seed = self.rng.env.random::<u64>();
            let obs = self.env.reset(Some(seed)).map_err(self.env_err("reset"))?;
            self.agent.begin_episode();
            self.set_state(&obs, false, "state")?;
            self.c.need_reset = false;
        }
        let action =
            self.agent.act(&self.state, Mode::Explore, &mut self.rng.noise).map_err(self.agent_err("act"))?;
        let st = self.env.step(&action).map_err(self.env_err("step"))?;
        let resonance = self.set_state(&st.obs, true, "next state")?;
        self.c.server_restarts += u64::from(st.info.backend_restart);
        let reward = match (&mut self.shaper, resonance) {
            (Some(sh), Some(resonance)) => {
                let input = ShapeInput {
                    external: st.reward,
                    resonance,
                    encoded: &self.encoded,
                    prototype: &self.next_state,
                };
                sh.shape(input).map_err(|source| RunnerError::Shape(self.ctx("shape"), source))?.reward
            }
            _ => st.reward,
        };
        let t = Transition {
            state: &self.state,
            action: &action,
            reward,
            next_state: &self.next_state,
            terminated: st.terminated,
        };
        self.agent.observe(t).map_err(self.agent_err("observe"))?;
        if let Some(u) = self.agent.update(&mut self.rng.replay).map_err(self.agent_err("update"))? {
            self.c.losses.add(&u);
        }
        self.c.step += 1;
        if st.terminated || st.truncated {
            self.c.episodes += 1;
            self.c.need_reset = true;
        } else {
            std::mem::swap(&mut self.state, &mut self.next_state);
        }
        Ok(())
    }
}
