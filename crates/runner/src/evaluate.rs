//! Greedy episodes (the one loop): a record's evaluation on the training layout, the
//! generalization test of a finished run, and `artpilot eval` on a saved model.

use std::path::Path;

use rl_core::rng::stream;
use rl_core::trail::Trail;
pub use rl_core::trail::{TRAIL_CELL, TrailMetrics};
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
    /// Path length, distance and cells, where the environment reports a position.
    pub trail: Option<TrailMetrics>,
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
    let mut trail = Trail::default();
    trail.push(env.position());
    watch(env);
    let (mut reward, mut steps) = (0.0, 0u64);
    loop {
        to_state(&spec, clusterer.as_deref_mut(), false, &obs, &mut unit, &mut enc, &mut s, context)?;
        let a = agent
            .act(&s, Mode::Greedy, &mut rng)
            .map_err(|source| RunnerError::Agent(context.to_string(), source))?;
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
                        path_length: o.trail.map(|t| t.path_length),
                        max_distance: o.trail.map(|t| t.max_distance),
                        cells_visited: o.trail.map(|t| t.cells_visited),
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
    if !run_dir.join("run.json").is_file() {
        return Err(not_a_run(run_dir));
    }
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
    check_model(run_dir, model)?;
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

/// The runs (directories with a `run.json`) up to three levels below `dir`, relative to it, sorted.
fn runs_below(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut level = vec![dir.to_path_buf()];
    for _ in 0..3 {
        let mut next = Vec::new();
        for d in level {
            let Ok(entries) = std::fs::read_dir(&d) else { continue };
            for e in entries.flatten() {
                let p = e.path();
                if p.join("run.json").is_file() {
                    out.push(p.strip_prefix(dir).unwrap_or(&p).to_path_buf());
                } else if p.is_dir() {
                    next.push(p);
                }
            }
        }
        level = next;
    }
    out.sort();
    out
}

/// The error for a directory without `run.json`: what a run directory is, and the runs below it.
fn not_a_run(dir: &Path) -> RunnerError {
    let runs = runs_below(dir);
    let message = if runs.is_empty() {
        "is not a run directory (it has no run.json): give OUT/NAME/ARM/seed-K of an `artpilot run`"
            .to_string()
    } else {
        let shown: Vec<String> =
            runs.iter().take(12).map(|r| format!("  {}", dir.join(r).display())).collect();
        let more =
            if runs.len() > 12 { format!("\n  … and {} more", runs.len() - 12) } else { String::new() };
        format!(
            "is an experiment directory, not a run directory: give one of its {} run(s):\n{}{more}",
            runs.len(),
            shown.join("\n")
        )
    };
    RunnerError::RunDir { path: dir.to_path_buf(), message }
}

/// Checks that a run directory has the saved model `model`; for a missing final model of an
/// unfinished run, points at `--model best` when that exists.
///
/// # Errors
/// [`RunnerError::RunDir`] saying what is missing and what to use instead.
pub fn check_model(run_dir: &Path, model: Model) -> Result<(), RunnerError> {
    if run_dir.join(model.as_str()).is_dir() {
        return Ok(());
    }
    let unfinished = !run_dir.join("result.json").is_file();
    let message = match (model, unfinished, run_dir.join("best").is_dir()) {
        (Model::Final, true, true) => "has no final model: the run is unfinished (no result.json); the best \
             model of its records so far is saved: use --model best"
            .to_string(),
        (_, true, _) => format!(
            "has no {} model: the run is unfinished (no result.json) and has saved no model yet",
            model.as_str()
        ),
        (_, false, _) => format!("has no {} model (no {}/ directory)", model.as_str(), model.as_str()),
    };
    Err(RunnerError::RunDir { path: run_dir.to_path_buf(), message })
}
