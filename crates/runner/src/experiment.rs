//! An experiment: every (arm × seed) run on a pool of threads, skipping finished runs, then the report.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::metrics;
use crate::train::{Outcome, Run, RunPlan};
use crate::{Experiment, RunnerError, ValidExperiment};
use report::json::{read_json, write_json};
pub use report::run_dir::{
    CHECKPOINT, DAMAGED_CHECKPOINT, ERROR_FILE, PREVIOUS_CHECKPOINT, RESULT_FILE, RUN_INFO, RunResult,
    has_checkpoint,
};

/// Options of [`run_experiment`].
#[derive(Debug)]
pub struct RunOptions<'a> {
    /// Worker threads (each run is single-threaded).
    pub jobs: usize,
    /// Continue runs that have a checkpoint (without it, such runs are an error).
    pub resume: bool,
    /// Set (e.g. by Ctrl-C) to stop every run at its next step boundary with a checkpoint.
    pub stop: &'a AtomicBool,
    /// Stop each run once it reaches this many steps (testing interruptions).
    pub stop_at: Option<u64>,
    /// Show progress bars (they hide themselves when stderr is not a terminal).
    pub progress: bool,
}

/// What happened to one run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Trained (or resumed) to the end, generalization done.
    Finished,
    /// Already finished before: skipped.
    Skipped,
    /// Stopped with a checkpoint.
    Interrupted,
    /// Never started (a stop request came first).
    NotStarted,
}

/// The outcome of [`run_experiment`].
#[derive(Debug)]
pub struct ExperimentOutcome {
    /// `<output>/<name>`.
    pub dir: PathBuf,
    /// Every run and what happened to it.
    pub runs: Vec<(RunPlan, RunStatus)>,
}

impl ExperimentOutcome {
    /// Some run was interrupted.
    pub fn interrupted(&self) -> bool {
        self.runs.iter().any(|(_, s)| matches!(s, RunStatus::Interrupted | RunStatus::NotStarted))
    }

    /// How many runs ended with `status`.
    pub fn count(&self, status: RunStatus) -> usize {
        self.runs.iter().filter(|(_, s)| *s == status).count()
    }
}

/// The plans of every run, arm-major (arm 0 seeds…, arm 1 seeds…).
pub fn plans(exp: &Experiment) -> Vec<RunPlan> {
    let dir = exp.dir();
    let mut out = Vec::new();
    for (arm, a) in exp.arms.iter().enumerate() {
        for &seed in &exp.seeds {
            out.push(RunPlan {
                arm,
                arm_name: a.name.clone(),
                seed,
                steps: exp.train.steps,
                every: exp.eval.every,
                eval_episodes: exp.eval.episodes,
                eval_seed: exp.eval.seed,
                generalization_episodes: exp.eval.generalization_episodes,
                dir: dir.join(&a.name).join(format!("seed-{seed}")),
            });
        }
    }
    out
}

/// The description of a run written beside its results (`run.json`): the plan and the resolved
/// experiment, so `eval` and `render` can rebuild it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The plan.
    pub plan: RunPlan,
    /// The experiment (after overrides, with every default filled in).
    pub experiment: Experiment,
}

/// Reads a run's `run.json`.
///
/// # Errors
/// A missing or malformed file.
pub fn read_run_info(dir: &Path) -> Result<RunInfo, RunnerError> {
    let mut info: RunInfo = read_json(&dir.join(RUN_INFO))?;
    info.plan.dir = dir.to_path_buf();
    Ok(info)
}

/// Executes one run to its end (or to a stop): resume or skip as the directory says. `note` gets
/// what the user should hear of (a damaged checkpoint, and the one the run resumed from instead).
///
/// # Errors
/// A component failure, I/O, or a directory of another configuration.
pub fn execute_run(
    valid: &ValidExperiment,
    plan: RunPlan,
    job: usize,
    opts: &RunOptions<'_>,
    progress: &dyn Fn(u64),
    note: &dyn Fn(&str),
) -> Result<RunStatus, RunnerError> {
    let dir = plan.dir.clone();
    let r = execute(valid, plan, job, opts, progress, note);
    // A failure is kept beside the run (`artpilot status` shows it) until the run finishes.
    match &r {
        Err(e) if dir.join(RUN_INFO).is_file() && !matches!(e, RunnerError::RunDir { .. }) => {
            report::run_dir::write_error(&dir, e);
        }
        Ok(RunStatus::Finished) => report::run_dir::clear_error(&dir)?,
        _ => {}
    }
    r
}

