#![doc = include_str!("../README.md")]

mod error;
pub mod locate;
pub mod sweep;

pub use error::ConfigError;
pub use locate::{Seg, dotted, line_col, parse_path, path_at, snippet, span_of};
pub use sweep::{Point, Setting, Sweep, SweepError, set};
