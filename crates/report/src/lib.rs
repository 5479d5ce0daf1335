#![doc = include_str!("../README.md")]

mod analysis;
mod error;
pub mod files;
mod markdown;
pub mod paper;
pub mod plot;
pub mod spec;
pub mod stats;

use std::path::{Path, PathBuf};

pub use analysis::{
    ArmReport, BaselineReport, Comparison, CurvePoint, FamilyModels, ModelReport, Report, Trajectory,
    build_report,
};
pub use error::ReportError;
pub use files::{EpisodeRow, MetricsRow, Model};
pub use markdown::{console_summary, markdown};
pub use spec::{
    ArmKind, ArmSpec, BaselineSpec, EnvKind, EvalSpec, FamilySpec, PaperTable, ReportSpec, SPEC_FILE,
    SPEC_FORMAT,
};

use plot::Series;

fn series(r: &Report, get: impl Fn(&ArmReport) -> &Vec<CurvePoint>) -> Vec<Series> {
    r.arms
        .iter()
        .map(|a| {
            let c = get(a);
            Series {
                name: a.name.clone(),
                steps: c.iter().map(|p| p.step as f64).collect(),
                mean: c.iter().map(|p| p.mean).collect(),
                // 95% CI of the mean over seeds; min–max with a single seed.
                low: c.iter().map(|p| if p.ci95.is_finite() { p.mean - p.ci95 } else { p.min }).collect(),
                high: c.iter().map(|p| if p.ci95.is_finite() { p.mean + p.ci95 } else { p.max }).collect(),
            }
        })
        .collect()
}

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
    let text = serde_json::to_string_pretty(&r).map_err(|e| ReportError::Json {
        path: js.clone(),
        line: 0,
        column: 0,
        field: String::new(),
        message: e.to_string(),
    })?;
    rl_core::io::write_atomic(&js, text.as_bytes()).map_err(|e| ReportError::io(&js, e))?;
    let mut out = vec![md, js];
    let torcs = r.env.is_torcs();
    for (stem, title, y, s) in [
        (
            "avg_episode_reward",
            if torcs {
                "avg_episode_reward on the training track (Fig. 7)"
            } else {
                "avg_episode_reward on the training layout (Fig. 4)"
            },
            "avg_episode_reward",
            series(&r, |a| &a.reward_curve),
        ),
        (
            "q_loss",
            if torcs { "q_loss (Fig. 8)" } else { "q_loss (Fig. 5)" },
            "q_loss",
            series(&r, |a| &a.q_loss_curve),
        ),
        (
            "policy_loss",
            if torcs { "policy_loss (Fig. 9)" } else { "policy_loss (Fig. 6)" },
            "policy_loss",
            series(&r, |a| &a.policy_loss_curve),
        ),
    ] {
        let p = dir.join(stem);
        plot::figure(&p, title, y, &s)?;
        out.push(p.with_extension("svg"));
        out.push(p.with_extension("png"));
    }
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
