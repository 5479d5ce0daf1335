//! `report.md`, `summary.json` and the figures of an experiment, built from the runs' files.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::config::{ArmKind, EnvConfig, PaperTable};
use crate::experiment::plans;
use crate::metrics::{self, EpisodeRow, MetricsRow, Model};
use crate::plot::{self, Series};
use crate::stats::{self, Summary, Welch};
use crate::{Experiment, Factory, RunnerError};

/// The paper's Table 3 (2D generalization): per index DDPG, FARTDDPG, curiosity-FARTDDPG; then Avg.
pub const PAPER_TABLE3: [[f64; 3]; 10] = [
    [402.1587914, 463.9824723, 485.2187719],
    [428.2318722, 477.4526018, 502.6054528],
    [443.5647921, 436.1044782, 521.7320514],
    [392.1581487, 444.8412965, 495.5421385],
    [405.4825972, 432.4214802, 528.4587021],
    [410.5682391, 439.0021472, 540.2870250],
    [450.5819462, 457.6185439, 503.9726114],
    [420.2124387, 474.2588754, 522.1586210],
    [387.8738531, 450.5487125, 509.1872348],
    [399.0856812, 461.2487101, 483.1678992],
];
/// The Avg row of the paper's Table 3.
pub const PAPER_TABLE3_AVG: [f64; 3] = [413.9918360, 453.7479318, 509.2330508];
/// The paper's Table 4 (TORCS generalization).
pub const PAPER_TABLE4: [[f64; 3]; 10] = [
    [1423.4877512, 1608.2657487, 1615.0354857],
    [1355.1812371, 1675.0455745, 1586.1158741],
    [1379.3079422, 1712.4673205, 1660.7321582],
    [1540.8125469, 1592.2451154, 1625.5108713],
    [1457.2272813, 1648.6064821, 1691.2198741],
    [1360.2079857, 1642.2379872, 1614.0560822],
    [1430.7457861, 1703.0189726, 1652.6510528],
    [1320.9582124, 1622.1678135, 1645.6008758],
    [1367.8956473, 1549.1878915, 1669.3562472],
    [1405.0785421, 1683.4854633, 1621.9223014],
];
/// The Avg row of the paper's Table 4.
pub const PAPER_TABLE4_AVG: [f64; 3] = [1404.0902932, 1643.6728369, 1638.2200823];

/// Statistics of one model kind (final or best) of one arm.
#[derive(Clone, Debug, Serialize)]
pub struct ModelReport {
    /// Per layout: the mean over seeds of each seed's mean return on that layout.
    pub per_layout: Vec<f64>,
    /// Per seed: its mean return over every layout and episode (the independent unit).
    pub per_seed: Vec<f64>,
    /// Mean ± CI over seeds of `per_seed`.
    pub summary: Summary,
    /// Welch's t-test of `per_seed` against the reference (DDPG) arm's.
    pub welch_vs_reference: Option<Welch>,
    /// Fraction of generalization episodes that ended in a collision.
    pub collision_rate: f64,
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
    /// Half-width of the 95% CI of the mean over seeds (NaN with one seed).
    pub ci95: f64,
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
    /// Final-model statistics.
    pub final_model: ModelReport,
    /// Best-model statistics.
    pub best_model: ModelReport,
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
}

/// Pairwise comparison of two arms (experiments without a DDPG arm).
#[derive(Clone, Debug, Serialize)]
pub struct Pairwise {
    /// Arm a.
    pub a: String,
    /// Arm b.
    pub b: String,
    /// Model kind.
    pub model: Model,
    /// Welch's test of a against b.
    pub welch: Option<Welch>,
}

