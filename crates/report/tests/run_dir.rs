//! A run directory's files: the portable plan, result.json, error.txt, invocation.json, and the
//! state of a run as `artpilot status` shows it.

mod common;

use std::path::{Path, PathBuf};

use report::Model;
use report::run_dir::{
    self, Best, CHECKPOINT, ERROR_FILE, Invocation, RESULT_FILE, RUN_INFO, RunPlan, RunResult, RunState,
};

fn plan(dir: PathBuf) -> RunPlan {
    RunPlan {
        arm: 1,
        arm_name: "FART".into(),
        seed: 3,
        steps: 2000,
        every: 500,
        eval_episodes: 2,
        eval_seed: 7,
        generalization_episodes: 1,
        dir,
    }
}

#[test]
fn result_json_holds_the_portable_plan_and_reads_back_with_its_directory() {
    let run = common::tmp("result").join("exp/FART/seed-3");
    std::fs::create_dir_all(&run).unwrap();
    assert_eq!(plan(run.clone()).portable().dir, Path::new("FART/seed-3"));
    assert_eq!(plan(run.clone()).label(), "FART/seed-3");
    assert_eq!(RunResult::read(&run).unwrap(), None, "not finished yet");
    let r = RunResult {
        plan: plan(run.clone()),
        best: Some(Best { step: 1500, reward: 12.5 }),
        final_reward: 10.0,
        wall_seconds: 1.25,
    };
    r.write().unwrap();
    let text = std::fs::read_to_string(run.join(RESULT_FILE)).unwrap();
    assert!(text.contains("\"dir\": \"FART/seed-3\"") && text.ends_with("}\n"), "{text}");
    assert_eq!(RunResult::read(&run).unwrap(), Some(r));
    std::fs::write(run.join(RESULT_FILE), "{\"plan\": 3}").unwrap();
    let e = RunResult::read(&run).unwrap_err().to_string();
    assert!(e.contains("result.json:1:"), "{e}");
}

#[test]
fn the_state_of_a_run_comes_from_its_files() {
    let run = common::tmp("state");
    let state = || run_dir::run_state(&run, |_| Ok::<u64, String>(4000)).unwrap();
    assert_eq!(state(), RunState::NotStarted);
    std::fs::write(run.join(RUN_INFO), "{}").unwrap();
    assert_eq!(state(), RunState::Started);
    // Only the previous checkpoint (a crash between the two renames of a checkpoint write).
    std::fs::write(run.join(run_dir::PREVIOUS_CHECKPOINT), "").unwrap();
    assert!(run_dir::has_checkpoint(&run));
    assert_eq!(state(), RunState::Checkpoint(4000));
    std::fs::write(run.join(CHECKPOINT), "").unwrap();
    assert_eq!(state(), RunState::Checkpoint(4000));
    let inner = std::io::Error::other("disk full");
    let outer = report::ReportError::io("/x/metrics.csv", inner);
    run_dir::write_error(&run, &outer);
    let text = std::fs::read_to_string(run.join(ERROR_FILE)).unwrap();
    assert_eq!(text, "/x/metrics.csv: disk full\ncaused by: disk full\n");
    assert_eq!(state(), RunState::Failed("caused by: disk full".into()));
    run_dir::clear_error(&run).unwrap();
    run_dir::clear_error(&run).unwrap();
    std::fs::write(run.join(RESULT_FILE), "{}").unwrap();
    assert_eq!(state(), RunState::Finished);
    let all = [RunState::Finished, RunState::Checkpoint(1), RunState::NotStarted, RunState::NotStarted];
    assert_eq!(
        run_dir::summary(&all),
        "4 runs: 1 finished, 1 with a checkpoint, 0 failed, 0 started without a checkpoint, 2 not started"
    );
    assert_eq!(RunState::Checkpoint(1).to_string(), "checkpoint at step 1");
}

#[test]
fn a_missing_model_points_at_what_there_is() {
    let run = common::tmp("model");
    std::fs::create_dir_all(run.join("best")).unwrap();
    assert!(run_dir::check_model(&run, Model::Best).is_ok());
    let e = run_dir::check_model(&run, Model::Final).unwrap_err().to_string();
    assert!(e.contains("the run is unfinished") && e.contains("use --model best"), "{e}");
    let e = run_dir::check_run_dir(&run).unwrap_err().to_string();
    assert!(e.contains("is not a run directory (it has no run.json)"), "{e}");
}

