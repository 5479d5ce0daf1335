//! Slurm: a study's unfinished runs as one job array of `artpilot run --only` tasks plus a
//! dependent report job (`artpilot submit`), and the state of every run of a directory
//! (`artpilot status`). Slurm does the scheduling; each task is an ordinary local run.

use std::path::{Path, PathBuf};

pub use slurm_array::submission::Outcome;
use slurm_array::submission::Request;
use slurm_array::{SlurmConfig, Submissions};

use crate::experiment::RESULT_FILE;
use crate::{RunnerError, Study};

fn absolute(p: &Path) -> Result<PathBuf, RunnerError> {
    std::path::absolute(p).map_err(|e| RunnerError::io(p, e))
}

/// Writes the sbatch scripts of every unfinished run of `study` into `<dir>/slurm/` and, unless
/// a dry run, submits them: the arrays (requeued on preemption), then a report job after all of
/// them (`afterany`). The tasks call this same binary with absolute paths: `run CONFIG FLAGS --out
/// OUT --quiet --only LABEL`, `FLAGS` being what every task repeats (`--seeds N`, `--steps S`).
///
/// # Errors
/// I/O, a binary that cannot find itself, or sbatch failing.
pub fn submit(
    study: &Study,
    config: &Path,
    flags: &[String],
    resources: SlurmConfig,
    dry_run: bool,
) -> Result<Outcome, RunnerError> {
    let unfinished = study.runs().into_iter().filter(|(_, _, p)| !p.dir.join(RESULT_FILE).is_file());
    let exe = std::env::current_exe().map_err(|e| RunnerError::io("the artpilot binary", e))?;
    let exe = exe.display().to_string();
    let dir = absolute(&study.dir)?;
    let out = dir.parent().map(Path::to_path_buf).unwrap_or_else(|| dir.clone());
    let mut command = vec![exe.clone(), "run".into(), absolute(config)?.display().to_string()];
    command.extend(flags.iter().cloned());
    command.extend(["--out".into(), out.display().to_string(), "--quiet".into(), "--only".into()]);
    let req = Request {
        name: format!("artpilot-{}", dir.file_name().and_then(|n| n.to_str()).unwrap_or("run")),
        command,
        tasks: unfinished.map(|(label, _, _)| label).collect(),
        after: vec![exe, "report".into(), dir.display().to_string()],
        resources,
        dry_run,
    };
    slurm_array::submission::submit(&dir, req, || study.prepare())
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
    let queue = Submissions::read(dir).and_then(|s| s.queued())?;
    let mut lines = Vec::new();
    for label in labels {
        let state = report::run_dir::run_state(&dir.join(&label), crate::checkpoint_step)?;
        let queued = queue.as_ref().and_then(|q| q.get(&label).cloned());
        lines.push(RunLine { label, state, queued });
    }
    Ok((lines, queue.is_some()))
}
