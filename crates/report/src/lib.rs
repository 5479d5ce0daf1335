#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod analysis;
mod error;
mod figures;
pub mod files;
pub mod json;
mod markdown;
pub mod paper;
pub mod plot;
pub mod run_dir;
pub mod spec;
pub mod stats;
pub mod sweep;

use std::path::{Path, PathBuf};

pub use analysis::{
    ArmReport, BaselineReport, Comparison, CurvePoint, FamilyModels, ModelReport, Report, Trajectory,
    build_report,
};
pub use error::ReportError;
pub use files::{EpisodeRow, MetricsRow, Model};
pub use markdown::{console_summary, markdown};
pub use spec::{
    ArmKind, ArmSpec, BaselineSpec, EnvKind, EvalSpec, FamilySpec, PaperTable, ReportConfig, ReportSpec,
    SPEC_FILE, SPEC_FORMAT,
};

/// Builds the report of the experiment directory `dir` from `spec` and the runs' files, and writes
/// `report.md`, `summary.json` and the figures into `dir`; returns the report and the paths written.
///
/// # Errors
/// Missing or malformed result files, I/O or drawing failures.
pub fn write_report(dir: &Path, spec: &ReportSpec) -> Result<(Report, Vec<PathBuf>), ReportError> {
    let r = build_report(dir, spec)?;
    let md = dir.join("report.md");
    rl_core::io::write_atomic(&md, markdown(&r, spec).as_bytes()).map_err(|e| ReportError::io(&md, e))?;
    let js = dir.join("summary.json");
    // No final newline: the committed summary.json files have none.
    let text = json::pretty(&js, &r)?;
    rl_core::io::write_atomic(&js, text.as_bytes()).map_err(|e| ReportError::io(&js, e))?;
    let mut out = vec![md, js];
    out.extend(figures::write_figures(dir, &r)?);
    Ok((r, out))
}

/// Rebuilds the report of an experiment directory from its files alone: `<dir>/report-spec.json`
/// and every run's `metrics.csv` and `generalization.csv`.
///
/// # Errors
/// [`ReportError::NotExperiment`] naming what is missing; malformed files; I/O or drawing failures.
pub fn report_dir(dir: &Path) -> Result<(Report, Vec<PathBuf>), ReportError> {
    if !dir.is_dir() {
        return Err(ReportError::NotExperiment {
            dir: dir.to_path_buf(),
            missing: "the directory itself".into(),
            hint: String::new(),
        });
    }
    let spec = ReportSpec::read(dir)?;
    write_report(dir, &spec)
}

/// Rebuilds the report of an experiment or a sweep directory (a sweep: every point's and
/// `sweep.md`) from its files; returns what the console shows.
///
/// # Errors
/// As [`report_dir`] and [`sweep::sweep_report_dir`].
pub fn rebuild(dir: &Path) -> Result<String, ReportError> {
    if sweep::SweepSpec::read(dir)?.is_some() {
        let (r, files) = sweep::sweep_report_dir(dir)?;
        return Ok(sweep::sweep_console(&r, &files));
    }
    let (r, files) = report_dir(dir)?;
    Ok(console_summary(&r, &files))
}
