//! A crash is an event, not the end: a launched server that hangs or is killed mid-episode
//! truncates the episode (`backend_restart`), the next reset relaunches it; counters and their
//! checkpoint; and the seeded steer perturbation.

mod common;

use std::net::UdpSocket;
use std::time::Duration;

use common::{assert_all_gone, cfg, direct, free_port, marker};
use rand::RngExt;
use rl_core::{Env, Persist, PersistError, Step};
use torcs_link::sim::SimConfig;
use torcs_link::{
    EpisodeEnd, IDENTIFIED, Sensors, TorcsConfig, TorcsEnv, format_init, parse_action, push_sensors,
};

/// Steps with a constant action until `backend_restart` (returns that step and its index) or `n`.
fn until_failure(env: &mut TorcsEnv, n: usize) -> Option<(usize, Step, Vec<f32>)> {
    let mut prev_obs = Vec::new();
    for k in 1..=n {
        let step = env.step(&[0.0, 0.4, -1.0]).unwrap();
        if step.info.backend_restart {
            return Some((k, step, prev_obs));
        }
        prev_obs = step.obs.clone();
    }
    None
}

#[test]
fn a_hung_launched_server_truncates_and_the_next_reset_relaunches() {
    let (port, m) = (free_port(), marker("hung"));
    let c = cfg(port, direct(port, &["--silent-after-steps", "5"], &m))
        .max_steps(100)
        .timeouts_ms(3_000, 300, 300);
    let mut env = TorcsEnv::new(c.check().unwrap()).unwrap();
    for episode in 1..=3u64 {
        env.reset(None).unwrap();
        assert_eq!(env.consecutive_failures(), 0);
        let pgid = env.server_pgid().unwrap();
        let (k, step, prev_obs) = until_failure(&mut env, 20).expect("the server hangs");
        // Sensors stop after the 5th simulated step: steps 1–4 are normal, the 5th times out.
        assert_eq!(k, 5);
        assert!(step.truncated && !step.terminated && !step.info.collision);
        assert_eq!(step.reward, 0.0);
        assert_eq!(step.obs, prev_obs, "the last observation is repeated");
        assert_eq!(env.last_end(), Some(EpisodeEnd::ServerFailure));
        assert!(env.last_failure().unwrap().contains("no message from the server"));
        // The hung group is ended at once, not at the next reset.
        assert!(!torcs_link::group_alive(pgid));
        assert_eq!(
            (env.launches(), env.server_restarts(), env.consecutive_failures()),
            (episode, episode - 1, 1)
        );
    }
    env.reset(None).unwrap();
    assert_eq!((env.launches(), env.server_restarts(), env.consecutive_failures()), (4, 3, 0));
    drop(env);
    assert_all_gone(&m, None, port, Duration::ZERO);
}

#[test]
fn a_killed_server_truncates_and_the_next_reset_relaunches() {
    let (port, m) = (free_port(), marker("killed"));
    let c = cfg(port, direct(port, &[], &m)).max_steps(1000).timeouts_ms(3_000, 2_000, 300);
    let mut env = TorcsEnv::new(c.check().unwrap()).unwrap();
    env.reset(None).unwrap();
    for _ in 0..3 {
        assert!(!env.step(&[0.0, 0.4, -1.0]).unwrap().truncated);
    }
    let pid = env.server_pid().unwrap();
    // SAFETY: kill(2) on the pid of the child this test's environment launched.
    assert_eq!(unsafe { libc::kill(pid as i32, libc::SIGKILL) }, 0);
    let step = env.step(&[0.0, 0.4, -1.0]).unwrap();
    assert!(step.truncated && step.info.backend_restart && step.reward == 0.0);
    let why = env.last_failure().unwrap();
    assert!(why.contains("exited") || why.contains("gone"), "{why}");
    env.reset(None).unwrap();
    assert_ne!(env.server_pid(), Some(pid));
    for _ in 0..3 {
        assert!(!env.step(&[0.0, 0.4, -1.0]).unwrap().info.backend_restart);
    }
    assert_eq!((env.launches(), env.server_restarts()), (2, 1));
    drop(env);
    assert_all_gone(&m, None, port, Duration::ZERO);
}

#[test]
fn counters_are_checkpointed_between_episodes() {
    let (port, m) = (free_port(), marker("persist"));
    let c = cfg(port, direct(port, &["--silent-after-steps", "2"], &m))
        .max_steps(100)
        .timeouts_ms(3_000, 200, 200);
    let mut env = TorcsEnv::new(c.clone().check().unwrap()).unwrap();
    env.reset(None).unwrap();
    assert!(until_failure(&mut env, 5).is_some());
    env.reset(None).unwrap();
    assert!(until_failure(&mut env, 5).is_some());
    assert_eq!((env.episodes(), env.server_restarts(), env.consecutive_failures()), (2, 1, 1));
    let mut buf = Vec::new();
    env.save_state(&mut buf).unwrap();
    // Header (8-byte tag + u32 version 2) then five u64: episodes, since launch, races, restarts, failures.
    assert_eq!(&buf[..8], b"TORCSENV");
    assert_eq!(u32::from_le_bytes(buf[8..12].try_into().unwrap()), 2);
    assert_eq!(buf.len(), 12 + 5 * 8);
    drop(env);
    let mut other = TorcsEnv::new(c.check().unwrap()).unwrap();
    other.load_state(&mut buf.as_slice()).unwrap();
    assert_eq!((other.episodes(), other.server_restarts(), other.consecutive_failures()), (2, 1, 1));
    // A version-1 state is refused with a typed error.
    let mut v1 = buf.clone();
    v1[8..12].copy_from_slice(&1u32.to_le_bytes());
    v1.truncate(12 + 3 * 8);
    assert!(matches!(other.load_state(&mut v1.as_slice()), Err(PersistError::Format { .. })));
    drop(other);
    assert_all_gone(&m, None, port, Duration::ZERO);
}

