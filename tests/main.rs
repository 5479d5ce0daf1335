//! End-to-end tests of the artpilot workspace (one binary).

mod checkpoints;
mod configs;
mod examples;
mod experiment;
mod torcs;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use runner::{Experiment, Registry, RunOptions, RunStatus, ValidExperiment, run_experiment};

/// A fresh scratch directory for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("artpilot-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `exp` checked against the built-in registry.
fn valid(exp: &Experiment) -> ValidExperiment {
    exp.check(&Registry::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs every arm × seed of `exp` on 2 threads and returns each run's status.
fn run(exp: &Experiment, resume: bool, stop_at: Option<u64>) -> Vec<RunStatus> {
    let stop = AtomicBool::new(false);
    let opts = RunOptions { jobs: 2, resume, stop: &stop, stop_at, progress: false };
    run_experiment(&valid(exp), &opts).unwrap().runs.into_iter().map(|(_, s)| s).collect()
}

/// metrics.csv without its wall_seconds column.
fn without_wall(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect()
}

/// The run directories of `exp`, in plan order.
fn run_dirs(exp: &Experiment) -> Vec<PathBuf> {
    runner::experiment::plans(exp).into_iter().map(|p| p.dir).collect()
}
