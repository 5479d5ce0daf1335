//! torcs-sim end to end on the loopback SCR simulator (in-process, lockstep): outputs, Table 4
//! report, determinism, stop-and-resume at an episode boundary.

use std::path::Path;

use runner::metrics::{GENERALIZATION_HEADER, METRICS_HEADER};
use runner::{Experiment, Overrides, Registry, RunStatus, config, write_report};
use torcs_link::experiment::TorcsSection;

use crate::{run, run_dirs, tmp, valid, without_wall};

/// Changes the `[env.torcs]` section of `exp`.
fn edit_torcs(exp: &mut Experiment, f: impl FnOnce(&mut TorcsSection)) {
    let mut t: TorcsSection = exp.env_section("torcs").unwrap().expect("a torcs experiment");
    f(&mut t);
    exp.set_env("torcs", &t).unwrap();
}

/// configs/torcs-sim.toml made tiny: 1 seed × 400 steps, records every 200, 100-step episodes,
/// 3 test rows.
fn tiny(out: &Path) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/torcs-sim.toml");
    let o = Overrides { seeds: Some(1), steps: Some(400), out: Some(out.into()) };
    let mut exp = config::load(&path, &o, &Registry::default()).unwrap().experiment().clone();
    exp.eval.every = 200;
    exp.eval.episodes = 2;
    exp.eval.generalization_episodes = 1;
    exp.agent.insert("warmup_steps".into(), 100.into());
    exp.agent.insert("replay_capacity".into(), 1000.into());
    edit_torcs(&mut exp, |t| {
        t.train.max_steps = 100;
        t.train.stuck_steps = 50;
        t.test_runs = 3;
    });
    exp
}

fn same_results(a: &Experiment, b: &Experiment) {
    for (da, db) in run_dirs(a).into_iter().zip(run_dirs(b)) {
        assert_eq!(without_wall(&da.join("metrics.csv")), without_wall(&db.join("metrics.csv")), "{da:?}");
        assert_eq!(
            std::fs::read(da.join("generalization.csv")).unwrap(),
            std::fs::read(db.join("generalization.csv")).unwrap(),
            "{da:?}"
        );
    }
}

#[test]
fn torcs_sim_end_to_end() {
    let out = tmp("torcs-e2e");
    let exp = tiny(&out);
    assert!(run(&exp, false, None).iter().all(|s| *s == RunStatus::Finished));
    let (report, files) = write_report(&valid(&exp)).unwrap();
    for f in &files {
        assert!(std::fs::metadata(f).unwrap().len() > 0, "{}", f.display());
    }
    assert_eq!(run_dirs(&exp).len(), 3, "3 arms × 1 seed");
    for dir in run_dirs(&exp) {
        let m = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
        let mut lines = m.lines();
        assert_eq!(lines.next(), Some(METRICS_HEADER));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.iter().map(|r| r[0]).collect::<Vec<_>>(), ["200", "400"]);
        // Episodes of at most 100 steps: at least 4 finished in 400 steps.
        assert!(rows[1][5].parse::<u64>().unwrap() >= 4, "{m}");
        let g = std::fs::read_to_string(dir.join("generalization.csv")).unwrap();
        let mut lines = g.lines();
        assert_eq!(lines.next(), Some(GENERALIZATION_HEADER));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        // final + best × 3 test rows × 1 episode, on the test track.
        assert_eq!(rows.len(), 2 * 3);
        let layouts: Vec<&str> = rows.iter().map(|r| r[1]).collect();
        assert_eq!(&layouts[..3], ["ruudskogen-like:1", "ruudskogen-like:2", "ruudskogen-like:3"]);
        for r in &rows {
            let steps: u64 = r[4].parse().unwrap();
            assert!((1..=100).contains(&steps), "{r:?}");
        }
        assert!(!dir.join(runner::CHECKPOINT).exists());
    }
    let md = std::fs::read_to_string(out.join("torcs-sim/report.md")).unwrap();
    assert!(md.contains("loopback kinematic simulator (a test peer), not TORCS"), "{md}");
    assert!(md.contains("Table 4 shape"), "{md}");
    assert!(md.contains("| 3 | ruudskogen-like:3 |"), "{md}");
    // The paper's Table 4 beside ours: DDPG 1404.09, FARTDDPG 1643.67, curiosity 1638.22 (Avg).
    assert!(md.contains("1404.09") && md.contains("1643.67") && md.contains("1638.22"), "{md}");
    assert!(md.contains("1423.49"), "index 1 of the paper's DDPG column");
    assert!(md.contains("Welch p vs DDPG"));
    assert_eq!(report.reference.as_deref(), Some("DDPG"));
    assert_eq!(report.layouts.len(), 3);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn torcs_sim_same_seed_same_metrics_and_stop_resume_equals_whole() {
    let (a, b, c) = (tmp("torcs-det-a"), tmp("torcs-det-b"), tmp("torcs-det-c"));
    let (ea, eb, ec) = (tiny(&a), tiny(&b), tiny(&c));
    run(&ea, false, None);
    run(&eb, false, None);
    same_results(&ea, &eb);
    // Stop requested at step 150 (mid-episode, between records): the run goes on to the end of
    // its episode (a live race cannot be saved), checkpoints there, and resumes bit-identically.
    assert!(run(&ec, false, Some(150)).iter().all(|s| *s == RunStatus::Interrupted));
    for dir in run_dirs(&ec) {
        assert!(dir.join(runner::CHECKPOINT).exists());
    }
    assert!(run(&ec, true, None).iter().all(|s| *s == RunStatus::Finished));
    same_results(&ea, &ec);
    for d in [a, b, c] {
        std::fs::remove_dir_all(&d).unwrap();
    }
}

