//! The numbers of a report ([`Report`], written as `summary.json`), computed from the result files.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::ReportError;
use crate::files::{self, EpisodeRow, MetricsRow, Model};
use crate::spec::{ArmKind, EnvKind, FamilySpec, ReportSpec};
use crate::stats::{self, MannWhitney, Summary, WelchDifference};

/// Statistics of one model kind (final or best) of one arm on one generalization family.
#[derive(Clone, Debug, Serialize)]
pub struct ModelReport {
    /// Per layout of the family: the mean over seeds of each seed's mean return on that layout.
    pub per_layout: Vec<f64>,
    /// Per layout: each seed's mean return on it (the values behind `per_layout`).
    pub per_layout_seeds: Vec<Vec<f64>>,
    /// Per layout: the seeded percentile bootstrap 95% CI of `per_layout` (the figure's whiskers).
    pub per_layout_bootstrap_ci95: Vec<Option<(f64, f64)>>,
    /// Per seed: its mean return over every layout of the family and episode (the independent unit).
    pub per_seed: Vec<f64>,
    /// Mean ± t-based 95% CI over seeds of `per_seed`.
    pub summary: Summary,
    /// The seeded percentile bootstrap 95% CI of the mean of `per_seed`.
    pub bootstrap_ci95: Option<(f64, f64)>,
    /// Fraction of the family's generalization episodes that ended in a collision.
    pub collision_rate: f64,
    /// Means over the episodes of the optional trajectory measures (when generalization.csv has them).
    pub trajectory: Trajectory,
}

/// Means of the optional per-episode trajectory measures (`None` when no episode has the column).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Trajectory {
    /// Mean path length.
    pub path_length: Option<f64>,
    /// Mean largest distance from the start.
    pub max_distance: Option<f64>,
    /// Mean cells visited.
    pub cells_visited: Option<f64>,
}

impl Trajectory {
    /// Some measure is present.
    pub fn any(&self) -> bool {
        self.path_length.is_some() || self.max_distance.is_some() || self.cells_visited.is_some()
    }
}

/// The final- and best-model statistics of one arm on one family.
#[derive(Clone, Debug, Serialize)]
pub struct FamilyModels {
    /// The family's name.
    pub family: String,
    /// Final-model statistics.
    pub final_model: ModelReport,
    /// Best-model statistics.
    pub best_model: ModelReport,
}

impl FamilyModels {
    /// The statistics of `model`.
    pub fn model(&self, model: Model) -> &ModelReport {
        match model {
            Model::Final => &self.final_model,
            Model::Best => &self.best_model,
        }
    }
}

/// One point of a training curve over seeds.
#[derive(Clone, Debug, Serialize)]
pub struct CurvePoint {
    /// Step.
    pub step: u64,
    /// Seeds with a value.
    pub n: usize,
    /// Mean over seeds.
    pub mean: f64,
    /// Minimum over seeds.
    pub min: f64,
    /// Maximum over seeds.
    pub max: f64,
    /// Half-width of the t-based 95% CI of the mean over seeds (NaN with one seed).
    pub ci95: f64,
    /// The seeded percentile bootstrap 95% CI of the mean over seeds (the figures' band).
    pub bootstrap_ci95: (f64, f64),
}

/// One arm's results.
#[derive(Clone, Debug, Serialize)]
pub struct ArmReport {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: ArmKind,
    /// Seeds with results.
    pub seeds: Vec<u64>,
    /// Generalization statistics per family (the spec's order).
    pub generalization: Vec<FamilyModels>,
    /// avg_episode_reward curve.
    pub reward_curve: Vec<CurvePoint>,
    /// q_loss curve (records without updates are skipped).
    pub q_loss_curve: Vec<CurvePoint>,
    /// policy_loss curve.
    pub policy_loss_curve: Vec<CurvePoint>,
    /// Mean training wall seconds per run.
    pub wall_seconds: f64,
    /// Mean categories at the last record.
    pub final_categories: f64,
    /// Per seed: backend (server) failures during training (last record's `server_restarts`).
    pub server_restarts: Vec<u64>,
}

