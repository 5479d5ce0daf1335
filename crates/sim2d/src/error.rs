//! Error types of the crate.

use crate::Rect;

/// A configuration value outside its allowed range, or a layout that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// A numeric field is NaN, infinite or outside its range.
    #[error("{field} = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// Dotted name of the field (`speed`, `eval_jitter.heading_deg`, …).
        field: &'static str,
        /// The allowed range, in words.
        allowed: &'static str,
        /// The value given.
        value: f64,
    },
    /// The layout named or described by `field` is invalid.
    #[error("{field}: {source}")]
    Layout {
        /// `layout` or `generalization`.
        field: &'static str,
        /// What is wrong with it.
        source: LayoutError,
    },
}

/// A layout (or a layout name) that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LayoutError {
    /// No built-in layout or family has this name.
    #[error(
        "unknown layout {name:?}: known names are training, generalization, generalization-dense, and NAME:k for a member of a family"
    )]
    UnknownName {
        /// The name given.
        name: String,
    },
    /// `NAME:k` where `NAME` is a single layout, not a family.
    #[error("{name:?} is a single layout, not a family: write {base:?} without \":k\"")]
    NotAFamily {
        /// The name given.
        name: String,
        /// The single layout's name.
        base: String,
    },
    /// A family name where one layout is wanted.
    #[error("{name:?} is a family of {count} layouts: name one member as \"{name}:k\" with k in 1..={count}")]
    IsAFamily {
        /// The name given.
        name: String,
        /// Number of members.
        count: usize,
    },
    /// `NAME:k` with `k` not a number in `1..=count`.
    #[error(
        "{name:?}: members of {family} are numbered 1..={count} (1-based, as the paper's Index), got {k:?}"
    )]
    BadMember {
        /// The name given.
        name: String,
        /// The family.
        family: String,
        /// The member text after the colon.
        k: String,
        /// Number of members.
        count: usize,
    },
    /// The same layout twice in one list of generalization layouts.
    #[error("layout {name:?} appears twice in the list (a family adds all its members)")]
    Duplicate {
        /// The repeated layout.
        name: String,
    },
    /// A family with no members.
    #[error("layout family {name:?} has no members")]
    EmptyFamily {
        /// Family name.
        name: String,
    },
    /// An obstacle with a NaN, infinite or non-positive size.
    #[error("layout {layout:?}, obstacle {index}: {field} = {value} must be finite (w and h > 0)")]
    BadObstacle {
        /// Layout name.
        layout: String,
        /// Obstacle index (0-based, in list order).
        index: usize,
        /// `x`, `y`, `w` or `h`.
        field: &'static str,
        /// The value.
        value: f32,
    },
    /// An obstacle not wholly inside the 600 × 600 field.
    #[error("layout {layout:?}, obstacle {index} {rect} is not wholly inside the field [0, 600] x [0, 600]")]
    ObstacleOutsideField {
        /// Layout name.
        layout: String,
        /// Obstacle index (0-based).
        index: usize,
        /// The obstacle.
        rect: Rect,
    },
    /// An obstacle that overlaps (or touches) the car at the start pose (40, 580), θ = 0.
    #[error(
        "layout {layout:?}, obstacle {index} {rect} covers the start pose: the car occupies [20, 60] x [570, 590]"
    )]
    ObstacleCoversStart {
        /// Layout name.
        layout: String,
        /// Obstacle index (0-based).
        index: usize,
        /// The obstacle.
        rect: Rect,
    },
    /// A generator parameter outside its range.
    #[error("layout {layout:?}: generator {field} = {value} is outside the allowed range {allowed}")]
    Generator {
        /// Layout name.
        layout: String,
        /// `count`, `side_range` or `start_clearance`.
        field: &'static str,
        /// The allowed range, in words.
        allowed: &'static str,
        /// The value.
        value: f64,
    },
    /// Rejection sampling found no place for an obstacle.
    #[error(
        "layout {layout:?}: no valid place found for obstacle {index} after {attempts} attempts (start_clearance too large?)"
    )]
    GeneratorExhausted {
        /// Layout name.
        layout: String,
        /// Obstacle index.
        index: usize,
        /// Attempts made.
        attempts: u32,
    },
}

/// Any failure of this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Sim2dError {
    /// Invalid configuration.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// Invalid layout.
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// The start jitter found no collision-free start pose.
    #[error("layout {layout:?}: no collision-free jittered start pose in {tries} draws")]
    NoFreeStart {
        /// Layout name.
        layout: String,
        /// Draws made.
        tries: u32,
    },
    /// An environment error during a baseline episode.
    #[error("environment: {0}")]
    Env(#[from] rl_core::EnvError),
    /// Rendering failed.
    #[error("render {path}: {detail}")]
    Render {
        /// Output file.
        path: String,
        /// What went wrong.
        detail: String,
    },
}

impl From<Sim2dError> for rl_core::EnvError {
    fn from(e: Sim2dError) -> Self {
        match e {
            Sim2dError::Env(e) => e,
            other => rl_core::EnvError::Backend(Box::new(other)),
        }
    }
}