/// The `scr-sim` binary of the workspace (built beside this test binary by `cargo test --workspace`).
fn scr_sim() -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(Path::parent).unwrap();
    let p = dir.join("scr-sim");
    assert!(p.exists(), "{} missing: build the workspace (cargo test --workspace)", p.display());
    p
}

/// A launcher like TORCS's `bin/torcs`: starts the server as a child (no exec) and waits for it.
fn launcher(dir: &Path) -> std::path::PathBuf {
    use std::os::unix::fs::PermissionsExt;
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("fake-torcs.sh");
    std::fs::write(&p, format!("#!/bin/sh\n\"{}\" \"$@\" &\nwait\n", scr_sim().display())).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

/// torcs-sim's experiment against a LAUNCHED server (the real-TORCS code path): `program` is a
/// launcher script, every job has its own port (`${port}` = 31xxx + job), the server relaunches at
/// every episode, and `silent_after_steps` makes it hang mid-episode (a crash to recover from).
fn launched(out: &Path, base_port: u16, silent_after: Option<u64>) -> Experiment {
    let mut exp = tiny(out);
    let script = launcher(&out.join("bin"));
    edit_torcs(&mut exp, |t| {
        let mut args = vec!["--port".to_string(), "${port}".into(), "--on-meta".into(), "exit".into()];
        if let Some(n) = silent_after {
            args.extend(["--silent-after-steps".into(), n.to_string()]);
        }
        let launch: torcs_link::LaunchConfig = toml::from_str(&format!(
            "program = {:?}\nargs = [{}]\n",
            script.display().to_string(),
            args.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(", ")
        ))
        .unwrap();
        t.train.simulator = None;
        t.train.launch = Some(launch);
        t.train.port = base_port;
        t.train.reset = torcs_link::Reset::Relaunch;
        t.train.identify_resend_ms = 50;
        t.train.step_timeout_ms = 300;
        let mut test = t.train.clone();
        test.launch.as_mut().unwrap().args.extend(["--track".into(), "ruudskogen-like".into()]);
        t.test_track = None;
        t.test = Some(test);
    });
    exp
}

/// No process listens on `port` any more (its server and every child of the launcher are gone).
fn port_is_free(port: u16) -> bool {
    std::net::UdpSocket::bind(("127.0.0.1", port)).is_ok()
}

#[test]
fn launched_servers_one_port_per_job_and_no_survivors() {
    let out = tmp("torcs-launched");
    let exp = launched(&out, 31301, None);
    assert!(run(&exp, false, None).iter().all(|s| *s == RunStatus::Finished));
    for dir in run_dirs(&exp) {
        let m = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
        assert!(m.lines().count() == 3, "{m}");
        assert!(dir.join("server-train.log").exists(), "{}", dir.display());
    }
    // Two jobs ⇒ servers on 31301 and 31302; none of them (nor a launcher's child) survives.
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(port_is_free(31301) && port_is_free(31302));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_server_that_hangs_mid_episode_is_an_event_not_the_end() {
    let out = tmp("torcs-crash");
    // The server stops answering after 30 steps of every race: each training episode is cut short
    // (truncated), the server relaunched, and the run finishes with the restarts counted.
    let exp = launched(&out, 31311, Some(30));
    assert!(run(&exp, false, None).iter().all(|s| *s == RunStatus::Finished));
    for dir in run_dirs(&exp) {
        let m = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
        let header: Vec<&str> = m.lines().next().unwrap().split(',').collect();
        let col = header.iter().position(|h| *h == "server_restarts").expect("server_restarts column");
        assert_eq!(header.last(), Some(&"wall_seconds"));
        let last: Vec<&str> = m.lines().last().unwrap().split(',').collect();
        let restarts: u64 = last[col].parse().unwrap();
        // 400 steps in episodes of at most 30 steps ⇒ at least 13 cut short (plus the evaluations).
        assert!(restarts >= 13, "{m}");
    }
    assert!(port_is_free(31311) && port_is_free(31312));
    std::fs::remove_dir_all(&out).unwrap();
}

/// configs/torcs-real.toml (real TORCS, meta resets) made small: 1 seed × 4,000 steps, records every
/// 2,000, 3 test rows, a relaunch every 3 episodes; `reset` replaced by `mode`.
fn real_small(out: &Path, mode: torcs_link::Reset) -> Experiment {
    let prefix = std::env::var("ARTPILOT_TORCS").ok().filter(|p| !p.is_empty());
    assert!(
        prefix.is_some(),
        "needs ARTPILOT_TORCS: set ARTPILOT_TORCS=PREFIX, a TORCS installed by scripts/install-torcs.sh"
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/torcs-real.toml");
    let o = Overrides { seeds: Some(1), steps: Some(4000), out: Some(out.into()) };
    let mut exp = config::load(&path, &o, &Registry::default()).unwrap().experiment().clone();
    exp.eval.every = 2000;
    edit_torcs(&mut exp, |t| {
        t.test_runs = 3;
        for c in [&mut t.train, t.test.as_mut().unwrap()] {
            c.reset = mode;
            c.relaunch_every =
                (mode == torcs_link::Reset::Meta).then(|| std::num::NonZeroU32::new(3).unwrap());
        }
    });
    exp
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn real_torcs_meta_resets_repeat_exactly_across_relaunches_resume_and_the_relaunch_mode() {
    use torcs_link::Reset;
    let dirs = [tmp("real-meta-a"), tmp("real-meta-b"), tmp("real-relaunch"), tmp("real-meta-resume")];
    let a = real_small(&dirs[0], Reset::Meta);
    assert!(run(&a, false, None).iter().all(|s| *s == RunStatus::Finished));
    // Same seed, same results: metrics.csv but wall_seconds, and generalization.csv.
    let b = real_small(&dirs[1], Reset::Meta);
    run(&b, false, None);
    same_results(&a, &b);
    // A restarted race equals a freshly launched one, so relaunching at every episode changes nothing.
    let c = real_small(&dirs[2], Reset::Relaunch);
    run(&c, false, None);
    same_results(&a, &c);
    // Stopped at step 1,500 (a checkpoint at the end of that episode), then resumed: a resumed run
    // starts with a new server, and finishes with the numbers of the uninterrupted one.
    let d = real_small(&dirs[3], Reset::Meta);
    assert!(run(&d, false, Some(1500)).iter().all(|s| *s == RunStatus::Interrupted));
    assert!(run(&d, true, None).iter().all(|s| *s == RunStatus::Finished));
    same_results(&a, &d);
    for dir in run_dirs(&a) {
        let m = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
        let episodes: u64 = m.lines().last().unwrap().split(',').nth(5).unwrap().parse().unwrap();
        assert!(episodes > 3, "relaunches happened in between: {m}");
    }
    for d in dirs {
        std::fs::remove_dir_all(&d).unwrap();
    }
}
