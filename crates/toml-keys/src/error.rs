//! [`ConfigError`]: a TOML file that cannot be read, parsed or validated, placed at the file, line,
//! column and dotted key at fault.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::locate;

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
        /// 1-based line of the key, or of its nearest table in the file when a default is at fault
        /// (0: neither is in the file).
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

impl ConfigError {
    /// The file `path` could not be read.
    pub fn read(path: &Path, source: std::io::Error) -> Self {
        Self::Read { path: path.to_path_buf(), source }
    }

    /// A deserialisation error of `text` (the file `path`), placed at its span and key.
    pub fn parse(text: &str, path: &Path, e: &toml::de::Error) -> Self {
        let span = e.span().unwrap_or(0..0);
        let (line, column) = locate::line_col(text, span.start);
        Self::Parse {
            path: path.to_path_buf(),
            line,
            column,
            key: locate::dotted(&locate::path_at(text, span.start)),
            message: e.message().to_string(),
            snippet: locate::snippet(text, span),
        }
    }

    /// A value of `key` that is out of range or inconsistent, placed at the key's line in `text`
    /// (line 0 when the key is not in the file and a default applies).
    pub fn invalid(text: &str, path: &Path, key: String, message: String) -> Self {
        let span = locate::span_of(text, &locate::parse_path(&key));
        Self::at(text, path, key, span, message)
    }

    /// A problem reported under `key` and placed at `span` of `text` (line 0 without one).
    pub fn at(text: &str, path: &Path, key: String, span: Option<Range<usize>>, message: String) -> Self {
        let (line, column) = span.map_or((0, 0), |s| locate::line_col(text, s.start));
        Self::Invalid { path: path.to_path_buf(), line, column, key, message }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::ConfigError;

    const TEXT: &str = "name = \"x\"\n[train]\nsteps = 0\n";

    #[test]
    fn an_invalid_value_is_placed_at_its_key() {
        let e = ConfigError::invalid(
            TEXT,
            Path::new("c.toml"),
            "train.steps".into(),
            "must be at least 1".into(),
        );
        // `steps` starts line 3 at column 1.
        assert_eq!(e.to_string(), "c.toml:3:1: key `train.steps`: must be at least 1");
        let e = ConfigError::invalid(TEXT, Path::new("c.toml"), "eval.every".into(), "too big".into());
        assert_eq!(e.to_string(), "c.toml:0:0: key `eval.every`: too big", "an absent key has line 0");
    }

    #[test]
    fn a_type_error_is_placed_at_its_value_with_a_snippet() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Train {
            steps: u64,
        }
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Doc {
            name: String,
            train: Train,
        }
        let text = TEXT.replace("steps = 0", "steps = \"many\"");
        let de = toml::from_str::<Doc>(&text).unwrap_err();
        let ConfigError::Parse { line, column, key, snippet, .. } =
            ConfigError::parse(&text, Path::new("c.toml"), &de)
        else {
            panic!("not a parse error")
        };
        // The value `"many"` starts at column 9 of line 3.
        assert_eq!((line, column, key.as_str()), (3, 9, "train.steps"));
        assert!(snippet.contains("steps = \"many\""), "{snippet}");
    }
}
