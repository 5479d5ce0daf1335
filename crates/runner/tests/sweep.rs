//! Sweeps through the `artpilot` binary: `[sweep.grid]` × `[[sweep.points]]` expand into complete
//! experiments, errors name the sweep's key, value and line, one run schedules every point, the
//! selection metric is the mean of the last k training records, and `--resume` works across points.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_artpilot"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("artpilot-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// quick-2d as a sweep named `sw` with `sweep` appended, one seed.
fn sweep_config(dir: &Path, sweep: &str) -> PathBuf {
    let quick = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/quick-2d.toml");
    let text = std::fs::read_to_string(quick).unwrap().replacen("name = \"quick-2d\"", "name = \"sw\"", 1);
    let path = dir.join("sw.toml");
    std::fs::write(&path, format!("{text}\n{sweep}")).unwrap();
    path
}

const SWEEP: &str = r#"[sweep.grid]
"agent.warmup_steps" = [200, 400]

[[sweep.points]]
"agent.noise" = { ornstein_uhlenbeck = { sigma = 0.2 } }

[sweep.select]
metric = "last_k_mean"
k = 2
"#;

fn line_of(path: &Path, needle: &str) -> usize {
    std::fs::read_to_string(path).unwrap().lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn run(config: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("run")
        .arg(config)
        .args(["--seeds", "1", "--steps", "2000", "--jobs", "2", "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn without_wall(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect()
}

const POINTS: [&str; 3] = ["warmup_steps-200", "warmup_steps-400", "noise-ornstein_uhlenbeck-sigma-0.2"];
const ARMS: [&str; 3] = ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"];

#[test]
fn check_lists_the_points() {
    let d = tmp("check");
    let cfg = sweep_config(&d, SWEEP);
    let out = bin().arg("check").arg(&cfg).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    for (i, p) in POINTS.iter().enumerate() {
        assert!(text.contains(&format!("point {}: {p} (", i + 1)), "{text}");
    }
    assert!(text.contains("sweep \"sw\": 3 points × 3 arms × 3 seeds"), "{text}");
}

#[test]
fn errors_name_the_sweep_key_value_and_line() {
    let d = tmp("errors");
    let cases = [
        // A key no section has.
        (
            "[sweep.grid]\n\"agent.warmup_stpes\" = [1, 2]\n",
            "\"agent.warmup_stpes\"",
            "sweep.grid.\"agent.warmup_stpes\"[0]",
            "agent.warmup_stpes = 1",
        ),
        // A value of the wrong type, as the second value of its list.
        (
            "[sweep.grid]\n\"train.steps\" = [100, \"many\"]\n",
            "\"train.steps\"",
            "sweep.grid.\"train.steps\"[1]",
            "train.steps = \"many\"",
        ),
        // An out-of-range value in a point.
        (
            "[[sweep.points]]\n\"agent.gamma\" = 1.5\n",
            "\"agent.gamma\" = 1.5",
            "sweep.points[0].\"agent.gamma\"",
            "agent.gamma = 1.5",
        ),
        // A key through something that is not a table.
        (
            "[[sweep.points]]\n\"train.steps.x\" = 1\n",
            "\"train.steps.x\"",
            "sweep.points[0].\"train.steps.x\"",
            "train.steps: is an integer",
        ),
        // A metric that does not exist.
        (
            "[sweep.grid]\n\"train.steps\" = [100]\n[sweep.select]\nmetric = \"best\"\n",
            "[sweep.select]",
            "sweep.select",
            "unknown variant `best`",
        ),
    ];
    for (sweep, needle, key, what) in cases {
        let cfg = sweep_config(&d, sweep);
        let out = bin().arg("check").arg(&cfg).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{sweep}: {out:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        let line = line_of(&cfg, needle);
        assert!(err.contains(&format!("sw.toml:{line}:")), "{sweep}: line {line}: {err}");
        assert!(err.contains(&format!("key `{key}`")), "{sweep}: {err}");
        assert!(err.contains(what), "{sweep}: {err}");
    }
}

#[test]
fn one_run_schedules_every_point_and_resume_crosses_points() {
    let (a, b) = (tmp("run-a"), tmp("run-b"));
    let cfg = sweep_config(&a, SWEEP);
    let whole = run(&cfg, &a, &[]);
    assert!(whole.status.success(), "{whole:?}");
    let stdout = String::from_utf8(whole.stdout).unwrap();
    assert!(stdout.contains("runs: 9 trained"), "{stdout}");
    let sw = a.join("sw");
    for f in ["sweep.md", "sweep.json", "sweep.png", "sweep.svg", "sweep-spec.json"] {
        assert!(sw.join(f).is_file(), "{f}");
    }
    // Each point is a complete experiment with its resolved settings and its own report.
    for p in POINTS {
        assert!(sw.join(p).join("report.md").is_file(), "{p}");
    }
    let toml = std::fs::read_to_string(sw.join("warmup_steps-400/experiment.toml")).unwrap();
    assert!(toml.contains("warmup_steps = 400") && toml.contains("name = \"warmup_steps-400\""), "{toml}");
    let toml = std::fs::read_to_string(sw.join(POINTS[2]).join("experiment.toml")).unwrap();
    assert!(
        toml.contains("[agent.ddpg.noise.ornstein_uhlenbeck]") && toml.contains("warmup_steps = 200"),
        "{toml}"
    );

    // The selection metric: the mean of the last 2 avg_episode_reward records of metrics.csv
    // (column 2), computed here from the file.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sw.join("sweep.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 9);
    for row in rows {
        let (p, arm) = (row["point"].as_str().unwrap(), row["arm"].as_str().unwrap());
        let m = std::fs::read_to_string(sw.join(p).join(arm).join("seed-0/metrics.csv")).unwrap();
        let r: Vec<f64> = m.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
        assert_eq!(r.len(), 2, "records at 1000 and 2000");
        let want = (r[0] + r[1]) / 2.0;
        assert!((row["mean"].as_f64().unwrap() - want).abs() < 1e-9, "{p}/{arm}");
        assert_eq!(row["n"].as_u64(), Some(1));
    }

    // Stopped at step 1500 everywhere, then resumed: the same bytes as the whole run.
    let cfg_b = sweep_config(&b, SWEEP);
    let stopped = run(&cfg_b, &b, &["--stop-at-step", "1500"]);
    assert_eq!(stopped.status.code(), Some(130), "{stopped:?}");
    let refused = run(&cfg_b, &b, &[]);
    assert_eq!(refused.status.code(), Some(2), "{refused:?}");
    let err = String::from_utf8(refused.stderr).unwrap();
    assert!(err.contains("9 unfinished run(s)"), "{err}");
    let resumed = run(&cfg_b, &b, &["--resume"]);
    assert!(resumed.status.success(), "{resumed:?}");
    for p in POINTS {
        for arm in ARMS {
            let (ra, rb) =
                (sw.join(p).join(arm).join("seed-0"), b.join("sw").join(p).join(arm).join("seed-0"));
            assert_eq!(
                without_wall(&ra.join("metrics.csv")),
                without_wall(&rb.join("metrics.csv")),
                "{p}/{arm}"
            );
            assert_eq!(
                std::fs::read(ra.join("generalization.csv")).unwrap(),
                std::fs::read(rb.join("generalization.csv")).unwrap()
            );
        }
    }
    // `artpilot report` rebuilds the sweep report from the files alone.
    let md = std::fs::read(sw.join("sweep.md")).unwrap();
    std::fs::remove_file(sw.join("sweep.md")).unwrap();
    let rep = bin().arg("report").arg(&sw).output().unwrap();
    assert!(rep.status.success(), "{rep:?}");
    assert_eq!(std::fs::read(sw.join("sweep.md")).unwrap(), md);
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn a_single_point_sweep_labels_its_runs_with_the_point() {
    let d = tmp("one-point");
    let config = sweep_config(&d, "[sweep.grid]\n\"agent.warmup_steps\" = [200]\n");
    let out = bin()
        .arg("run")
        .arg(&config)
        .args(["--seeds", "1", "--steps", "1000", "--jobs", "2", "--out"])
        .arg(d.join("out"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    // stderr is not a terminal here, so each finished run is one plain line.
    let err = String::from_utf8(out.stderr).unwrap();
    for arm in ARMS {
        assert!(err.contains(&format!("finished warmup_steps-200/{arm}/seed-0: 1000 steps")), "{err}");
    }
}
