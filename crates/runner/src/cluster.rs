//! Slurm: a study's unfinished runs as one job array of `artpilot run --only` tasks plus a
//! dependent report job (`artpilot submit`), and the state of every run of a directory
//! (`artpilot status`). Slurm does the scheduling; each task is an ordinary local run.

use std::path::{Path, PathBuf};

use slurm_array::{AfterJob, ArrayJob, SLURM_DIR, SlurmConfig, Submission, Submissions};

use crate::experiment::ERROR_FILE;
use crate::{CHECKPOINT, RunnerError, Study};

/// What `artpilot submit` was asked.
#[derive(Clone, Debug)]
pub struct SubmitRequest<'a> {
    /// The experiment file (made absolute for the tasks).
    pub config: &'a Path,
    /// Flags every task repeats (`--seeds N`, `--steps S`), before `--out`.
    pub flags: Vec<String>,
    /// Resources: the config's `[slurm]` overridden by the command line.
    pub resources: SlurmConfig,
    /// Print the scripts instead of submitting.
    pub dry_run: bool,
}

/// What a submission did (or, for a dry run, would do).
#[derive(Clone, Debug)]
pub struct SubmitOutcome {
    /// The unfinished runs the arrays run, in index order.
    pub tasks: Vec<String>,
    /// The scripts written (arrays, then the report job), with their text.
    pub scripts: Vec<(PathBuf, String)>,
    /// The submission, unless a dry run (or nothing to run).
    pub submitted: Option<Submission>,
}

fn absolute(p: &Path) -> Result<PathBuf, RunnerError> {
    std::path::absolute(p).map_err(|e| RunnerError::io(p, e))
}

/// Writes the sbatch scripts of every unfinished run of `study` into `<dir>/slurm/` and, unless
/// a dry run, submits them: the arrays (requeued on preemption), then a report job after all of
/// them (`afterany`). The tasks call this same binary with absolute paths.
///
/// # Errors
/// I/O, a binary that cannot find itself, or sbatch failing.
pub fn submit(study: &Study, req: &SubmitRequest<'_>) -> Result<SubmitOutcome, RunnerError> {
    let tasks: Vec<String> = study
        .runs()
        .into_iter()
        .filter(|(_, _, p)| !p.dir.join("result.json").is_file())
        .map(|(label, _, _)| label)
        .collect();
    let exe = std::env::current_exe().map_err(|e| RunnerError::io("the artpilot binary", e))?;
    let dir = absolute(&study.dir)?;
    let out = dir.parent().map(Path::to_path_buf).unwrap_or_else(|| dir.clone());
    let slurm = dir.join(SLURM_DIR);
    let name = format!("artpilot-{}", dir.file_name().and_then(|n| n.to_str()).unwrap_or("run"));
    let mut command =
        vec![exe.display().to_string(), "run".into(), absolute(req.config)?.display().to_string()];
    command.extend(req.flags.iter().cloned());
    command.extend(["--out".into(), out.display().to_string(), "--quiet".into(), "--only".into()]);
    let job = ArrayJob {
        name: name.clone(),
        command,
        tasks: tasks.clone(),
        resources: req.resources.clone(),
        log_dir: slurm.clone(),
    };
    let report_cmd = vec![exe.display().to_string(), "report".into(), dir.display().to_string()];
    let resources = SlurmConfig { cpus_per_task: Some(1), ..req.resources.clone() };
    let after = AfterJob { name: format!("{name}-report"), command: report_cmd, resources };
    let scripts = slurm_array::submission::scripts(&job, &after);
    if req.dry_run || tasks.is_empty() {
        return Ok(SubmitOutcome { tasks, scripts, submitted: None });
    }
    let fail = |e: slurm_array::SlurmError| RunnerError::Slurm(e.to_string());
    let before = Submissions::read(&dir).map_err(fail)?;
    before.check_idle(&dir).map_err(fail)?;
    study.prepare()?;
    let submission = before.submit(&dir, &job, &scripts).map_err(fail)?;
    Ok(SubmitOutcome { tasks, scripts, submitted: Some(submission) })
}

/// Where one run stands.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RunState {
    /// `result.json` is there.
    Finished,
    /// Failed; the last line of its error (the innermost cause).
    Failed(String),
    /// Has a checkpoint at this step.
    Checkpoint(u64),
    /// Started (its `run.json` is there) but has no checkpoint yet.
    Started,
    /// Nothing of it is there.
    NotStarted,
}

/// One run of a directory, with its Slurm task if one is queued.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunLine {
    /// `[POINT/]ARM/seed-K`.
    pub label: String,
    /// Its state on disk.
    pub state: RunState,
    /// `RUNNING on node1`, `PENDING (Resources)`, … when Slurm has it queued.
    pub queued: Option<String>,
}

/// The labels of every run an experiment or sweep directory should hold, from its specs.
fn expected_runs(dir: &Path) -> Result<Vec<String>, RunnerError> {
    let one = |d: &Path, prefix: &str| -> Result<Vec<String>, RunnerError> {
        let spec = report::ReportSpec::read(d)?;
        Ok(spec
            .arms
            .iter()
            .flat_map(|a| spec.seeds.iter().map(move |s| format!("{prefix}{}/seed-{s}", a.name)))
            .collect())
    };
    match report::sweep::SweepSpec::read(dir)? {
        Some(s) => {
            let mut v = Vec::new();
            for p in &s.points {
                for a in &s.arms {
                    v.extend(s.seeds.iter().map(|k| format!("{}/{a}/seed-{k}", p.name)));
                }
            }
            Ok(v)
        }
        None => one(dir, ""),
    }
}

fn state_of(run: &Path) -> Result<RunState, RunnerError> {
    if run.join("result.json").is_file() {
        return Ok(RunState::Finished);
    }
    if let Ok(text) = std::fs::read_to_string(run.join(ERROR_FILE)) {
        // The last line is the innermost cause.
        let last = text.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("").to_string();
        return Ok(RunState::Failed(last));
    }
    if run.join(CHECKPOINT).is_file() {
        return Ok(RunState::Checkpoint(crate::checkpoint_step(&run.join(CHECKPOINT))?));
    }
    Ok(if run.join("run.json").is_file() { RunState::Started } else { RunState::NotStarted })
}

/// Every run of `dir` (`<output>/<name>`) and its state; Slurm's queue is read when `squeue` is
/// on PATH and the directory has submissions. The bool says whether squeue was read.
///
/// # Errors
/// A directory that is not an experiment or sweep, or malformed files.
pub fn status(dir: &Path) -> Result<(Vec<RunLine>, bool), RunnerError> {
    let labels = expected_runs(dir)?;
    let fail = |e: slurm_array::SlurmError| RunnerError::Slurm(e.to_string());
    let queue = Submissions::read(dir).and_then(|s| s.queued()).map_err(fail)?;
    let mut lines = Vec::new();
    for label in labels {
        let state = state_of(&dir.join(&label))?;
        let queued = queue.as_ref().and_then(|q| q.get(&label).cloned());
        lines.push(RunLine { label, state, queued });
    }
    Ok((lines, queue.is_some()))
}
