//! Every file in configs/ parses and checks, including each crate's own `check`.

use std::path::Path;

use runner::build::Built;
use runner::{Overrides, config};

#[test]
fn every_config_parses_and_checks() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let exp = config::load(&path, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
        Built::new(&exp).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(!exp.arms.is_empty());
        n += 1;
    }
    assert!(n >= 3, "configs/ should hold paper-2d, quick-2d and ablation-vigilance");
}

#[test]
fn paper_2d_is_the_paper_experiment() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper-2d.toml");
    let exp = config::load(&path, &Overrides::default()).unwrap();
    assert_eq!(exp.name, "paper-2d");
    assert_eq!(exp.seeds, (0..10).collect::<Vec<u64>>());
    assert_eq!(exp.train.steps, 200_000);
    assert_eq!(exp.eval.every, 10_000);
    let names: Vec<&str> = exp.arms.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"]);
    assert_eq!(exp.dir(), Path::new("runs/paper-2d"));
}

#[test]
fn ablation_has_both_arms_at_every_vigilance() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/ablation-vigilance.toml");
    let exp = config::load(&path, &Overrides::default()).unwrap();
    for rho in [0.5f32, 0.7, 0.8, 0.9, 0.95] {
        for curious in [false, true] {
            assert!(
                exp.arms.iter().any(|a| {
                    let runner::ClustererConfig::FuzzyArt(p) = a.clusterer.as_ref().unwrap();
                    p.vigilance == rho && a.curiosity.is_some() == curious
                }),
                "rho {rho} curious {curious}"
            );
        }
    }
    assert!(exp.arms.iter().all(|a| a.clusterer.is_some()), "no DDPG arm: pairwise comparison");
}
