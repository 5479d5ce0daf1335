//! `report.md`: the tables and figures of a [`Report`] as Markdown.

use std::fmt::Write as _;

use crate::analysis::{ArmReport, Comparison, ModelReport, Report, mean};
use crate::figures;
use crate::files::Model;
use crate::paper::paper_column;
use crate::spec::{EnvKind, FamilySpec, ReportSpec};
use crate::stats::{MannWhitneyMethod, Welch};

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

fn family_title(r: &Report, f: &FamilySpec) -> String {
    if r.families.len() > 1 { format!(" on `{}`", f.name) } else { String::new() }
}

fn intro(s: &mut String, r: &Report, spec: &ReportSpec) -> (&'static str, &'static str) {
    let _ = writeln!(s, "# Experiment `{}`\n", r.experiment);
    let (table, eq) = match spec.env {
        EnvKind::Sim2d => ("Table 3", "eq. 13"),
        EnvKind::Other => ("generalization table", "the environment's reward"),
        EnvKind::Torcs | EnvKind::TorcsSimulator => {
            if spec.env == EnvKind::TorcsSimulator {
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
                 with seed eval.seed + (i − 1)·{g} + k: the simulator's start jitter, and with `perturb_steps` \
                 set (real TORCS, which cannot be seeded) the seeded steer perturbation of the first steps; \
                 without either, the rows are repeated races from the same grid position.\n",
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
        spec.seeds.len(),
        r.steps,
        spec.eval.every,
        spec.eval.episodes,
        spec.eval.seed,
        r.generalization_episodes
    );
    (table, eq)
}

fn layout_tables(s: &mut String, r: &Report, table: &str) {
    for (fi, f) in r.families.iter().enumerate() {
        let baseline = r.baseline_on(f);
        for model in [Model::Final, Model::Best] {
            let pick = |a: &ArmReport| a.generalization[fi].model(model).clone();
            let _ = writeln!(
                s,
                "## Generalization{}, {} model (the paper's {table} shape; cells = mean over seeds)\n",
                family_title(r, f),
                model.as_str()
            );
            let mut head = String::from("| Index | layout |");
            let mut rule = String::from("|---|---|");
            for a in &r.arms {
                let _ = write!(head, " {} |", a.name);
                rule.push_str("---:|");
            }
            if let Some(b) = &r.baseline {
                let _ = write!(head, " {} (baseline) |", b.name);
                rule.push_str("---:|");
            }
            let _ = writeln!(s, "{head}\n{rule}");
            for (i, l) in f.layouts.iter().enumerate() {
                let mut row = format!("| {} | {l} |", i + 1);
                for a in &r.arms {
                    let _ = write!(row, " {} |", f2(pick(a).per_layout[i]));
                }
                if let Some(b) = &baseline {
                    let _ = write!(row, " {} |", f2(b[i]));
                }
                let _ = writeln!(s, "{row}");
            }
            let mut avg = String::from("| **Avg** | |");
            for a in &r.arms {
                let _ = write!(avg, " **{}** |", f2(mean(&pick(a).per_layout)));
            }
            if let Some(b) = &baseline {
                let _ = write!(avg, " {} |", f2(mean(b)));
            }
            let _ = writeln!(s, "{avg}\n");
        }
    }
}

fn generalization_figures(s: &mut String, r: &Report) {
    for (fi, f) in r.families.iter().enumerate() {
        let (bars, summary) = figures::generalization_stems(r, fi);
        let _ = writeln!(s, "## Generalization figures{}\n", family_title(r, f));
        let _ = writeln!(
            s,
            "![generalization test, family {}]({bars}.svg)\n\n*{}*\n",
            f.name,
            figures::bars_caption(r, f)
        );
        let _ = writeln!(
            s,
            "![generalization test per arm and seed, family {}]({summary}.svg)\n\n*{}*\n",
            f.name,
            figures::summary_caption(r, f)
        );
    }
}

fn summary_tables(s: &mut String, r: &Report) {
    for (fi, f) in r.families.iter().enumerate() {
        let _ = writeln!(
            s,
            "## Mean ± 95% CI over seeds{} (per seed: mean over every layout and episode)\n",
            family_title(r, f)
        );
        let vs = match r.reference.as_deref() {
            Some(a) => format!("Welch p vs {a}"),
            None => "Welch p (no DDPG arm: see the pairwise table)".into(),
        };
        let traj = r.arms.iter().any(|a| {
            let g = &a.generalization[fi];
            g.final_model.trajectory.any() || g.best_model.trajectory.any()
        });
        let extra_head = if traj { " path length | max distance | cells visited |" } else { "" };
        let extra_rule = if traj { "---:|---:|---:|" } else { "" };
        let _ = writeln!(
            s,
            "| arm | model | seeds | mean ± 95% CI | min | max | collisions |{extra_head} {vs} |"
        );
        let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|{extra_rule}---|");
        for a in &r.arms {
            let g = &a.generalization[fi];
            for (m, mr) in [("final", &g.final_model), ("best", &g.best_model)] {
                let model = if m == "final" { Model::Final } else { Model::Best };
                let p = if r.reference.as_deref() == Some(a.name.as_str()) {
                    "—".to_string()
                } else {
                    r.comparisons
                        .iter()
                        .find(|c| {
                            c.family == f.name
                                && c.model == model
                                && c.a == a.name
                                && Some(c.b.as_str()) == r.reference.as_deref()
                        })
                        .map_or("n/a".into(), |c| pval(&c.difference.map(|d| d.test)))
                };
                let _ = writeln!(
                    s,
                    "| {} | {m} | {} | {} ± {} | {} | {} | {:.0}% |{} {p} |",
                    a.name,
                    mr.summary.n,
                    f2(mr.summary.mean),
                    f2(mr.summary.ci95),
                    f2(mr.summary.min),
                    f2(mr.summary.max),
                    100.0 * mr.collision_rate,
                    if traj { trajectory_cells(mr) } else { String::new() }
                );
            }
        }
        if let (Some(b), Some(per)) = (&r.baseline, r.baseline_on(f)) {
            let _ = writeln!(
                s,
                "| {} (baseline, scripted) | — | — | {} (mean over layouts) | {} | {} | |{} |",
                b.name,
                f2(mean(&per)),
                f2(per.iter().copied().fold(f64::INFINITY, f64::min)),
                f2(per.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
                if traj { " | | |" } else { "" }
            );
        }
        let _ = writeln!(s);
    }
}

fn p4(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 1e-4 => format!("{p:.1e}"),
        Some(p) => format!("{p:.4}"),
        None => "n/a".into(),
    }
}

fn statistics(s: &mut String, r: &Report) {
    for f in &r.families {
        let rows: Vec<&Comparison> = r.comparisons.iter().filter(|c| c.family == f.name).collect();
        if rows.is_empty() {
            continue;
        }
        match r.reference.as_deref() {
            Some(reference) => {
                let _ = writeln!(s, "## Statistics{}: each arm against {reference}\n", family_title(r, f));
            }
            None => {
                let _ = writeln!(
                    s,
                    "## Pairwise Welch's t-tests and Mann–Whitney U tests{} (no DDPG arm)\n",
                    family_title(r, f)
                );
            }
        }
        let _ = writeln!(
            s,
            "| a | b | model | seeds | a − b [95% CI] | Hedges' g | Welch p | Mann–Whitney p | Welch p (Holm) | \
             Mann–Whitney p (Holm) | detectable difference |"
        );
        let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
        let mut undetectable = 0;
        for c in &rows {
            let diff = c
                .difference
                .map_or("n/a".into(), |d| format!("{:+.2} [{:.2}, {:.2}]", d.difference, d.low, d.high));
            let mw = c.mann_whitney.map_or("n/a".into(), |m| {
                format!(
                    "{} ({})",
                    p4(Some(m.p)),
                    match m.method {
                        MannWhitneyMethod::Exact => "exact",
                        MannWhitneyMethod::Normal => "normal",
                    }
                )
            });
            if let (Some(d), Some(dd)) = (c.difference, c.detectable_difference)
                && d.difference.abs() < dd
            {
                undetectable += 1;
            }
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} / {} | {diff} | {} | {} | {mw} | {} | {} | {} |",
                c.a,
                c.b,
                c.model.as_str(),
                c.n.0,
                c.n.1,
                c.hedges_g.map_or("n/a".into(), |g| format!("{g:.2}")),
                p4(c.welch_p()),
                p4(c.welch_p_holm),
                p4(c.mann_whitney_p_holm),
                c.detectable_difference.map_or("n/a".into(), f2),
            );
        }
        let _ = writeln!(
            s,
            "\nPer seed: its mean return over every layout of the family and episode (the seed is the \
             independent unit). a − b: difference of means with its 95% CI from Welch's t (unequal \
             variances, Welch–Satterthwaite df). Hedges' g: the difference over the pooled SD, times the \
             exact small-sample factor J(ν) = Γ(ν/2)/(√(ν/2)·Γ((ν−1)/2)). Welch and Mann–Whitney p are \
             two-sided; Mann–Whitney uses the exact null distribution of U when there are no ties \
             (\"exact\") and otherwise the normal approximation with tie and continuity correction \
             (\"normal\"). Holm: Holm–Bonferroni over the {m} comparisons of this table (final and best \
             model together). Detectable difference: the smallest true difference that a two-sided \
             Welch test at α = 0.05 detects with power 0.8, with the observed SDs and seeds (noncentral \
             t with the Welch df, solved by bisection).\n",
            m = rows.len()
        );
        let _ = writeln!(
            s,
            "**Power:** {undetectable} of the {} observed differences are smaller than the smallest \
             difference these seeds detect with power 0.8; for those, \"not significant\" means too few \
             seeds to see an effect of that size, not evidence that there is none.\n",
            rows.len()
        );
    }
}

