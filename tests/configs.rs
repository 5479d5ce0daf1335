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
    assert!(n >= 5, "configs/ should hold paper-2d, quick-2d, ablation-vigilance, torcs-sim, torcs-alpine");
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

#[test]
fn torcs_configs_are_the_paper_set_up() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let sim = config::load(&root.join("torcs-sim.toml"), &Overrides::default()).unwrap();
    let runner::EnvConfig::Torcs(t) = &sim.env else { panic!("torcs-sim is not a torcs experiment") };
    let s = t.train.simulator.as_ref().expect("the loopback simulator");
    assert_eq!((s.track.name(), t.test_track.map(|t| t.name())), ("alpine-like", Some("ruudskogen-like")));
    assert_eq!(format!("{:?}", s.mode), "Lockstep");
    assert_eq!((sim.seeds.len(), sim.agent.hidden.as_slice(), sim.arms.len()), (5, &[64, 64][..], 3));
    let real = config::load(&root.join("torcs-alpine.toml"), &Overrides::default()).unwrap();
    let runner::EnvConfig::Torcs(t) = &real.env else { panic!("torcs-alpine is not a torcs experiment") };
    assert!(t.train.simulator.is_none() && t.test_track.is_none());
    assert_eq!(format!("{:?}", t.train.reset), "Relaunch");
    assert_eq!(t.train.port, 3001);
    let args = |c: &runner::build::TorcsSection, test: bool| {
        let cfg = if test { t.test.as_ref().unwrap() } else { &c.train };
        cfg.launch.as_ref().unwrap().args.clone()
    };
    // `-r RACE` (relative to configs/, shipped in configs/torcs/) and `-t` large enough that the
    // server waits for every answer.
    assert_eq!(args(t, false), ["-r", "torcs/race-alpine-1.xml", "-t", "100000000"]);
    assert_eq!(args(t, true), ["-r", "torcs/race-ruudskogen.xml", "-t", "100000000"]);
    let mut with_prefix = (**t).clone();
    with_prefix.prefix = Some("/opt/torcs".into());
    let resolved = with_prefix.resolved(&real.base_dir).unwrap_or_else(|e| panic!("{e}"));
    let race = resolved.train.launch.as_ref().unwrap().args[1].clone();
    assert!(Path::new(&race).is_absolute() && Path::new(&race).exists(), "{race}");
    assert_eq!((real.train.steps, real.eval.every), (2_100_000, 30_000));
    // torcs-real: the same set-up at [64, 64], with the seeded test-row perturbation.
    let small = config::load(&root.join("torcs-real.toml"), &Overrides::default()).unwrap();
    let runner::EnvConfig::Torcs(s) = &small.env else { panic!("torcs-real is not a torcs experiment") };
    assert_eq!((small.agent.hidden.as_slice(), small.seeds.len(), small.arms.len()), (&[64, 64][..], 5, 3));
    assert_eq!(s.train.launch.as_ref().unwrap().program, Path::new("${prefix}/bin/torcs"));
    assert!(s.test.as_ref().unwrap().perturb_steps > 0);
    assert_eq!(real.agent.hidden, [300, 600]);
    let names: Vec<&str> = real.arms.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"]);
    // Built::new contacts nothing for a real server: it checks anywhere, TORCS or not.
    let built = Built::new(&real).unwrap();
    use runner::Factory as _;
    assert_eq!(built.layouts()[9], "race-ruudskogen:10");
    assert!(built.shares_server());
}
