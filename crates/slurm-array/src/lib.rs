#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};

mod memory;
pub mod submission;

pub use submission::{AfterJob, SLURM_DIR, Submission, Submissions};

/// Tasks of one array job at most (Slurm's default `MaxArraySize` is 1001: indices 0–1000).
pub const MAX_ARRAY_TASKS: usize = 1000;

/// Resources of every task: a `[slurm]` table of a config, or command-line flags.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmConfig {
    /// `--partition`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partition: Option<String>,
    /// `--time`, in a Slurm time format (`MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`, `D-HH:MM:SS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// `--mem`, per node: a whole number with an optional `K`, `M`, `G` or `T` suffix (default M).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mem: Option<String>,
    /// `--cpus-per-task` (default 1: each task is single-threaded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpus_per_task: Option<u32>,
}

/// A value Slurm would refuse, named by its field.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field} = {value:?}: {reason}")]
pub struct ConfigError {
    /// `partition`, `time`, `mem` or `cpus_per_task`.
    pub field: &'static str,
    /// The value given.
    pub value: String,
    /// What is allowed.
    pub reason: &'static str,
}

fn is_time(t: &str) -> bool {
    let num = |s: &str| !s.is_empty() && s.len() <= 6 && s.bytes().all(|b| b.is_ascii_digit());
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    let parts: Vec<&str> = rest.split(':').collect();
    if !parts.iter().all(|p| num(p)) || days.is_some_and(|d| !num(d)) {
        return false;
    }
    // MM, MM:SS, HH:MM:SS; with days: D-HH, D-HH:MM, D-HH:MM:SS.
    (1..=3).contains(&parts.len())
}

impl SlurmConfig {
    /// `self` with every field that `over` sets replaced (command-line flags over the config).
    pub fn overridden_by(&self, over: &Self) -> Self {
        Self {
            partition: over.partition.clone().or_else(|| self.partition.clone()),
            time: over.time.clone().or_else(|| self.time.clone()),
            mem: over.mem.clone().or_else(|| self.mem.clone()),
            cpus_per_task: over.cpus_per_task.or(self.cpus_per_task),
        }
    }

    /// Checks every field against what sbatch accepts.
    ///
    /// # Errors
    /// The first bad field.
    pub fn check(&self) -> Result<(), ConfigError> {
        if let Some(p) = &self.partition
            && (p.is_empty() || p.chars().any(|c| c.is_whitespace() || c == '\''))
        {
            let reason = "a partition name: not empty, no spaces or quotes";
            return Err(ConfigError { field: "partition", value: p.clone(), reason });
        }
        if let Some(t) = &self.time
            && !is_time(t)
        {
            let reason = "a Slurm time: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS";
            return Err(ConfigError { field: "time", value: t.clone(), reason });
        }
        if let Some(m) = &self.mem {
            let digits = m.strip_suffix(['K', 'M', 'G', 'T']).unwrap_or(m);
            if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) || digits.len() > 12 {
                let reason = "a whole number with an optional K, M, G or T suffix (e.g. 2G)";
                return Err(ConfigError { field: "mem", value: m.clone(), reason });
            }
        }
        if self.cpus_per_task == Some(0) {
            let reason = "at least 1";
            return Err(ConfigError { field: "cpus_per_task", value: "0".into(), reason });
        }
        Ok(())
    }

    fn directives(&self, s: &mut String) {
        if let Some(p) = &self.partition {
            let _ = writeln!(s, "#SBATCH --partition={p}");
        }
        if let Some(t) = &self.time {
            let _ = writeln!(s, "#SBATCH --time={t}");
        }
        if let Some(m) = &self.mem {
            let _ = writeln!(s, "#SBATCH --mem={m}");
        }
        let _ = writeln!(s, "#SBATCH --cpus-per-task={}", self.cpus_per_task.unwrap_or(1));
    }
}