fn trajectory_cells(m: &ModelReport) -> String {
    let t = &m.trajectory;
    format!(
        " {} | {} | {} |",
        t.path_length.map_or("—".into(), f2),
        t.max_distance.map_or("—".into(), f2),
        t.cells_visited.map_or("—".into(), |c| format!("{c:.1}"))
    )
}

fn paper_table(s: &mut String, r: &Report) {
    let Some(paper) = &r.paper else { return };
    let fi = 0;
    let _ = writeln!(s, "## The paper's table beside ours (final model)\n");
    let _ = writeln!(
        s,
        "| Index | DDPG (paper) | FARTDDPG (paper) | Curiosity-FARTDDPG (paper) | ours: {} |",
        r.arms.iter().map(|a| a.name.clone()).collect::<Vec<_>>().join(" | ours: ")
    );
    let _ = writeln!(s, "|---|---:|---:|---:|{}", "---:|".repeat(r.arms.len()));
    let ours = |a: &ArmReport| a.generalization[fi].final_model.per_layout.clone();
    for (i, row) in paper.iter().enumerate() {
        let mut line = format!("| {} | {:.2} | {:.2} | {:.2} |", i + 1, row[0], row[1], row[2]);
        for a in &r.arms {
            let _ = write!(line, " {} |", f2(ours(a).get(i).copied().unwrap_or(f64::NAN)));
        }
        let _ = writeln!(s, "{line}");
    }
    let avg: Vec<f64> = (0..3).map(|c| mean(&paper.iter().map(|r| r[c]).collect::<Vec<_>>())).collect();
    let mut line = format!("| **Avg** | {:.2} | {:.2} | {:.2} |", avg[0], avg[1], avg[2]);
    for a in &r.arms {
        let _ = write!(line, " {} |", f2(mean(&ours(a))));
    }
    let _ = writeln!(s, "{line}\n");
    let _ =
        writeln!(s, "Paper ordering (Avg): DDPG < FARTDDPG < curiosity-FARTDDPG. Ours (final-model Avg):");
    let mut order: Vec<(&str, f64)> = r.arms.iter().map(|a| (a.name.as_str(), mean(&ours(a)))).collect();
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
                ["DDPG", "FARTDDPG", "Curiosity-FARTDDPG"][paper_column(a.kind)]
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

fn training(s: &mut String, r: &Report) {
    let figs = if r.env.is_torcs() { "Figs. 7–9" } else { "Figs. 4–6" };
    let _ = writeln!(s, "## Training ({figs}: mean over seeds, band = {})\n", figures::ci_words());
    for (stem, title, y, _) in figures::curve_figures(r) {
        let _ = writeln!(s, "![{title}]({stem}.svg)\n\n*{}*\n", figures::curve_caption(r, y));
    }
    let restarts = r.arms.iter().any(|a| a.server_restarts.iter().any(|&n| n > 0));
    let _ = writeln!(
        s,
        "| arm | last avg_episode_reward (mean) | categories at end | wall s per run (shared machine) |{}\n|---|---:|---:|---:|{}",
        if restarts { " server restarts (per seed) |" } else { "" },
        if restarts { "---|" } else { "" }
    );
    for a in &r.arms {
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.1} |{}",
            a.name,
            f2(a.reward_curve.last().map_or(f64::NAN, |p| p.mean)),
            a.final_categories,
            a.wall_seconds,
            if restarts {
                format!(
                    " {} ({}) |",
                    a.server_restarts.iter().sum::<u64>(),
                    a.server_restarts.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
                )
            } else {
                String::new()
            }
        );
    }
    if restarts {
        let _ = writeln!(
            s,
            "\nserver restarts: backend failures during training, each of which cut a training episode \
             short (truncated) and restarted the server."
        );
    }
    let _ = writeln!(
        s,
        "\nq_loss / policy_loss are means over the updates since the previous record; a record with no \
         update (DDPG warm-up) has a blank cell in metrics.csv and is left out of the curves."
    );
}

