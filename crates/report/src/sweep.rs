//! The sweep report: for every (point, arm), the selection metric as mean ± 95 % CI over seeds
//! (`sweep.md`, `sweep.json`), the best point of each arm, and a figure of the metric per point.
//! The metric reads only `metrics.csv` (the training layout), never a generalization layout.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::files::read_metrics;
use crate::plot::{Series, curves_over};
use crate::stats::{bootstrap_mean_ci, summary};
use crate::{ReportError, report_dir};

/// The file beside a sweep's points that describes it.
pub const SWEEP_SPEC_FILE: &str = "sweep-spec.json";

/// How points are compared (`[sweep.select]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "metric", rename_all = "snake_case", deny_unknown_fields)]
pub enum Select {
    /// The mean of the last `k` records of avg_episode_reward (greedy episodes on the training
    /// layout), per run.
    LastKMean {
        /// Records averaged (at least 1).
        k: usize,
    },
}

impl Default for Select {
    fn default() -> Self {
        Self::LastKMean { k: 5 }
    }
}

impl Select {
    /// What the metric is, for captions.
    pub fn describe(&self) -> String {
        match self {
            Self::LastKMean { k } => {
                format!("mean avg_episode_reward of the last {k} records (training layout)")
            }
        }
    }

    /// The metric of one run's records; `None` when the run has fewer than the records it needs.
    pub fn of(&self, avg_episode_reward: &[f64]) -> Option<f64> {
        match *self {
            Self::LastKMean { k } => {
                let n = avg_episode_reward.len();
                (k >= 1 && n >= k).then(|| avg_episode_reward[n - k..].iter().sum::<f64>() / k as f64)
            }
        }
    }
}

/// One point of a sweep, as recorded in the spec.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointSpec {
    /// The point's directory name.
    pub name: String,
    /// (dotted key, value as TOML) pairs it sets.
    pub settings: Vec<(String, String)>,
}

/// What a sweep directory holds: its points (each a complete experiment directory) and metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The sweep's name (the config's `name`).
    pub name: String,
    /// The selection metric.
    pub select: Select,
    /// Arm names (the same in every point).
    pub arms: Vec<String>,
    /// Seeds (the same in every point).
    pub seeds: Vec<u64>,
    /// The points, in run order.
    pub points: Vec<PointSpec>,
}

impl SweepSpec {
    /// Reads `<dir>/sweep-spec.json`; `Ok(None)` when the directory is not a sweep.
    ///
    /// # Errors
    /// I/O failures or a malformed file (line and column).
    pub fn read(dir: &Path) -> Result<Option<Self>, ReportError> {
        let path = dir.join(SWEEP_SPEC_FILE);
        if !path.is_file() {
            return Ok(None);
        }
        crate::json::read_json(&path).map(Some)
    }

    /// Writes `<dir>/sweep-spec.json` atomically.
    ///
    /// # Errors
    /// I/O failures.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, ReportError> {
        write_json(&dir.join(SWEEP_SPEC_FILE), self)
    }
}

/// The metric of one (point, arm) over seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRow {
    /// Point name.
    pub point: String,
    /// Arm name.
    pub arm: String,
    /// Seeds with a finished run.
    pub n: usize,
    /// Mean over those seeds.
    pub mean: f64,
    /// 95 % t-interval of the mean (NaN for n < 2).
    pub ci_low: f64,
    /// Upper end.
    pub ci_high: f64,
    /// Sample standard deviation over seeds.
    pub sd: f64,
    /// Per seed, in the spec's seed order (`None`: not finished).
    pub values: Vec<Option<f64>>,
}

/// The sweep's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepReport {
    /// The spec it was built from.
    pub spec: SweepSpec,
    /// One row per (point, arm), points in order, arms in order within a point.
    pub rows: Vec<SweepRow>,
    /// Per arm, the point with the highest mean (ties: the first).
    pub best: Vec<(String, String)>,
}

