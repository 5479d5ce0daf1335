//! Greedy episodes (the one loop): a record's evaluation on the training layout, the
//! generalization test of a finished run, and `artpilot eval` on a saved model.

use std::path::Path;

pub use rl_core::episode::{EpisodeOutcome, MAX_EPISODE_STEPS, greedy_episode, greedy_episodes};
pub use rl_core::trail::{TRAIL_CELL, TrailMetrics};

pub use report::run_dir::{check_model, check_run_dir};

use rl_core::experiment::RunContext;

use crate::experiment::{RUN_INFO, RunInfo, read_run_info};
use crate::factory::Factory;
use crate::metrics::{EpisodeRow, Model};
use crate::record::load_model;
use crate::train::Run;
use crate::{Registry, RunnerError, ValidExperiment};

impl Run {
    /// Mean external return of the greedy evaluation episodes on the training layout (episode k
    /// seeded `eval_seed + k`, the same at every record).
    ///
    /// # Errors
    /// Any component's failure.
    pub fn evaluate(&mut self) -> Result<f64, RunnerError> {
        let ctx = self.ctx("evaluation");
        let (n, seed, cl) = (self.plan.eval_episodes, self.plan.eval_seed, self.t.pipeline.clusterer_mut());
        let mut sum = 0.0;
        for o in greedy_episodes(self.eval_env.as_mut(), self.agent.as_mut(), cl, n, seed, &ctx)? {
            sum += o.reward;
            self.t.counters.server_restarts += u64::from(o.backend_restart);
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
                let ctx = RunContext { job: self.job, run_dir: Some(&plan.dir) };
                let mut env = factory.env().layout_env(&layout, &ctx)?;
                let ctx = format!("{}: generalization ({} model, {layout})", plan.label(), model.as_str());
                let (agent, cl) = match model {
                    Model::Final => (self.agent.as_mut(), self.t.pipeline.clusterer_mut()),
                    Model::Best => (best_agent.as_mut(), best_clusterer.as_deref_mut()),
                };
                let (n, seed) = (plan.generalization_episodes, plan.eval_seed);
                let eps = greedy_episodes(env.as_mut(), agent, cl, n, seed, &ctx)?;
                rows.extend((0..n).zip(&eps).map(|(k, o)| EpisodeRow::new(model, &layout, k, o)));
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
    check_run_dir(run_dir)?;
    let info = read_run_info(run_dir)?;
    let path = run_dir.join(RUN_INFO);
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
    check_model(run_dir, model)?;
    let ctx = RunContext { job: 0, run_dir: Some(run_dir) };
    let envs = match layout {
        Some(name) => valid.envs().named_envs(name, &ctx)?,
        None => {
            let names = valid.envs().layouts();
            names
                .into_iter()
                .map(|n| valid.envs().layout_env(&n, &ctx).map(|e| (n, e)))
                .collect::<Result<_, _>>()?
        }
    };
    let mut out = Vec::new();
    for (name, mut env) in envs {
        let dir = run_dir.join(model.as_str());
        let (mut agent, mut clusterer) = load_model(&valid, info.plan.arm, info.plan.seed, &dir, env.spec())?;
        let ctx = format!("eval {} on {name}", run_dir.display());
        let n = episodes.unwrap_or(info.plan.generalization_episodes);
        let cl = clusterer.as_deref_mut();
        let v = greedy_episodes(env.as_mut(), agent.as_mut(), cl, n, info.plan.eval_seed, &ctx)?;
        out.push((name, v));
    }
    Ok(out)
}
