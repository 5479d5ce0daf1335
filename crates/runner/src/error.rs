//! Errors of the runner.

use std::path::PathBuf;

/// A configuration file could not be read, parsed or validated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML, or a key is unknown, misspelt, missing or of the wrong type.
    #[error("{}:{line}:{column}: {}{message}{snippet}", path.display(), key_prefix(key))]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted key path (e.g. `arms[1].clusterer.fuzzy_art.vigilance`), empty for the whole file.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
        /// The offending line with a caret, prefixed by a newline (or empty).
        snippet: String,
    },
    /// A value parsed but is out of range or inconsistent.
    #[error("{}:{line}:{column}: {}{message}", path.display(), key_prefix(key))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the key (0 when the key is absent from the file and a default applies).
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted key path.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

fn key_prefix(key: &str) -> String {
    if key.is_empty() { String::new() } else { format!("key `{key}`: ") }
}

/// Failure of a run or an experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunnerError {
    /// A configuration error.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// An I/O failure on a path.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The environment failed.
    #[error("{context}: environment: {source}")]
    Env {
        /// Where (run and phase).
        context: String,
        /// The error.
        source: rl_core::EnvError,
    },
    /// The agent failed.
    #[error("{context}: agent: {source}")]
    Agent {
        /// Where.
        context: String,
        /// The error.
        source: rl_core::AgentError,
    },
    /// The clusterer failed.
    #[error("{context}: clusterer: {source}")]
    Cluster {
        /// Where.
        context: String,
        /// The error.
        source: rl_core::ClusterError,
    },
    /// The reward shaper failed.
    #[error("{context}: curiosity: {source}")]
    Shape {
        /// Where.
        context: String,
        /// The error.
        source: curiosity::CuriosityError,
    },
    /// An observation did not fit the environment's spec.
    #[error("{context}: observation: {source}")]
    Spec {
        /// Where.
        context: String,
        /// The error.
        source: rl_core::SpecError,
    },
    /// A checkpoint or saved model could not be written or read.
    #[error("{context}: {source}")]
    Persist {
        /// Where.
        context: String,
        /// The error.
        source: rl_core::PersistError,
    },
    /// A run directory holds results of a different configuration, or is otherwise unusable.
    #[error("{}: {message}", path.display())]
    RunDir {
        /// The directory.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A component could not be built from its configuration.
    #[error("{0}")]
    Build(String),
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