#[test]
fn the_resume_command_runs_in_a_shell_as_printed() {
    let inv = Invocation { seeds: Some(1), steps: None };
    let vars = [("ARTPILOT_TORCS".to_string(), "/opt/my torcs".to_string())];
    let program = ["cargo", "run", "--release", "-p", "runner", "--"].map(String::from);
    let cmd =
        inv.resume_command(&vars, &program, Path::new("my configs/it's.toml"), Some(Path::new("/r")), 2);
    // By hand: the value and the config are single-quoted (`'` as `'\''`), nothing else is.
    assert_eq!(
        cmd,
        "ARTPILOT_TORCS='/opt/my torcs' cargo run --release -p runner -- run 'my configs/it'\\''s.toml' \
         --out /r --seeds 1 --jobs 2 --resume"
    );
    let bare = Invocation::default().resume_command(&[], &["artpilot".into()], Path::new("c.toml"), None, 1);
    assert_eq!(bare, "artpilot run c.toml --jobs 1 --resume");
    // Run by sh with a program that prints the variable and its arguments, one per line, from a
    // folder whose name has a space: every word arrives whole.
    let dir = common::tmp("resume").join("a b");
    std::fs::create_dir_all(&dir).unwrap();
    let echo = dir.join("echo args");
    std::fs::write(&echo, "#!/bin/sh\nprintf '%s\\n' \"$ARTPILOT_TORCS\" \"$@\"\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&echo, std::fs::Permissions::from_mode(0o755)).unwrap();
    let program = [echo.display().to_string()];
    let cmd = inv.resume_command(&vars, &program, Path::new("my configs/it's.toml"), Some(&dir), 2);
    let out =
        std::process::Command::new("sh").arg("-c").arg(&cmd).env_remove("ARTPILOT_TORCS").output().unwrap();
    assert!(out.status.success(), "{cmd}: {out:?}");
    let want = format!(
        "/opt/my torcs\nrun\nmy configs/it's.toml\n--out\n{}\n--seeds\n1\n--jobs\n2\n--resume\n",
        dir.display()
    );
    assert_eq!(String::from_utf8(out.stdout).unwrap(), want);
}

#[test]
fn the_program_is_cargo_run_when_the_executable_is_in_a_cargo_target_directory() {
    let ws = common::tmp("program").join("my ws");
    for profile in ["release", "debug", "fast"] {
        std::fs::create_dir_all(ws.join("target").join(profile)).unwrap();
        std::fs::write(ws.join("target").join(profile).join("artpilot"), "").unwrap();
    }
    std::fs::write(ws.join("Cargo.toml"), "[workspace]\n").unwrap();
    let exe = |p: &str| ws.join("target").join(p).join("artpilot");
    let words = |v: &[&str]| v.iter().map(|w| w.to_string()).collect::<Vec<_>>();
    let inside = ws.join("crates/runner");
    // No CACHEDIR.TAG: not a cargo target directory, so the program as invoked.
    assert_eq!(run_dir::program("./artpilot", &exe("release"), &inside, "runner"), ["./artpilot"]);
    std::fs::write(ws.join("target/CACHEDIR.TAG"), "Signature: 8a477f597d28d172789f06886806bc55\n").unwrap();
    let release = run_dir::program("/x/artpilot", &exe("release"), &inside, "runner");
    assert_eq!(release, words(&["cargo", "run", "--release", "-p", "runner", "--"]));
    assert_eq!(
        run_dir::program("a", &exe("debug"), &ws, "runner"),
        words(&["cargo", "run", "-p", "runner", "--"])
    );
    let fast = run_dir::program("a", &exe("fast"), &ws, "runner");
    assert_eq!(fast, words(&["cargo", "run", "--profile", "fast", "-p", "runner", "--"]));
    // From outside the workspace cargo needs the manifest.
    let manifest = ws.join("Cargo.toml").display().to_string();
    let outside = run_dir::program("a", &exe("release"), Path::new("/"), "runner");
    assert_eq!(
        outside,
        words(&["cargo", "run", "--release", "--manifest-path", &manifest, "-p", "runner", "--"])
    );
    // An installed binary elsewhere: as invoked (a name found on PATH stays a name).
    assert_eq!(
        run_dir::program("artpilot", Path::new("/usr/local/bin/artpilot"), &ws, "runner"),
        ["artpilot"]
    );
    // Without a workspace manifest above the target directory: as invoked.
    std::fs::remove_file(ws.join("Cargo.toml")).unwrap();
    assert_eq!(run_dir::program("/x/artpilot", &exe("release"), &inside, "runner"), ["/x/artpilot"]);
}

#[test]
fn invocation_round_trips_and_gives_its_flags() {
    let dir = common::tmp("invocation");
    assert_eq!(Invocation::read(&dir).unwrap(), None);
    let inv = Invocation { seeds: Some(2), steps: None };
    inv.write(&dir).unwrap();
    assert_eq!(Invocation::read(&dir).unwrap(), Some(inv));
    assert_eq!(inv.flags(), ["--seeds", "2"]);
    assert_eq!(Invocation { seeds: Some(1), steps: Some(300) }.flags(), ["--seeds", "1", "--steps", "300"]);
    assert!(Invocation::default().flags().is_empty());
}