/// `s` quoted for a POSIX shell (single quotes; `'` as `'\''`).
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@%".contains(&b)) {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// One array job: task `i` runs `command` followed by `tasks[i]` as its last argument.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArrayJob {
    /// The job name (`--job-name`).
    pub name: String,
    /// The program and its leading arguments (absolute paths, so that nodes find them).
    pub command: Vec<String>,
    /// The last argument of each task.
    pub tasks: Vec<String>,
    /// Resources per task.
    pub resources: SlurmConfig,
    /// Where the tasks' output files go (`task-<job>_<index>.out`).
    pub log_dir: PathBuf,
}

fn header(s: &mut String, name: &str, resources: &SlurmConfig, log: &Path) {
    s.push_str("#!/bin/bash\n");
    let _ = writeln!(s, "#SBATCH --job-name={}", shell_quote(name));
    resources.directives(s);
    let _ = writeln!(s, "#SBATCH --output={}", shell_quote(&log.display().to_string()));
    // A requeued task appends to its file instead of overwriting it.
    s.push_str("#SBATCH --open-mode=append\n");
}

fn command_line(command: &[String]) -> String {
    command.iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" ")
}

impl ArrayJob {
    /// The sbatch script of tasks `range` (at most [`MAX_ARRAY_TASKS`]), as array indices
    /// `0..range.len()`. Tasks are requeued on node failure or preemption, and `exec` hands the
    /// task's signals (SIGTERM at the time limit) straight to the program.
    pub fn script(&self, range: std::ops::Range<usize>) -> String {
        let tasks = &self.tasks[range];
        let mut s = String::new();
        header(&mut s, &self.name, &self.resources, &self.log_dir.join("task-%A_%a.out"));
        let _ = writeln!(s, "#SBATCH --array=0-{}", tasks.len().saturating_sub(1));
        s.push_str("#SBATCH --requeue\nset -eu\nTASKS=(\n");
        for t in tasks {
            let _ = writeln!(s, "  {}", shell_quote(t));
        }
        s.push_str(")\n");
        let _ = writeln!(s, "exec {} \"${{TASKS[$SLURM_ARRAY_TASK_ID]}}\"", command_line(&self.command));
        s
    }

    /// The tasks split into arrays of at most [`MAX_ARRAY_TASKS`].
    pub fn chunks(&self) -> Vec<std::ops::Range<usize>> {
        (0..self.tasks.len())
            .step_by(MAX_ARRAY_TASKS)
            .map(|a| a..(a + MAX_ARRAY_TASKS).min(self.tasks.len()))
            .collect()
    }
}

/// The script of one plain job that runs `command` (e.g. the report after an array).
pub fn single_script(name: &str, command: &[String], resources: &SlurmConfig, log: &Path) -> String {
    let mut s = String::new();
    header(&mut s, name, resources, log);
    s.push_str("set -eu\n");
    let _ = writeln!(s, "exec {}", command_line(command));
    s
}

/// A Slurm command failed or printed something unexpected.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// The command could not be started (not installed, not on PATH).
    #[error("{program}: cannot run it ({source}); is Slurm installed and on PATH?")]
    Spawn {
        /// `sbatch`, `squeue`, …
        program: &'static str,
        /// The failure.
        source: std::io::Error,
    },
    /// The command exited non-zero.
    #[error("{program} {args} failed: {stderr}")]
    Failed {
        /// The program.
        program: &'static str,
        /// Its arguments.
        args: String,
        /// What it printed on stderr (trimmed).
        stderr: String,
    },
    /// sbatch printed no job id.
    #[error("sbatch printed {printed:?}, not a job id")]
    NoJobId {
        /// What it printed.
        printed: String,
    },
    /// A script or record file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
    /// `mem` asks for less than one task needs by the experiment's memory estimate.
    #[error(
        "mem = {mem:?} ({given}) is below the memory one task needs, {needed} ({} bytes): ask for at \
         least {}M (--mem or [slurm] mem), or leave it unset to ask for that",
        needed.0,
        needed.mib_ceil()
    )]
    MemBelowEstimate {
        /// `mem` as written.
        mem: String,
        /// Its bytes.
        given: rl_core::memory::Bytes,
        /// The estimate.
        needed: rl_core::memory::Bytes,
    },
    /// `slurm/jobs.json` is malformed.
    #[error("{}: {message}", path.display())]
    Record {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Tasks of earlier submissions from the directory are still queued or running.
    #[error(
        "{tasks} task(s) of earlier submissions for {} are still queued or running (job {}): wait for them \
         or scancel them first",
        dir.display(),
        jobs.join(", ")
    )]
    Busy {
        /// How many tasks.
        tasks: usize,
        /// The directory.
        dir: PathBuf,
        /// Their job ids.
        jobs: Vec<String>,
    },
    /// A submission without scripts.
    #[error("nothing to submit: no scripts")]
    NoScripts,
}

