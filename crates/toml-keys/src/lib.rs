#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod error;
pub mod locate;
mod section;
pub mod sweep;

pub use error::ConfigError;
pub use locate::{Seg, dotted, line_col, parse_path, path_at, snippet, span_of};
pub use section::{SectionError, parse_section};
pub use sweep::{Point, Setting, Sweep, SweepError, set};
