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
mod progress;
pub mod spec;
pub mod train;

/// The per-run result files `metrics.csv` and `generalization.csv` (the `report` crate's formats).
pub use report::files as metrics;

pub use checkpoint::CHECKPOINT;
pub use config::{
    ArmConfig, ArmKind, ClustererConfig, EnvConfig, EvalConfig, Experiment, Overrides, TrainConfig,
};
pub use error::{ConfigError, RunnerError};
pub use experiment::{ExperimentOutcome, RunOptions, RunStatus, run_experiment};
pub use factory::Factory;
pub use report::Report;
pub use spec::write_report;
pub use train::{Outcome, Run, RunPlan};

#[cfg(test)]
mod tests;