/// One comparison of arm `a` with arm `b` (the reference arm, or every other arm without one) on
/// a family's per-seed means (the seed is the independent unit).
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// The family.
    pub family: String,
    /// Model kind.
    pub model: Model,
    /// Arm a.
    pub a: String,
    /// Arm b (the reference).
    pub b: String,
    /// Seeds of a and b.
    pub n: (usize, usize),
    /// mean(a) − mean(b) with its Welch 95% CI and Welch's test (t, df, two-sided p).
    pub difference: Option<WelchDifference>,
    /// Hedges' g (pooled-SD standardised difference, exact small-sample correction).
    pub hedges_g: Option<f64>,
    /// The two-sided Mann–Whitney U test (exact or normal approximation: see its `method`).
    pub mann_whitney: Option<MannWhitney>,
    /// Welch's p, Holm–Bonferroni adjusted over the family's comparisons (both models).
    pub welch_p_holm: Option<f64>,
    /// Mann–Whitney p, Holm–Bonferroni adjusted over the same comparisons.
    pub mann_whitney_p_holm: Option<f64>,
    /// The smallest true difference a two-sided Welch test at α = 0.05 detects with power 0.8,
    /// given the observed SDs and n (noncentral t).
    pub detectable_difference: Option<f64>,
}

impl Comparison {
    /// Welch's two-sided p, unadjusted.
    pub fn welch_p(&self) -> Option<f64> {
        self.difference.map(|d| d.test.p)
    }
}

/// The scripted baseline's mean return per layout.
#[derive(Clone, Debug, Serialize)]
pub struct BaselineReport {
    /// The policy's name.
    pub name: String,
    /// Per layout of [`Report::layouts`].
    pub per_layout: Vec<f64>,
}

/// The whole report (`summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Experiment name.
    pub experiment: String,
    /// The environment.
    pub env: EnvKind,
    /// Steps per run.
    pub steps: u64,
    /// Every generalization layout, family by family.
    pub layouts: Vec<String>,
    /// The families and their layouts ("Index" 1.. within each).
    pub families: Vec<FamilySpec>,
    /// Episodes per layout, model and seed.
    pub generalization_episodes: u32,
    /// The arms.
    pub arms: Vec<ArmReport>,
    /// The reference arm (first arm without clusterer), if any.
    pub reference: Option<String>,
    /// Every arm against the reference (or every pair without one), per family and model.
    pub comparisons: Vec<Comparison>,
    /// The baseline policy's mean return per layout.
    pub baseline: Option<BaselineReport>,
    /// The paper's table used for comparison, as [index][DDPG, FARTDDPG, curiosity-FARTDDPG].
    pub paper: Option<Vec<[f64; 3]>>,
}

