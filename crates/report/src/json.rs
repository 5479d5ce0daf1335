//! JSON files of an experiment directory: read with errors placed at their line and column, written
//! atomically and pretty-printed.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::ReportError;

/// Parses JSON `text` read from `path`.
///
/// # Errors
/// [`ReportError::Json`] at the line and column of the first problem.
pub fn parse_json<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T, ReportError> {
    serde_json::from_str(text).map_err(|e| ReportError::Json {
        path: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        field: String::new(),
        // serde_json appends " at line L column C", which the error already says.
        message: e.to_string().split(" at line ").next().unwrap_or_default().to_string(),
    })
}

/// Reads the JSON file `path`.
///
/// # Errors
/// I/O, or [`ReportError::Json`] at the line and column of the first problem.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
    parse_json(path, &text)
}

/// `v` as pretty JSON, without a final newline (`path` names it in the error).
///
/// # Errors
/// A value that does not serialise.
pub fn pretty<T: Serialize + ?Sized>(path: &Path, v: &T) -> Result<String, ReportError> {
    serde_json::to_string_pretty(v).map_err(|e| ReportError::Json {
        path: path.to_path_buf(),
        line: 0,
        column: 0,
        field: String::new(),
        message: e.to_string(),
    })
}

/// Writes `v` to `path` as pretty JSON with a final newline, atomically.
///
/// # Errors
/// I/O, or a value that does not serialise.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, v: &T) -> Result<(), ReportError> {
    let text = pretty(path, v)? + "\n";
    rl_core::io::write_atomic(path, text.as_bytes()).map_err(|e| ReportError::io(path, e))
}
