//! What a new user meets first, through the `artpilot` binary: layout errors at their own key and
//! line, `eval` and `render` on the wrong directory or model, render formats and folders, and
//! trajectory captions that say what they show.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_artpilot"))
}

fn quick() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/quick-2d.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("artpilot-first-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn line_of(path: &Path, needle: &str) -> usize {
    std::fs::read_to_string(path).unwrap().lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn stderr_of(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn layout_errors_carry_their_own_key_and_line() {
    let d = tmp("layout");
    let text = std::fs::read_to_string(quick()).unwrap();
    let cases = [
        ("layout = \"training\"", "layout = \"trainign\"", "env.sim2d.layout", "unknown layout \"trainign\""),
        (
            "layout = \"training\"",
            "layout = \"generalization\"",
            "env.sim2d.layout",
            "is a family of 10 layouts",
        ),
        (
            "generalization = \"generalization\"",
            "generalization = \"generalization:11\"",
            "env.sim2d.generalization",
            "numbered 1..=10",
        ),
        (
            "generalization = \"generalization\"",
            "generalization = [\"generalization\", \"generalization\"]",
            "env.sim2d.generalization",
            "appears twice",
        ),
    ];
    for (from, to, key, what) in cases {
        let path = d.join("badlayout.toml");
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        let err = stderr_of(bin().arg("check").arg(&path));
        let line = line_of(&path, to);
        assert!(err.contains(&format!("badlayout.toml:{line}:1: key `{key}`")), "{to}: {err}");
        assert!(err.contains(what), "{to}: {err}");
    }
}

/// quick-2d, one seed of 2,000 steps into `out`, stopped at `stop_at` if given.
fn quick_run(out: &Path, stop_at: Option<&str>) -> PathBuf {
    let mut c = bin();
    c.arg("run")
        .arg(quick())
        .args(["--seeds", "1", "--steps", "2000", "--jobs", "2", "--quiet", "--out"])
        .arg(out);
    if let Some(s) = stop_at {
        c.args(["--stop-at-step", s]);
    }
    let o = c.output().unwrap();
    assert_eq!(o.status.code(), Some(if stop_at.is_some() { 130 } else { 0 }), "{o:?}");
    out.join("quick-2d")
}

#[test]
fn eval_and_render_say_what_they_need() {
    let d = tmp("eval");
    let exp = quick_run(&d, None);
    // An experiment directory: a run directory is expected, and the runs are listed.
    let err = stderr_of(bin().arg("eval").arg(&exp));
    assert!(
        err.contains("is an experiment directory, not a run directory: give one of its 3 run(s)"),
        "{err}"
    );
    for arm in ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"] {
        assert!(err.contains(&exp.join(arm).join("seed-0").display().to_string()), "{err}");
    }
    let err = stderr_of(bin().arg("eval").arg(&d));
    assert!(err.contains("give one of its 3 run(s)"), "{err}");
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let err = stderr_of(bin().arg("eval").arg(&empty));
    assert!(err.contains("is not a run directory (it has no run.json)"), "{err}");

    // render: the format comes from the extension; anything else is refused before any work.
    let run = exp.join("FARTDDPG/seed-0");
    for (name, what) in [("x.jpg", "unknown image format .jpg: use .svg or .png"), ("x", "has no extension")]
    {
        let err = stderr_of(bin().arg("render").arg(&run).arg("-o").arg(d.join(name)));
        assert!(err.contains(what), "{name}: {err}");
        assert!(!d.join(name).exists());
    }
    let missing = d.join("no/such/folder/x.png");
    let err = stderr_of(bin().arg("render").arg(&run).arg("-o").arg(&missing));
    assert!(
        err.contains(&format!("the folder {} does not exist", d.join("no/such/folder").display())),
        "{err}"
    );
    assert!(!err.contains("IoError") && !err.contains("Os {"), "{err}");
    // PNG by extension (upper case too): the PNG signature.
    let png = d.join("traj.PNG");
    let ok = bin().arg("render").arg(&run).arg("-o").arg(&png).output().unwrap();
    assert!(ok.status.success(), "{ok:?}");
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    // The caption names the arm, the seed, the model and the layout.
    let svg = d.join("traj.svg");
    let ok = bin()
        .arg("render")
        .arg(&run)
        .arg("-o")
        .arg(&svg)
        .args(["--model", "best", "--layout", "generalization:2", "--seed", "7"])
        .output()
        .unwrap();
    assert!(ok.status.success(), "{ok:?}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("FARTDDPG seed 0, best model, layout generalization:2, episode seed 7:"),
        "caption"
    );
}

#[test]
fn an_unfinished_run_points_at_its_best_model() {
    let d = tmp("unfinished");
    let exp = quick_run(&d, Some("1500"));
    let run = exp.join("DDPG/seed-0");
    assert!(run.join("best").is_dir() && !run.join("final").exists());
    let err = stderr_of(bin().arg("eval").arg(&run));
    assert!(
        err.contains("has no final model: the run is unfinished") && err.contains("use --model best"),
        "{err}"
    );
    let ok = bin().arg("eval").arg(&run).args(["--model", "best", "--episodes", "1"]).output().unwrap();
    assert!(ok.status.success(), "{ok:?}");
}

#[test]
fn status_tells_each_runs_state() {
    let d = tmp("status");
    let exp = quick_run(&d, Some("1500"));
    // One run failed (its error kept beside it), one finished, one stopped with a checkpoint.
    std::fs::write(exp.join("FARTDDPG/seed-0/error.txt"), "FARTDDPG/seed-0: evaluation\ncaused by: boom\n")
        .unwrap();
    let only = || {
        let o = bin()
            .arg("run")
            .arg(quick())
            .args(["--seeds", "1", "--steps", "2000", "--quiet", "--out"])
            .arg(&d)
            .args(["--only", "DDPG/seed-0"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{o:?}");
        String::from_utf8(o.stdout).unwrap().trim().to_string()
    };
    assert_eq!(only(), "DDPG/seed-0: finished");
    assert_eq!(only(), "DDPG/seed-0: already finished");
    let out = bin().arg("status").arg(&exp).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    let line = |label: &str| {
        text.lines().find(|l| l.starts_with(label)).unwrap_or_else(|| panic!("{text}")).to_string()
    };
    assert!(line("DDPG/seed-0 ").ends_with(" finished"), "{text}");
    assert!(line("FARTDDPG/seed-0 ").ends_with(" failed: caused by: boom"), "{text}");
    assert!(line("curiosity-FARTDDPG/seed-0 ").ends_with(" checkpoint at step 1500"), "{text}");
    assert_eq!(
        text.lines().last().unwrap(),
        "3 runs: 1 finished, 1 with a checkpoint, 1 failed, 0 started without a checkpoint, 0 not started"
    );
    let bad = bin().arg("run").arg(quick()).args(["--only", "DDPG/seed-9"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8(bad.stderr).unwrap();
    assert!(err.contains("has no run \"DDPG/seed-9\": --only takes ARM/seed-K, e.g. DDPG/seed-0"), "{err}");
}