fn run(program: &'static str, args: &[&str]) -> Result<String, SlurmError> {
    let out =
        Command::new(program).args(args).output().map_err(|source| SlurmError::Spawn { program, source })?;
    if !out.status.success() {
        return Err(SlurmError::Failed {
            program,
            args: args.join(" "),
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The job id in `sbatch --parsable` output (`123` or `123;cluster`).
///
/// # Errors
/// Output that does not start with a number.
pub fn parse_job_id(printed: &str) -> Result<String, SlurmError> {
    let id = printed.trim().split(';').next().unwrap_or_default();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(SlurmError::NoJobId { printed: printed.trim().to_string() });
    }
    Ok(id.to_string())
}

/// Submits `script` with `sbatch --parsable`, after `after` (`--dependency=afterany:ID:ID…`) when
/// given; returns the job id.
///
/// # Errors
/// sbatch missing, refusing the job, or printing no id.
pub fn sbatch(script: &Path, after_any: &[String]) -> Result<String, SlurmError> {
    let dep = format!("--dependency=afterany:{}", after_any.join(":"));
    let path = script.display().to_string();
    let mut args = vec!["--parsable"];
    if !after_any.is_empty() {
        args.push(&dep);
    }
    args.push(&path);
    parse_job_id(&run("sbatch", &args)?)
}

/// One array task or job in the queue.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Queued {
    /// The job id (`123`).
    pub job: String,
    /// The array index, for array tasks.
    pub index: Option<usize>,
    /// `PENDING`, `RUNNING`, …
    pub state: String,
    /// The node list, or the reason it is pending.
    pub where_or_why: String,
}

/// Parses `squeue -h -r -o '%F|%K|%T|%R'` lines: array job id, task index (`N/A` outside
/// arrays), state, and nodes or pending reason.
pub fn parse_queue(text: &str) -> Vec<Queued> {
    text.lines()
        .filter_map(|l| {
            let mut f = l.trim().splitn(4, '|');
            let (job, index, state, r) = (f.next()?, f.next()?, f.next()?, f.next().unwrap_or(""));
            let index = index.parse().ok();
            Some(Queued {
                job: job.to_string(),
                index,
                state: state.to_string(),
                where_or_why: r.to_string(),
            })
        })
        .collect()
}

/// The tasks of `jobs` still in the queue; `Ok(None)` where `squeue` is not installed.
///
/// # Errors
/// squeue failing for another reason than unknown job ids.
pub fn queue(jobs: &[String]) -> Result<Option<Vec<Queued>>, SlurmError> {
    if jobs.is_empty() {
        return Ok(Some(Vec::new()));
    }
    let ids = jobs.join(",");
    match run("squeue", &["-h", "-r", "-j", &ids, "-o", "%F|%K|%T|%R"]) {
        Ok(text) => Ok(Some(parse_queue(&text))),
        Err(SlurmError::Spawn { .. }) => Ok(None),
        // Jobs that left the queue long ago are "invalid job id": nothing of them is queued.
        Err(SlurmError::Failed { stderr, .. }) if stderr.contains("Invalid job id") => Ok(Some(Vec::new())),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests;
