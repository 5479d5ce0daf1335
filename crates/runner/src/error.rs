//! Errors of the runner.

use std::path::PathBuf;

pub use rl_core::experiment::{BuildError, FieldError};
pub use toml_keys::ConfigError;

/// Failure of a run or an experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunnerError {
    /// A configuration error.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A component could not be built.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// An I/O failure on a path.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The environment failed (where: run and phase; the error).
    #[error("{0}: environment: {1}")]
    Env(String, rl_core::EnvError),
    /// The agent failed (where: run and phase; the error).
    #[error("{0}: agent: {1}")]
    Agent(String, rl_core::AgentError),
    /// The clusterer failed (where: run and phase; the error).
    #[error("{0}: clusterer: {1}")]
    Cluster(String, rl_core::ClusterError),
    /// The reward shaper failed (where: run and phase; the error).
    #[error("{0}: curiosity: {1}")]
    Shape(String, curiosity::CuriosityError),
    /// An observation did not fit the environment's spec (where: run and phase; the error).
    #[error("{0}: observation: {1}")]
    Spec(String, rl_core::SpecError),
    /// A checkpoint or saved model could not be written or read (where; the error).
    #[error("{0}: {1}")]
    Persist(String, rl_core::PersistError),
    /// A greedy episode that never ends (the environment never terminates nor truncates).
    #[error("{context}: the episode did not end in {steps} steps")]
    EndlessEpisode {
        /// Where.
        context: String,
        /// Steps taken.
        steps: u64,
    },
    /// The environment failed, and so did the checkpoint written after it.
    #[error("{error}; and the checkpoint failed: {checkpoint}")]
    CheckpointAfter {
        /// The environment's failure.
        error: Box<RunnerError>,
        /// The checkpoint's failure.
        checkpoint: Box<RunnerError>,
    },
    /// A Slurm command failed (`artpilot submit`, `artpilot status`).
    #[error("slurm: {0}")]
    Slurm(String),
    /// An output file cannot be written as asked (its format or folder).
    #[error("{}: {message}", path.display())]
    Output {
        /// The file asked for.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A run directory holds results of a different configuration, or is otherwise unusable.
    #[error("{}: {message}", path.display())]
    RunDir {
        /// The directory.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A results file could not be parsed.
    #[error("{}: {message}", path.display())]
    Results {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A result file or the report failed (the `report` crate).
    #[error(transparent)]
    Report(#[from] report::ReportError),
}

impl RunnerError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
}