/// Builds the sweep report from `<dir>/<point>/<arm>/seed-K/metrics.csv` of finished runs
/// (those with a `result.json`).
///
/// # Errors
/// Malformed metrics files.
pub fn build_sweep(dir: &Path, spec: &SweepSpec) -> Result<SweepReport, ReportError> {
    let mut rows = Vec::new();
    for p in &spec.points {
        for arm in &spec.arms {
            let mut values = Vec::new();
            for seed in &spec.seeds {
                let run = dir.join(&p.name).join(arm).join(format!("seed-{seed}"));
                values.push(if run.join("result.json").is_file() {
                    let m = read_metrics(&run.join("metrics.csv"))?;
                    let r: Vec<f64> = m.iter().map(|r| r.avg_episode_reward).collect();
                    spec.select.of(&r)
                } else {
                    None
                });
            }
            let have: Vec<f64> = values.iter().flatten().copied().collect();
            let s = summary(&have);
            rows.push(SweepRow {
                point: p.name.clone(),
                arm: arm.clone(),
                n: s.n,
                mean: s.mean,
                ci_low: s.mean - s.ci95,
                ci_high: s.mean + s.ci95,
                sd: s.sd,
                values,
            });
        }
    }
    let best = spec
        .arms
        .iter()
        .filter_map(|arm| {
            rows.iter()
                .filter(|r| &r.arm == arm && r.mean.is_finite())
                .fold(None::<&SweepRow>, |b, r| if b.is_none_or(|b| r.mean > b.mean) { Some(r) } else { b })
                .map(|r| (arm.clone(), r.point.clone()))
        })
        .collect();
    Ok(SweepReport { spec: spec.clone(), rows, best })
}

fn num(x: f64) -> String {
    if x.is_finite() { format!("{x:.2}") } else { "n/a".into() }
}

/// The report as markdown.
pub fn sweep_markdown(r: &SweepReport) -> String {
    let mut s = format!("# Sweep {}\n\n", r.spec.name);
    let _ = writeln!(
        s,
        "Selection metric: {}, per run; mean ± 95 % CI (t-interval) over seeds {:?}. Each point is a \
         complete experiment in its own directory, with its own report.md.\n",
        r.spec.select.describe(),
        r.spec.seeds
    );
    s.push_str("| # | point | settings |\n|---:|---|---|\n");
    for (i, p) in r.spec.points.iter().enumerate() {
        let set: Vec<String> = p.settings.iter().map(|(k, v)| format!("`{k} = {v}`")).collect();
        let _ = writeln!(s, "| {} | [{}]({}/report.md) | {} |", i + 1, p.name, p.name, set.join(", "));
    }
    s.push_str("\n| point | arm | n | mean | 95 % CI | SD |\n|---|---|---:|---:|---|---:|\n");
    for row in &r.rows {
        let best = r.best.iter().any(|(a, p)| a == &row.arm && p == &row.point);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}{} | [{}, {}] | {} |",
            row.point,
            row.arm,
            row.n,
            num(row.mean),
            if best { " **(best)**" } else { "" },
            num(row.ci_low),
            num(row.ci_high),
            num(row.sd)
        );
    }
    s.push_str("\nBest point per arm (highest mean of the selection metric):\n\n");
    for (arm, point) in &r.best {
        let _ = writeln!(s, "- {arm}: {point}");
    }
    let missing: usize = r.rows.iter().map(|row| row.values.iter().filter(|v| v.is_none()).count()).sum();
    if missing > 0 {
        let _ = writeln!(s, "\n{missing} run(s) not finished yet: their seeds are left out above.");
    }
    s.push_str("\n![the metric per point](sweep.png)\n");
    s
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<PathBuf, ReportError> {
    crate::json::write_json(path, v)?;
    Ok(path.to_path_buf())
}

