//! Which figures a report has, their file names and captions, and drawing them from a [`Report`].

use std::path::{Path, PathBuf};

use crate::ReportError;
use crate::analysis::{ArmReport, CurvePoint, Report, mean};
use crate::files::Model;
use crate::plot::{self, Bars, Dots, Series};
use crate::spec::FamilySpec;
use crate::stats::BOOTSTRAP_RESAMPLES;

/// The band and whisker method, as the captions say it.
pub(crate) fn ci_words() -> String {
    let n = BOOTSTRAP_RESAMPLES;
    let n = if n >= 1000 { format!("{},{:03}", n / 1000, n % 1000) } else { n.to_string() };
    format!("95% percentile bootstrap CI of the mean over seeds ({n} seeded resamples)")
}

/// Which curve of an arm a figure shows.
type CurveOf = fn(&ArmReport) -> &Vec<CurvePoint>;

/// The training curves: (file stem, title, y label, curve of an arm).
pub(crate) fn curve_figures(r: &Report) -> [(&'static str, String, &'static str, CurveOf); 3] {
    let torcs = r.env.is_torcs();
    let (fig, layout) = if torcs { ([7, 8, 9], "track") } else { ([4, 5, 6], "layout") };
    [
        (
            "avg_episode_reward",
            format!("avg_episode_reward on the training {layout} (Fig. {})", fig[0]),
            "avg_episode_reward",
            |a| &a.reward_curve,
        ),
        ("q_loss", format!("q_loss (Fig. {})", fig[1]), "q_loss", |a| &a.q_loss_curve),
        ("policy_loss", format!("policy_loss (Fig. {})", fig[2]), "policy_loss", |a| &a.policy_loss_curve),
    ]
}

/// The caption of a training-curve figure.
pub(crate) fn curve_caption(r: &Report, y: &str) -> String {
    let seeds = r.arms.first().map_or(0, |a| a.seeds.len());
    let what = if y == "avg_episode_reward" {
        "mean external return of the greedy evaluation episodes at each record"
    } else {
        "mean over the updates since the previous record (records without updates left out)"
    };
    format!("{y}: {what}. Line: mean over {seeds} seeds per arm; band: {}.", ci_words())
}

/// File stems of a family's two generalization figures (bars, summary).
pub(crate) fn generalization_stems(r: &Report, fi: usize) -> (String, String) {
    if fi == 0 {
        ("generalization".into(), "generalization_summary".into())
    } else {
        let f = &r.families[fi].name;
        (format!("generalization-{f}"), format!("generalization_summary-{f}"))
    }
}

/// Caption of a family's bar figure.
pub(crate) fn bars_caption(r: &Report, f: &FamilySpec) -> String {
    let base = r.baseline.as_ref().map_or(String::new(), |b| {
        format!(" Black tick: the scripted {} baseline's mean return on the layout.", b.name)
    });
    format!(
        "Generalization test on family {} (the paper's {} as a figure): per layout \"Index\" 1–{} and arm, the mean over \
         seeds of each seed's mean return ({} episode{} per {}); whiskers: {}.{base}",
        f.name,
        r.env.table(),
        f.layouts.len(),
        r.generalization_episodes,
        if r.generalization_episodes == 1 { "" } else { "s" },
        if r.env.is_torcs() { "test run" } else { "layout" },
        ci_words()
    )
}

/// Caption of a family's summary figure.
pub(crate) fn summary_caption(r: &Report, f: &FamilySpec) -> String {
    let base = r.baseline.as_ref().map_or(String::new(), |b| {
        format!(" Dashed line: the scripted {} baseline (mean over the layouts).", b.name)
    });
    format!(
        "Generalization test on family {} per arm: one point per seed (its mean return over every layout and episode, \
         the unit of the statistics); black tick: the mean over seeds; black bar: {}.{base}",
        f.name,
        ci_words()
    )
}

fn series(r: &Report, get: fn(&ArmReport) -> &Vec<CurvePoint>) -> Vec<Series> {
    r.arms
        .iter()
        .map(|a| {
            let c = get(a);
            Series {
                name: a.name.clone(),
                steps: c.iter().map(|p| p.step as f64).collect(),
                mean: c.iter().map(|p| p.mean).collect(),
                low: c.iter().map(|p| p.bootstrap_ci95.0).collect(),
                high: c.iter().map(|p| p.bootstrap_ci95.1).collect(),
            }
        })
        .collect()
}

/// Draws every figure of `r` into `dir`; returns the paths written.
pub(crate) fn write_figures(dir: &Path, r: &Report) -> Result<Vec<PathBuf>, ReportError> {
    let mut out = Vec::new();
    for (stem, title, y, get) in curve_figures(r) {
        out.extend(plot::curves(&dir.join(stem), &title, y, &curve_caption(r, y), &series(r, get))?);
    }
    for (fi, f) in r.families.iter().enumerate() {
        let (bars_stem, summary_stem) = generalization_stems(r, fi);
        let panel = |m: Model| format!("{} model", m.as_str());
        let bars: Vec<(String, Vec<Bars>)> = [Model::Final, Model::Best]
            .into_iter()
            .map(|m| {
                let b = r
                    .arms
                    .iter()
                    .map(|a| {
                        let mr = a.generalization[fi].model(m);
                        Bars {
                            name: a.name.clone(),
                            per_layout: mr.per_layout.clone(),
                            ci: mr.per_layout_bootstrap_ci95.clone(),
                        }
                    })
                    .collect();
                (panel(m), b)
            })
            .collect();
        let base = r.baseline_on(f);
        let name = r.baseline.as_ref().map(|b| b.name.as_str()).unwrap_or_default();
        out.extend(plot::generalization_bars(
            &dir.join(&bars_stem),
            &format!("Generalization test, family {} (the paper's {} as a figure)", f.name, r.env.table()),
            &bars,
            base.as_deref().map(|v| (name, v)),
            (
                f.layouts.len(),
                if r.env.is_torcs() {
                    "Index (repeated test run on the test track)"
                } else {
                    "Index (generalization layout)"
                },
            ),
            &bars_caption(r, f),
        )?);
        let dots: Vec<(String, Vec<Dots>)> = [Model::Final, Model::Best]
            .into_iter()
            .map(|m| {
                let d = r
                    .arms
                    .iter()
                    .map(|a| {
                        let mr = a.generalization[fi].model(m);
                        Dots {
                            name: a.name.clone(),
                            per_seed: mr.per_seed.clone(),
                            mean: mr.summary.mean,
                            ci: mr.bootstrap_ci95,
                        }
                    })
                    .collect();
                (panel(m), d)
            })
            .collect();
        out.extend(plot::generalization_summary(
            &dir.join(&summary_stem),
            &format!("Generalization test, family {}: per arm and seed", f.name),
            &dots,
            base.as_deref().map(|v| (name, mean(v))),
            &summary_caption(r, f),
        )?);
    }
    Ok(out)
}