fn execute(
    valid: &ValidExperiment,
    plan: RunPlan,
    job: usize,
    opts: &RunOptions<'_>,
    progress: &dyn Fn(u64),
    note: &dyn Fn(&str),
) -> Result<RunStatus, RunnerError> {
    let dir = plan.dir.clone();
    if let Some(done) = RunResult::read(&dir)? {
        if done.plan == plan {
            return Ok(RunStatus::Skipped);
        }
        return Err(RunnerError::RunDir {
            path: dir,
            message: "holds a finished run of a different configuration; delete it or use another --out"
                .into(),
        });
    }
    let mut run = if has_checkpoint(&dir) {
        if !opts.resume {
            return Err(RunnerError::RunDir {
                path: dir,
                message: "holds an unfinished run: pass --resume to continue it, or delete the directory"
                    .into(),
            });
        }
        Run::resume_noting(plan.clone(), valid, job, note)?
    } else {
        std::fs::create_dir_all(&dir).map_err(|e| RunnerError::io(&dir, e))?;
        Run::new_on(plan.clone(), valid, job)?
    };
    write_json(
        &dir.join(RUN_INFO),
        &RunInfo { plan: plan.portable(), experiment: valid.resolved().clone() },
    )?;
    if run.train(opts.stop, opts.stop_at, progress)? == Outcome::Interrupted {
        return Ok(RunStatus::Interrupted);
    }
    run.save_model(&dir.join("final"))?;
    let rows = run.generalize(valid)?;
    metrics::write_generalization(&dir.join("generalization.csv"), &rows)?;
    let last = run.rows().last().cloned();
    RunResult {
        plan,
        best: run.best(),
        final_reward: last.as_ref().map_or(f64::NAN, |r| r.avg_episode_reward),
        wall_seconds: last.map_or(0.0, |r| r.wall_seconds),
    }
    .write()?;
    for name in [CHECKPOINT, PREVIOUS_CHECKPOINT, DAMAGED_CHECKPOINT] {
        let ck = dir.join(name);
        match std::fs::remove_file(&ck) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(RunnerError::io(&ck, e)),
            _ => {}
        }
    }
    Ok(RunStatus::Finished)
}

/// Creates the experiment directory with its resolved `experiment.toml` and `report-spec.json`.
///
/// # Errors
/// I/O, or a failing baseline (for the spec).
pub fn prepare(valid: &ValidExperiment) -> Result<(), RunnerError> {
    let edir = valid.experiment().dir();
    std::fs::create_dir_all(&edir).map_err(|e| RunnerError::io(&edir, e))?;
    let toml_path = edir.join("experiment.toml");
    let text = toml::to_string(valid.resolved())
        .map_err(|e| RunnerError::io(&toml_path, std::io::Error::other(e)))?;
    rl_core::io::write_atomic(&toml_path, text.as_bytes()).map_err(|e| RunnerError::io(&toml_path, e))?;
    crate::spec::report_spec(valid)?.write(&edir)?;
    Ok(())
}

/// Runs every (arm × seed) of the experiment on `opts.jobs` threads. The report is written
/// separately ([`crate::write_report`]) once no run is interrupted.
///
/// # Errors
/// [`RunnerError::RunsFailed`] with every failed run (after every other run has finished or stopped).
pub fn run_experiment(
    valid: &ValidExperiment,
    opts: &RunOptions<'_>,
) -> Result<ExperimentOutcome, RunnerError> {
    run_experiments(&[valid], &valid.experiment().dir(), opts)
}

