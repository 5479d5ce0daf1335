//! The root examples as a user runs them: plain error messages (no backtrace), `--help`, and the
//! `cluster` example's input rules.

use std::path::PathBuf;
use std::process::Command;

/// A root example's binary (`cargo test` builds the examples beside the test binaries).
fn example(name: &str) -> Command {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap().join("examples").join(name);
    assert!(dir.exists(), "{} missing: cargo test builds the examples", dir.display());
    Command::new(dir)
}

fn data(name: &str, text: &str) -> PathBuf {
    let d = crate::tmp("examples");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn cluster(path: &std::path::Path) -> std::process::Output {
    example("cluster")
        .args(["--rho", "0.75", "--alpha", "0.001", "--beta", "1"])
        .arg(path)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap()
}

#[test]
fn cluster_accepts_trailing_blank_lines_only() {
    // Two rows, worked by hand: x = 0.1 commits category 0; x = 0.9 matches it with
    // |I ∧ w| / |I| = (0.1 + 0.1) / 1 = 0.2 < 0.75, so it commits category 1.
    let ok = cluster(&data("trailing.csv", "0.1\n0.9\n\n\n"));
    assert!(ok.status.success(), "{ok:?}");
    assert_eq!(String::from_utf8(ok.stdout).unwrap(), "0\n1\n");
    let bad = cluster(&data("middle.csv", "0.1\n\n0.9\n"));
    assert_eq!(bad.status.code(), Some(2), "{bad:?}");
    let err = String::from_utf8(bad.stderr).unwrap();
    assert!(err.contains("line 2: empty line"), "{err}");
    // A plain user error: the message chain alone, no backtrace even with RUST_BACKTRACE=1.
    assert!(!err.contains("Stack backtrace") && !err.contains("stack backtrace"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn render_layouts_has_help() {
    let out = example("render_layouts").arg("--help").output().unwrap();
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8(out.stdout).unwrap().contains("--out DIR"));
    let out = example("render_layouts").arg("--bogus").env("RUST_BACKTRACE", "1").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!String::from_utf8(out.stderr).unwrap().contains("backtrace"));
}
