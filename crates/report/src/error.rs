//! Errors of the report crate.

use std::path::PathBuf;

/// A results file could not be read, parsed or written, or a directory is not an experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// An I/O failure on a path.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A CSV file has a bad header or cell.
    #[error("{}:{line}:{column}: {}{message}", path.display(), field_prefix(field))]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (character) where the cell starts.
        column: usize,
        /// The column name (empty for the header or the line as a whole).
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A JSON file (report-spec.json) is malformed or inconsistent.
    #[error("{}:{line}:{column}: {}{message}", path.display(), field_prefix(field))]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 for a problem of the whole document).
        line: usize,
        /// 1-based column.
        column: usize,
        /// The offending field (dotted), if known.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A directory is not an experiment directory (or lacks a run's results).
    #[error("{} is not a complete experiment directory: {missing} is missing{hint}", dir.display())]
    NotExperiment {
        /// The directory.
        dir: PathBuf,
        /// What is missing (a file relative to `dir`).
        missing: String,
        /// What to do, prefixed by "; " (or empty).
        hint: String,
    },
    /// A directory is not a run directory, or lacks what is asked of it (a saved model).
    #[error("{}: {message}", path.display())]
    RunDir {
        /// The directory.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// Drawing a figure failed.
    #[error("plot {}: {message}", path.display())]
    Plot {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

fn field_prefix(field: &str) -> String {
    if field.is_empty() { String::new() } else { format!("field `{field}`: ") }
}

impl ReportError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
}
