//! Slurm: a study's unfinished runs as one job array of `artpilot run --only` tasks plus a
//! dependent report job (`artpilot submit`), and the state of every run of a directory
//! (`artpilot status`). Slurm does the scheduling; each task is an ordinary local run.

use std::path::{Path, PathBuf};

use slurm_array::{AfterJob, ArrayJob, SLURM_DIR, SlurmConfig, Submission, Submissions};

use crate::experiment::RESULT_FILE;
use crate::{RunnerError, Study};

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
        .filter(|(_, _, p)| !p.dir.join(RESULT_FILE).is_file())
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

pub use report::run_dir::RunState;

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

/// Every run of `dir` (`<output>/<name>`) and its state; Slurm's queue is read when `squeue` is
/// on PATH and the directory has submissions. The bool says whether squeue was read.
///
/// # Errors
/// A directory that is not an experiment or sweep, or malformed files.
pub fn status(dir: &Path) -> Result<(Vec<RunLine>, bool), RunnerError> {
    let labels = report::run_dir::expected_runs(dir)?;
    let fail = |e: slurm_array::SlurmError| RunnerError::Slurm(e.to_string());
    let queue = Submissions::read(dir).and_then(|s| s.queued()).map_err(fail)?;
    let mut lines = Vec::new();
    for label in labels {
        let state = report::run_dir::run_state(&dir.join(&label), crate::checkpoint_step)?;
        let queued = queue.as_ref().and_then(|q| q.get(&label).cloned());
        lines.push(RunLine { label, state, queued });
    }
    Ok((lines, queue.is_some()))
}
