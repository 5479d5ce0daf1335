//! A run directory, `<experiment>/<arm>/seed-<k>`: the plan it runs, the marker of a finished run
//! (`result.json`), the error of a failed one (`error.txt`), and where each run of an experiment or
//! sweep directory stands.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::json::{read_json, write_json};
use crate::{Model, ReportError, ReportSpec};

/// The description of a run (its plan and experiment), written when it starts.
pub const RUN_INFO: &str = "run.json";
/// The marker of a finished run ([`RunResult`]).
pub const RESULT_FILE: &str = "result.json";
/// The file in which a run that failed keeps its error (removed once it finishes).
pub const ERROR_FILE: &str = "error.txt";
/// The newest checkpoint of an unfinished run (removed once it finishes).
pub const CHECKPOINT: &str = "checkpoint.bin";
/// The checkpoint before the newest, kept so that a run whose newest checkpoint is damaged
/// resumes from it (removed once the run finishes).
pub const PREVIOUS_CHECKPOINT: &str = "checkpoint.prev.bin";
/// Where a damaged newest checkpoint is moved when a run resumes from the previous one (removed
/// once the run finishes).
pub const DAMAGED_CHECKPOINT: &str = "checkpoint.damaged.bin";

/// Whether the run in `dir` has a checkpoint to resume from: the newest or the previous one.
pub fn has_checkpoint(dir: &Path) -> bool {
    dir.join(CHECKPOINT).is_file() || dir.join(PREVIOUS_CHECKPOINT).is_file()
}

/// What one run does (all numbers already resolved from the experiment).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunPlan {
    /// Index of the arm in the experiment.
    pub arm: usize,
    /// Name of the arm.
    pub arm_name: String,
    /// The run's seed (every random stream derives from it).
    pub seed: u64,
    /// Training steps.
    pub steps: u64,
    /// Steps between records.
    pub every: u64,
    /// Greedy evaluation episodes per record.
    pub eval_episodes: u32,
    /// Evaluation episode k uses seed `eval_seed + k`.
    pub eval_seed: u64,
    /// Episodes per generalization layout and model.
    pub generalization_episodes: u32,
    /// The run directory (`<experiment>/<arm>/seed-<k>`).
    pub dir: PathBuf,
}

impl RunPlan {
    /// `arm/seed-k`, for messages.
    pub fn label(&self) -> String {
        format!("{}/seed-{}", self.arm_name, self.seed)
    }

    /// The plan as written into a run's files: its `dir` relative to the experiment directory
    /// (`<arm>/seed-<k>`), so that results hold no machine path and can be moved; readers put the
    /// directory they read from back in.
    pub fn portable(&self) -> RunPlan {
        let rel: PathBuf = self.dir.iter().rev().take(2).collect::<Vec<_>>().into_iter().rev().collect();
        RunPlan { dir: rel, ..self.clone() }
    }
}

/// The best record of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Step of the record.
    pub step: u64,
    /// Its avg_episode_reward.
    pub reward: f64,
}

/// The marker of a finished run (`result.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The plan it ran.
    pub plan: RunPlan,
    /// The best record.
    pub best: Option<Best>,
    /// avg_episode_reward of the last record.
    pub final_reward: f64,
    /// Training wall seconds.
    pub wall_seconds: f64,
}

impl RunResult {
    /// Writes `<plan.dir>/result.json` with the portable plan, atomically.
    ///
    /// # Errors
    /// I/O.
    pub fn write(&self) -> Result<(), ReportError> {
        let r = RunResult { plan: self.plan.portable(), ..self.clone() };
        write_json(&self.plan.dir.join(RESULT_FILE), &r)
    }

    /// Reads a finished run's `result.json` (`None` if the run is not finished).
    ///
    /// # Errors
    /// A malformed file.
    pub fn read(dir: &Path) -> Result<Option<RunResult>, ReportError> {
        let p = dir.join(RESULT_FILE);
        if !p.exists() {
            return Ok(None);
        }
        let mut r: RunResult = read_json(&p)?;
        r.plan.dir = dir.to_path_buf();
        Ok(Some(r))
    }
}

/// Keeps the error of a failed run in `<dir>/error.txt` (the error, then each `caused by:` line),
/// for `artpilot status`; best effort, since the error itself is what the caller reports.
pub fn write_error(dir: &Path, e: &dyn std::error::Error) {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(&format!("\ncaused by: {s}"));
        source = s.source();
    }
    text.push('\n');
    let _ = rl_core::io::write_atomic(&dir.join(ERROR_FILE), text.as_bytes());
}