pub(crate) fn mean(v: &[f64]) -> f64 {
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

fn curve(runs: &[Vec<MetricsRow>], what: &str, get: impl Fn(&MetricsRow) -> Option<f64>) -> Vec<CurvePoint> {
    let mut by_step: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    for rows in runs {
        for r in rows {
            if let Some(v) = get(r).filter(|v| v.is_finite()) {
                by_step.entry(r.step).or_default().push(v);
            }
        }
    }
    by_step
        .into_iter()
        .map(|(step, v)| {
            let s = stats::summary(&v);
            let boot =
                stats::bootstrap_mean_ci(&v, &format!("{what}/{step}")).unwrap_or((f64::NAN, f64::NAN));
            CurvePoint {
                step,
                n: s.n,
                mean: s.mean,
                min: s.min,
                max: s.max,
                ci95: s.ci95,
                bootstrap_ci95: boot,
            }
        })
        .collect()
}

fn mean_of<T>(rows: &[&EpisodeRow], get: impl Fn(&EpisodeRow) -> Option<T>) -> Option<f64>
where
    f64: From<T>,
{
    let v: Vec<f64> = rows.iter().filter_map(|r| get(r).map(f64::from)).collect();
    if v.is_empty() { None } else { Some(mean(&v)) }
}

fn model_report(episodes: &[Vec<EpisodeRow>], layouts: &[String], model: Model, what: &str) -> ModelReport {
    let mut per_layout_seeds: Vec<Vec<f64>> = vec![Vec::new(); layouts.len()];
    let mut per_seed = Vec::new();
    let (mut coll, mut total) = (0usize, 0usize);
    let mut all: Vec<&EpisodeRow> = Vec::new();
    for rows in episodes {
        let mine: Vec<&EpisodeRow> =
            rows.iter().filter(|r| r.model == model && layouts.contains(&r.layout)).collect();
        if mine.is_empty() {
            continue;
        }
        per_seed.push(mean(&mine.iter().map(|r| r.reward).collect::<Vec<_>>()));
        coll += mine.iter().filter(|r| r.collided).count();
        total += mine.len();
        for (i, l) in layouts.iter().enumerate() {
            let v: Vec<f64> = mine.iter().filter(|r| &r.layout == l).map(|r| r.reward).collect();
            if !v.is_empty() {
                per_layout_seeds[i].push(mean(&v));
            }
        }
        all.extend(mine);
    }
    // cells_visited is a u64 count; as f64 its mean is exact below 2^53.
    let cells: Vec<f64> = all.iter().filter_map(|r| r.cells_visited.map(|c| c as f64)).collect();
    let what = format!("{what}/{}", model.as_str());
    ModelReport {
        per_layout: per_layout_seeds.iter().map(|v| mean(v)).collect(),
        per_layout_bootstrap_ci95: per_layout_seeds
            .iter()
            .zip(layouts)
            .map(|(v, l)| stats::bootstrap_mean_ci(v, &format!("{what}/{l}")))
            .collect(),
        per_layout_seeds,
        summary: stats::summary(&per_seed),
        bootstrap_ci95: stats::bootstrap_mean_ci(&per_seed, &format!("{what}/per-seed")),
        per_seed,
        collision_rate: if total == 0 { f64::NAN } else { coll as f64 / total as f64 },
        trajectory: Trajectory {
            path_length: mean_of(&all, |r| r.path_length),
            max_distance: mean_of(&all, |r| r.max_distance),
            cells_visited: if cells.is_empty() { None } else { Some(mean(&cells)) },
        },
    }
}

/// The files of one run, or an error naming the missing one.
fn read_run(dir: &Path, arm: &str, seed: u64) -> Result<(Vec<MetricsRow>, Vec<EpisodeRow>), ReportError> {
    let rel = format!("{arm}/seed-{seed}");
    let run = dir.join(&rel);
    let need = |file: &str| -> Result<std::path::PathBuf, ReportError> {
        let p = run.join(file);
        if p.is_file() {
            Ok(p)
        } else {
            Err(ReportError::NotExperiment {
                dir: dir.to_path_buf(),
                missing: format!("{rel}/{file}"),
                hint: if run.join("result.json").is_file() {
                    String::new()
                } else {
                    "; the run is not finished (no result.json): finish it with `artpilot run CONFIG --resume`"
                        .into()
                },
            })
        }
    };
    let metrics = files::read_metrics(&need("metrics.csv")?)?;
    let gpath = need("generalization.csv")?;
    let episodes = files::read_generalization(&gpath)?;
    Ok((metrics, episodes))
}

/// Builds the report of the experiment in `dir` (runs in `<dir>/<arm>/seed-<k>/`) described by `spec`.
///
/// # Errors
/// A missing or malformed result file, or a generalization layout the spec does not list.
pub fn build_report(dir: &Path, spec: &ReportSpec) -> Result<Report, ReportError> {
    let layouts = spec.layouts();
    let mut arms = Vec::new();
    for a in &spec.arms {
        let mut metrics_runs = Vec::new();
        let mut episodes = Vec::new();
        for &seed in &spec.seeds {
            let (m, e) = read_run(dir, &a.name, seed)?;
            if let Some((i, r)) = e.iter().enumerate().find(|(_, r)| !layouts.contains(&r.layout)) {
                return Err(ReportError::Csv {
                    path: dir.join(format!("{}/seed-{seed}/generalization.csv", a.name)),
                    line: i + 2,
                    column: r.model.as_str().len() + 2,
                    field: "layout".into(),
                    message: format!(
                        "{:?} is not a layout of report-spec.json's families ({})",
                        r.layout,
                        spec.families.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", ")
                    ),
                });
            }
            metrics_runs.push(m);
            episodes.push(e);
        }
        let last = |f: &dyn Fn(&MetricsRow) -> f64| {
            mean(&metrics_runs.iter().filter_map(|r| r.last().map(f)).collect::<Vec<_>>())
        };
        arms.push(ArmReport {
            name: a.name.clone(),
            kind: a.kind,
            seeds: spec.seeds.clone(),
            generalization: spec
                .families
                .iter()
                .map(|f| FamilyModels {
                    family: f.name.clone(),
                    final_model: model_report(
                        &episodes,
                        &f.layouts,
                        Model::Final,
                        &format!("{}/{}", a.name, f.name),
                    ),
                    best_model: model_report(
                        &episodes,
                        &f.layouts,
                        Model::Best,
                        &format!("{}/{}", a.name, f.name),
                    ),
                })
                .collect(),
            reward_curve: curve(&metrics_runs, &format!("{}/avg_episode_reward", a.name), |r| {
                Some(r.avg_episode_reward)
            }),
            q_loss_curve: curve(&metrics_runs, &format!("{}/q_loss", a.name), |r| r.q_loss),
            policy_loss_curve: curve(&metrics_runs, &format!("{}/policy_loss", a.name), |r| r.policy_loss),
            wall_seconds: last(&|r| r.wall_seconds),
            final_categories: last(&|r| r.categories as f64),
            server_restarts: metrics_runs.iter().map(|r| r.last().map_or(0, |r| r.server_restarts)).collect(),
        });
    }
    let reference = spec.reference();
    let mut comparisons = Vec::new();
    for (fi, f) in spec.families.iter().enumerate() {
        let mut pairs = Vec::new();
        match reference {
            Some(r) => pairs.extend((0..arms.len()).filter(|&i| i != r).map(|i| (i, r))),
            None => {
                for i in 0..arms.len() {
                    pairs.extend((i + 1..arms.len()).map(|j| (i, j)));
                }
            }
        }
        let first = comparisons.len();
        for &(i, j) in &pairs {
            for model in [Model::Final, Model::Best] {
                let (a, b) = (
                    &arms[i].generalization[fi].model(model).per_seed,
                    &arms[j].generalization[fi].model(model).per_seed,
                );
                comparisons.push(Comparison {
                    family: f.name.clone(),
                    model,
                    a: arms[i].name.clone(),
                    b: arms[j].name.clone(),
                    n: (a.len(), b.len()),
                    difference: stats::welch_difference(a, b),
                    hedges_g: stats::hedges_g(a, b),
                    mann_whitney: stats::mann_whitney(a, b),
                    welch_p_holm: None,
                    mann_whitney_p_holm: None,
                    detectable_difference: stats::detectable_difference(a, b, 0.05, 0.8),
                });
            }
        }
        let family = &mut comparisons[first..];
        let welch = stats::holm(&family.iter().map(Comparison::welch_p).collect::<Vec<_>>());
        let mw = stats::holm(&family.iter().map(|c| c.mann_whitney.map(|m| m.p)).collect::<Vec<_>>());
        for ((c, w), m) in family.iter_mut().zip(welch).zip(mw) {
            c.welch_p_holm = w;
            c.mann_whitney_p_holm = m;
        }
    }
    Ok(Report {
        experiment: spec.experiment.clone(),
        env: spec.env,
        steps: spec.steps,
        families: spec.families.clone(),
        generalization_episodes: spec.eval.generalization_episodes,
        arms,
        reference: reference.map(|r| spec.arms[r].name.clone()),
        comparisons,
        baseline: spec.baseline.as_ref().map(|b| BaselineReport {
            name: b.name.clone(),
            per_layout: layouts.iter().map(|l| b.per_layout.get(l).copied().unwrap_or(f64::NAN)).collect(),
        }),
        paper: spec.paper_table.map(|t| t.rows().to_vec()),
        layouts,
    })
}

impl Report {
    /// The baseline's scores on the layouts of `family`.
    pub fn baseline_on(&self, family: &FamilySpec) -> Option<Vec<f64>> {
        let b = self.baseline.as_ref()?;
        Some(
            family
                .layouts
                .iter()
                .map(|l| self.layouts.iter().position(|x| x == l).map_or(f64::NAN, |i| b.per_layout[i]))
                .collect(),
        )
    }
}