/// The whole report (`summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Experiment name.
    pub experiment: String,
    /// Steps per run.
    pub steps: u64,
    /// Generalization layouts ("Index" 1..).
    pub layouts: Vec<String>,
    /// Episodes per layout, model and seed.
    pub generalization_episodes: u32,
    /// The arms.
    pub arms: Vec<ArmReport>,
    /// The reference arm (first arm without clusterer), if any.
    pub reference: Option<String>,
    /// Pairwise tests when there is no reference arm.
    pub pairwise: Vec<Pairwise>,
    /// The baseline policy's mean return per layout.
    pub baseline: Option<(String, Vec<f64>)>,
    /// The paper's table used for comparison, as [index][DDPG, FARTDDPG, curiosity-FARTDDPG].
    pub paper: Option<Vec<[f64; 3]>>,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

fn curve(runs: &[Vec<MetricsRow>], get: impl Fn(&MetricsRow) -> Option<f64>) -> Vec<CurvePoint> {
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
            CurvePoint { step, n: s.n, mean: s.mean, min: s.min, max: s.max, ci95: s.ci95 }
        })
        .collect()
}

fn model_report(episodes: &[Vec<EpisodeRow>], layouts: &[String], model: Model) -> ModelReport {
    let mut per_layout_seed: Vec<Vec<f64>> = vec![Vec::new(); layouts.len()];
    let mut per_seed = Vec::new();
    let (mut coll, mut total) = (0usize, 0usize);
    for rows in episodes {
        let mine: Vec<&EpisodeRow> = rows.iter().filter(|r| r.model == model).collect();
        if mine.is_empty() {
            continue;
        }
        per_seed.push(mean(&mine.iter().map(|r| r.reward).collect::<Vec<_>>()));
        coll += mine.iter().filter(|r| r.collided).count();
        total += mine.len();
        for (i, l) in layouts.iter().enumerate() {
            let v: Vec<f64> = mine.iter().filter(|r| &r.layout == l).map(|r| r.reward).collect();
            if !v.is_empty() {
                per_layout_seed[i].push(mean(&v));
            }
        }
    }
    ModelReport {
        per_layout: per_layout_seed.iter().map(|v| mean(v)).collect(),
        summary: stats::summary(&per_seed),
        per_seed,
        welch_vs_reference: None,
        collision_rate: if total == 0 { f64::NAN } else { coll as f64 / total as f64 },
    }
}

/// Builds the report from the files of every run of `exp`.
///
/// # Errors
/// Missing or malformed result files, or a failing baseline.
pub fn build_report(exp: &Experiment, factory: &dyn Factory) -> Result<Report, RunnerError> {
    let layouts = factory.layouts();
    let all = plans(exp);
    let mut arms = Vec::new();
    for (i, a) in exp.arms.iter().enumerate() {
        let mut metrics_runs = Vec::new();
        let mut episodes = Vec::new();
        let mut seeds = Vec::new();
        for p in all.iter().filter(|p| p.arm == i) {
            metrics_runs.push(metrics::read_metrics(&p.dir.join("metrics.csv"))?);
            episodes.push(metrics::read_generalization(&p.dir.join("generalization.csv"))?);
            seeds.push(p.seed);
        }
        let last = |f: &dyn Fn(&MetricsRow) -> f64| {
            mean(&metrics_runs.iter().filter_map(|r| r.last().map(f)).collect::<Vec<_>>())
        };
        arms.push(ArmReport {
            name: a.name.clone(),
            kind: a.kind(),
            seeds,
            final_model: model_report(&episodes, &layouts, Model::Final),
            best_model: model_report(&episodes, &layouts, Model::Best),
            reward_curve: curve(&metrics_runs, |r| Some(r.avg_episode_reward)),
            q_loss_curve: curve(&metrics_runs, |r| r.q_loss),
            policy_loss_curve: curve(&metrics_runs, |r| r.policy_loss),
            wall_seconds: last(&|r| r.wall_seconds),
            final_categories: last(&|r| r.categories as f64),
        });
    }
    let reference = exp.arms.iter().position(|a| a.kind() == ArmKind::Plain);
    let mut pairwise = Vec::new();
    if let Some(r) = reference {
        let (rf, rb) = (arms[r].final_model.per_seed.clone(), arms[r].best_model.per_seed.clone());
        for (i, a) in arms.iter_mut().enumerate() {
            if i != r {
                a.final_model.welch_vs_reference = stats::welch(&a.final_model.per_seed, &rf);
                a.best_model.welch_vs_reference = stats::welch(&a.best_model.per_seed, &rb);
            }
        }
    } else {
        for i in 0..arms.len() {
            for j in i + 1..arms.len() {
                for model in [Model::Final, Model::Best] {
                    let pick = |a: &ArmReport| match model {
                        Model::Final => a.final_model.per_seed.clone(),
                        Model::Best => a.best_model.per_seed.clone(),
                    };
                    pairwise.push(Pairwise {
                        a: arms[i].name.clone(),
                        b: arms[j].name.clone(),
                        model,
                        welch: stats::welch(&pick(&arms[i]), &pick(&arms[j])),
                    });
                }
            }
        }
    }
    let baseline = match &exp.report.baseline {
        Some(name) => {
            let mut per = Vec::new();
            for l in &layouts {
                let v =
                    factory.baseline(l, exp.eval.generalization_episodes, exp.eval.seed)?.unwrap_or_default();
                per.push(mean(&v));
            }
            Some((name.clone(), per))
        }
        None => None,
    };
    let paper = exp.report.paper_table.map(|t| match t {
        PaperTable::Table3 => PAPER_TABLE3.to_vec(),
        PaperTable::Table4 => PAPER_TABLE4.to_vec(),
    });
    Ok(Report {
        experiment: exp.name.clone(),
        steps: exp.train.steps,
        layouts,
        generalization_episodes: exp.eval.generalization_episodes,
        arms,
        reference: reference.map(|r| exp.arms[r].name.clone()),
        pairwise,
        baseline,
        paper,
    })
}