/// Renders `report.md`.
pub fn markdown(r: &Report, spec: &ReportSpec) -> String {
    let mut s = String::new();
    let (table, _) = intro(&mut s, r, spec);
    layout_tables(&mut s, r, table);
    generalization_figures(&mut s, r);
    summary_tables(&mut s, r);
    statistics(&mut s, r);
    paper_table(&mut s, r);
    training(&mut s, r);
    s
}

/// A few lines for the terminal: each arm's generalization mean ± 95% CI (final and best model,
/// per family), the files written, and `avg_episode_reward[arm]: X` (final model, first family).
pub fn console_summary(r: &Report, files: &[std::path::PathBuf]) -> String {
    let mut s = String::new();
    for (fi, f) in r.families.iter().enumerate() {
        let _ = writeln!(
            s,
            "generalization on {} ({} layouts × {} episodes per seed; mean ± 95% CI over seeds):",
            f.name,
            f.layouts.len(),
            r.generalization_episodes
        );
        for a in &r.arms {
            let g = &a.generalization[fi];
            let p = r
                .comparisons
                .iter()
                .find(|c| {
                    c.family == f.name
                        && c.model == Model::Final
                        && c.a == a.name
                        && r.reference.as_deref() == Some(c.b.as_str())
                })
                .and_then(|c| c.difference.map(|d| d.test))
                .map_or(String::new(), |w| format!(", p vs {} = {:.3}", c_ref(r), w.p));
            // One seed has no interval: "n/a", not "± NaN".
            let ci = |m: f64, h: f64| {
                if h.is_finite() { format!("{m:.2} ± {h:.2}") } else { format!("{m:.2} ± n/a") }
            };
            let _ = writeln!(
                s,
                "  {:<24} final {:>18} best {:>18}{p}",
                a.name,
                ci(g.final_model.summary.mean, g.final_model.summary.ci95),
                ci(g.best_model.summary.mean, g.best_model.summary.ci95),
            );
        }
    }
    let _ = writeln!(s, "\nwrote:");
    for f in files {
        let _ = writeln!(s, "  {}", f.display());
    }
    // The training metric (last record, mean over seeds), then the generalization figure (final
    // model on the first family, mean over seeds): two names for two different numbers.
    for a in &r.arms {
        let last = a.reward_curve.last().map_or(f64::NAN, |c| c.mean);
        let _ = writeln!(s, "train_avg_episode_reward[{}]: {last:.2}", a.name);
    }
    for a in &r.arms {
        let m = a.generalization.first().map_or(f64::NAN, |g| g.final_model.summary.mean);
        let _ = writeln!(s, "generalization_reward[{}]: {m:.2}", a.name);
    }
    s.trim_end().to_string()
}

fn c_ref(r: &Report) -> &str {
    r.reference.as_deref().unwrap_or("-")
}
