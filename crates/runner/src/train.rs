//! One run (arm × seed) and its training loop, Algorithm 1; records, models and checkpoints are in
//! [`crate::record`], the greedy episodes in [`crate::evaluate`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rl_core::episode::ComponentError;
use rl_core::experiment::RunContext;
use rl_core::rng::stream;
use rl_core::train::{Pipeline, Trainer};
use rl_core::{Agent, Env, PersistError};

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
pub(crate) type Streams = rl_core::train::Streams;

/// Counters and sums saved in checkpoints.
pub(crate) type Counters = rl_core::train::Counters;

/// Every component and counter of a run in progress: Algorithm 1's [`Trainer`] (state pipeline,
/// streams, counters) with the run's environments, agent, records and best model.
///
/// Invariants: the agent takes the pipeline's state and the environment's actions (checked by
/// [`Run::new`]); `t.counters.step` only grows; a record is taken every `plan.every` steps and at
/// the last one, and every record is followed by a checkpoint; `best` is the record with the
/// highest reward so far (the first of equals).
pub struct Run {
    pub(crate) plan: RunPlan,
    pub(crate) env: Box<dyn Env>,
    pub(crate) eval_env: Box<dyn Env>,
    pub(crate) agent: Box<dyn Agent>,
    pub(crate) t: Trainer,
    pub(crate) rows: Vec<MetricsRow>,
    pub(crate) losses: Vec<LossRow>,
    pub(crate) best: Option<Best>,
    /// Evaluation takes the training env's server over (real TORCS): restart the episode after it.
    pub(crate) shares_server: bool,
    /// The worker of the runner's pool that runs it (its environments' `RunContext::job`).
    pub(crate) job: usize,
}

impl Run {
    /// Builds a fresh run (step 0) from the factory as job 0, with streams derived from the plan's seed.
    ///
    /// # Errors
    /// A component cannot be built, or their dimensions disagree.
    pub fn new(plan: RunPlan, factory: &dyn Factory) -> Result<Self, RunnerError> {
        Self::new_on(plan, factory, 0)
    }

    /// [`Run::new`] for worker `job` of the runner's pool (its environments get
    /// `RunContext { job, run_dir: the plan's directory }`).
    ///
    /// # Errors
    /// As [`Run::new`].
    pub fn new_on(plan: RunPlan, factory: &dyn Factory, job: usize) -> Result<Self, RunnerError> {
        let ctx = RunContext { job, run_dir: Some(&plan.dir) };
        let (env, eval_env) = (factory.env().train_env(&ctx)?, factory.env().eval_env(&ctx)?);
        let spec = env.spec().clone();
        let clusterer = factory.clusterer(plan.arm, spec.obs_dim)?;
        let state_dim = clusterer.as_ref().map_or(spec.obs_dim, |c| c.state_dim());
        let agent = factory.agent(plan.arm, state_dim, spec.act_dim, &mut stream(plan.seed, "ddpg.init"))?;
        let (got, needs) = ((agent.state_dim(), agent.action_dim()), (state_dim, spec.act_dim));
        if got != needs {
            return Err(BuildError::Dimensions { arm: plan.arm, got, needs }.into());
        }
        let pipeline = Pipeline::new(spec, clusterer, factory.shaper(plan.arm)?)
            .map_err(|e| RunnerError::from(e.within(format!("{}: building", plan.label()))))?;
        Ok(Self {
            t: Trainer::new(pipeline, plan.seed, plan.label()),
            plan,
            env,
            eval_env,
            agent,
            rows: Vec::new(),
            losses: Vec::new(),
            best: None,
            shares_server: factory.env().shares_server(),
            job,
        })
    }

    /// The plan.
    pub fn plan(&self) -> &RunPlan {
        &self.plan
    }

    /// Steps done.
    pub fn step(&self) -> u64 {
        self.t.counters.step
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
        self.t.context(phase)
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
        let (started, wall0) = (Instant::now(), self.t.counters.wall);
        let wall = |c: &mut Counters| c.wall = wall0 + started.elapsed().as_secs_f64();
        while self.t.counters.step < self.plan.steps {
            let step = self.t.counters.step;
            if (stop.load(Ordering::Relaxed) || stop_at.is_some_and(|s| step >= s)) && self.can_stop_here() {
                wall(&mut self.t.counters);
                self.checkpoint()?;
                return Ok(Outcome::Interrupted);
            }
            if let Err(e) = self.t.step(self.env.as_mut(), self.agent.as_mut()) {
                if matches!(e, ComponentError::Env(..)) && self.t.counters.step > 0 {
                    // The environment gave up (e.g. a server that cannot be relaunched): the episode
                    // is lost, the run so far is not. Resuming starts a new episode at this step.
                    self.t.counters.need_reset = true;
                    wall(&mut self.t.counters);
                    if let Err(ck) = self.checkpoint() {
                        return Err(RunnerError::CheckpointAfter {
                            error: Box::new(e.into()),
                            checkpoint: Box::new(ck),
                        });
                    }
                }
                return Err(e.into());
            }
            let step = self.t.counters.step;
            if step.is_multiple_of(self.plan.every) || step == self.plan.steps {
                wall(&mut self.t.counters);
                self.record()?;
                // The evaluation episodes took the server (real TORCS): the training race is gone.
                self.t.counters.need_reset |= self.shares_server;
                self.checkpoint()?;
            }
            if step.is_multiple_of(1000) {
                progress(step);
            }
        }
        progress(self.t.counters.step);
        Ok(Outcome::Finished)
    }

    /// A stop request is honoured between episodes, or mid-episode when the environment can save a
    /// running episode (sim2d). TORCS cannot (`PersistError::NotResumable`): its run goes on to the
    /// end of the episode, so that a stopped and resumed run equals an uninterrupted one.
    fn can_stop_here(&self) -> bool {
        self.t.counters.need_reset
            || !matches!(self.env.save_state(&mut std::io::sink()), Err(PersistError::NotResumable { .. }))
    }
}
