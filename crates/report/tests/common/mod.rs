//! Helpers shared by the report crate's integration tests: scratch directories and a small
//! synthetic experiment written file by file.

#![allow(dead_code, unreachable_pub)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use report::{ArmKind, ArmSpec, BaselineSpec, EnvKind, EvalSpec, ReportSpec, SPEC_FORMAT};

/// A fresh scratch directory.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("report-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Spec of a synthetic experiment: 2 arms (DDPG, FART) × seeds 0, 1; family `g` with layouts
/// g:1, g:2; a baseline.
pub fn spec() -> ReportSpec {
    ReportSpec {
        format: SPEC_FORMAT,
        experiment: "synthetic".into(),
        env: EnvKind::Sim2d,
        steps: 20,
        eval: EvalSpec { every: 10, episodes: 2, seed: 100, generalization_episodes: 2 },
        seeds: vec![0, 1],
        arms: vec![
            ArmSpec { name: "DDPG".into(), kind: ArmKind::Plain },
            ArmSpec { name: "FART".into(), kind: ArmKind::Clustered },
        ],
        families: report::spec::families_of(&["g:1".into(), "g:2".into()]),
        paper_table: None,
        baseline: Some(BaselineSpec {
            name: "reactive".into(),
            per_layout: BTreeMap::from([("g:1".into(), 50.0), ("g:2".into(), 70.0)]),
        }),
    }
}

/// Writes one run's files: metrics rows (step, reward) and generalization rows (model, layout, reward, collided).
pub fn write_run(
    dir: &Path,
    arm: &str,
    seed: u64,
    metrics: &[(u64, f64)],
    episodes: &[(&str, &str, f64, bool)],
) {
    let run = dir.join(arm).join(format!("seed-{seed}"));
    std::fs::create_dir_all(&run).unwrap();
    let mut m = String::from(report::files::METRICS_HEADER);
    m.push('\n');
    for (step, r) in metrics {
        m.push_str(&format!("{step},{r},0.5,,3,4,0,{seed},1.000\n"));
    }
    std::fs::write(run.join("metrics.csv"), m).unwrap();
    let mut g = String::from(report::files::GENERALIZATION_HEADER);
    g.push('\n');
    let mut k = BTreeMap::<(&str, &str), u32>::new();
    for (model, layout, reward, collided) in episodes {
        let e = k.entry((model, layout)).or_default();
        g.push_str(&format!("{model},{layout},{e},{reward},7,{collided}\n"));
        *e += 1;
    }
    std::fs::write(run.join("generalization.csv"), g).unwrap();
    std::fs::write(run.join("result.json"), "{}").unwrap();
}

/// The synthetic experiment: every run's files plus the spec. Returns the directory.
///
/// Generalization rewards (final model; best = final + 10):
/// DDPG seed 0: g:1 → 10, 20; g:2 → 30, 40.   DDPG seed 1: g:1 → 0, 0; g:2 → 20, 20.
/// FART seed 0: g:1 → 40, 60; g:2 → 50, 50.   FART seed 1: g:1 → 30, 30; g:2 → 70, 90.
pub fn synthetic(name: &str) -> PathBuf {
    let dir = tmp(name).join("synthetic");
    std::fs::create_dir_all(&dir).unwrap();
    let data: [(&str, u64, [f64; 4]); 4] = [
        ("DDPG", 0, [10.0, 20.0, 30.0, 40.0]),
        ("DDPG", 1, [0.0, 0.0, 20.0, 20.0]),
        ("FART", 0, [40.0, 60.0, 50.0, 50.0]),
        ("FART", 1, [30.0, 30.0, 70.0, 90.0]),
    ];
    for (arm, seed, r) in data {
        let mut eps = Vec::new();
        for (model, add) in [("final", 0.0), ("best", 10.0)] {
            eps.push((model, "g:1", r[0] + add, true));
            eps.push((model, "g:1", r[1] + add, false));
            eps.push((model, "g:2", r[2] + add, false));
            eps.push((model, "g:2", r[3] + add, false));
        }
        let m = [(10, 1.0 + seed as f64), (20, 2.0 + 2.0 * seed as f64)];
        write_run(&dir, arm, seed, &m, &eps);
    }
    spec().write(&dir).unwrap();
    dir
}
