//! A study: one experiment, or every point of a `[sweep]`, each point a complete experiment in
//! `<output>/<name>/<point>/`, loaded and checked from one file.

use std::path::{Path, PathBuf};

use report::sweep::{PointSpec, Select, SweepSpec};
use rl_core::memory::{Available, MemoryReport};
use toml_keys::{Sweep, SweepError};

use crate::config::{self, Experiment};
use crate::{ConfigError, Overrides, Registry, ValidExperiment};

/// What one file describes, checked.
#[derive(Debug)]
pub struct Study {
    /// One experiment per sweep point, in order (a single one without `[sweep]`).
    pub experiments: Vec<ValidExperiment>,
    /// The sweep, if the file has one.
    pub sweep: Option<SweepSpec>,
    /// `<output>/<name>`: the experiment's directory, or the sweep's (its points are inside).
    pub dir: PathBuf,
}

impl Study {
    /// Every run as (label, experiment index, plan): labels are `ARM/seed-K`, or `POINT/ARM/seed-K`
    /// in a sweep, seed-major (the order `artpilot run` schedules them in).
    pub fn runs(&self) -> Vec<(String, usize, crate::RunPlan)> {
        let refs: Vec<&ValidExperiment> = self.experiments.iter().collect();
        crate::experiment::schedule(&refs, self.sweep.is_some())
    }

    /// Writes the sweep's `sweep-spec.json` (first, so that `artpilot report` works on a partial run).
    fn write_sweep_spec(&self) -> Result<(), crate::RunnerError> {
        if let Some(s) = &self.sweep {
            std::fs::create_dir_all(&self.dir).map_err(|e| crate::RunnerError::io(&self.dir, e))?;
            s.write(&self.dir)?;
        }
        Ok(())
    }

    /// Runs exactly the run `label` (`[POINT/]ARM/seed-K`): resumed from its checkpoint if it has
    /// one, skipped if finished (what a Slurm task does).
    ///
    /// # Errors
    /// An unknown label (the message shows the form and an example), or the run's failure.
    pub fn run_only(
        &self,
        label: &str,
        opts: &crate::RunOptions<'_>,
    ) -> Result<crate::RunStatus, crate::RunnerError> {
        let runs = self.runs();
        let Some((_, i, plan)) = runs.iter().find(|(l, _, _)| l == label) else {
            let form = if self.sweep.is_some() { "POINT/ARM/seed-K" } else { "ARM/seed-K" };
            return Err(crate::RunnerError::RunDir {
                path: self.dir.clone(),
                message: format!(
                    "has no run {label:?}: --only takes {form}, e.g. {}",
                    runs.first().map_or("", |(l, _, _)| l.as_str())
                ),
            });
        };
        self.write_sweep_spec()?;
        let valid = &self.experiments[*i];
        crate::experiment::prepare(valid)?;
        let opts = crate::RunOptions { resume: true, ..*opts };
        crate::experiment::execute_run(valid, plan.clone(), 0, &opts, &|_| {}, &|text| eprintln!("{text}"))
    }

    /// Writes what a report needs before any run: the sweep's spec, and each experiment's
    /// `experiment.toml` and `report-spec.json`.
    ///
    /// # Errors
    /// I/O, or a failing baseline.
    pub fn prepare(&self) -> Result<(), crate::RunnerError> {
        self.write_sweep_spec()?;
        self.experiments.iter().try_for_each(crate::experiment::prepare)
    }
}

/// Reads and checks an experiment file, expanding its `[sweep]` if it has one.
///
/// # Errors
/// [`ConfigError`] naming the file, line, key and what is allowed; for a sweep point, the line of
/// the setting at fault and its key and value.
pub fn load(path: &Path, overrides: &Overrides, registry: &Registry) -> Result<Study, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::read(path, source))?;
    parse(&text, path, overrides, registry)
}

fn at(text: &str, path: &Path, origin: &str, span: Option<std::ops::Range<usize>>, m: String) -> ConfigError {
    ConfigError::at(text, path, origin.to_string(), span, m)
}

fn sweep_error(text: &str, path: &Path, e: SweepError) -> ConfigError {
    at(text, path, &e.origin, e.span, e.message)
}

