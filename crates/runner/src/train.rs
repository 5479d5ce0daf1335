//! One run (arm × seed): Algorithm 1, evaluation records, best model, checkpoints.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use curiosity::{RewardShaper, ShapeInput};
use rand::RngExt;
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, Clusterer, Env, EnvSpec, Mode, PersistError, Real, Resonance, Transition};
use serde::{Deserialize, Serialize};

use crate::metrics::{self, MetricsRow};
use crate::{Factory, RunnerError};

/// What one run does (all numbers already resolved from the experiment).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunPlan {
    /// Index of the arm in the experiment.
    pub arm: usize,
    /// Name of the arm.
    pub arm_name: String,
    /// The run's seed (every random stream derives from it).
    pub seed: u64,
    /// Training steps.
    pub steps: u64,
    /// Steps between records.
    pub every: u64,
    /// Greedy evaluation episodes per record.
    pub eval_episodes: u32,
    /// Evaluation episode k uses seed `eval_seed + k`.
    pub eval_seed: u64,
    /// Episodes per generalization layout and model.
    pub generalization_episodes: u32,
    /// The run directory (`<experiment>/<arm>/seed-<k>`).
    pub dir: PathBuf,
}

impl RunPlan {
    /// `arm/seed-k`, for messages.
    pub fn label(&self) -> String {
        format!("{}/seed-{}", self.arm_name, self.seed)
    }
}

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

/// The best record so far.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Step of the record.
    pub step: u64,
    /// Its avg_episode_reward.
    pub reward: f64,
}

/// Counters and sums saved in checkpoints.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Counters {
    pub step: u64,
    pub episodes: u64,
    pub obs_clipped: u64,
    pub need_reset: bool,
    pub q_sum: f64,
    pub p_sum: f64,
    pub n_updates: u64,
    /// Updates that trained the actor (all of DDPG's; every `policy_delay`-th of TD3's).
    pub n_policy: u64,
    /// Backend (server) failures since the run started, each of which cut an episode short.
    pub server_restarts: u64,
    pub wall: f64,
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
    pub(crate) best: Option<Best>,
    /// Evaluation takes the training env's server over (real TORCS): restart the episode after it.
    shares_server: bool,
    spec: EnvSpec,
    unit: Vec<Real>,
    encoded: Vec<Real>,
    pub(crate) state: Vec<Real>,
    next_state: Vec<Real>,
}

