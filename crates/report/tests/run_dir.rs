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