/// Removes the error file of a run that has now finished.
///
/// # Errors
/// I/O.
pub fn clear_error(dir: &Path) -> Result<(), ReportError> {
    let path = dir.join(ERROR_FILE);
    match std::fs::remove_file(&path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(ReportError::io(&path, e)),
        _ => Ok(()),
    }
}

/// The command-line overrides a study was started with, kept in `<dir>/invocation.json` so that
/// `--resume` continues the same study (and refuses another).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Invocation {
    /// `--seeds N`.
    pub seeds: Option<usize>,
    /// `--steps S`.
    pub steps: Option<u64>,
}

/// The file of [`Invocation`].
pub const INVOCATION_FILE: &str = "invocation.json";

impl Invocation {
    /// The flags that repeat it: `--seeds N`, `--steps S`, as given.
    pub fn flags(&self) -> Vec<String> {
        let seeds = self.seeds.map(|n| ["--seeds".to_string(), n.to_string()]);
        let steps = self.steps.map(|n| ["--steps".to_string(), n.to_string()]);
        seeds.into_iter().chain(steps).flatten().collect()
    }

    /// The command that continues the study, to be pasted into a POSIX shell in the directory the
    /// study was started from: `VAR=VALUE … PROGRAM… run CONFIG [--out OUT] FLAGS --jobs N --resume`,
    /// with `vars` in front (e.g. `ARTPILOT_TORCS`) and `program` the words that start the program
    /// ([`program`]); every word that needs it is single-quoted.
    pub fn resume_command(
        &self,
        vars: &[(String, String)],
        program: &[String],
        config: &Path,
        out: Option<&Path>,
        jobs: usize,
    ) -> String {
        let mut args = program.to_vec();
        args.extend(["run".into(), config.display().to_string()]);
        args.extend(out.into_iter().flat_map(|o| ["--out".into(), o.display().to_string()]));
        args.extend(self.flags());
        args.extend(["--jobs".into(), jobs.to_string(), "--resume".into()]);
        let vars = vars.iter().map(|(k, v)| format!("{k}={}", shell_word(v)));
        vars.chain(args.iter().map(|a| shell_word(a))).collect::<Vec<_>>().join(" ")
    }

    /// Reads `<dir>/invocation.json` (`None` if the study has none yet).
    ///
    /// # Errors
    /// A malformed file.
    pub fn read(dir: &Path) -> Result<Option<Self>, ReportError> {
        let path = dir.join(INVOCATION_FILE);
        if path.is_file() { read_json(&path).map(Some) } else { Ok(None) }
    }

    /// Writes `<dir>/invocation.json` atomically.
    ///
    /// # Errors
    /// I/O.
    pub fn write(&self, dir: &Path) -> Result<(), ReportError> {
        write_json(&dir.join(INVOCATION_FILE), self)
    }
}

