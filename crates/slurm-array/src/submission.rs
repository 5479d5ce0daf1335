//! The submissions made from one directory: each an [`ArrayJob`] (in arrays of at most
//! [`MAX_ARRAY_TASKS`](crate::MAX_ARRAY_TASKS)) plus one job that runs after all of them, recorded
//! in `<dir>/slurm/jobs.json`, and which of their tasks are still queued.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{ArrayJob, SlurmError, queue, sbatch, single_script};

/// The folder of a directory that holds the sbatch scripts, task logs and job ids.
pub const SLURM_DIR: &str = "slurm";

/// One submission: its arrays (job id and the task labels by index) and the job after them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// (array job id, task labels in index order) per array.
    pub arrays: Vec<(String, Vec<String>)>,
    /// The id of the job that runs after every array (`afterany`).
    pub report: String,
}

/// Every submission made from a directory (`slurm/jobs.json`), oldest first.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Submissions {
    /// The submissions.
    pub submissions: Vec<Submission>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SlurmError + '_ {
    move |source| SlurmError::Io { path: path.to_path_buf(), source }
}

fn jobs_file(dir: &Path) -> PathBuf {
    dir.join(SLURM_DIR).join("jobs.json")
}

impl Submissions {
    /// Reads `<dir>/slurm/jobs.json` (empty if absent).
    ///
    /// # Errors
    /// A malformed or unreadable file.
    pub fn read(dir: &Path) -> Result<Self, SlurmError> {
        let path = jobs_file(dir);
        match std::fs::read_to_string(&path) {
            Ok(t) => {
                serde_json::from_str(&t).map_err(|e| SlurmError::Record { path, message: e.to_string() })
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Self::default()),
            Err(e) => Err(io(&path)(e)),
        }
    }

    fn write(&self, dir: &Path) -> Result<(), SlurmError> {
        let path = jobs_file(dir);
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| SlurmError::Record { path: path.clone(), message: e.to_string() })?;
        write_atomic(&path, &(text + "\n"))
    }

    /// The ids of every array job submitted.
    pub fn array_ids(&self) -> Vec<String> {
        self.submissions.iter().flat_map(|s| s.arrays.iter().map(|(id, _)| id.clone())).collect()
    }

    /// Refuses while a task of an earlier submission is queued or running (two tasks of one label
    /// at once would write the same files).
    ///
    /// # Errors
    /// [`SlurmError::Busy`], or squeue failing.
    pub fn check_idle(&self, dir: &Path) -> Result<(), SlurmError> {
        if let Some(q) = queue(&self.array_ids())?
            && !q.is_empty()
        {
            let mut jobs: Vec<String> = q.iter().map(|t| t.job.clone()).collect();
            jobs.dedup();
            return Err(SlurmError::Busy { tasks: q.len(), dir: dir.to_path_buf(), jobs });
        }
        Ok(())
    }

    /// The queued tasks by label (`running on node1 (job 12_3)`, `pending Resources (job 12_4)`);
    /// `None` where squeue is not installed.
    ///
    /// # Errors
    /// squeue failing.
    pub fn queued(&self) -> Result<Option<BTreeMap<String, String>>, SlurmError> {
        let ids = self.array_ids();
        if ids.is_empty() {
            return Ok(None);
        }
        Ok(queue(&ids)?.map(|q| self.labels_of(&q)))
    }

    /// The tasks of `queue` (from [`queue`]) that belong to these submissions, by label.
    pub fn labels_of(&self, queue: &[crate::Queued]) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        for t in queue {
            let tasks = self.submissions.iter().flat_map(|s| &s.arrays).find(|(id, _)| *id == t.job);
            let Some(label) = tasks.and_then(|(_, tasks)| tasks.get(t.index?)) else { continue };
            let at =
                if t.state == "RUNNING" { format!("on {}", t.where_or_why) } else { t.where_or_why.clone() };
            let index = t.index.unwrap_or(0);
            out.entry(label.clone())
                .or_insert_with(|| format!("{} {at} (job {}_{index})", t.state.to_lowercase(), t.job));
        }
        out
    }
}

fn write_atomic(path: &Path, text: &str) -> Result<(), SlurmError> {
    rl_core::io::write_atomic(path, text.as_bytes()).map_err(io(path))
}

/// The job that runs once every array has ended: name, command and resources.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AfterJob {
    /// The job name.
    pub name: String,
    /// The program and its arguments.
    pub command: Vec<String>,
    /// Its resources.
    pub resources: crate::SlurmConfig,
}