fn f2(x: f64) -> String {
    if x.is_finite() { format!("{x:.2}") } else { "n/a".into() }
}

fn pval(w: &Option<Welch>) -> String {
    match w {
        Some(w) if w.p < 1e-4 => format!("{:.1e} (t = {:.2}, df = {:.1})", w.p, w.t, w.df),
        Some(w) => format!("{:.4} (t = {:.2}, df = {:.1})", w.p, w.t, w.df),
        None => "n/a".into(),
    }
}

fn paper_col(kind: ArmKind) -> usize {
    match kind {
        ArmKind::Plain => 0,
        ArmKind::Clustered => 1,
        ArmKind::Curious => 2,
    }
}

/// Renders `report.md`.
pub fn markdown(r: &Report, exp: &Experiment) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Experiment `{}`\n", r.experiment);
    let (table, eq) = match &exp.env {
        EnvConfig::Sim2d(_) => ("Table 3", "eq. 13"),
        EnvConfig::Torcs(t) => {
            if t.train.simulator.is_some() {
                let _ = writeln!(
                    s,
                    "> **This is torcs-link's loopback kinematic simulator (a test peer), not TORCS.** It \
                     speaks the SCR protocol byte for byte, but the car, the tracks and so the reward scale \
                     are its own. The paper's Table 4 numbers are printed beside ours for the shape of the \
                     comparison only (different simulator, different reward scale).\n"
                );
            }
            let _ = writeln!(
                s,
                "Rows \"Index\" 1–{n} are repeated test runs on the test track: index i, episode k starts \
                 with seed eval.seed + (i − 1)·{g} + k (the simulator's start jitter; real TORCS ignores \
                 it, so there the rows are repeated races from the same grid position).\n",
                n = r.layouts.len(),
                g = r.generalization_episodes
            );
            let _ = writeln!(
                s,
                "\"collisions\" below = episodes that ended terminally (damage, off the track, turned around \
                 or stuck; reward −1), the rest were truncated at max_steps.\n"
            );
            ("Table 4", "eq. 15")
        }
    };
    let _ = writeln!(
        s,
        "{} arms × {} seeds × {} training steps; a record every {} steps ({} greedy episodes on the \
         training layout, evaluation jitter, seeds {}+k). Generalization: {} jittered episodes per layout, \
         model and seed. All rewards are external ({eq}), whatever the arm learnt from.\n",
        r.arms.len(),
        exp.seeds.len(),
        r.steps,
        exp.eval.every,
        exp.eval.episodes,
        exp.eval.seed,
        r.generalization_episodes
    );
    for model in [Model::Final, Model::Best] {
        let pick = |a: &ArmReport| match model {
            Model::Final => a.final_model.clone(),
            Model::Best => a.best_model.clone(),
        };
        let _ = writeln!(
            s,
            "## Generalization, {} model (the paper's {table} shape; cells = mean over seeds)\n",
            model.as_str()
        );
        let mut head = String::from("| Index | layout |");
        let mut rule = String::from("|---|---|");
        for a in &r.arms {
            let _ = write!(head, " {} |", a.name);
            rule.push_str("---:|");
        }
        if let Some((b, _)) = &r.baseline {
            let _ = write!(head, " {b} (baseline) |");
            rule.push_str("---:|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for (i, l) in r.layouts.iter().enumerate() {
            let mut row = format!("| {} | {l} |", i + 1);
            for a in &r.arms {
                let _ = write!(row, " {} |", f2(pick(a).per_layout[i]));
            }
            if let Some((_, b)) = &r.baseline {
                let _ = write!(row, " {} |", f2(b[i]));
            }
            let _ = writeln!(s, "{row}");
        }
        let mut avg = String::from("| **Avg** | |");
        for a in &r.arms {
            let _ = write!(avg, " **{}** |", f2(mean(&pick(a).per_layout)));
        }
        if let Some((_, b)) = &r.baseline {
            let _ = write!(avg, " {} |", f2(mean(b)));
        }
        let _ = writeln!(s, "{avg}\n");
    }
    let _ = writeln!(s, "## Mean ± 95% CI over seeds (per seed: mean over every layout and episode)\n");
    let vs = match r.reference.as_deref() {
        Some(a) => format!("Welch p vs {a}"),
        None => "Welch p (no DDPG arm: see the pairwise table)".into(),
    };
    let _ = writeln!(s, "| arm | model | seeds | mean ± 95% CI | min | max | collisions | {vs} |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---|");
    for a in &r.arms {
        for (m, mr) in [("final", &a.final_model), ("best", &a.best_model)] {
            let _ = writeln!(
                s,
                "| {} | {m} | {} | {} ± {} | {} | {} | {:.0}% | {} |",
                a.name,
                mr.summary.n,
                f2(mr.summary.mean),
                f2(mr.summary.ci95),
                f2(mr.summary.min),
                f2(mr.summary.max),
                100.0 * mr.collision_rate,
                if r.reference.as_deref() == Some(a.name.as_str()) {
                    "—".into()
                } else {
                    pval(&mr.welch_vs_reference)
                }
            );
        }
    }
    if let Some((b, per)) = &r.baseline {
        let _ = writeln!(
            s,
            "| {b} (baseline, scripted) | — | — | {} (mean over layouts) | {} | {} | | |",
            f2(mean(per)),
            f2(per.iter().copied().fold(f64::INFINITY, f64::min)),
            f2(per.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        );
    }
    let _ = writeln!(s);
    if !r.pairwise.is_empty() {
        let _ = writeln!(
            s,
            "## Pairwise Welch's t-tests (no DDPG arm)\n\n| a | b | model | p (a vs b) |\n|---|---|---|---|"
        );
        for p in &r.pairwise {
            let _ = writeln!(s, "| {} | {} | {} | {} |", p.a, p.b, p.model.as_str(), pval(&p.welch));
        }
        let _ = writeln!(s);
    }
    if let Some(paper) = &r.paper {
        let _ = writeln!(s, "## The paper's table beside ours (final model)\n");
        let _ = writeln!(
            s,
            "| Index | DDPG (paper) | FARTDDPG (paper) | Curiosity-FARTDDPG (paper) | ours: {} |",
            r.arms.iter().map(|a| a.name.clone()).collect::<Vec<_>>().join(" | ours: ")
        );
        let _ = writeln!(s, "|---|---:|---:|---:|{}", "---:|".repeat(r.arms.len()));
        for (i, row) in paper.iter().enumerate() {
            let mut line = format!("| {} | {:.2} | {:.2} | {:.2} |", i + 1, row[0], row[1], row[2]);
            for a in &r.arms {
                let _ =
                    write!(line, " {} |", f2(a.final_model.per_layout.get(i).copied().unwrap_or(f64::NAN)));
            }
            let _ = writeln!(s, "{line}");
        }
        let avg: Vec<f64> = (0..3).map(|c| mean(&paper.iter().map(|r| r[c]).collect::<Vec<_>>())).collect();
        let mut line = format!("| **Avg** | {:.2} | {:.2} | {:.2} |", avg[0], avg[1], avg[2]);
        for a in &r.arms {
            let _ = write!(line, " {} |", f2(mean(&a.final_model.per_layout)));
        }
        let _ = writeln!(s, "{line}\n");
        let _ = writeln!(
            s,
            "Paper ordering (Avg): DDPG < FARTDDPG < curiosity-FARTDDPG. Ours (final-model Avg):"
        );
        let mut order: Vec<(&str, f64)> =
            r.arms.iter().map(|a| (a.name.as_str(), mean(&a.final_model.per_layout))).collect();
        order.sort_by(|x, y| x.1.total_cmp(&y.1));
        let _ = writeln!(
            s,
            "{} (paper column by arm kind: {}).\n",
            order.iter().map(|(n, v)| format!("{n} {}", f2(*v))).collect::<Vec<_>>().join(" < "),
            r.arms
                .iter()
                .map(|a| format!(
                    "{} ↔ {}",
                    a.name,
                    ["DDPG", "FARTDDPG", "Curiosity-FARTDDPG"][paper_col(a.kind)]
                ))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let figs = if matches!(exp.env, EnvConfig::Torcs(_)) { "Figs. 7–9" } else { "Figs. 4–6" };
    let _ = writeln!(s, "## Training ({figs}: mean over seeds, band = 95% CI of the mean)\n");
    let _ = writeln!(
        s,
        "![avg_episode_reward](avg_episode_reward.svg)\n![q_loss](q_loss.svg)\n![policy_loss](policy_loss.svg)\n"
    );
    let _ = writeln!(
        s,
        "| arm | last avg_episode_reward (mean) | categories at end | wall s per run (shared machine) |\n|---|---:|---:|---:|"
    );
    for a in &r.arms {
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.1} |",
            a.name,
            f2(a.reward_curve.last().map_or(f64::NAN, |p| p.mean)),
            a.final_categories,
            a.wall_seconds
        );
    }
    let _ = writeln!(
        s,
        "\nq_loss / policy_loss are means over the updates since the previous record; a record with no \
         update (DDPG warm-up) has a blank cell in metrics.csv and is left out of the curves."
    );
    s
}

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

/// Writes `report.md`, `summary.json` and the figures into the experiment directory; returns the
/// paths written.
///
/// # Errors
/// Missing results, I/O or drawing failures.
pub fn write_report(exp: &Experiment, factory: &dyn Factory) -> Result<(Report, Vec<PathBuf>), RunnerError> {
    let dir = exp.dir();
    let r = build_report(exp, factory)?;
    let md = dir.join("report.md");
    rl_core::io::write_atomic(&md, markdown(&r, exp).as_bytes()).map_err(|e| RunnerError::io(&md, e))?;
    let js = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&r)
        .map_err(|e| RunnerError::Results { path: js.clone(), message: e.to_string() })?;
    rl_core::io::write_atomic(&js, text.as_bytes()).map_err(|e| RunnerError::io(&js, e))?;
    let mut out = vec![md, js];
    let torcs = matches!(exp.env, EnvConfig::Torcs(_));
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

/// The experiment directory of a run directory (`<exp>/<arm>/seed-k` → `<exp>`).
pub fn experiment_dir(run_dir: &Path) -> Option<&Path> {
    run_dir.parent()?.parent()
}