/// `s` as one word for a POSIX shell: as it is when it is only letters, digits and `/._-+=:,@%`,
/// else single-quoted (`'` as `'\''`); the quoting of `slurm_array::shell_quote`.
fn shell_word(s: &str) -> String {
    if !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@%".contains(&b)) {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The words that start this program again from `cwd`: `cargo run [--release | --profile P]
/// [--manifest-path W/Cargo.toml] -p PACKAGE --` when the executable `exe` was built by cargo (it
/// lies in `W/target/PROFILE/`: a target directory, marked by cargo's `CACHEDIR.TAG`, inside a
/// workspace `W` with a `Cargo.toml`; the manifest path only when `cwd` is outside `W`), else
/// `arg0`, the program as it was invoked.
pub fn program(arg0: &str, exe: &Path, cwd: &Path, package: &str) -> Vec<String> {
    let profile_dir = exe.parent().filter(|_| exe.is_file());
    let target = profile_dir.and_then(Path::parent).filter(|t| t.join("CACHEDIR.TAG").is_file());
    let Some(ws) = target.and_then(Path::parent).filter(|w| w.join("Cargo.toml").is_file()) else {
        return vec![arg0.to_string()];
    };
    let mut words = vec!["cargo".to_string(), "run".into()];
    match profile_dir.and_then(Path::file_name).and_then(|n| n.to_str()) {
        Some("release") => words.push("--release".into()),
        Some("debug") | None => {}
        Some(p) => words.extend(["--profile".into(), p.to_string()]),
    }
    if !cwd.starts_with(ws) {
        words.extend(["--manifest-path".into(), ws.join("Cargo.toml").display().to_string()]);
    }
    words.extend(["-p".into(), package.to_string(), "--".into()]);
    words
}

/// [`program`] for this process: its `argv[0]`, its executable and its working directory.
pub fn this_program(package: &str) -> Vec<String> {
    let arg0 = std::env::args_os().next().map(|a| a.to_string_lossy().into_owned());
    let (exe, cwd) =
        (std::env::current_exe().unwrap_or_default(), std::env::current_dir().unwrap_or_default());
    program(arg0.as_deref().unwrap_or(package), &exe, &cwd, package)
}

/// The runs (directories with a `run.json`) up to three levels below `dir`, relative to it, sorted.
fn runs_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut level = vec![dir.to_path_buf()];
    for _ in 0..3 {
        let mut next = Vec::new();
        for d in level {
            let Ok(entries) = std::fs::read_dir(&d) else { continue };
            for e in entries.flatten() {
                let p = e.path();
                if p.join(RUN_INFO).is_file() {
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

/// Checks that `dir` is a run directory (it has a `run.json`).
///
/// # Errors
/// [`ReportError::RunDir`] saying what a run directory is, and listing the runs below `dir`.
pub fn check_run_dir(dir: &Path) -> Result<(), ReportError> {
    if dir.join(RUN_INFO).is_file() {
        return Ok(());
    }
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
    Err(ReportError::RunDir { path: dir.to_path_buf(), message })
}

/// Checks that a run directory has the saved model `model`; for a missing final model of an
/// unfinished run, points at `--model best` when that exists.
///
/// # Errors
/// [`ReportError::RunDir`] saying what is missing and what to use instead.
pub fn check_model(run_dir: &Path, model: Model) -> Result<(), ReportError> {
    if run_dir.join(model.as_str()).is_dir() {
        return Ok(());
    }
    let unfinished = !run_dir.join(RESULT_FILE).is_file();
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
    Err(ReportError::RunDir { path: run_dir.to_path_buf(), message })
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

impl std::fmt::Display for RunState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Finished => write!(f, "finished"),
            Self::Checkpoint(k) => write!(f, "checkpoint at step {k}"),
            Self::Failed(e) => write!(f, "failed: {e}"),
            Self::Started => write!(f, "started, no checkpoint yet"),
            Self::NotStarted => write!(f, "not started"),
        }
    }
}

/// How many runs are in each state: `N runs: a finished, b with a checkpoint, c failed, d started
/// without a checkpoint, e not started`.
pub fn summary<'a>(states: impl IntoIterator<Item = &'a RunState>) -> String {
    let mut n = [0usize; 5];
    for s in states {
        n[match s {
            RunState::Finished => 0,
            RunState::Checkpoint(_) => 1,
            RunState::Failed(_) => 2,
            RunState::Started => 3,
            RunState::NotStarted => 4,
        }] += 1;
    }
    format!(
        "{} runs: {} finished, {} with a checkpoint, {} failed, {} started without a checkpoint, {} not started",
        n.iter().sum::<usize>(),
        n[0],
        n[1],
        n[2],
        n[3],
        n[4]
    )
}

/// The state of the run in `run`; `checkpoint_step` reads the step of its checkpoint (it is given
/// the path of the newest, [`CHECKPOINT`], also when only the previous one is left).
///
/// # Errors
/// `checkpoint_step`'s.
pub fn run_state<E>(run: &Path, checkpoint_step: impl Fn(&Path) -> Result<u64, E>) -> Result<RunState, E> {
    if run.join(RESULT_FILE).is_file() {
        return Ok(RunState::Finished);
    }
    if let Ok(text) = std::fs::read_to_string(run.join(ERROR_FILE)) {
        // The last line is the innermost cause.
        let last = text.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("").to_string();
        return Ok(RunState::Failed(last));
    }
    if has_checkpoint(run) {
        return Ok(RunState::Checkpoint(checkpoint_step(&run.join(CHECKPOINT))?));
    }
    Ok(if run.join(RUN_INFO).is_file() { RunState::Started } else { RunState::NotStarted })
}

/// The labels of every run an experiment or sweep directory should hold, from its specs:
/// `ARM/seed-K`, or `POINT/ARM/seed-K` in a sweep.
///
/// # Errors
/// A directory without a spec, or a malformed one.
pub fn expected_runs(dir: &Path) -> Result<Vec<String>, ReportError> {
    let Some(s) = crate::sweep::SweepSpec::read(dir)? else {
        let spec = ReportSpec::read(dir)?;
        let arms = spec.arms.iter().map(|a| a.name.as_str());
        return Ok(arms.flat_map(|a| spec.seeds.iter().map(move |k| format!("{a}/seed-{k}"))).collect());
    };
    let mut v = Vec::new();
    for p in &s.points {
        for a in &s.arms {
            v.extend(s.seeds.iter().map(|k| format!("{}/{a}/seed-{k}", p.name)));
        }
    }
    Ok(v)
}
