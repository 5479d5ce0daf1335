#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod baseline;
pub mod builtin;
mod config;
mod env;
mod error;
pub mod experiment;
mod geometry;
mod layout;
#[cfg(feature = "render")]
mod render;

pub use baseline::{
    Baseline, BaselinePolicy, BaselineSummary, CIRCLE_AFTER_DEFAULT, EpisodeOutcome, circle_calibration,
    evaluate_baseline, run_episode,
};
pub use config::{Jitter, Physics, Sim2dConfig, ValidSim2dConfig};
pub use env::Sim2d;
pub use error::{LayoutError, ParamsError, Sim2dError};
pub use geometry::{
    CAR_LENGTH, CAR_WIDTH, FIELD_SIZE, N_RAYS, Pose, RAY_OFFSETS_DEG, Rect, START_POSE, World,
};
pub use layout::{FamilyRef, GeneratorSpec, Layout, LayoutRef, LayoutSpec, layout_family, layout_set};
#[cfg(feature = "render")]
pub use render::{ImageFormat, Scene, image_format, render_file, render_png, render_svg};

/// The rl-core crate whose traits the world implements, so users need no dependency of their own.
pub use rl_core;

/// What a user of the world calls: the environment and its configuration, layouts, the scripted
/// baselines, and the rl-core traits and types its API uses (so their methods are in scope).
pub mod prelude {
    pub use crate::{
        Baseline, BaselinePolicy, Layout, LayoutRef, Pose, Sim2d, Sim2dConfig, ValidSim2dConfig,
        evaluate_baseline,
    };
    pub use rl_core::{Env, EnvSpec, Persist, Real, Step, StepInfo};
}

#[cfg(test)]
mod tests;