/// Maps a raw observation to the agent's state: [0, 1] by the spec (clipped features counted), then
/// the winning prototype if there is a clusterer (learning or classifying). Writes `out` (and
/// `encoded` = the clusterer's encoding of the observation) and returns (clipped, resonance).
#[allow(clippy::too_many_arguments)] // the buffers are the caller's, to avoid allocating per step
pub(crate) fn to_state(
    spec: &EnvSpec,
    clusterer: Option<&mut (dyn Clusterer + '_)>,
    learn: bool,
    obs: &[Real],
    unit: &mut [Real],
    encoded: &mut [Real],
    out: &mut [Real],
    context: &str,
) -> Result<(usize, Option<Resonance>), RunnerError> {
    let clipped = spec
        .normalise_into(obs, unit)
        .map_err(|source| RunnerError::Spec { context: context.to_string(), source })?;
    let cl = |source| RunnerError::Cluster { context: context.to_string(), source };
    match clusterer {
        None => {
            out.copy_from_slice(unit);
            Ok((clipped, None))
        }
        Some(c) => {
            let r = if learn { c.learn(unit) } else { c.classify(unit) }.map_err(cl)?;
            c.write_prototype(r.category, out).map_err(cl)?;
            if learn {
                c.encode(unit, encoded).map_err(cl)?;
            }
            Ok((clipped, Some(r)))
        }
    }
}

/// Runs one greedy episode with the clusterer in classify mode (no learning); external reward only.
///
/// # Errors
/// Any component's failure.
pub fn greedy_episode(
    env: &mut dyn Env,
    agent: &mut dyn Agent,
    mut clusterer: Option<&mut (dyn Clusterer + '_)>,
    seed: u64,
    context: &str,
) -> Result<EpisodeOutcome, RunnerError> {
    let spec = env.spec().clone();
    let sdim = agent.state_dim();
    let mut unit = vec![0.0; spec.obs_dim];
    let mut enc = vec![0.0; sdim];
    let mut s = vec![0.0; sdim];
    let mut rng = stream(seed, "eval");
    let env_err = |source| RunnerError::Env { context: context.to_string(), source };
    let mut obs = env.reset(Some(seed)).map_err(env_err)?;
    let (mut reward, mut steps) = (0.0, 0u64);
    loop {
        to_state(&spec, clusterer.as_deref_mut(), false, &obs, &mut unit, &mut enc, &mut s, context)?;
        let a = agent
            .act(&s, Mode::Greedy, &mut rng)
            .map_err(|source| RunnerError::Agent { context: context.to_string(), source })?;
        let st = env.step(&a).map_err(env_err)?;
        reward += st.reward;
        steps += 1;
        if st.terminated || st.truncated {
            return Ok(EpisodeOutcome {
                reward,
                steps,
                collided: st.info.collision,
                backend_restart: st.info.backend_restart,
            });
        }
        if steps >= 10_000_000 {
            return Err(RunnerError::Build(format!(
                "{context}: evaluation episode did not end in 10^7 steps"
            )));
        }
        obs = st.obs;
    }
}

impl Run {
    /// Builds a fresh run (step 0) from the factory, with streams derived from the plan's seed.
    ///
    /// # Errors
    /// A component cannot be built, or their dimensions disagree.
    pub fn new(plan: RunPlan, factory: &dyn Factory) -> Result<Self, RunnerError> {
        let env = factory.train_env()?;
        let eval_env = factory.eval_env()?;
        let spec = env.spec().clone();
        let clusterer = factory.clusterer(plan.arm, spec.obs_dim)?;
        let state_dim = clusterer.as_ref().map_or(spec.obs_dim, |c| c.state_dim());
        let mut init = stream(plan.seed, "ddpg.init");
        let agent = factory.agent(plan.arm, state_dim, spec.act_dim, &mut init)?;
        if agent.state_dim() != state_dim || agent.action_dim() != spec.act_dim {
            return Err(RunnerError::Build(format!(
                "{}: agent takes states of {} and gives actions of {}, the run needs {state_dim} and {}",
                plan.label(),
                agent.state_dim(),
                agent.action_dim(),
                spec.act_dim
            )));
        }
        let shaper = factory.shaper(plan.arm)?;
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
            plan,
            env,
            eval_env,
            agent,
            clusterer,
            shaper,
            rng,
            c: Counters { need_reset: true, ..Counters::default() },
            rows: Vec::new(),
            best: None,
            shares_server: factory.shares_server(),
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

    /// The best record so far.
    pub fn best(&self) -> Option<Best> {
        self.best
    }

    fn ctx(&self, phase: &str) -> String {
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
        let started = Instant::now();
        let wall0 = self.c.wall;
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
                if matches!(e, RunnerError::Env { .. }) && self.c.step > 0 {
                    // The environment gave up (e.g. a server that cannot be relaunched): the episode
                    // is lost, the run so far is not. Resuming starts a new episode at this step.
                    self.c.need_reset = true;
                    wall(&mut self.c);
                    if let Err(ck) = self.checkpoint() {
                        return Err(RunnerError::Build(format!("{e}; and the checkpoint failed: {ck}")));
                    }
                }
                return Err(e);
            }
            if self.c.step.is_multiple_of(self.plan.every) || self.c.step == self.plan.steps {
                wall(&mut self.c);
                self.record()?;
                if self.shares_server && !self.c.need_reset {
                    // The evaluation episodes took the server: the training race is gone.
                    self.c.need_reset = true;
                }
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

    /// One step of Algorithm 1.
    fn one_step(&mut self) -> Result<(), RunnerError> {
        if self.c.need_reset {
            let seed = self.rng.env.random::<u64>();
            let obs = self
                .env
                .reset(Some(seed))
                .map_err(|source| RunnerError::Env { context: self.ctx("reset"), source })?;
            self.agent.begin_episode();
            let ctx = self.ctx("state");
            let (clipped, _) = to_state(
                &self.spec,
                self.clusterer.as_deref_mut(),
                true,
                &obs,
                &mut self.unit,
                &mut self.encoded,
                &mut self.state,
                &ctx,
            )?;
            self.c.obs_clipped += clipped as u64;
            self.c.need_reset = false;
        }
        let action = self
            .agent
            .act(&self.state, Mode::Explore, &mut self.rng.noise)
            .map_err(|source| RunnerError::Agent { context: self.ctx("act"), source })?;
        let st = self
            .env
            .step(&action)
            .map_err(|source| RunnerError::Env { context: self.ctx("step"), source })?;
        let ctx = self.ctx("next state");
        let (clipped, resonance) = to_state(
            &self.spec,
            self.clusterer.as_deref_mut(),
            true,
            &st.obs,
            &mut self.unit,
            &mut self.encoded,
            &mut self.next_state,
            &ctx,
        )?;
        self.c.obs_clipped += clipped as u64;
        self.c.server_restarts += u64::from(st.info.backend_restart);
        let reward = match (&mut self.shaper, resonance) {
            (Some(sh), Some(resonance)) => {
                sh.shape(ShapeInput {
                    external: st.reward,
                    resonance,
                    encoded: &self.encoded,
                    prototype: &self.next_state,
                })
                .map_err(|source| RunnerError::Shape { context: ctx.clone(), source })?
                .reward
            }
            _ => st.reward,
        };
        self.agent
            .observe(Transition {
                state: &self.state,
                action: &action,
                reward,
                next_state: &self.next_state,
                terminated: st.terminated,
            })
            .map_err(|source| RunnerError::Agent { context: self.ctx("observe"), source })?;
        if let Some(u) = self
            .agent
            .update(&mut self.rng.replay)
            .map_err(|source| RunnerError::Agent { context: self.ctx("update"), source })?
        {
            self.c.q_sum += u.q_loss;
            if let Some(p) = u.policy_loss {
                self.c.p_sum += p;
                self.c.n_policy += 1;
            }
            self.c.n_updates += 1;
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

    /// Mean external return of the greedy evaluation episodes on the training layout.
    ///
    /// # Errors
    /// Any component's failure.
    pub fn evaluate(&mut self) -> Result<f64, RunnerError> {
        let ctx = self.ctx("evaluation");
        let mut sum = 0.0;
        for k in 0..self.plan.eval_episodes {
            let o = greedy_episode(
                self.eval_env.as_mut(),
                self.agent.as_mut(),
                self.clusterer.as_deref_mut(),
                self.plan.eval_seed + u64::from(k),
                &ctx,
            )?;
            sum += o.reward;
            self.c.server_restarts += u64::from(o.backend_restart);
        }
        Ok(sum / f64::from(self.plan.eval_episodes))
    }

    fn record(&mut self) -> Result<(), RunnerError> {
        let reward = self.evaluate()?;
        let (n, n_policy) = (self.c.n_updates, self.c.n_policy);
        let mean = |s: f64, n: u64| if n == 0 { None } else { Some(s / n as f64) };
        let row = MetricsRow {
            step: self.c.step,
            avg_episode_reward: reward,
            q_loss: mean(self.c.q_sum, n),
            policy_loss: mean(self.c.p_sum, n_policy),
            categories: self.clusterer.as_ref().map_or(0, |c| c.n_categories() as u64),
            episodes: self.c.episodes,
            obs_clipped: self.c.obs_clipped,
            server_restarts: self.c.server_restarts,
            wall_seconds: self.c.wall,
        };
        self.c.q_sum = 0.0;
        self.c.p_sum = 0.0;
        self.c.n_updates = 0;
        self.c.n_policy = 0;
        self.rows.push(row);
        metrics::write_metrics(&self.plan.dir.join("metrics.csv"), &self.rows)?;
        if self.best.is_none_or(|b| reward > b.reward) {
            self.best = Some(Best { step: self.c.step, reward });
            self.save_model(&self.plan.dir.join("best"))?;
        }
        Ok(())
    }

    /// Saves the trained model: `dir/agent/` (Agent::save) and `dir/clusterer.bin` (its state).
    ///
    /// # Errors
    /// I/O or component failures.
    pub fn save_model(&self, dir: &Path) -> Result<(), RunnerError> {
        let tmp = dir.with_extension("tmp");
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| RunnerError::io(&tmp, e))?;
        }
        std::fs::create_dir_all(tmp.join("agent")).map_err(|e| RunnerError::io(&tmp, e))?;
        self.agent
            .save(&tmp.join("agent"))
            .map_err(|source| RunnerError::Agent { context: format!("saving {}", dir.display()), source })?;
        if let Some(c) = &self.clusterer {
            let path = tmp.join("clusterer.bin");
            rl_core::io::write_atomic_with(&path, |w| c.save_state(w)).map_err(|source| {
                RunnerError::Persist { context: format!("saving {}", path.display()), source }
            })?;
        }
        if dir.exists() {
            std::fs::remove_dir_all(dir).map_err(|e| RunnerError::io(dir, e))?;
        }
        std::fs::rename(&tmp, dir).map_err(|e| RunnerError::io(dir, e))
    }
}

/// A saved model loaded into fresh components: the agent and the clusterer (if the arm has one).
pub type LoadedModel = (Box<dyn Agent>, Option<Box<dyn Clusterer>>);

/// Loads a model saved by [`Run::save_model`] into fresh components of arm `arm`.
///
/// # Errors
/// Missing files or components that do not match.
pub fn load_model(
    factory: &dyn Factory,
    arm: usize,
    seed: u64,
    dir: &Path,
    spec: &EnvSpec,
) -> Result<LoadedModel, RunnerError> {
    let mut clusterer = factory.clusterer(arm, spec.obs_dim)?;
    let state_dim = clusterer.as_ref().map_or(spec.obs_dim, |c| c.state_dim());
    let mut agent = factory.agent(arm, state_dim, spec.act_dim, &mut stream(seed, "ddpg.init"))?;
    agent
        .load(&dir.join("agent"))
        .map_err(|source| RunnerError::Agent { context: format!("loading {}", dir.display()), source })?;
    if let Some(c) = clusterer.as_mut() {
        let path = dir.join("clusterer.bin");
        let f = std::fs::File::open(&path).map_err(|e| RunnerError::io(&path, e))?;
        c.load_state(&mut std::io::BufReader::new(f)).map_err(|source| RunnerError::Persist {
            context: format!("loading {}", path.display()),
            source,
        })?;
    }
    Ok((agent, clusterer))
}
