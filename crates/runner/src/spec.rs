//! The link to the `report` crate: an experiment's [`ReportSpec`], written beside its runs as
//! `report-spec.json`, and the report built from it.

use std::path::{Path, PathBuf};

use report::{ArmSpec, EvalSpec, Report, ReportSpec, SPEC_FORMAT};

use crate::{Overrides, Registry, RunnerError, ValidExperiment};

/// The facts the report needs about the experiment (arms, seeds, layouts, and the environment's:
/// its kind and the scripted baseline's scores, computed here by running the baseline).
///
/// # Errors
/// A failing baseline.
pub fn report_spec(valid: &ValidExperiment) -> Result<ReportSpec, RunnerError> {
    let exp = valid.experiment();
    let facts = valid.envs().facts(exp.eval.generalization_episodes, exp.eval.seed)?;
    Ok(ReportSpec {
        format: SPEC_FORMAT,
        experiment: exp.name.clone(),
        env: report::EnvKind::from_label(&facts.label),
        steps: exp.train.steps,
        eval: EvalSpec {
            every: exp.eval.every,
            episodes: exp.eval.episodes,
            seed: exp.eval.seed,
            generalization_episodes: exp.eval.generalization_episodes,
        },
        seeds: exp.seeds.clone(),
        arms: exp.arms.iter().map(|a| ArmSpec { name: a.name.clone(), kind: a.kind() }).collect(),
        families: report::spec::families_of(&valid.envs().layouts()),
        paper_table: exp.report.paper_table,
        baseline: facts.baseline,
    })
}

/// Writes the spec, then `report.md`, `summary.json` and the figures into the experiment
/// directory; returns the report and the paths written.
///
/// # Errors
/// Missing results, I/O or drawing failures.
pub fn write_report(valid: &ValidExperiment) -> Result<(Report, Vec<PathBuf>), RunnerError> {
    let dir = valid.experiment().dir();
    let spec = report_spec(valid)?;
    let written = spec.write(&dir)?;
    let (r, mut files) = report::write_report(&dir, &spec)?;
    files.insert(0, written);
    Ok((r, files))
}

/// Writes `<dir>/report-spec.json` from an experiment file, for an experiment directory from
/// before the spec existed (`artpilot report DIR --config FILE`); the file's experiment name must
/// be the directory's name. Returns the path written.
///
/// # Errors
/// A bad config, a name mismatch, a failing baseline, or I/O.
pub fn write_spec_from_config(
    dir: &Path,
    config: &Path,
    registry: &Registry,
) -> Result<PathBuf, RunnerError> {
    let valid = crate::config::load(config, &Overrides::default(), registry)?;
    let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    if name != valid.experiment().name {
        let message = format!(
            "is the directory of experiment {name:?}, but {} describes experiment {:?}",
            config.display(),
            valid.experiment().name
        );
        return Err(RunnerError::RunDir { path: dir.to_path_buf(), message });
    }
    Ok(report_spec(&valid)?.write(dir)?)
}