/// The scripts of a submission, in `job.log_dir`: `array-K.sbatch` per array of `job`, then
/// `report.sbatch` for `after` (its output in `report-<id>.out`).
pub fn scripts(job: &ArrayJob, after: &AfterJob) -> Vec<(PathBuf, String)> {
    let dir = &job.log_dir;
    let mut out: Vec<(PathBuf, String)> = (job.chunks().into_iter().enumerate())
        .map(|(k, range)| (dir.join(format!("array-{k}.sbatch")), job.script(range)))
        .collect();
    let log = dir.join("report-%j.out");
    out.push((dir.join("report.sbatch"), single_script(&after.name, &after.command, &after.resources, &log)));
    out
}

impl Submissions {
    /// Writes `scripts` (from [`scripts`]) and submits them: the arrays, then the last script after
    /// all of them (`afterany`); the submission is added to this record (read from `dir`), which is
    /// written back to `<dir>/slurm/jobs.json`.
    ///
    /// # Errors
    /// I/O, or sbatch failing.
    pub fn submit(
        mut self,
        dir: &Path,
        job: &ArrayJob,
        scripts: &[(PathBuf, String)],
    ) -> Result<Submission, SlurmError> {
        std::fs::create_dir_all(&job.log_dir).map_err(io(&job.log_dir))?;
        for (path, text) in scripts {
            write_atomic(path, text)?;
        }
        let mut arrays = Vec::new();
        for (range, (path, _)) in job.chunks().into_iter().zip(scripts) {
            arrays.push((sbatch(path, &[])?, job.tasks[range].to_vec()));
        }
        let ids: Vec<String> = arrays.iter().map(|(id, _)| id.clone()).collect();
        let (last, _) = scripts.last().ok_or(SlurmError::NoScripts)?;
        let submission = Submission { arrays, report: sbatch(last, &ids)? };
        self.submissions.push(submission.clone());
        self.write(dir)?;
        Ok(submission)
    }
}

/// A submission to make from a directory: an array of `command TASK` tasks, then `after` once every
/// task has ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Request {
    /// The array's name; the follow-up job is `<name>-report`.
    pub name: String,
    /// The program and leading arguments of every task (absolute paths, so that nodes find them).
    pub command: Vec<String>,
    /// The last argument of each task.
    pub tasks: Vec<String>,
    /// The follow-up job's program and arguments (it runs on one CPU).
    pub after: Vec<String>,
    /// Resources per task.
    pub resources: crate::SlurmConfig,
    /// Write the scripts' text only; submit nothing.
    pub dry_run: bool,
}

/// What [`submit`] did (or, for a dry run, would do).
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The tasks, in index order.
    pub tasks: Vec<String>,
    /// The scripts (arrays, then the follow-up job), with their text.
    pub scripts: Vec<(PathBuf, String)>,
    /// The submission, unless a dry run (or no tasks).
    pub submitted: Option<Submission>,
}

/// Makes the scripts of `req` in `<dir>/slurm/` and, unless a dry run or there are no tasks,
/// refuses while an earlier task of `dir` is queued, calls `ready` (e.g. to write what the tasks
/// read), then submits ([`Submissions::submit`]).
///
/// # Errors
/// A queued earlier task, `ready`'s error, I/O, or sbatch failing.
pub fn submit<E: From<SlurmError>>(
    dir: &Path,
    req: Request,
    ready: impl FnOnce() -> Result<(), E>,
) -> Result<Outcome, E> {
    let resources = crate::SlurmConfig { cpus_per_task: Some(1), ..req.resources.clone() };
    let after = AfterJob { name: format!("{}-report", req.name), command: req.after, resources };
    let (tasks, dry_run) = (req.tasks.clone(), req.dry_run);
    let job = ArrayJob {
        name: req.name,
        command: req.command,
        tasks: req.tasks,
        resources: req.resources,
        log_dir: dir.join(SLURM_DIR),
    };
    let scripts = scripts(&job, &after);
    if dry_run || tasks.is_empty() {
        return Ok(Outcome { tasks, scripts, submitted: None });
    }
    let before = Submissions::read(dir)?;
    before.check_idle(dir)?;
    ready()?;
    let submission = before.submit(dir, &job, &scripts)?;
    Ok(Outcome { tasks, scripts, submitted: Some(submission) })
}
