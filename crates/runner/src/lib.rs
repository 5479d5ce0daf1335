#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![allow(clippy::print_stdout)]

mod check;
mod checkpoint;
pub mod config;
mod error;
pub mod evaluate;
pub mod experiment;
mod factory;
pub mod record;
mod registry;
pub mod render;
pub mod slurm;
pub mod spec;
pub mod study;
pub mod train;

/// The per-run result files `metrics.csv` and `generalization.csv` (the `report` crate's formats).
pub use report::files as metrics;

pub use check::ValidExperiment;
pub use checkpoint::{CHECKPOINT, DAMAGED_CHECKPOINT, PREVIOUS_CHECKPOINT, checkpoint_step};
pub use config::{
    ArmConfig, ArmKind, ClustererConfig, EvalConfig, Experiment, Overrides, ReportConfig, TrainConfig,
};
pub use error::{BuildError, ConfigError, FieldError, RunnerError};
pub use experiment::{ExperimentOutcome, RunOptions, RunStatus, run_experiment};
pub use factory::Factory;
pub use registry::{AgentBuilder, Registry};
pub use report::Report;
pub use rl_core::experiment::{EnvContext, EnvFactory, EnvFacts, NamedEnvs, NotRunnable};
pub use spec::write_report;
pub use study::Study;
pub use train::{Outcome, Run, RunPlan};
