//! The `artpilot` binary: errors name file, line and key with a non-zero exit; run, eval, render;
//! a stopped run resumed from the command line equals an uninterrupted one.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_artpilot"))
}

fn quick() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/quick-2d.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("artpilot-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// quick-2d with `from` replaced by `to` (once), written to a temp file.
fn variant(name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(quick()).unwrap();
    assert!(text.contains(from), "{from}");
    let path = tmp(name).join("bad.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

fn line_of(path: &Path, needle: &str) -> usize {
    std::fs::read_to_string(path).unwrap().lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn check_fails(path: &Path) -> String {
    let out = bin().arg("check").arg(path).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn misspelt_key() {
    let p = variant("misspelt", "steps = 3000", "stpes = 3000");
    let err = check_fails(&p);
    let line = line_of(&p, "stpes");
    assert!(err.contains(&format!("bad.toml:{line}:1:")), "{err}");
    assert!(err.contains("key `train.stpes`") && err.contains("expected `steps`"), "{err}");
}

#[test]
fn wrong_type() {
    let p = variant("type", "steps = 3000", "steps = \"many\"");
    let err = check_fails(&p);
    let line = line_of(&p, "steps = \"many\"");
    assert!(err.contains(&format!("bad.toml:{line}:9:")), "{err}");
    assert!(err.contains("key `train.steps`") && err.contains("expected u64"), "{err}");
}

#[test]
fn out_of_range_value() {
    let p = variant(
        "range",
        "clusterer = { fuzzy_art = { vigilance = 0.9 } }",
        "clusterer = { fuzzy_art = { vigilance = 1.5 } }",
    );
    let err = check_fails(&p);
    let line = line_of(&p, "vigilance = 1.5");
    assert!(err.contains(&format!("bad.toml:{line}:")), "{err}");
    assert!(
        err.contains("arms[1].clusterer.fuzzy_art.vigilance")
            && err.contains("[0, 1]")
            && err.contains("1.5"),
        "{err}"
    );
    let p = variant("range2", "warmup_steps = 200", "warmup_steps = 200\ngamma = 1.5");
    let err = check_fails(&p);
    assert!(err.contains(&format!("bad.toml:{}:1: key `agent.gamma`", line_of(&p, "gamma"))), "{err}");
}

#[test]
fn curiosity_without_clusterer() {
    let p = variant("nocl", "name = \"DDPG\"", "name = \"DDPG\"\ncuriosity = {}");
    let err = check_fails(&p);
    assert!(err.contains("arms[0].curiosity") && err.contains("needs a clusterer"), "{err}");
}

#[test]
fn missing_file() {
    let err = check_fails(Path::new("/nonexistent/experiment.toml"));
    assert!(err.contains("/nonexistent/experiment.toml") && err.contains("No such file"), "{err}");
}

#[test]
fn check_accepts_the_shipped_configs() {
    for name in ["quick-2d", "paper-2d", "ablation-vigilance"] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../configs/{name}.toml"));
        let out = bin().arg("check").arg(&p).output().unwrap();
        assert!(out.status.success(), "{name}: {out:?}");
    }
    // One line: ok, and the size from quick-2d.toml (3 arms, seeds 0–2, 3,000 steps, every 1,000).
    let out = bin().arg("check").arg(quick()).output().unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let want = format!(
        "{}: ok — experiment \"quick-2d\": 3 arms × 3 seeds × 3000 steps, records every 1000 steps, output ",
        quick().display()
    );
    assert!(stdout.starts_with(&want) && stdout.lines().count() == 1, "{stdout}");
}

fn run(args: &[&str]) -> Output {
    bin().arg("run").arg(quick()).args(args).arg("--quiet").output().unwrap()
}

fn metrics_without_wall(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect()
}

#[test]
fn run_stop_resume_eval_render() {
    let (a, b) = (tmp("run-a"), tmp("run-b"));
    let common = ["--seeds", "1", "--steps", "500", "--jobs", "2"];
    let whole = run(&[&common[..], &["--out", a.to_str().unwrap()]].concat());
    assert!(whole.status.success(), "{whole:?}");
    let stdout = String::from_utf8(whole.stdout).unwrap();
    assert!(
        stdout.lines().last().unwrap().starts_with("generalization_reward[curiosity-FARTDDPG]: "),
        "{stdout}"
    );
    assert!(a.join("quick-2d/report.md").exists() && a.join("quick-2d/avg_episode_reward.png").exists());
    // report: rebuilt from the experiment directory's files alone, byte for byte; a directory
    // without report-spec.json is refused, naming what is missing.
    let md = std::fs::read(a.join("quick-2d/report.md")).unwrap();
    std::fs::remove_file(a.join("quick-2d/report.md")).unwrap();
    let rep = bin().arg("report").arg(a.join("quick-2d")).output().unwrap();
    assert!(rep.status.success(), "{rep:?}");
    assert_eq!(std::fs::read(a.join("quick-2d/report.md")).unwrap(), md);
    let not = bin().arg("report").arg(&a).output().unwrap();
    assert_eq!(not.status.code(), Some(2), "{not:?}");
    let err = String::from_utf8(not.stderr).unwrap();
    assert!(err.contains("report-spec.json is missing"), "{err}");
    // Stopped at step 250: exit 130, checkpoints; a plain rerun refuses; --resume finishes.
    let out_b = ["--out", b.to_str().unwrap()];
    let stopped = run(&[&common[..], &out_b, &["--stop-at-step", "250"]].concat());
    assert_eq!(stopped.status.code(), Some(130), "{stopped:?}");
    assert!(b.join("quick-2d/DDPG/seed-0").join(runner::CHECKPOINT).exists());
    // The hint is the exact command, flags included.
    let hint = String::from_utf8(stopped.stdout).unwrap();
    let want = format!("--out {} --seeds 1 --steps 500 --jobs 2 --resume", b.display());
    assert!(hint.contains(&want), "{hint}");
    assert!(hint.contains("3 interrupted, 0 not started"), "{hint}");
    // A plain rerun refuses before training anything, listing every unfinished run.
    let refused = run(&[&common[..], &out_b].concat());
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8(refused.stderr).unwrap();
    assert!(err.contains("--resume") && err.contains("3 unfinished run(s)"), "{err}");
    for arm in ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"] {
        assert!(err.contains(&format!("{arm}/seed-0")), "{err}");
    }
    // --resume with other flags refuses and prints the right command.
    let other =
        run(&["--seeds", "1", "--steps", "600", "--jobs", "2", "--out", b.to_str().unwrap(), "--resume"]);
    assert_eq!(other.status.code(), Some(2), "{other:?}");
    let err = String::from_utf8(other.stderr).unwrap();
    assert!(err.contains("--steps 500"), "{err}");
    let resumed = run(&[&common[..], &out_b, &["--resume"]].concat());
    assert!(resumed.status.success(), "{resumed:?}");
    for arm in ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"] {
        let (ra, rb) =
            (a.join("quick-2d").join(arm).join("seed-0"), b.join("quick-2d").join(arm).join("seed-0"));
        assert_eq!(
            metrics_without_wall(&ra.join("metrics.csv")),
            metrics_without_wall(&rb.join("metrics.csv"))
        );
        assert_eq!(
            std::fs::read(ra.join("generalization.csv")).unwrap(),
            std::fs::read(rb.join("generalization.csv")).unwrap()
        );
    }
    // eval: the final model on two layouts, 2 episodes each; the mean of its printed figure matches
    // generalization.csv (same seeds eval.seed + k).
    let run_dir = a.join("quick-2d/FARTDDPG/seed-0");
    let ev = bin()
        .arg("eval")
        .arg(&run_dir)
        .args(["--layout", "generalization:3", "--episodes", "1"])
        .output()
        .unwrap();
    assert!(ev.status.success(), "{ev:?}");
    let text = String::from_utf8(ev.stdout).unwrap();
    let figure: f64 =
        text.lines().last().unwrap().strip_prefix("avg_episode_reward: ").unwrap().parse().unwrap();
    let g = std::fs::read_to_string(run_dir.join("generalization.csv")).unwrap();
    let expected: f64 = g
        .lines()
        .find(|l| l.starts_with("final,generalization:3,0,"))
        .unwrap()
        .split(',')
        .nth(3)
        .unwrap()
        .parse()
        .unwrap();
    assert!((figure - expected).abs() < 0.005, "eval {figure} vs generalization.csv {expected}");
    // render: an SVG of the trajectory.
    let svg = a.join("traj.svg");
    let r = bin()
        .arg("render")
        .arg(&run_dir)
        .arg("-o")
        .arg(&svg)
        .args(["--layout", "generalization:3"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{r:?}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn sigterm_leaves_checkpoints_and_resume_matches() {
    let (a, b) = (tmp("term-a"), tmp("term-b"));
    let common = ["--seeds", "1", "--steps", "8000", "--jobs", "1", "--quiet"];
    let whole = bin().arg("run").arg(quick()).args(common).arg("--out").arg(&a).output().unwrap();
    assert!(whole.status.success(), "{whole:?}");
    let mut child = bin()
        .arg("run")
        .arg(quick())
        .args(common)
        .arg("--out")
        .arg(&b)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let first = b.join("quick-2d/DDPG/seed-0").join(runner::CHECKPOINT);
    let t0 = std::time::Instant::now();
    while !first.exists() {
        assert!(t0.elapsed().as_secs() < 60, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = Command::new("kill").arg("-TERM").arg(child.id().to_string()).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "SIGTERM → checkpoint and exit 130");
    assert!(first.exists() || b.join("quick-2d/DDPG/seed-0/result.json").exists());
    let resumed =
        bin().arg("run").arg(quick()).args(common).arg("--out").arg(&b).arg("--resume").output().unwrap();
    assert!(resumed.status.success(), "{resumed:?}");
    for arm in ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"] {
        let (ra, rb) =
            (a.join("quick-2d").join(arm).join("seed-0"), b.join("quick-2d").join(arm).join("seed-0"));
        assert_eq!(
            metrics_without_wall(&ra.join("metrics.csv")),
            metrics_without_wall(&rb.join("metrics.csv"))
        );
        assert_eq!(
            std::fs::read(ra.join("generalization.csv")).unwrap(),
            std::fs::read(rb.join("generalization.csv")).unwrap()
        );
    }
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn every_failed_run_is_counted_and_named_with_its_error() {
    // quick-2d with 2 seeds: 3 arms × 2 seeds = 6 runs. A file where the DDPG arm's folder would go
    // makes both DDPG runs fail at start (their directories cannot be made); the 4 others train.
    let out = tmp("failed");
    std::fs::create_dir_all(out.join("quick-2d")).unwrap();
    std::fs::write(out.join("quick-2d/DDPG"), "not a folder").unwrap();
    let r = run(&["--seeds", "2", "--steps", "200", "--jobs", "2", "--out", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2), "{r:?}");
    let (stdout, stderr) = (String::from_utf8(r.stdout).unwrap(), String::from_utf8(r.stderr).unwrap());
    assert!(
        stdout.contains(
            "runs: 4 trained, 0 skipped (already finished), 0 interrupted, 0 not started, 2 failed in "
        ),
        "{stdout}"
    );
    for seed in [0, 1] {
        // The first line of each run's error: the run directory that could not be made.
        let dir = out.join(format!("quick-2d/DDPG/seed-{seed}"));
        let line = format!("failed DDPG/seed-{seed}: {}: Not a directory", dir.display());
        assert!(stderr.lines().any(|l| l.starts_with(&line)), "{stderr}");
    }
    assert!(stderr.contains("error: 2 run(s) failed"), "{stderr}");
    assert!(out.join("quick-2d/FARTDDPG/seed-1/result.json").is_file(), "the other runs finished");
    assert!(!out.join("quick-2d/report.md").exists(), "no report while runs failed");
    std::fs::remove_dir_all(&out).unwrap();
}

/// configs/torcs-real.toml copied beside its race files, so relative paths resolve as in the repo.
fn torcs_real_copy(name: &str, program: Option<&str>) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut text = std::fs::read_to_string(root.join("torcs-real.toml")).unwrap();
    if let Some(p) = program {
        text = text.replace("${prefix}/bin/torcs", p);
    }
    let dir = tmp(name);
    std::fs::create_dir_all(dir.join("torcs")).unwrap();
    for f in ["race-alpine-1.xml", "race-ruudskogen.xml"] {
        std::fs::copy(root.join("torcs").join(f), dir.join("torcs").join(f)).unwrap();
    }
    let path = dir.join("torcs-real.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn check_says_what_keeps_a_valid_config_from_running_here() {
    // A valid schema: plain check exits 0, says once that the config is valid (not "ok") and lists
    // what it lacks here, one problem a line; --runnable prints the same and exits 2; run refuses.
    let p = torcs_real_copy("runnable", Some("/nonexistent/bin/torcs"));
    let out = bin().arg("check").arg(&p).env_remove("ARTPILOT_TORCS").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    let head = format!("{}: valid — experiment \"torcs-real\": 3 arms × 5 seeds × 300000 steps", p.display());
    assert!(lines[0].starts_with(&head) && lines[0].ends_with("; not runnable here:"), "{stdout}");
    assert_eq!(
        lines[1..],
        [
            "  env.torcs.train.launch.program = \"/nonexistent/bin/torcs\": no such file",
            "  env.torcs.test.launch.program = \"/nonexistent/bin/torcs\": no such file"
        ],
        "{stdout}"
    );
    assert!(!stdout.contains(": ok"), "{stdout}");
    // The race files exist (resolved against the config's folder): no complaint about them.
    assert!(!stdout.contains("race file not found"), "{stdout}");
    let runnable = bin().args(["check", "--runnable"]).arg(&p).env_remove("ARTPILOT_TORCS").output().unwrap();
    assert_eq!(runnable.status.code(), Some(2), "{runnable:?}");
    assert_eq!(String::from_utf8(runnable.stdout).unwrap(), stdout);
    let err = String::from_utf8(runnable.stderr).unwrap();
    assert!(err.contains("2 problem(s) keep this experiment from running here"), "{err}");
    let out_dir = tmp("runnable-out");
    let out = bin().arg("run").arg(&p).arg("--out").arg(&out_dir).arg("--quiet").output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("not runnable here") && err.contains("nothing was launched"), "{err}");
    assert!(!out_dir.join("torcs-real").exists(), "run refused before writing anything");
    // Without a prefix, ${prefix} itself is the problem, named with the variable to set.
    let p = torcs_real_copy("runnable-prefix", None);
    let out = bin().arg("check").arg(&p).env_remove("ARTPILOT_TORCS").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("= \"${prefix}/bin/torcs\"") && stdout.contains("ARTPILOT_TORCS"), "{stdout}");
    // A missing race file is named by its argument.
    std::fs::remove_file(p.parent().unwrap().join("torcs/race-ruudskogen.xml")).unwrap();
    let out = bin().arg("check").arg(&p).env("ARTPILOT_TORCS", "/nonexistent-prefix").output().unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("env.torcs.test.launch.args[1]") && stdout.contains("race file not found"),
        "{stdout}"
    );
}

#[test]
fn check_runnable_names_a_race_file_whose_track_is_not_installed() {
    // A fake TORCS prefix: an executable bin/torcs and only the track road/alpine-1 (TORCS given a
    // race on a track it lacks segfaults, so `check --runnable` must catch it).
    let p = torcs_real_copy("track", None);
    let prefix = p.parent().unwrap().join("prefix");
    std::fs::create_dir_all(prefix.join("bin")).unwrap();
    std::fs::write(prefix.join("bin/torcs"), "#!/bin/sh\nexit 1\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(prefix.join("bin/torcs"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let tracks = prefix.join("share/games/torcs/tracks/road");
    std::fs::create_dir_all(tracks.join("alpine-1")).unwrap();
    std::fs::write(tracks.join("alpine-1/alpine-1.xml"), "<params/>").unwrap();
    let check =
        || bin().args(["check", "--runnable"]).arg(&p).env("ARTPILOT_TORCS", &prefix).output().unwrap();
    let out = check();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    // The test launch's race file (args[1]), its track and the file TORCS would load.
    let race = p.parent().unwrap().join("torcs/race-ruudskogen.xml");
    let want = format!(
        "env.torcs.test.launch.args[1] = \"{}\": its track \"ruudskogen\" (category \"road\") is not installed \
         under the TORCS prefix {}: no {}",
        race.display(),
        prefix.display(),
        tracks.join("ruudskogen/ruudskogen.xml").display()
    );
    assert!(stdout.contains(&want), "{stdout}");
    assert!(!stdout.contains("alpine-1\""), "alpine-1 is installed: {stdout}");
    // With ruudskogen installed too, the config can run here.
    std::fs::create_dir_all(tracks.join("ruudskogen")).unwrap();
    std::fs::write(tracks.join("ruudskogen/ruudskogen.xml"), "<params/>").unwrap();
    let out = check();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(!String::from_utf8(out.stdout).unwrap().contains("not runnable"));
}

#[test]
fn the_resume_command_sets_the_torcs_prefix_it_was_given() {
    // Started with --seeds 1 (its invocation.json), continued with --seeds 2: refused, with the
    // command that continues it. torcs-real uses ${prefix}, so ARTPILOT_TORCS goes in front, quoted
    // like the --out folder (both have a space); quick-2d does not use it, so it gets none.
    let p = torcs_real_copy("resume-prefix", None);
    let out = p.parent().unwrap().join("out dir");
    for (config, name) in [(p.clone(), "torcs-real"), (quick(), "quick-2d")] {
        std::fs::create_dir_all(out.join(name)).unwrap();
        report::run_dir::Invocation { seeds: Some(1), steps: None }.write(&out.join(name)).unwrap();
        let r = bin()
            .arg("run")
            .arg(&config)
            .args(["--seeds", "2", "--jobs", "1", "--resume", "--quiet", "--out"])
            .arg(&out)
            .env("ARTPILOT_TORCS", "/opt/my torcs")
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(2), "{r:?}");
        let err = String::from_utf8(r.stderr).unwrap();
        let (head, command) = err.trim_end().split_once("continue it with: ").unwrap();
        assert!(head.contains("was started with other flags"), "{err}");
        let tail = format!(" run {} --out '{}' --seeds 1 --jobs 1 --resume", config.display(), out.display());
        assert!(command.ends_with(&tail), "{err}");
        assert_eq!(command.starts_with("ARTPILOT_TORCS='/opt/my torcs' "), name == "torcs-real", "{err}");
    }
}

#[test]
fn flag_errors_name_the_flag() {
    for (flag, value, words) in [
        ("--steps", "0", "--steps 0: must be at least 1"),
        ("--seeds", "0", "--seeds 0: must be at least 1"),
        ("--seeds", "99", "--seeds 99: "),
        ("--jobs", "0", "must be at least 1"),
    ] {
        let out = bin()
            .arg("run")
            .arg(quick())
            .args([flag, value])
            .arg("--out")
            .arg(tmp("flags"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flag} {value}: {out:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(words), "{flag} {value}: {err}");
        assert!(!err.contains("quick-2d.toml:"), "{flag} {value} is not the config's fault: {err}");
    }
    let out = bin().args(["eval", "/nonexistent", "--episodes", "0"]).output().unwrap();
    assert_ne!(out.status.code(), Some(0), "{out:?}");
    assert!(String::from_utf8(out.stderr).unwrap().contains("must be at least 1"));
}

#[test]
fn check_states_the_memory_and_that_fuzzy_art_is_unbounded_without_max_categories() {
    let out = bin().args(["check", "--jobs", "2"]).arg(quick()).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    for part in [
        "; memory ≤ ",
        " (2 runs at a time, the largest ",
        " available (MemAvailable ",
        "; unbounded: arms[1].clusterer.fuzzy_art.max_categories, arms[2].clusterer.fuzzy_art.max_categories \
         not set (Fuzzy ART grows by ",
    ] {
        assert!(stdout.contains(part), "{part:?}: {stdout}");
    }
    let capped = variant(
        "capped",
        "vigilance = 0.9 } }\n\n[[arms]]",
        "vigilance = 0.9, max_categories = 500 } }\n\n[[arms]]",
    );
    let out = bin().arg("check").arg(&capped).output().unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("; unbounded: arms[2].clusterer.fuzzy_art.max_categories not set"), "{stdout}");
}

#[test]
fn a_replay_that_cannot_fit_is_refused_by_check_and_run_naming_the_key() {
    // 10^11 transitions of quick-2d's agent: 8.4 TiB per run, more than the machines tests run on.
    let p = variant("huge-replay", "replay_capacity = 3000", "replay_capacity = 100000000000");
    let err = check_fails(&p);
    for part in [
        "error: key `agent.replay_capacity`: the replay buffer takes 8.4 TiB (",
        " are available (MemAvailable ",
    ] {
        assert!(err.contains(part), "{part:?}: {err}");
    }
    let out_dir = tmp("huge-replay-run");
    let out =
        bin().arg("run").arg(&p).args(["--jobs", "1", "--quiet", "--out"]).arg(&out_dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("key `agent.replay_capacity`"), "{out:?}");
    assert!(!out_dir.join("quick-2d").exists(), "nothing is launched");
}

#[test]
fn the_memory_check_refuses_what_does_not_fit_in_what_it_is_given() {
    use rl_core::memory::{Available, Bound, Bytes};
    let study =
        runner::study::load(&quick(), &runner::Overrides::default(), &runner::Registry::default()).unwrap();
    let spec = study.experiments[0].envs().spec().unwrap();
    // The DDPG arm: the replay buffer of ddpg's estimate, with the keys of the file.
    let arms: Vec<_> = study.experiments[0].memory().unwrap().into_iter().map(|r| r.needs).collect();
    let replay = arms[0].iter().find(|n| n.key == "agent.replay_capacity").unwrap();
    assert_eq!(
        replay.bound,
        Bound::AtMost(Bytes(
            ddpg::memory::replay_bytes(3000, spec.obs_dim, spec.act_dim).0
                + 4 * (3000 * spec.obs_dim as u64).min(1 << 16),
        ))
    );
    assert!(
        arms[0].iter().any(|n| n.key == "agent.hidden")
            && arms[0].iter().any(|n| n.key == "agent.batch_size")
    );
    // A FARTDDPG arm: its state is the prototype, 2 × obs_dim (twice the states in the ring and
    // in the checkpoint's buffer).
    let fart = arms[1].iter().find(|n| n.key == "agent.replay_capacity").unwrap();
    let d = spec.obs_dim as u64;
    assert_eq!(fart.bytes().0 - replay.bytes().0, 3000 * 2 * d * 4 + 3000 * d * 4);
    // Enough for 2 runs at a time, not for 3: the largest runs are the 6 with a clusterer.
    let per_run: Vec<Bytes> = arms.iter().map(|a| a.iter().map(|n| n.bytes()).sum()).collect();
    assert!(per_run[1] == per_run[2] && per_run[1] > per_run[0], "{per_run:?}");
    let two = rl_core::memory::PROCESS_BYTES + per_run[1] * 2;
    let machine = Available { mem_available: Some(two), ..Available::default() };
    assert_eq!(study.memory(2, &machine).unwrap().total, two);
    match study.memory(3, &machine) {
        // The largest part of a quick-2d run: its networks, with the 4 MiB matmul scratch.
        Err(runner::RunnerError::Memory(e)) => {
            assert_eq!((e.key.as_str(), e.jobs, e.available.limit()), ("agent.hidden", 3, Some(two)));
            assert_eq!(e.needed, two + per_run[1]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn submit_dry_run_asks_slurm_for_the_memory_estimate_at_least() {
    let dir = tmp("submit-mem");
    let out = bin().args(["submit", "--dry-run", "--out"]).arg(&dir).arg(quick()).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    let study =
        runner::study::load(&quick(), &runner::Overrides::default(), &runner::Registry::default()).unwrap();
    let floor = study.memory(1, &rl_core::memory::Available::default()).unwrap().total.mib_ceil();
    assert!(stdout.contains(&format!("#SBATCH --mem={floor}M\n")), "{floor}: {stdout}");
    // Enough is kept; too little is refused, naming what one task needs.
    let out =
        bin().args(["submit", "--dry-run", "--mem", "4G", "--out"]).arg(&dir).arg(quick()).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("#SBATCH --mem=4G\n"), "{out:?}");
    let out =
        bin().args(["submit", "--dry-run", "--mem", "1M", "--out"]).arg(&dir).arg(quick()).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("mem = \"1M\" (1.0 MiB) is below the memory one task needs, "), "{err}");
    assert!(err.contains(&format!("ask for at least {floor}M")), "{err}");
}
