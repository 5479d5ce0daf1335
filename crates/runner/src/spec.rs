//! The link to the `report` crate: an experiment's [`ReportSpec`] (from its config and factory),
//! written beside its runs as `report-spec.json`, and the report built from it.

use std::path::{Path, PathBuf};

use report::{ArmSpec, BaselineSpec, EnvKind, EvalSpec, Report, ReportSpec, SPEC_FORMAT};

use crate::config::{ArmKind, PaperTable};
use crate::{EnvConfig, Experiment, Factory, RunnerError};

/// The facts the report needs about `exp` (arms, seeds, layouts, the scripted baseline's scores,
/// which are computed here by running the baseline on every layout).
///
/// # Errors
/// A failing baseline.
pub fn report_spec(exp: &Experiment, factory: &dyn Factory) -> Result<ReportSpec, RunnerError> {
    let layouts = factory.layouts();
    let baseline = match &exp.report.baseline {
        Some(name) => {
            let mut per_layout = std::collections::BTreeMap::new();
            for l in &layouts {
                let v =
                    factory.baseline(l, exp.eval.generalization_episodes, exp.eval.seed)?.unwrap_or_default();
                per_layout.insert(l.clone(), v.iter().sum::<f64>() / v.len() as f64);
            }
            Some(BaselineSpec { name: name.clone(), per_layout })
        }
        None => None,
    };
    Ok(ReportSpec {
        format: SPEC_FORMAT,
        experiment: exp.name.clone(),
        env: match &exp.env {
            EnvConfig::Sim2d(_) => EnvKind::Sim2d,
            EnvConfig::Torcs(t) if t.train.simulator.is_some() => EnvKind::TorcsSimulator,
            EnvConfig::Torcs(_) => EnvKind::Torcs,
        },
        steps: exp.train.steps,
        eval: EvalSpec {
            every: exp.eval.every,
            episodes: exp.eval.episodes,
            seed: exp.eval.seed,
            generalization_episodes: exp.eval.generalization_episodes,
        },
        seeds: exp.seeds.clone(),
        arms: exp
            .arms
            .iter()
            .map(|a| ArmSpec {
                name: a.name.clone(),
                kind: match a.kind() {
                    ArmKind::Plain => report::ArmKind::Plain,
                    ArmKind::Clustered => report::ArmKind::Clustered,
                    ArmKind::Curious => report::ArmKind::Curious,
                },
            })
            .collect(),
        families: report::spec::families_of(&layouts),
        paper_table: exp.report.paper_table.map(|t| match t {
            PaperTable::Table3 => report::PaperTable::Table3,
            PaperTable::Table4 => report::PaperTable::Table4,
        }),
        baseline,
    })
}

/// Writes `<dir>/report-spec.json` for `exp` (`dir` is normally `exp.dir()`); returns its path.
///
/// # Errors
/// A failing baseline, or I/O.
pub fn write_spec(exp: &Experiment, factory: &dyn Factory, dir: &Path) -> Result<PathBuf, RunnerError> {
    Ok(report_spec(exp, factory)?.write(dir)?)
}

/// Writes the spec, then `report.md`, `summary.json` and the figures into the experiment
/// directory; returns the report and the paths written.
///
/// # Errors
/// Missing results, I/O or drawing failures.
pub fn write_report(exp: &Experiment, factory: &dyn Factory) -> Result<(Report, Vec<PathBuf>), RunnerError> {
    let dir = exp.dir();
    let spec = report_spec(exp, factory)?;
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
pub fn write_spec_from_config(dir: &Path, config: &Path) -> Result<PathBuf, RunnerError> {
    let exp = crate::config::load(config, &crate::Overrides::default())?;
    let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    if name != exp.name {
        return Err(RunnerError::RunDir {
            path: dir.to_path_buf(),
            message: format!(
                "is the directory of experiment {name:?}, but {} describes experiment {:?}",
                config.display(),
                exp.name
            ),
        });
    }
    let built = crate::build::Built::new(&exp)?;
    write_spec(&exp, &built, dir)
}
