//! report-spec.json: round trip, typed errors, and reports rebuilt from files alone.

mod common;

use report::{ReportError, ReportSpec, SPEC_FILE};

#[test]
fn spec_round_trips() {
    let d = common::tmp("spec-rt");
    let s = common::spec();
    s.write(&d).unwrap();
    assert_eq!(ReportSpec::read(&d).unwrap(), s);
}

#[test]
fn families_from_layout_names() {
    let f = report::spec::families_of(&[
        "generalization:1".into(),
        "generalization:2".into(),
        "generalization-dense:1".into(),
        "ruudskogen-like".into(),
    ]);
    let names: Vec<(&str, usize)> = f.iter().map(|f| (f.name.as_str(), f.layouts.len())).collect();
    assert_eq!(names, [("generalization", 2), ("generalization-dense", 1), ("ruudskogen-like", 1)]);
}

#[test]
fn spec_errors_are_typed_and_located() {
    let d = common::tmp("spec-err");
    // Missing: names the file and says what to do.
    let e = ReportSpec::read(&d).unwrap_err();
    assert!(matches!(&e, ReportError::NotExperiment { missing, .. } if missing == SPEC_FILE), "{e}");
    // Unknown field: line and column of the JSON.
    let text = serde_json::to_string_pretty(&common::spec()).unwrap().replacen("\"steps\"", "\"stepz\"", 1);
    std::fs::write(d.join(SPEC_FILE), &text).unwrap();
    let line = text.lines().position(|l| l.contains("stepz")).unwrap() + 1;
    match ReportSpec::read(&d).unwrap_err() {
        ReportError::Json { line: l, message, .. } => {
            assert_eq!(l, line, "{message}");
            assert!(message.contains("unknown field `stepz`"), "{message}");
        }
        e => panic!("{e}"),
    }
    // Inconsistent: a baseline without a score for a layout, named by field.
    let mut s = common::spec();
    s.baseline.as_mut().unwrap().per_layout.remove("g:2");
    s.write(&d).unwrap();
    let e = ReportSpec::read(&d).unwrap_err();
    assert!(e.to_string().contains("field `baseline.per_layout`: has no score for layout \"g:2\""), "{e}");
    // An arm name that would leave the directory.
    let mut s = common::spec();
    s.arms[1].name = "../x".into();
    s.write(&d).unwrap();
    assert!(ReportSpec::read(&d).unwrap_err().to_string().contains("arms[1].name"));
}

#[test]
fn missing_run_file_is_named() {
    let dir = common::synthetic("missing-run");
    std::fs::remove_file(dir.join("FART/seed-1/generalization.csv")).unwrap();
    let e = report::report_dir(&dir).unwrap_err();
    assert!(
        matches!(&e, ReportError::NotExperiment { missing, .. } if missing == "FART/seed-1/generalization.csv"),
        "{e}"
    );
    std::fs::remove_file(dir.join("FART/seed-1/result.json")).unwrap();
    let e = report::report_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("the run is not finished"), "{e}");
    let e = report::report_dir(&dir.join("nope")).unwrap_err().to_string();
    assert!(e.contains("the directory itself is missing"), "{e}");
}

#[test]
fn unknown_layout_in_results_is_an_error() {
    let dir = common::synthetic("unknown-layout");
    let p = dir.join("DDPG/seed-0/generalization.csv");
    let text = std::fs::read_to_string(&p).unwrap().replacen("final,g:2,", "final,h:2,", 1);
    std::fs::write(&p, text).unwrap();
    let e = report::report_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("generalization.csv:4:7: field `layout`: \"h:2\" is not a layout"), "{e}");
}