/// A scripted server that records the client's steer commands: identifies, then answers every
/// action with the same sensor message.
fn recording_server(steps: usize) -> (u16, std::thread::JoinHandle<Vec<f32>>) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = sock.local_addr().unwrap().port();
    let t = std::thread::spawn(move || {
        sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut buf = [0u8; 2048];
        let mut msg = Vec::new();
        let s = Sensors {
            track_pos: 0.1,
            speed_x: 50.0,
            dist_raced: 1.0,
            gear: 1,
            rpm: 3000.0,
            ..Sensors::default()
        };
        push_sensors(&mut msg, &s);
        let (n, from) = sock.recv_from(&mut buf).unwrap();
        assert_eq!(&buf[..n], format_init("SCR", &torcs_link::DEFAULT_ANGLES).as_slice());
        sock.send_to(IDENTIFIED, from).unwrap();
        sock.send_to(&msg, from).unwrap();
        let mut steers = Vec::new();
        while steers.len() < steps {
            let (n, from) = sock.recv_from(&mut buf).unwrap();
            if buf[..n].starts_with(b"SCR(init") {
                continue; // a resend that crossed the answer (a loaded machine)
            }
            steers.push(parse_action(&buf[..n]).unwrap().steer);
            sock.send_to(&msg, from).unwrap();
        }
        steers
    });
    (port, t)
}

fn steers_sent(cfg: TorcsConfig, seed: Option<u64>, steer: f32, steps: usize) -> Vec<f32> {
    let (port, server) = recording_server(steps);
    let mut env = TorcsEnv::new(cfg.port(port).max_steps(1000).check().unwrap()).unwrap();
    env.reset(seed).unwrap();
    for _ in 0..steps {
        env.step(&[steer, 0.0, -1.0]).unwrap();
    }
    server.join().unwrap()
}

#[test]
fn the_steer_perturbation_is_seeded_bounded_and_short() {
    let c = TorcsConfig::default().perturb(5, 0.25);
    let a = steers_sent(c.clone(), Some(7), 0.1, 8);
    // The draws, made independently here: U(−0.25, 0.25) from stream(7, "torcs.perturb"), added to
    // 0.1 for the first 5 steps; the server sees them with the client's 4 decimals.
    let mut rng = rl_core::rng::stream(7, "torcs.perturb");
    for (k, &s) in a.iter().enumerate() {
        let want = if k < 5 { 0.1 + rng.random_range(-0.25f32..=0.25) } else { 0.1 };
        assert!((s - want).abs() <= 0.000_05 + 1e-7, "step {k}: sent {s}, expected {want}");
        assert!((s - 0.1).abs() <= 0.25 + 1e-4);
    }
    assert!(a[..5].iter().any(|&s| (s - 0.1).abs() > 1e-3), "perturbed: {a:?}");
    assert_eq!(a, steers_sent(c.clone(), Some(7), 0.1, 8), "same seed, same commands");
    assert_ne!(a, steers_sent(c.clone(), Some(8), 0.1, 8), "another seed, other commands");
    // reset(None) and the default config (off) send the agent's steer unchanged.
    assert_eq!(steers_sent(c, None, 0.1, 8), vec![0.1; 8]);
    assert_eq!(steers_sent(TorcsConfig::default(), Some(7), 0.1, 8), vec![0.1; 8]);
    // The command stays in the SCR range [−1, 1].
    let full = steers_sent(TorcsConfig::default().perturb(20, 1.0), Some(3), 1.0, 20);
    assert!(full.iter().all(|&s| (0.0..=1.0).contains(&s)), "{full:?}");
    assert!(full.contains(&1.0) && full.iter().any(|&s| s < 0.9), "{full:?}");
}

#[test]
fn the_perturbation_changes_a_simulated_drive_reproducibly() {
    let run = |perturb: (u32, f32), seed: Option<u64>| {
        let sim = SimConfig { start_jitter: 0.0, start_heading_jitter: 0.0, ..SimConfig::default() };
        let c = TorcsConfig::default().perturb(perturb.0, perturb.1).max_steps(60).simulator(Some(sim));
        let mut env = TorcsEnv::new(c.check().unwrap()).unwrap();
        env.reset(seed).unwrap();
        let mut trace = Vec::new();
        for _ in 0..60 {
            let s = env.step(&[0.0, 0.6, -1.0]).unwrap();
            trace.push(s.obs);
            if s.terminated || s.truncated {
                break;
            }
        }
        trace
    };
    let off = run((0, 0.0), Some(1));
    assert_eq!(run((30, 0.3), None), off, "reset(None): no perturbation");
    let a = run((30, 0.3), Some(1));
    assert_ne!(a, off);
    assert_eq!(a, run((30, 0.3), Some(1)));
    assert_ne!(a, run((30, 0.3), Some(2)));
}
