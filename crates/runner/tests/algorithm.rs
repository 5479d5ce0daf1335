//! Algorithm 1 and the record logic against small fakes with hand-known numbers.

#[path = "support/fakes.rs"]
mod fakes;

use std::sync::atomic::AtomicBool;

use fakes::*;

use runner::{Run, RunPlan};

fn plan(dir: &std::path::Path, arm: usize, steps: u64, every: u64) -> RunPlan {
    RunPlan {
        arm,
        arm_name: format!("arm{arm}"),
        seed: 7,
        steps,
        every,
        eval_episodes: 2,
        eval_seed: 100,
        generalization_episodes: 1,
        dir: dir.to_path_buf(),
    }
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("runner-unit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn algorithm1_feeds_prototypes_and_shaped_rewards() {
    let log = Log::default();
    let f = FakeFactory { log: log.clone(), kinds: vec![Kind::Curious] };
    let dir = tmp("alg1");
    // Episode: obs x_t = 2t (bounds [0, 10]: t ≥ 6 clips), collision when t reaches 7 → 7 steps.
    let mut run = Run::new(plan(&dir, 0, 7, 7), &f).unwrap();
    let stop = AtomicBool::new(false);
    run.train(&stop, None, &|_| {}).unwrap();
    let t = log.transitions.lock().unwrap().clone();
    assert_eq!(t.len(), 7);
    for (k, tr) in t.iter().enumerate() {
        // State = prototype of the category of x_k/10 (Grid: category = floor(4u), prototype
        // (c/4, 1 − c/4)); next state the same for x_{k+1}.
        let proto = |step: usize| {
            let u = ((2 * step) as f32 / 10.0).min(1.0);
            let c = (u * 4.0).floor().min(3.0);
            vec![c / 4.0, 1.0 - c / 4.0]
        };
        assert_eq!(tr.state, proto(k), "transition {k}");
        assert_eq!(tr.next_state, proto(k + 1), "transition {k}");
        // Shaped reward (eq. 11): P_J = 0.5 → 0.5·r_ext + 0.5·‖I − w_J‖ with I = (u, 1 − u).
        let u = ((2 * (k + 1)) as f32 / 10.0).min(1.0);
        let w = proto(k + 1);
        let c = (((u - w[0]) as f64).powi(2) + ((1.0 - u - w[1]) as f64).powi(2)).sqrt();
        let ext = if k == 6 { 0.0 } else { 1.0 };
        assert!((tr.reward - (0.5 * ext + 0.5 * c)).abs() < 1e-6, "reward {k}: {}", tr.reward);
        assert_eq!(tr.terminated, k == 6);
    }
    // Learning: 8 training observations (reset + 7 steps); evaluation only classifies.
    assert_eq!(*log.learns.lock().unwrap(), 8);
    assert!(*log.classifies.lock().unwrap() > 0);
    let rows = run.rows().to_vec();
    assert_eq!(rows.len(), 1);
    // Clipped: x = 12, 14 (t = 6, 7) exceed the bound 10 → 2 features.
    assert_eq!(rows[0].obs_clipped, 2);
    assert_eq!(rows[0].episodes, 1);
    // Updates from the 3rd observe on: q_loss = mean of 1..=5 = 3, policy_loss = −3.
    assert_eq!(rows[0].q_loss, Some(3.0));
    assert_eq!(rows[0].policy_loss, Some(-3.0));
    // Evaluation: greedy episodes of the fake env last 7 steps with reward 1 each but the last.
    assert_eq!(rows[0].avg_episode_reward, 6.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn match_value_outside_unit_interval_is_an_error_even_by_one_ulp() {
    // Clusterers guarantee P_J ∈ [0, 1] (fuzzy-art clamps and counts f32 rounding); a clusterer that
    // breaks the contract stops the run with the shaper's error, however small the excess.
    let stop = AtomicBool::new(false);
    for p in [1.0 + f32::EPSILON, 1.01, -0.01] {
        let dir = tmp("pj");
        let log = Log::default();
        *log.match_value.lock().unwrap() = Some(p);
        let f = FakeFactory { log, kinds: vec![Kind::Curious] };
        let mut run = Run::new(plan(&dir, 0, 7, 7), &f).unwrap();
        let e = run.train(&stop, None, &|_| {}).expect_err("P_J outside [0, 1] is refused").to_string();
        assert!(e.contains("[0, 1]"), "{p}: {e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn plain_arm_uses_normalised_observation_and_external_reward() {
    let log = Log::default();
    let f = FakeFactory { log: log.clone(), kinds: vec![Kind::Plain] };
    let dir = tmp("plain");
    let mut run = Run::new(plan(&dir, 0, 3, 10), &f).unwrap();
    run.train(&AtomicBool::new(false), None, &|_| {}).unwrap();
    let t = log.transitions.lock().unwrap().clone();
    assert_eq!(t.iter().map(|t| t.state[0]).collect::<Vec<_>>(), vec![0.0, 0.2, 0.4]);
    assert!(t.iter().all(|t| t.reward == 1.0));
    // No updates before the 3rd observe → one update (q 1) in this record.
    assert_eq!(run.rows()[0].q_loss, Some(1.0));
    assert_eq!(*log.learns.lock().unwrap(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn losses_blank_without_updates() {
    let log = Log::default();
    let f = FakeFactory { log, kinds: vec![Kind::Plain] };
    let dir = tmp("blank");
    let mut run = Run::new(plan(&dir, 0, 2, 1), &f).unwrap();
    run.train(&AtomicBool::new(false), None, &|_| {}).unwrap();
    assert_eq!(run.rows()[0].q_loss, None);
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let first = text.lines().nth(1).unwrap();
    assert!(first.starts_with("1,6,,,0,0,0,"), "{first}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn interrupted_and_resumed_equals_uninterrupted() {
    let f = FakeFactory { log: Log::default(), kinds: vec![Kind::Curious] };
    let (a, b) = (tmp("resume-a"), tmp("resume-b"));
    let mut whole = Run::new(plan(&a, 0, 40, 10), &f).unwrap();
    whole.train(&AtomicBool::new(false), None, &|_| {}).unwrap();
    let mut part = Run::new(plan(&b, 0, 40, 10), &f).unwrap();
    // Stop mid-episode (step 23) and resume from the checkpoint in a fresh Run.
    assert_eq!(part.train(&AtomicBool::new(false), Some(23), &|_| {}).unwrap(), runner::Outcome::Interrupted);
    drop(part);
    let mut resumed = Run::resume(plan(&b, 0, 40, 10), &f).unwrap();
    assert_eq!(resumed.step(), 23);
    resumed.train(&AtomicBool::new(false), None, &|_| {}).unwrap();
    let strip = |rows: &[runner::metrics::MetricsRow]| {
        rows.iter()
            .map(|r| runner::metrics::MetricsRow { wall_seconds: 0.0, ..r.clone() })
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(whole.rows()), strip(resumed.rows()));
    assert_eq!(whole.rows().len(), 4);
    // A different plan is refused.
    assert!(Run::resume(plan(&b, 0, 50, 10), &f).is_err());
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn delayed_policy_loss_and_extra_losses_are_averaged_per_record() {
    let log = Log::default();
    *log.delayed.lock().unwrap() = true;
    let f = FakeFactory { log, kinds: vec![Kind::Plain] };
    let dir = tmp("td3like");
    // Records at steps 4 and 7; update k happens at observe k + 2, so k = 1, 2 before the first
    // record and k = 3, 4, 5 before the second. policy_loss only on k = 2 and 4; q2_loss = 10k.
    let mut run = Run::new(plan(&dir, 0, 7, 4), &f).unwrap();
    run.train(&AtomicBool::new(false), None, &|_| {}).unwrap();
    let r = run.rows();
    assert_eq!((r[0].q_loss, r[0].policy_loss), (Some(1.5), Some(-2.0)));
    assert_eq!((r[1].q_loss, r[1].policy_loss), (Some(4.0), Some(-4.0)));
    let text = std::fs::read_to_string(dir.join("extra_losses.csv")).unwrap();
    assert_eq!(text, "step,loss,mean\n4,q2_loss,15\n7,q2_loss,40\n");
    // A plain agent reports no extras: no file.
    let plain = tmp("noextra");
    let f = FakeFactory { log: Log::default(), kinds: vec![Kind::Plain] };
    Run::new(plan(&plain, 0, 7, 4), &f).unwrap().train(&AtomicBool::new(false), None, &|_| {}).unwrap();
    assert!(!plain.join("extra_losses.csv").exists());
    for d in [dir, plain] {
        std::fs::remove_dir_all(&d).unwrap();
    }
}
