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
    /// A component failed: the environment, the agent, the clusterer or an observation (where: run
    /// and phase; the error).
    #[error(transparent)]
    Component(#[from] rl_core::episode::ComponentError),
    /// A checkpoint or saved model could not be written or read (where; the error).
    #[error("{0}: {1}")]
    Persist(String, rl_core::PersistError),
    /// A checkpoint or saved model is damaged: its path, what is wrong and what to do. Nothing of
    /// it was used.
    #[error(transparent)]
    Damaged(#[from] rl_core::io::DamagedFile),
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
    Slurm(#[from] slurm_array::SlurmError),
    /// A picture could not be drawn (`artpilot render`: its path, format or folder).
    #[error(transparent)]
    Render(#[from] sim2d::Sim2dError),
    /// A run directory holds results of a different configuration, or is otherwise unusable.
    #[error("{}: {message}", path.display())]
    RunDir {
        /// The directory.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// The runs cannot fit in the memory available (`artpilot check`, `run`).
    #[error(transparent)]
    Memory(#[from] rl_core::memory::MemoryError),
    /// A result file or the report failed (the `report` crate).
    #[error(transparent)]
    Report(#[from] report::ReportError),
    /// Runs failed, after every other run finished or stopped: the outcome of the others, and
    /// each failed run's label and error (in schedule order).
    #[error("{} run(s) failed{}", .0.1.len(), first_failed(&.0.1))]
    RunsFailed(Box<(crate::ExperimentOutcome, Vec<(String, RunnerError)>)>),
}

fn first_failed(f: &[(String, RunnerError)]) -> String {
    f.first().map_or(String::new(), |(label, e)| format!("; the first, {label}: {e}"))
}

impl RunnerError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
}
