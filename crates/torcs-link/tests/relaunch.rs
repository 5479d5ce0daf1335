//! Process control: the `scr-sim` binary as a launched server, killed by handle and relaunched.

use std::num::NonZeroU32;
use std::time::{Duration, Instant};

mod common;

use common::free_port;
use rl_core::Env;
use torcs_link::{LaunchConfig, Reset, TorcsConfig, TorcsEnv};

fn launch(port: u16, extra: &[&str]) -> LaunchConfig {
    let mut args: Vec<String> = vec!["--port".into(), port.to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    LaunchConfig {
        program: env!("CARGO_BIN_EXE_scr-sim").into(),
        args,
        env: [("SCR_SIM_TEST".to_string(), "1".to_string())].into(),
        cwd: Some(std::env::temp_dir()),
        log: None,
        line_buffered: true,
    }
}

fn cfg(port: u16, l: LaunchConfig) -> TorcsConfig {
    TorcsConfig::default()
        .port(port)
        .launch(Some(l))
        .timeouts_ms(3_000, 2_000, 1_000)
        .identify_resend_ms(50)
        .max_steps(10)
}

fn run_episode(env: &mut TorcsEnv) {
    env.reset(None).unwrap();
    for k in 1..=10 {
        let step = env.step(&[0.0, 0.3, -1.0]).unwrap();
        assert_eq!(step.truncated, k == 10);
    }
}

#[test]
fn relaunch_strategy_kills_and_restarts_the_server_every_episode() {
    // TORCS 1.3.7 console mode dies on meta 1: emulate it with --on-meta exit.
    let port = free_port();
    let c = cfg(port, launch(port, &["--on-meta", "exit"])).reset(Reset::Relaunch).check().unwrap();
    let mut env = TorcsEnv::new(c).unwrap();
    let mut pids = Vec::new();
    for _ in 0..3 {
        run_episode(&mut env);
        pids.push(env.server_pid().unwrap());
        assert!(env.last_sensors().dist_raced > 0.0);
    }
    assert_eq!(env.launches(), 3);
    pids.dedup();
    assert_eq!(pids.len(), 3, "a new process every episode");
}

#[test]
fn meta_strategy_relaunches_every_n_episodes() {
    let port = free_port();
    let c = cfg(port, launch(port, &[])).relaunch_every(NonZeroU32::new(2)).check().unwrap();
    let mut env = TorcsEnv::new(c).unwrap();
    for _ in 0..4 {
        run_episode(&mut env);
    }
    // Launched for episode 1, relaunched before episode 3; episodes 2 and 4 used meta 1.
    assert_eq!(env.launches(), 2);
}

#[test]
fn meta_against_a_server_that_dies_on_meta_recovers_by_relaunching() {
    let port = free_port();
    let c = cfg(port, launch(port, &["--on-meta", "exit"])).check().unwrap();
    let mut env = TorcsEnv::new(c).unwrap();
    run_episode(&mut env);
    let t = Instant::now();
    // meta 1 kills the server; the reset notices (exited / gone / no ***restart***), counts one
    // failure, relaunches and identifies.
    run_episode(&mut env);
    assert!(t.elapsed() < Duration::from_millis(4_000), "{:?}", t.elapsed());
    assert_eq!((env.launches(), env.server_restarts(), env.consecutive_failures()), (2, 1, 0));
    let why = env.last_failure().unwrap();
    assert!(why.contains("exited") || why.contains("restart") || why.contains("gone"), "{why}");
    drop(env);
    // With at most one failure in a row, the same reset gives up with the error.
    let c = cfg(port, launch(port, &["--on-meta", "exit"])).max_consecutive_failures(1).check().unwrap();
    let mut env = TorcsEnv::new(c).unwrap();
    run_episode(&mut env);
    let err = env.reset(None).unwrap_err().to_string();
    assert!(err.contains("exited") || err.contains("restart") || err.contains("gone"), "{err}");
    run_episode(&mut env);
    assert_eq!(env.launches(), 2);
}

#[test]
fn a_server_that_exits_at_once_is_reported() {
    let port = free_port();
    let c = cfg(port, launch(port, &["--no-such-flag", "x"])).check().unwrap();
    let mut env = TorcsEnv::new(c).unwrap();
    let t = Instant::now();
    let err = env.reset(None).unwrap_err().to_string();
    assert!(err.contains("exited"), "{err}");
    // The error quotes scr-sim's own complaint (its stderr).
    assert!(err.contains("unknown option \"--no-such-flag\""), "{err}");
    assert!(t.elapsed() < Duration::from_millis(4_000), "{:?}", t.elapsed());
    assert_eq!(env.launches(), 3, "max_consecutive_failures = 3 attempts");
    let c = cfg(port, LaunchConfig { program: "/nonexistent/torcs".into(), ..launch(port, &[]) })
        .check()
        .unwrap();
    let err = TorcsEnv::new(c).unwrap().reset(None).unwrap_err().to_string();
    assert!(err.contains("cannot launch"), "{err}");
}
