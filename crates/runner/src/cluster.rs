//! Slurm: a study's unfinished runs as one job array of `artpilot run --only` tasks plus a
//! dependent report job (`artpilot submit`), and the state of every run of a directory
//! (`artpilot status`). Slurm does the scheduling; each task is an ordinary local run.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use slurm_array::{ArrayJob, SlurmConfig, single_script};

use crate::experiment::ERROR_FILE;
use crate::{CHECKPOINT, RunnerError, Study};

/// The folder of an experiment directory that holds the sbatch scripts, task logs and job ids.
pub const SLURM_DIR: &str = "slurm";

/// One submission: its arrays (job id and the task labels by index) and the report job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// (array job id, task labels in index order) per array.
    pub arrays: Vec<(String, Vec<String>)>,
    /// The report job's id.
    pub report: String,
}

/// Every submission made from a directory (`slurm/jobs.json`), oldest first.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Submissions {
    /// The submissions.
    pub submissions: Vec<Submission>,
}

impl Submissions {
    /// Reads `<dir>/slurm/jobs.json` (empty if absent).
    ///
    /// # Errors
    /// A malformed file.
    pub fn read(dir: &Path) -> Result<Self, RunnerError> {
        let path = dir.join(SLURM_DIR).join("jobs.json");
        match std::fs::read_to_string(&path) {
            Ok(t) => serde_json::from_str(&t)
                .map_err(|e| RunnerError::Results { path: path.clone(), message: e.to_string() }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Self::default()),
            Err(e) => Err(RunnerError::io(path, e)),
        }
    }

    fn write(&self, dir: &Path) -> Result<(), RunnerError> {
        let path = dir.join(SLURM_DIR).join("jobs.json");
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| RunnerError::Results { path: path.clone(), message: e.to_string() })?;
        rl_core::io::write_atomic(&path, (text + "\n").as_bytes()).map_err(|e| RunnerError::io(&path, e))
    }
}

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
    let mut scripts = Vec::new();
    for (k, range) in job.chunks().into_iter().enumerate() {
        scripts.push((slurm.join(format!("array-{k}.sbatch")), job.script(range)));
    }
    let report_cmd = [exe.display().to_string(), "report".into(), dir.display().to_string()];
    let report_res = SlurmConfig { cpus_per_task: Some(1), ..req.resources.clone() };
    let report =
        single_script(&format!("{name}-report"), &report_cmd, &report_res, &slurm.join("report-%j.out"));
    scripts.push((slurm.join("report.sbatch"), report));
    if req.dry_run || tasks.is_empty() {
        return Ok(SubmitOutcome { tasks, scripts, submitted: None });
    }
    // Two tasks of one run at once would corrupt it: earlier submissions must be done.
    let before = Submissions::read(&dir)?;
    let ids: Vec<String> =
        before.submissions.iter().flat_map(|s| s.arrays.iter().map(|(id, _)| id.clone())).collect();
    let fail = |e: slurm_array::SlurmError| RunnerError::Slurm(e.to_string());
    if let Some(q) = slurm_array::queue(&ids).map_err(fail)?
        && !q.is_empty()
    {
        let mut jobs: Vec<&str> = q.iter().map(|t| t.job.as_str()).collect();
        jobs.dedup();
        return Err(RunnerError::Slurm(format!(
            "{} task(s) of earlier submissions for {} are still queued or running (job {}): wait for them \
             or scancel them first",
            q.len(),
            dir.display(),
            jobs.join(", ")
        )));
    }
    study.prepare()?;
    std::fs::create_dir_all(&slurm).map_err(|e| RunnerError::io(&slurm, e))?;
    for (path, text) in &scripts {
        rl_core::io::write_atomic(path, text.as_bytes()).map_err(|e| RunnerError::io(path, e))?;
    }
    let mut arrays = Vec::new();
    for (range, (path, _)) in job.chunks().into_iter().zip(&scripts) {
        arrays.push((slurm_array::sbatch(path, &[]).map_err(fail)?, tasks[range].to_vec()));
    }
    let ids: Vec<String> = arrays.iter().map(|(id, _)| id.clone()).collect();
    let (report_path, _) = scripts.last().ok_or_else(|| RunnerError::Slurm("no report script".into()))?;
    let report = slurm_array::sbatch(report_path, &ids).map_err(fail)?;
    let submission = Submission { arrays, report };
    let mut all = before;
    all.submissions.push(submission.clone());
    all.write(&dir)?;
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
    let subs = Submissions::read(dir)?;
    let ids: Vec<String> =
        subs.submissions.iter().flat_map(|s| s.arrays.iter().map(|(id, _)| id.clone())).collect();
    let queue = if ids.is_empty() {
        None
    } else {
        slurm_array::queue(&ids).map_err(|e| RunnerError::Slurm(e.to_string()))?
    };
    let mut lines = Vec::new();
    for label in labels {
        let state = state_of(&dir.join(&label))?;
        let queued = queue.as_ref().and_then(|q| {
            q.iter().find_map(|t| {
                let (_, tasks) =
                    subs.submissions.iter().flat_map(|s| &s.arrays).find(|(id, _)| *id == t.job)?;
                let at = if t.state == "RUNNING" {
                    format!("on {}", t.where_or_why)
                } else {
                    t.where_or_why.clone()
                };
                (tasks.get(t.index?)? == &label).then(|| {
                    format!("{} {at} (job {}_{})", t.state.to_lowercase(), t.job, t.index.unwrap_or(0))
                })
            })
        });
        lines.push(RunLine { label, state, queued });
    }
    Ok((lines, queue.is_some()))
}
