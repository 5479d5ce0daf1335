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
    // Curves: mean over seeds of (1, 2) at step 10 and (2, 4) at step 20.
    let c: Vec<(u64, f64)> = r.arms[0].reward_curve.iter().map(|p| (p.step, p.mean)).collect();
    assert_eq!(c, [(10, 1.5), (20, 3.0)]);
    assert_eq!(r.arms[0].server_restarts, [0, 1]);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("| 1 | g:1 | 7.50 | 40.00 | 50.00 |"), "{md}");
    assert!(md.contains("server restarts (per seed)"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["arms"][1]["generalization"][0]["final_model"]["per_layout"][1], 65.0);
}
