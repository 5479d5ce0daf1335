//! Greedy episodes (the one loop): a record's evaluation on the training layout, the
//! generalization test of a finished run, and `artpilot eval` on a saved model.

use std::path::Path;

use rl_core::rng::stream;
use rl_core::{Agent, Clusterer, Env, Mode};

use crate::experiment::{RunInfo, read_run_info};
use crate::factory::Factory;
use crate::metrics::{EpisodeRow, Model};
use crate::record::load_model;
use crate::train::{Run, to_state};
use crate::{Registry, RunnerError, ValidExperiment};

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

/// A greedy episode longer than this is an error (an environment that never ends).
const MAX_EPISODE_STEPS: u64 = 10_000_000;

/// Runs one greedy episode (actions from `stream(seed, "eval")`, reset with `seed`) with the
/// clusterer in classify mode; external reward only. `watch` sees the environment after the reset
/// and after every step.
///
/// # Errors
/// Any component's failure, or an episode that does not end in 10⁷ steps.
pub fn greedy_episode<E: Env + ?Sized>(
    env: &mut E,
    agent: &mut dyn Agent,
    mut clusterer: Option<&mut (dyn Clusterer + '_)>,
    seed: u64,
    context: &str,
    watch: &mut dyn FnMut(&E),
) -> Result<EpisodeOutcome, RunnerError> {
    let spec = env.spec().clone();
    let sdim = agent.state_dim();
    let (mut unit, mut enc, mut s) = (vec![0.0; spec.obs_dim], vec![0.0; sdim], vec![0.0; sdim]);
    let mut rng = stream(seed, "eval");
    let env_err = |source| RunnerError::Env(context.to_string(), source);
    let mut obs = env.reset(Some(seed)).map_err(env_err)?;
    watch(env);
    let (mut reward, mut steps) = (0.0, 0u64);
    loop {
        to_state(&spec, clusterer.as_deref_mut(), false, &obs, &mut unit, &mut enc, &mut s, context)?;
        let a = agent
            .act(&s, Mode::Greedy, &mut rng)
            .map_err(|source| RunnerError::Agent(context.to_string(), source))?;
        let st = env.step(&a).map_err(env_err)?;
        watch(env);
        reward += st.reward;
        steps += 1;
        if st.terminated || st.truncated {
            let (collided, backend_restart) = (st.info.collision, st.info.backend_restart);
            return Ok(EpisodeOutcome { reward, steps, collided, backend_restart });
        }
        if steps >= MAX_EPISODE_STEPS {
            return Err(RunnerError::EndlessEpisode { context: context.to_string(), steps });
        }
        obs = st.obs;
    }
}

impl Run {
    /// Mean external return of the greedy evaluation episodes on the training layout (episode k
    /// seeded `eval_seed + k`, the same at every record).
    ///
    /// # Errors
    /// Any component's failure.
    pub fn evaluate(&mut self) -> Result<f64, RunnerError> {
        let ctx = self.ctx("evaluation");
        let mut sum = 0.0;
        for k in 0..self.plan.eval_episodes {
            let seed = self.plan.eval_seed + u64::from(k);
            let cl = self.clusterer.as_deref_mut();
            let o = greedy_episode(self.eval_env.as_mut(), self.agent.as_mut(), cl, seed, &ctx, &mut |_| {})?;
            sum += o.reward;
            self.c.server_restarts += u64::from(o.backend_restart);
        }
        Ok(sum / f64::from(self.plan.eval_episodes))
    }

    /// The generalization test: the final and the best model on every layout of the environment,
    /// `generalization_episodes` each (episode k seeded `eval_seed + k`).
    ///
    /// # Errors
    /// Component failures.
    pub fn generalize(&mut self, factory: &dyn Factory) -> Result<Vec<EpisodeRow>, RunnerError> {
        let plan = self.plan.clone();
        let spec = self.env.spec().clone();
        let (mut best_agent, mut best_clusterer) =
            load_model(factory, plan.arm, plan.seed, &plan.dir.join("best"), &spec)?;
        let mut rows = Vec::new();
        for model in [Model::Final, Model::Best] {
            for layout in factory.env().layouts() {
                let mut env = factory.env().layout_env(&layout)?;
                for k in 0..plan.generalization_episodes {
                    let ctx =
                        format!("{}: generalization ({} model, {layout})", plan.label(), model.as_str());
                    let (agent, cl) = match model {
                        Model::Final => (self.agent.as_mut(), self.clusterer.as_deref_mut()),
                        Model::Best => (best_agent.as_mut(), best_clusterer.as_deref_mut()),
                    };
                    let o = greedy_episode(
                        env.as_mut(),
                        agent,
                        cl,
                        plan.eval_seed + u64::from(k),
                        &ctx,
                        &mut |_| {},
                    )?;
                    rows.push(EpisodeRow {
                        model,
                        layout: layout.clone(),
                        episode: k,
                        reward: o.reward,
                        steps: o.steps,
                        collided: o.collided,
                        path_length: None,
                        max_distance: None,
                        cells_visited: None,
                    });
                }
            }
        }
        Ok(rows)
    }
}

/// A run directory's `run.json` and its experiment, checked against `registry`.
///
/// # Errors
/// A missing or malformed run.json, or an experiment that no longer checks.
pub fn open_run(run_dir: &Path, registry: &Registry) -> Result<(RunInfo, ValidExperiment), RunnerError> {
    let info = read_run_info(run_dir)?;
    let path = run_dir.join("run.json");
    let valid = info.experiment.check(registry).map_err(|e| crate::config::located("", &path, e))?;
    Ok((info, valid))
}

/// Greedy episodes of a run's saved model: on `layout` (a layout name, or whatever else the
/// environment accepts: sim2d takes a family for all its members; default the experiment's
/// generalization layouts), `episodes` each (default `generalization_episodes`), seeds
/// `eval.seed + k`. Returns (layout, outcomes).
///
/// # Errors
/// A missing model or run.json, or an unknown layout.
pub fn eval_run(
    run_dir: &Path,
    model: Model,
    layout: Option<&str>,
    episodes: Option<u32>,
    registry: &Registry,
) -> Result<Vec<(String, Vec<EpisodeOutcome>)>, RunnerError> {
    let (info, valid) = open_run(run_dir, registry)?;
    let envs = match layout {
        Some(name) => valid.envs().named_envs(name)?,
        None => {
            let names = valid.envs().layouts();
            names
                .into_iter()
                .map(|n| valid.envs().layout_env(&n).map(|e| (n, e)))
                .collect::<Result<_, _>>()?
        }
    };
    let mut out = Vec::new();
    for (name, mut env) in envs {
        let dir = run_dir.join(model.as_str());
        let (mut agent, mut clusterer) = load_model(&valid, info.plan.arm, info.plan.seed, &dir, env.spec())?;
        let ctx = format!("eval {} on {name}", run_dir.display());
        let mut v = Vec::new();
        for k in 0..episodes.unwrap_or(info.plan.generalization_episodes) {
            let seed = info.plan.eval_seed + u64::from(k);
            v.push(greedy_episode(
                env.as_mut(),
                agent.as_mut(),
                clusterer.as_deref_mut(),
                seed,
                &ctx,
                &mut |_| {},
            )?);
        }
        out.push((name, v));
    }
    Ok(out)
}