/// Every run of `exps` as (label, experiment index, plan), seed-major: every point and arm of a seed
/// before the next seed, so that a study stopped part-way holds the same seeds for every arm.
/// Labels are `ARM/seed-K`, or `POINT/ARM/seed-K` when `points` (a sweep).
pub fn schedule(exps: &[&ValidExperiment], points: bool) -> Vec<(String, usize, RunPlan)> {
    let mut out = Vec::new();
    for (i, v) in exps.iter().enumerate() {
        for p in plans(v.experiment()) {
            let label = if points { format!("{}/{}", v.experiment().name, p.label()) } else { p.label() };
            out.push((label, i, p));
        }
    }
    out.sort_by_key(|(_, i, p)| exps[*i].experiment().seeds.iter().position(|s| *s == p.seed));
    out
}

/// Runs every (point × arm × seed) of a study (one experiment, or a sweep's points) on one pool of
/// `opts.jobs` threads; `dir` is the study's directory (for messages and the outcome). Runs are
/// labelled `POINT/ARM/seed-K` when the experiments are a sweep's points (directories inside `dir`).
///
/// # Errors
/// An unfinished run without `opts.resume`; [`RunnerError::RunsFailed`] with every failed run
/// (after every other run has finished or stopped).
pub fn run_experiments(
    exps: &[&ValidExperiment],
    dir: &Path,
    opts: &RunOptions<'_>,
) -> Result<ExperimentOutcome, RunnerError> {
    let dir = dir.to_path_buf();
    exps.iter().try_for_each(|v| prepare(v))?;
    let all = schedule(exps, exps.iter().any(|v| v.experiment().dir() != dir));
    if !opts.resume {
        let unfinished: Vec<String> = all
            .iter()
            .filter(|(_, _, p)| has_checkpoint(&p.dir) && !p.dir.join(RESULT_FILE).exists())
            .map(|(_, _, p)| p.dir.display().to_string())
            .collect();
        if !unfinished.is_empty() {
            return Err(RunnerError::RunDir {
                path: dir,
                message: format!(
                    "holds {} unfinished run(s): pass --resume to continue them, or delete them:\n  {}",
                    unfinished.len(),
                    unfinished.join("\n  ")
                ),
            });
        }
    }
    let jobs: Vec<job_pool::Job> =
        all.iter().map(|(label, _, p)| job_pool::Job { label: label.clone(), steps: p.steps }).collect();
    let results = job_pool::run(&jobs, opts.jobs, opts.stop, opts.progress, |i, worker, bar| {
        let (_, e, plan) = all[i].clone();
        let run_dir = plan.dir.clone();
        // Always shown, also with --quiet: above the bars, or as a line of its own.
        let note = |text: &str| if opts.progress { bar.line(text) } else { eprintln!("{text}") };
        let r = execute_run(exps[e], plan, worker, opts, &|step| bar.set(step), &note);
        if let Ok(RunStatus::Finished) = &r
            && let Ok(Some(res)) = RunResult::read(&run_dir)
        {
            let (label, steps) = (&jobs[i].label, jobs[i].steps);
            let (wall, reward) = (res.wall_seconds, res.final_reward);
            bar.line(&format!(
                "finished {label}: {steps} steps in {wall:.1} s, final avg_episode_reward {reward:.2}"
            ));
        }
        bar.finish(match &r {
            Ok(RunStatus::Finished) => "done",
            Ok(RunStatus::Skipped) => "skipped (finished before)",
            Ok(RunStatus::Interrupted) => "interrupted (checkpoint written)",
            Ok(RunStatus::NotStarted) => "not started",
            Err(_) => "failed",
        });
        r
    });
    let (mut runs, mut failed) = (Vec::new(), Vec::new());
    for ((label, _, plan), r) in all.into_iter().zip(results) {
        match r {
            Some(Ok(st)) => runs.push((plan, st)),
            Some(Err(e)) => failed.push((label, e)),
            // Not started because of a stop request.
            None => runs.push((plan, RunStatus::NotStarted)),
        }
    }
    let outcome = ExperimentOutcome { dir, runs };
    if failed.is_empty() { Ok(outcome) } else { Err(RunnerError::RunsFailed(Box::new((outcome, failed)))) }
}