/// Writes `sweep.md`, `sweep.json` and `sweep.svg`/`sweep.png` into `dir`; returns the report and
/// the paths written.
///
/// # Errors
/// Malformed metrics files, I/O or drawing failures.
pub fn write_sweep_report(dir: &Path, spec: &SweepSpec) -> Result<(SweepReport, Vec<PathBuf>), ReportError> {
    let r = build_sweep(dir, spec)?;
    let md = dir.join("sweep.md");
    rl_core::io::write_atomic(&md, sweep_markdown(&r).as_bytes()).map_err(|e| ReportError::io(&md, e))?;
    let mut out = vec![md, write_json(&dir.join("sweep.json"), &r)?];
    let series: Vec<Series> = spec
        .arms
        .iter()
        .map(|arm| {
            let rows: Vec<&SweepRow> = r.rows.iter().filter(|row| &row.arm == arm).collect();
            let mut s = Series {
                name: arm.clone(),
                steps: (1..=rows.len()).map(|i| i as f64).collect(),
                mean: rows.iter().map(|row| row.mean).collect(),
                low: Vec::new(),
                high: Vec::new(),
            };
            for row in rows {
                let have: Vec<f64> = row.values.iter().flatten().copied().collect();
                let (lo, hi) = bootstrap_mean_ci(&have, &format!("{}/{}", row.point, row.arm))
                    .unwrap_or((f64::NAN, f64::NAN));
                s.low.push(lo);
                s.high.push(hi);
            }
            s
        })
        .collect();
    let note = format!(
        "Points numbered as in sweep.md. Line: mean over seeds of the {}; band: percentile bootstrap \
         95 % CI of that mean (it stays within the values' range; sweep.md gives t-intervals).",
        r.spec.select.describe()
    );
    let title = format!("{}: selection metric per sweep point", spec.name);
    let x = ("sweep point", Some(spec.points.len()));
    out.extend(curves_over(&dir.join("sweep"), &title, x, "selection metric", &note, &series)?);
    Ok((r, out))
}

/// Rebuilds every point's report and the sweep report of a sweep directory from its files.
///
/// # Errors
/// A directory that is not a sweep, malformed files, I/O or drawing failures.
pub fn sweep_report_dir(dir: &Path) -> Result<(SweepReport, Vec<PathBuf>), ReportError> {
    let Some(spec) = SweepSpec::read(dir)? else {
        return Err(ReportError::NotExperiment {
            dir: dir.to_path_buf(),
            missing: SWEEP_SPEC_FILE.into(),
            hint: "; DIR must be <output>/<name> of an `artpilot run` of a config with [sweep]".into(),
        });
    };
    let mut files = Vec::new();
    for p in &spec.points {
        files.extend(report_dir(&dir.join(&p.name))?.1);
    }
    let (r, more) = write_sweep_report(dir, &spec)?;
    files.extend(more);
    Ok((r, files))
}

/// One line per arm for the console: its best point and metric.
pub fn sweep_console(r: &SweepReport, files: &[PathBuf]) -> String {
    let mut s = String::new();
    for (arm, point) in &r.best {
        if let Some(row) = r.rows.iter().find(|row| &row.arm == arm && &row.point == point) {
            let _ = writeln!(
                s,
                "best[{arm}]: {point} ({} = {} [{}, {}], n = {})",
                match r.spec.select {
                    Select::LastKMean { k } => format!("last_{k}_mean"),
                },
                num(row.mean),
                num(row.ci_low),
                num(row.ci_high),
                row.n
            );
        }
    }
    if let Some(md) = files.iter().find(|f| f.file_name().is_some_and(|n| n == "sweep.md")) {
        let _ = write!(s, "sweep report: {}", md.display());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::Select;

    #[test]
    fn last_k_mean_averages_the_last_k_records() {
        let s = Select::LastKMean { k: 3 };
        // (4 + 5 + 9) / 3 = 6.
        assert_eq!(s.of(&[100.0, 4.0, 5.0, 9.0]), Some(6.0));
        assert_eq!(s.of(&[1.0, 2.0]), None);
        assert_eq!(Select::LastKMean { k: 0 }.of(&[1.0]), None);
    }
}
