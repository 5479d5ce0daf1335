//! metrics.csv and generalization.csv: round trips, the old header, optional columns, and errors
//! that name line, column and field.

mod common;

use std::path::Path;

use report::ReportError;
use report::files::{
    self, EpisodeRow, GENERALIZATION_HEADER, GENERALIZATION_HEADER_EXTRA, METRICS_HEADER, METRICS_HEADER_V1,
    MetricsRow, Model,
};

fn row(step: u64, restarts: u64) -> MetricsRow {
    MetricsRow {
        step,
        avg_episode_reward: -12.5,
        q_loss: None,
        policy_loss: Some(0.25),
        categories: 7,
        episodes: 3,
        obs_clipped: 1,
        server_restarts: restarts,
        wall_seconds: 1.5,
    }
}

/// An expected CSV error: (line, column, field, words of the message).
type Expected = (usize, usize, &'static str, &'static str);

fn csv_error(e: ReportError) -> (usize, usize, String, String) {
    match e {
        ReportError::Csv { line, column, field, message, .. } => (line, column, field, message),
        e => panic!("not a CSV error: {e}"),
    }
}

#[test]
fn metrics_round_trip_with_server_restarts_before_wall_seconds() {
    let d = common::tmp("metrics-rt");
    let p = d.join("metrics.csv");
    let rows = vec![row(10, 0), row(20, 2)];
    files::write_metrics(&p, &rows).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert_eq!(
        text,
        "step,avg_episode_reward,q_loss,policy_loss,categories,episodes,obs_clipped,server_restarts,wall_seconds\n\
         10,-12.5,,0.25,7,3,1,0,1.500\n20,-12.5,,0.25,7,3,1,2,1.500\n"
    );
    assert_eq!(files::read_metrics(&p).unwrap(), rows);
    assert!(METRICS_HEADER.ends_with(",server_restarts,wall_seconds"));
}

#[test]
fn metrics_without_the_column_read_as_zero_restarts() {
    let d = common::tmp("metrics-v1");
    let p = d.join("metrics.csv");
    std::fs::write(&p, format!("{METRICS_HEADER_V1}\n10,5,,,0,2,0,3.250\n")).unwrap();
    let r = files::read_metrics(&p).unwrap();
    assert_eq!(r[0].server_restarts, 0);
    assert_eq!((r[0].step, r[0].avg_episode_reward, r[0].q_loss, r[0].wall_seconds), (10, 5.0, None, 3.25));
}

#[test]
fn committed_results_still_parse() {
    let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results");
    // Files of the first format: no server_restarts column, no trajectory columns.
    let old = results.join("ablation-vigilance/FARTDDPG-rho0.5/seed-0");
    let m = files::read_metrics(&old.join("metrics.csv")).unwrap();
    assert_eq!(m.len(), 20);
    assert!(m.iter().all(|r| r.server_restarts == 0));
    let g = files::read_generalization(&old.join("generalization.csv")).unwrap();
    assert_eq!(g.len(), 2 * 10 * 5);
    assert!(g.iter().all(|r| r.path_length.is_none()));
    // The current format: the car drives 3 px a step, so the path is 3 px × steps.
    let new = results.join("paper-2d/DDPG/seed-0");
    assert_eq!(files::read_metrics(&new.join("metrics.csv")).unwrap().len(), 20);
    let g = files::read_generalization(&new.join("generalization.csv")).unwrap();
    assert_eq!(g.len(), 2 * 10 * 5);
    for r in &g {
        let path = r.path_length.unwrap();
        assert!((path - 3.0 * r.steps as f64).abs() < 1e-6 * path, "{r:?}");
        assert!(r.max_distance.unwrap() <= path && r.cells_visited.unwrap() >= 1);
    }
}

#[test]
fn metrics_errors_name_line_column_and_field() {
    let d = common::tmp("metrics-err");
    let p = d.join("metrics.csv");
    let cases: [(&str, Expected); 4] = [
        ("10,abc,,,0,2,0,0,1.0", (2, 4, "avg_episode_reward", "\"abc\" is not a number")),
        ("10,1,,,0,-2,0,0,1.0", (2, 10, "episodes", "not a non-negative integer")),
        ("10,1,,,0,2,0", (2, 13, "server_restarts", "missing")),
        ("10,1,,,0,2,0,0,1.0,9", (2, 20, "", "10 cells, the header has 9 columns")),
    ];
    for (line, (l, c, f, m)) in cases {
        std::fs::write(&p, format!("{METRICS_HEADER}\n{line}\n")).unwrap();
        let (line_no, col, field, msg) = csv_error(files::read_metrics(&p).unwrap_err());
        assert_eq!((line_no, col, field.as_str()), (l, c, f), "{line}: {msg}");
        assert!(msg.contains(m), "{line}: {msg}");
    }
    std::fs::write(&p, "step,reward\n").unwrap();
    let e = files::read_metrics(&p).unwrap_err();
    assert!(e.to_string().contains("metrics.csv:1:1: unexpected header \"step,reward\""), "{e}");
    std::fs::write(&p, "").unwrap();
    assert!(files::read_metrics(&p).unwrap_err().to_string().contains("empty file"));
}

fn episode(extra: Option<(f64, f64, u64)>) -> EpisodeRow {
    EpisodeRow {
        model: Model::Best,
        layout: "generalization:3".into(),
        episode: 4,
        reward: 123.25,
        steps: 1000,
        collided: false,
        path_length: extra.map(|e| e.0),
        max_distance: extra.map(|e| e.1),
        cells_visited: extra.map(|e| e.2),
    }
}

#[test]
fn generalization_extra_columns_only_when_present() {
    let d = common::tmp("gen-extra");
    let p = d.join("generalization.csv");
    files::write_generalization(&p, &[episode(None)]).unwrap();
    assert_eq!(
        std::fs::read_to_string(&p).unwrap(),
        format!("{GENERALIZATION_HEADER}\nbest,generalization:3,4,123.25,1000,false\n")
    );
    let rows = vec![episode(Some((812.5, 240.0, 31))), episode(None)];
    files::write_generalization(&p, &rows).unwrap();
    assert_eq!(
        std::fs::read_to_string(&p).unwrap(),
        format!(
            "{GENERALIZATION_HEADER_EXTRA}\nbest,generalization:3,4,123.25,1000,false,812.5,240,31\n\
             best,generalization:3,4,123.25,1000,false,,,\n"
        )
    );
    assert_eq!(files::read_generalization(&p).unwrap(), rows);
}

#[test]
fn generalization_errors_name_line_column_and_field() {
    let d = common::tmp("gen-err");
    let p = d.join("generalization.csv");
    let cases: [(&str, &str, Expected); 4] = [
        (GENERALIZATION_HEADER, "last,g:1,0,1,2,true", (2, 1, "model", "not final or best")),
        (GENERALIZATION_HEADER, "final,g:1,0,1,2,yes", (2, 17, "collided", "not true or false")),
        (GENERALIZATION_HEADER, "final,,0,1,2,true", (2, 7, "layout", "blank")),
        (GENERALIZATION_HEADER_EXTRA, "final,g:1,0,1,2,true,1,2,x", (2, 26, "cells_visited", "\"x\"")),
    ];
    for (header, line, (l, c, f, m)) in cases {
        std::fs::write(&p, format!("{header}\n{line}\n")).unwrap();
        let (line_no, col, field, msg) = csv_error(files::read_generalization(&p).unwrap_err());
        assert_eq!((line_no, col, field.as_str()), (l, c, f), "{line}: {msg}");
        assert!(msg.contains(m), "{line}: {msg}");
    }
}
