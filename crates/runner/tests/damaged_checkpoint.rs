//! `artpilot run --resume` with a damaged checkpoint: it says which file is damaged and how, resumes
//! from the previous checkpoint and finishes with the numbers of an uninterrupted run; with no
//! undamaged checkpoint left the run fails with the damage and what to do, and `status` shows it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("artpilot-damaged-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// quick-2d recording every 100 steps (so a stop at 250 leaves checkpoints at 250 and 200).
fn config(dir: &Path) -> PathBuf {
    let quick = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/quick-2d.toml");
    let text = std::fs::read_to_string(quick).unwrap();
    assert!(text.contains("every = 1000"));
    let path = dir.join("quick-2d.toml");
    std::fs::write(&path, text.replacen("every = 1000", "every = 100", 1)).unwrap();
    path
}

fn artpilot(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_artpilot"))
        .arg("run")
        .arg(cfg)
        .args(["--seeds", "1", "--steps", "400", "--jobs", "2", "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn without_wall(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect()
}

fn flip_middle(path: &Path) {
    let mut b = std::fs::read(path).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 0x01;
    std::fs::write(path, b).unwrap();
}

fn status(dir: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_artpilot")).arg("status").arg(dir).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn resume_reports_a_damaged_checkpoint_and_continues_from_the_previous_one() {
    let (a, b) = (tmp("whole"), tmp("part"));
    let cfg = config(&a);
    let whole = artpilot(&cfg, &a, &[]);
    assert!(whole.status.success(), "{whole:?}");
    let stopped = artpilot(&cfg, &b, &["--stop-at-step", "250"]);
    assert_eq!(stopped.status.code(), Some(130), "{stopped:?}");
    let run = b.join("quick-2d/FARTDDPG/seed-0");
    assert!(run.join(runner::PREVIOUS_CHECKPOINT).is_file());
    flip_middle(&run.join(runner::CHECKPOINT));
    let st = status(&b.join("quick-2d"));
    assert!(st.contains("FARTDDPG/seed-0") && st.contains("checkpoint at step 200"), "{st}");
    let resumed = artpilot(&cfg, &b, &["--resume"]);
    assert!(resumed.status.success(), "{resumed:?}");
    let err = String::from_utf8(resumed.stderr).unwrap();
    let note = format!("{}: damaged: checksum mismatch: CRC-32 ", run.join(runner::CHECKPOINT).display());
    assert!(err.contains(&note), "{err}");
    assert!(err.contains("resuming from the checkpoint before it, checkpoint.prev.bin (step 200)"), "{err}");
    for arm in ["DDPG", "FARTDDPG", "curiosity-FARTDDPG"] {
        let (ra, rb) =
            (a.join("quick-2d").join(arm).join("seed-0"), b.join("quick-2d").join(arm).join("seed-0"));
        assert_eq!(without_wall(&ra.join("metrics.csv")), without_wall(&rb.join("metrics.csv")), "{arm}");
        assert_eq!(
            std::fs::read(ra.join("generalization.csv")).unwrap(),
            std::fs::read(rb.join("generalization.csv")).unwrap(),
            "{arm}"
        );
    }
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn with_both_checkpoints_damaged_the_run_fails_saying_what_to_do() {
    let out = tmp("both");
    let cfg = config(&out);
    let stopped = artpilot(&cfg, &out, &["--stop-at-step", "250"]);
    assert_eq!(stopped.status.code(), Some(130), "{stopped:?}");
    let run = out.join("quick-2d/DDPG/seed-0");
    flip_middle(&run.join(runner::CHECKPOINT));
    flip_middle(&run.join(runner::PREVIOUS_CHECKPOINT));
    let resumed = artpilot(&cfg, &out, &["--resume"]);
    assert_eq!(resumed.status.code(), Some(2), "{resumed:?}");
    let err = String::from_utf8(resumed.stderr).unwrap();
    let line = err.lines().find(|l| l.starts_with("failed DDPG/seed-0: ")).unwrap_or_else(|| panic!("{err}"));
    assert!(
        line.contains(&format!("{}: damaged: checksum mismatch", run.join(runner::CHECKPOINT).display())),
        "{line}"
    );
    assert!(line.contains("the checkpoint before it") && line.contains("is damaged too"), "{line}");
    assert!(
        line.ends_with(&format!(
            "delete the run directory {} to train this run again from the start",
            run.display()
        )),
        "{line}"
    );
    // The other runs finished; status shows the failed one with its damage.
    let st = status(&out.join("quick-2d"));
    assert!(st.contains("2 finished") && st.contains("1 failed"), "{st}");
    assert!(st.lines().any(|l| l.contains("DDPG/seed-0") && l.contains("damaged")), "{st}");
    std::fs::remove_dir_all(&out).unwrap();
}
