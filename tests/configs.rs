//! Every file in configs/ parses and checks, including each crate's own `check`.

use std::path::Path;

use runner::{Overrides, Registry, ValidExperiment, config};
use torcs_link::experiment::TorcsSection;

fn load(path: &Path) -> ValidExperiment {
    config::load(path, &Overrides::default(), &Registry::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The DDPG parameters of the experiment's `[agent]` (resolved: every default filled in).
fn ddpg(v: &ValidExperiment) -> ddpg::DdpgParams {
    v.resolved().agent["ddpg"].clone().try_into().unwrap()
}

fn torcs(v: &ValidExperiment) -> TorcsSection {
    v.experiment().env_section("torcs").unwrap().expect("a torcs experiment")
}

#[test]
fn every_config_parses_and_checks() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let study = runner::study::load(&path, &Overrides::default(), &Registry::default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(study.experiments.iter().all(|v| !v.experiment().arms.is_empty()));
        n += 1;
    }
    assert!(n >= 7, "configs/ should hold paper-2d, quick-2d, ablation-vigilance, ablation-agents, torcs-*");
}

#[test]
fn paper_2d_is_the_paper_experiment() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper-2d.toml");
    let v = load(&path);
    let exp = v.experiment();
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
    let v = load(&path);
    let exp = v.experiment();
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
    let sim = load(&root.join("torcs-sim.toml"));
    let t = torcs(&sim);
    let s = t.train.simulator.as_ref().expect("the loopback simulator");
    assert_eq!((s.track.name(), t.test_track.map(|t| t.name())), ("alpine-like", Some("ruudskogen-like")));
    assert_eq!(format!("{:?}", s.mode), "Lockstep");
    let (e, hidden) = (sim.experiment(), ddpg(&sim).hidden);
    assert_eq!((e.seeds.len(), hidden.as_slice(), e.arms.len()), (5, &[64, 64][..], 3));
    let real_valid = load(&root.join("torcs-alpine.toml"));
    let (real, t) = (real_valid.experiment(), &torcs(&real_valid));
    assert!(t.train.simulator.is_none() && t.test_track.is_none());
    // In-process restarts (a TORCS patched by scripts/install-torcs.sh), a fresh process every 500.
    assert_eq!(format!("{:?}", t.train.reset), "Meta");
    assert_eq!(t.train.relaunch_every.map(|n| n.get()), Some(500));
    assert_eq!(
        t.test.as_ref().map(|c| (c.reset, c.relaunch_every.map(|n| n.get()))),
        Some((t.train.reset, Some(500)))
    );
    assert_eq!(t.train.port, 3001);
    let args = |c: &TorcsSection, test: bool| {
        let cfg = if test { t.test.as_ref().unwrap() } else { &c.train };
        cfg.launch.as_ref().unwrap().args.clone()
    };
    // `-r RACE` (relative to configs/, shipped in configs/torcs/) and `-t` large enough that the
    // server waits for every answer.
    assert_eq!(args(t, false), ["-r", "torcs/race-alpine-1.xml", "-t", "100000000"]);
    assert_eq!(args(t, true), ["-r", "torcs/race-ruudskogen.xml", "-t", "100000000"]);
    let mut with_prefix = t.clone();
    with_prefix.prefix = Some("/opt/torcs".into());
    let resolved = with_prefix.resolved(&real.base_dir).unwrap_or_else(|e| panic!("{e}"));
    let race = resolved.train.launch.as_ref().unwrap().args[1].clone();
    assert!(Path::new(&race).is_absolute() && Path::new(&race).exists(), "{race}");
    assert_eq!((real.train.steps, real.eval.every), (2_100_000, 30_000));
    // torcs-real: the same set-up at [64, 64], with the seeded test-row perturbation.
    let small_valid = load(&root.join("torcs-real.toml"));
    let (small, s) = (small_valid.experiment(), torcs(&small_valid));
    let hidden = ddpg(&small_valid).hidden;
    assert_eq!((hidden.as_slice(), small.seeds.len(), small.arms.len()), (&[64, 64][..], 5, 3));
    assert_eq!(s.train.launch.as_ref().unwrap().program, Path::new("${prefix}/bin/torcs"));
    assert!(s.test.as_ref().unwrap().perturb_steps > 0);
    assert_eq!(ddpg(&real_valid).hidden, [300, 600]);
    let names: Vec<&str> = real.arms.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"]);
    // Checking contacts nothing for a real server: it checks anywhere, TORCS or not.
    assert_eq!(real_valid.envs().layouts()[9], "race-ruudskogen:10");
    assert!(real_valid.envs().shares_server());
}

#[test]
fn ablation_agents_pairs_ddpg_and_td3_with_and_without_fuzzy_art() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/ablation-agents.toml");
    let v = load(&path);
    let (exp, paper) =
        (v.experiment(), load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper-2d.toml")));
    let p = paper.experiment();
    assert_eq!((&exp.env, &exp.train, &exp.eval), (&p.env, &p.train, &p.eval), "paper-2d's world and budget");
    assert_eq!(exp.seeds.len(), 10);
    let names: Vec<&str> = exp.arms.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["DDPG", "FARTDDPG", "TD3", "FARTTD3"]);
    let shared = ddpg(&paper);
    assert_eq!(ddpg(&v), shared);
    for arm in &v.resolved().arms[2..] {
        let td3: ddpg::Td3Params = arm.agent.as_ref().unwrap()["td3"].clone().try_into().unwrap();
        assert_eq!(td3.shared(), shared, "{}: DDPG's settings where they map", arm.name);
        assert_eq!((td3.policy_delay, td3.target_noise, td3.target_noise_clip), (2, 0.2, 0.5));
    }
    assert!(v.resolved().arms[..2].iter().all(|a| a.agent.is_none()), "DDPG arms use [agent]");
}

#[test]
fn the_tuning_sweep_is_the_protocols_grid_around_paper_2d() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let study = runner::study::load(
        &root.join("configs/paper-2d-sweep.toml"),
        &Overrides::default(),
        &Registry::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let spec = study.sweep.as_ref().expect("a sweep");
    assert_eq!(spec.points.len(), 9, "4 σ × 2 warm-ups + OU");
    assert_eq!(spec.seeds, (0..10).collect::<Vec<u64>>());
    // Every point differs from paper-2d only in its exploration; the first is paper-2d itself.
    let paper = load(&root.join("configs/paper-2d.toml"));
    let (p0, base) = (ddpg(&study.experiments[0]), ddpg(&paper));
    assert_eq!(p0, base);
    let mut sigmas = Vec::new();
    for v in &study.experiments {
        let d = ddpg(v);
        assert_eq!(
            (d.hidden.clone(), d.actor_lr, d.critic_lr, d.batch_size),
            (base.hidden.clone(), base.actor_lr, base.critic_lr, base.batch_size)
        );
        assert_eq!(v.experiment().train, paper.experiment().train);
        assert_eq!(v.experiment().arms, paper.experiment().arms);
        sigmas.push((format!("{:?}", d.noise), d.warmup_steps));
    }
    assert_eq!(sigmas[3], ("Gaussian { sigma: 0.2 }".to_string(), 10_000));
    assert!(sigmas[8].0.starts_with("OrnsteinUhlenbeck { theta: 0.15, sigma: 0.2"), "{:?}", sigmas[8]);
}
