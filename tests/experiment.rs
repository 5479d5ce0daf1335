//! quick-2d end to end on the real crates: outputs, determinism, kill-and-resume.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use runner::metrics::{GENERALIZATION_HEADER_EXTRA, METRICS_HEADER};
use runner::{Experiment, Overrides, Registry, RunOptions, RunStatus, config, run_experiment, write_report};

use crate::{run, run_dirs, tmp, valid, without_wall};

/// quick-2d, made smaller still: 2 seeds × 600 steps, records every 200 steps.
fn quick(out: &Path) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/quick-2d.toml");
    let o = Overrides { seeds: Some(2), steps: Some(600), out: Some(out.into()) };
    let mut exp = config::load(&path, &o, &Registry::default()).unwrap().experiment().clone();
    exp.eval.every = 200;
    exp.eval.episodes = 2;
    exp.eval.generalization_episodes = 1;
    exp
}

#[test]
fn quick_2d_end_to_end() {
    let out = tmp("e2e-quick");
    let exp = quick(&out);
    assert!(run(&exp, false, None).iter().all(|s| *s == RunStatus::Finished));
    let (report, files) = write_report(&valid(&exp)).unwrap();
    for f in &files {
        assert!(std::fs::metadata(f).unwrap().len() > 0, "{}", f.display());
    }
    let dir = out.join("quick-2d");
    for run_dir in run_dirs(&exp) {
        // No machine path in the results: the run's dir is written relative to the experiment.
        let res: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run_dir.join("result.json")).unwrap()).unwrap();
        let rel = run_dir.strip_prefix(&dir).unwrap().to_str().unwrap().to_string();
        assert_eq!(res["plan"]["dir"], serde_json::Value::String(rel.clone()), "{}", run_dir.display());
        let info: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run_dir.join("run.json")).unwrap()).unwrap();
        assert_eq!(info["plan"]["dir"], serde_json::Value::String(rel));
        let m = std::fs::read_to_string(run_dir.join("metrics.csv")).unwrap();
        let mut lines = m.lines();
        assert_eq!(lines.next(), Some(METRICS_HEADER));
        let steps: Vec<u64> = lines.map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
        assert_eq!(steps, [200, 400, 600]);
        let g = std::fs::read_to_string(run_dir.join("generalization.csv")).unwrap();
        assert_eq!(g.lines().next(), Some(GENERALIZATION_HEADER_EXTRA));
        // final + best × 10 layouts × 1 episode.
        assert_eq!(g.lines().count(), 1 + 2 * 10);
        // The car moves `speed` = 3 px in a straight line every step, so the path is 3 px × steps;
        // it never gets farther from the start than it drove.
        for row in g.lines().skip(1) {
            let c: Vec<&str> = row.split(',').collect();
            let (steps, path, far): (f64, f64, f64) =
                (c[4].parse().unwrap(), c[6].parse().unwrap(), c[7].parse().unwrap());
            assert!((path - 3.0 * steps).abs() < 1e-6 * path.max(1.0), "{row}");
            assert!(far <= path + 1e-9 && c[8].parse::<u64>().unwrap() >= 1, "{row}");
        }
        assert!(run_dir.join("final/agent").is_dir() && run_dir.join("best/agent").is_dir());
        assert!(!run_dir.join(runner::CHECKPOINT).exists(), "finished runs drop their checkpoint");
    }
    // The clustered arms have Fuzzy ART categories, DDPG none.
    let last = |arm: &str| {
        let m = std::fs::read_to_string(dir.join(arm).join("seed-0/metrics.csv")).unwrap();
        m.lines().last().unwrap().split(',').nth(4).unwrap().parse::<u64>().unwrap()
    };
    assert_eq!(last("DDPG"), 0);
    assert!(last("FARTDDPG") > 0 && last("curiosity-FARTDDPG") > 0);
    // Report: Table 3 shape, the paper's numbers, the baseline, p-values vs DDPG.
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("| 10 | generalization:10 |"), "{md}");
    assert!(md.contains("413.99") && md.contains("453.75") && md.contains("509.23"));
    assert!(md.contains("reactive (baseline)"));
    assert!(md.contains("Welch p vs DDPG"));
    assert_eq!(report.layouts.len(), 10);
    assert_eq!(report.reference.as_deref(), Some("DDPG"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["arms"].as_array().unwrap().len(), 3);
    // Cell = mean over seeds of each seed's layout mean: recompute one from generalization.csv.
    let mut per_seed = Vec::new();
    for seed in [0, 1] {
        let g =
            std::fs::read_to_string(dir.join(format!("FARTDDPG/seed-{seed}/generalization.csv"))).unwrap();
        let v: Vec<f64> = g
            .lines()
            .skip(1)
            .filter(|l| l.starts_with("final,generalization:3,"))
            .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
            .collect();
        per_seed.push(v.iter().sum::<f64>() / v.len() as f64);
    }
    let cell = report.arms[1].generalization[0].final_model.per_layout[2];
    assert!((cell - (per_seed[0] + per_seed[1]) / 2.0).abs() < 1e-9);
    // A second run skips every finished run.
    assert!(run(&exp, false, None).iter().all(|s| *s == RunStatus::Skipped));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn same_seed_same_metrics() {
    let (a, b) = (tmp("e2e-det-a"), tmp("e2e-det-b"));
    let (ea, eb) = (quick(&a), quick(&b));
    run(&ea, false, None);
    run(&eb, false, None);
    for (da, db) in run_dirs(&ea).into_iter().zip(run_dirs(&eb)) {
        assert_eq!(without_wall(&da.join("metrics.csv")), without_wall(&db.join("metrics.csv")));
        assert_eq!(
            std::fs::read(da.join("generalization.csv")).unwrap(),
            std::fs::read(db.join("generalization.csv")).unwrap()
        );
    }
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn kill_and_resume_equals_uninterrupted() {
    let (a, b) = (tmp("e2e-res-a"), tmp("e2e-res-b"));
    let (whole, part) = (quick(&a), quick(&b));
    run(&whole, false, None);
    // Stop at step 333 (mid-episode, between records), then again at 450, then finish.
    assert!(run(&part, false, Some(333)).iter().all(|s| *s == RunStatus::Interrupted));
    let stop = AtomicBool::new(false);
    let no_resume = RunOptions { jobs: 1, resume: false, stop: &stop, stop_at: None, progress: false };
    let err = run_experiment(&valid(&part), &no_resume).unwrap_err().to_string();
    assert!(err.contains("--resume"), "{err}");
    assert!(run(&part, true, Some(450)).iter().all(|s| *s == RunStatus::Interrupted));
    assert!(run(&part, true, None).iter().all(|s| *s == RunStatus::Finished));
    for (da, db) in run_dirs(&whole).into_iter().zip(run_dirs(&part)) {
        assert_eq!(without_wall(&da.join("metrics.csv")), without_wall(&db.join("metrics.csv")));
        assert_eq!(
            std::fs::read(da.join("generalization.csv")).unwrap(),
            std::fs::read(db.join("generalization.csv")).unwrap()
        );
    }
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn ablation_without_ddpg_arm_compares_pairwise() {
    let out = tmp("e2e-ablation");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/ablation-vigilance.toml");
    let o = Overrides { seeds: Some(2), steps: Some(200), out: Some(out.clone()) };
    let mut exp = config::load(&path, &o, &Registry::default()).unwrap().experiment().clone();
    exp.arms.truncate(4); // rho 0.5 and 0.7, with and without curiosity
    exp.eval.episodes = 1;
    exp.eval.generalization_episodes = 1;
    // The flat [agent] table of ablation-vigilance is DDPG's.
    exp.agent.insert("warmup_steps".into(), 50.into());
    exp.agent.insert("replay_capacity".into(), 200.into());
    run(&exp, false, None);
    let (report, _) = write_report(&valid(&exp)).unwrap();
    assert_eq!(report.reference, None);
    // 4 arms → 6 pairs × (final, best).
    assert_eq!(report.comparisons.len(), 12);
    let md = std::fs::read_to_string(out.join("ablation-vigilance/report.md")).unwrap();
    assert!(md.contains("Pairwise Welch"), "{md}");
    assert!(md.contains("| FARTDDPG-rho0.5 | curiosity-FARTDDPG-rho0.5 | final |"), "{md}");
    std::fs::remove_dir_all(&out).unwrap();
}