/// [`load`] on text (`path` names it in messages; relative paths resolve against its folder).
///
/// # Errors
/// As [`load`].
pub fn parse(
    text: &str,
    path: &Path,
    overrides: &Overrides,
    registry: &Registry,
) -> Result<Study, ConfigError> {
    let mut doc: toml::Table = match text.parse() {
        Ok(d) => d,
        // A syntax error: the single-experiment parser places it.
        Err(_) => return config::parse(text, path, overrides, registry).map(single),
    };
    let Some(sweep) = Sweep::take(&mut doc, text).map_err(|e| sweep_error(text, path, e))? else {
        return config::parse(text, path, overrides, registry).map(single);
    };
    // The file without its sweep must be a valid experiment itself: its errors are placed as usual.
    let base = config::parse_with(text, path, overrides, registry, |e| e.sweep = None)?;
    let base_exp = base.experiment().clone();
    let dir = base_exp.dir();
    let select = match &sweep.select {
        None => Select::default(),
        Some((t, span)) => {
            let s: Select = toml::Value::Table(t.clone()).try_into().map_err(|e: toml::de::Error| {
                at(text, path, "sweep.select", span.clone(), e.message().to_string())
            })?;
            let Select::LastKMean { k } = s;
            if k == 0 {
                return Err(at(text, path, "sweep.select.k", span.clone(), "must be at least 1".into()));
            }
            s
        }
    };
    let points = sweep.points().map_err(|e| sweep_error(text, path, e))?;
    let names = |e: &Experiment| e.arms.iter().map(|a| a.name.clone()).collect::<Vec<_>>();
    let experiments = toml_keys::sweep::expand(&doc, &points, |p, t, whole| {
        let mut exp: Experiment =
            toml::Value::Table(t).try_into().map_err(|e: toml::de::Error| e.message().to_string())?;
        exp.apply(&Overrides { out: None, ..overrides.clone() });
        exp.base_dir.clone_from(&base_exp.base_dir);
        exp.output.clone_from(&dir);
        exp.name.clone_from(&p.name);
        let valid = exp.check(registry).map_err(|e| format!("{}: {}", e.key, e.message))?;
        let v = valid.experiment();
        if whole && (names(v) != names(&base_exp) || v.seeds != base_exp.seeds) {
            return Err("a point may not change the arms' names or the seeds".into());
        }
        Ok(valid)
    })
    .map_err(|e| sweep_error(text, path, e))?;
    let spec = SweepSpec {
        name: base_exp.name.clone(),
        select,
        arms: base_exp.arms.iter().map(|a| a.name.clone()).collect(),
        seeds: base_exp.seeds.clone(),
        points: points
            .iter()
            .map(|p| PointSpec {
                name: p.name.clone(),
                settings: p.settings.iter().map(|s| (s.key.clone(), s.value.to_string())).collect(),
            })
            .collect(),
    };
    Ok(Study { experiments, sweep: Some(spec), dir })
}

fn single(v: ValidExperiment) -> Study {
    let dir = v.experiment().dir();
    Study { experiments: vec![v], sweep: None, dir }
}

impl Study {
    /// Runs every (point ×) arm × seed on one pool (see [`crate::experiment::run_experiments`]);
    /// a sweep first writes its `sweep-spec.json`, so that `artpilot report` works on a partial run.
    ///
    /// # Errors
    /// As [`crate::experiment::run_experiments`], or I/O.
    pub fn run(&self, opts: &crate::RunOptions<'_>) -> Result<crate::ExperimentOutcome, crate::RunnerError> {
        self.write_sweep_spec()?;
        let refs: Vec<&ValidExperiment> = self.experiments.iter().collect();
        crate::experiment::run_experiments(&refs, &self.dir, opts)
    }

    /// Writes every experiment's report (and the sweep's); returns what the console shows.
    ///
    /// # Errors
    /// Missing results, I/O or drawing failures.
    pub fn write_reports(&self) -> Result<String, crate::RunnerError> {
        let Some(spec) = &self.sweep else {
            let (r, files) = crate::write_report(&self.experiments[0])?;
            return Ok(report::console_summary(&r, &files));
        };
        for v in &self.experiments {
            crate::write_report(v)?;
        }
        let (r, files) = report::sweep::write_sweep_report(&self.dir, spec)?;
        Ok(report::sweep::sweep_console(&r, &files))
    }

    /// `experiment "NAME": A arms × S seeds × N steps`, or `sweep "NAME": P points × A arms × …`.
    pub fn size(&self) -> String {
        let e = self.experiments[0].experiment();
        let what = match &self.sweep {
            Some(s) => format!("sweep {:?}: {} points ×", s.name, s.points.len()),
            None => format!("experiment {:?}:", e.name),
        };
        format!("{what} {} arms × {} seeds × {} steps", e.arms.len(), e.seeds.len(), e.train.steps)
    }

    /// What `jobs` runs at a time take at most, against `available` ([`rl_core::memory::check`]).
    ///
    /// # Errors
    /// [`crate::RunnerError::Memory`] when they cannot fit; a spec or clusterer that cannot be built.
    pub fn memory(&self, jobs: usize, available: &Available) -> Result<MemoryReport, crate::RunnerError> {
        let runs: Result<Vec<_>, _> = self.experiments.iter().map(ValidExperiment::memory).collect();
        Ok(rl_core::memory::check(&runs?.concat(), jobs, available)?)
    }

    /// Every experiment's environments' reasons not to run here, without repeats.
    pub fn not_runnable(&self) -> Vec<crate::NotRunnable> {
        let mut out = Vec::new();
        for v in &self.experiments {
            for p in v.envs().not_runnable() {
                if !out.contains(&p) {
                    out.push(p);
                }
            }
        }
        out
    }
}
