#![doc = include_str!("../README.md")]
#![allow(clippy::print_stdout)]

pub mod build;
mod checkpoint;
pub mod config;
mod error;
pub mod experiment;
mod factory;
mod job;
mod locate;
pub mod metrics;
pub mod plot;
mod progress;
pub mod report;
pub mod stats;
pub mod train;

pub use checkpoint::CHECKPOINT;
pub use config::{
    ArmConfig, ArmKind, ClustererConfig, EnvConfig, EvalConfig, Experiment, Overrides, TrainConfig,
};
pub use error::{ConfigError, RunnerError};
pub use experiment::{ExperimentOutcome, RunOptions, RunStatus, run_experiment};
pub use factory::Factory;
pub use report::{Report, write_report};
pub use train::{Outcome, Run, RunPlan};

#[cfg(test)]
mod tests;