#[test]
fn report_from_files_matches_hand_computed_cells() {
    let dir = common::synthetic("hand");
    let (r, files) = report::report_dir(&dir).unwrap();
    for f in &files {
        assert!(std::fs::metadata(f).unwrap().len() > 0, "{}", f.display());
    }
    // Cells = mean over seeds of each seed's layout mean (see common::synthetic).
    // DDPG final g:1: seed 0 → 15, seed 1 → 0 → 7.5; g:2: 35, 20 → 27.5.
    let ddpg = &r.arms[0].generalization[0];
    assert_eq!(ddpg.final_model.per_layout, [7.5, 27.5]);
    // Per seed (mean over both layouts): 25 and 10; best = final + 10.
    assert_eq!(ddpg.final_model.per_seed, [25.0, 10.0]);
    assert_eq!(ddpg.best_model.per_seed, [35.0, 20.0]);
    let fart = &r.arms[1].generalization[0];
    assert_eq!(fart.final_model.per_layout, [40.0, 65.0]);
    assert_eq!(fart.final_model.per_seed, [50.0, 55.0]);
    // One of four episodes per seed collided.
    assert_eq!(ddpg.final_model.collision_rate, 0.25);
    // Comparisons: FART vs DDPG, final and best.
    assert_eq!(r.reference.as_deref(), Some("DDPG"));
    assert_eq!(r.comparisons.len(), 2);
    // Final: FART (50, 55) − DDPG (25, 10) = 52.5 − 17.5 = 35; best: the same (+10 on both).
    for c in &r.comparisons {
        assert_eq!((c.a.as_str(), c.b.as_str(), c.n), ("FART", "DDPG", (2, 2)));
        assert!((c.difference.unwrap().difference - 35.0).abs() < 1e-12);
    }
    // Holm over the table's 2 tests: p_(1) ↦ 2·p_(1), p_(2) ↦ max(2·p_(1), p_(2)).
    let p: Vec<f64> = r.comparisons.iter().map(|c| c.welch_p().unwrap()).collect();
    let (lo, hi) = (p[0].min(p[1]), p[0].max(p[1]));
    let adj: Vec<f64> = r.comparisons.iter().map(|c| c.welch_p_holm.unwrap()).collect();
    for (pi, ai) in p.iter().zip(&adj) {
        let want = if *pi == lo { (2.0 * lo).min(1.0) } else { (2.0 * lo).max(hi).min(1.0) };
        assert!((ai - want).abs() < 1e-15, "{p:?} → {adj:?}");
    }
    // Curves: mean over seeds of (1, 2) at step 10 and (2, 4) at step 20.
    let c: Vec<(u64, f64)> = r.arms[0].reward_curve.iter().map(|p| (p.step, p.mean)).collect();
    assert_eq!(c, [(10, 1.5), (20, 3.0)]);
    assert_eq!(r.arms[0].server_restarts, [0, 1]);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("| 1 | g:1 | 7.50 | 40.00 | 50.00 |"), "{md}");
    // The figures say what their bands are; the curves' bands are bootstrap CIs within the seeds' range.
    let svg = std::fs::read_to_string(dir.join("avg_episode_reward.svg")).unwrap();
    assert!(svg.contains("percentile"), "caption in the figure");
    assert!(
        md.contains("band: 95% percentile bootstrap CI of the mean over seeds (10,000 seeded resamples)")
    );
    for p in &r.arms[0].reward_curve {
        assert!(p.min <= p.bootstrap_ci95.0 && p.bootstrap_ci95.1 <= p.max, "{p:?}");
    }
    assert!(md.contains("server restarts (per seed)"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["arms"][1]["generalization"][0]["final_model"]["per_layout"][1], 65.0);
}

#[test]
fn several_families_get_one_table_each() {
    let dir = common::synthetic("families");
    let mut spec = common::spec();
    spec.families.push(report::FamilySpec { name: "h-dense".into(), layouts: vec!["h-dense:1".into()] });
    spec.baseline.as_mut().unwrap().per_layout.insert("h-dense:1".into(), 5.0);
    spec.write(&dir).unwrap();
    for (arm, seed, reward) in [("DDPG", 0, 1.0), ("DDPG", 1, 3.0), ("FART", 0, 8.0), ("FART", 1, 9.0)] {
        let p = dir.join(format!("{arm}/seed-{seed}/generalization.csv"));
        let mut text = std::fs::read_to_string(&p).unwrap();
        text.push_str(&format!("final,h-dense:1,0,{reward},7,false\nbest,h-dense:1,0,{reward},7,true\n"));
        std::fs::write(&p, text).unwrap();
    }
    let (r, _) = report::report_dir(&dir).unwrap();
    let names: Vec<&str> = r.families.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["g", "h-dense"]);
    // The g family is unchanged by the extra rows; h-dense: DDPG (1 + 3)/2 = 2, FART 8.5.
    assert_eq!(r.arms[0].generalization[0].final_model.per_layout, [7.5, 27.5]);
    assert_eq!(r.arms[0].generalization[1].final_model.per_layout, [2.0]);
    assert_eq!(r.arms[1].generalization[1].final_model.per_seed, [8.0, 9.0]);
    assert_eq!(r.arms[1].generalization[1].best_model.collision_rate, 1.0);
    // 1 comparison × 2 models per family; Holm within each family's table.
    assert_eq!(r.comparisons.iter().filter(|c| c.family == "h-dense").count(), 2);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for title in [
        "## Generalization on `g`, final model",
        "## Generalization on `h-dense`, best model",
        "## Statistics on `h-dense`: each arm against DDPG",
    ] {
        assert!(md.contains(title), "{title}\n{md}");
    }
    assert!(md.contains("| 1 | h-dense:1 | 2.00 | 8.50 | 5.00 |"), "{md}");
    // One pair of generalization figures per family, shown in report.md.
    for stem in [
        "generalization",
        "generalization_summary",
        "generalization-h-dense",
        "generalization_summary-h-dense",
    ] {
        for ext in ["svg", "png"] {
            assert!(dir.join(format!("{stem}.{ext}")).is_file(), "{stem}.{ext}");
        }
        assert!(md.contains(&format!("]({stem}.svg)")), "{stem}");
    }
}
