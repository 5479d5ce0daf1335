//! The client and `TorcsEnv` against the loopback simulator over real UDP on 127.0.0.1 (ephemeral
//! ports, bounded loops, short timeouts).

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use rl_core::{Env, Persist, PersistError};
use torcs_link::sim::{SimConfig, SimHandle, SimMode, TrackShape};
use torcs_link::{
    DEFAULT_ANGLES, EpisodeEnd, IDENTIFIED, RESTART, ScrClient, ServerMessage, TorcsConfig, TorcsEnv,
    TorcsError, format_init, parse_server_message,
};

fn loopback() -> SocketAddr {
    ([127, 0, 0, 1], 0).into()
}

fn quick() -> TorcsConfig {
    TorcsConfig::default().timeouts_ms(2_000, 2_000, 2_000).identify_resend_ms(100)
}

fn sim_env(sim: SimConfig, cfg: TorcsConfig) -> TorcsEnv {
    TorcsEnv::new(cfg.simulator(Some(sim)).check().unwrap()).unwrap()
}

fn no_jitter() -> SimConfig {
    SimConfig { start_jitter: 0.0, start_heading_jitter: 0.0, ..SimConfig::default() }
}

#[test]
fn raw_handshake_bytes_and_restart() {
    let sim = SimHandle::spawn(SimConfig::default(), loopback()).unwrap();
    let sock = UdpSocket::bind(loopback()).unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    sock.connect(sim.addr()).unwrap();
    let init = format_init("SCR", &DEFAULT_ANGLES);
    assert_eq!(init.len(), 72);
    sock.send(&init).unwrap();
    let mut buf = [0u8; 2048];
    let n = sock.recv(&mut buf).unwrap();
    assert_eq!(&buf[..n], IDENTIFIED);
    let n = sock.recv(&mut buf).unwrap();
    assert_eq!(buf[n - 1], 0, "NUL-terminated");
    assert!(buf[..n].starts_with(b"(angle "));
    assert!(matches!(parse_server_message(&buf[..n]).unwrap(), ServerMessage::Sensors(_)));
    sock.send(b"(accel 0.3)(brake 0)(gear 1)(steer 0.0000)(clutch 0)(focus 0)(meta 0)").unwrap();
    let n = sock.recv(&mut buf).unwrap();
    assert!(matches!(parse_server_message(&buf[..n]).unwrap(), ServerMessage::Sensors(_)));
    sock.send(b"(accel 0.3)(brake 0)(gear 1)(steer 0.0000)(clutch 0)(focus 0)(meta 1)").unwrap();
    let n = sock.recv(&mut buf).unwrap();
    assert_eq!(&buf[..n], RESTART);
    let stats = sim.stop().unwrap();
    assert_eq!((stats.races, stats.steps, stats.restarts), (1, 1, 1));
}

#[test]
fn handshake_steps_and_determinism() {
    let run = || {
        let mut env = sim_env(SimConfig { seed: 7, ..SimConfig::default() }, quick());
        let mut obs = env.reset(None).unwrap();
        let spec = env.spec().clone();
        let mut trace = vec![obs.clone()];
        for _ in 0..150 {
            let step = env.step(&[0.0, 1.0, -1.0]).unwrap();
            assert!(!step.terminated && !step.truncated);
            obs = step.obs;
            for (i, &x) in obs.iter().enumerate() {
                assert!(spec.obs_low[i] <= x && x <= spec.obs_high[i], "feature {i} = {x}");
            }
            trace.push(obs.clone());
        }
        (trace, env.last_sensors().clone())
    };
    let (a, last) = run();
    let (b, _) = run();
    assert_eq!(a, b, "lockstep is deterministic");
    // Full throttle for 3 s of race time: ≤ 6 m/s² in first gear, so at most 64.8 km/h; with the
    // second gear's 4.1 m/s² after 42.7 km/h (5,000 rpm) at least ~45 km/h. Gears shift up.
    assert!(last.speed_x > 45.0 && last.speed_x < 64.8 && last.gear >= 2, "{last:?}");
    assert!(last.dist_raced > 15.0 && last.last_lap_time == 0.0);
}

#[test]
fn reward_is_eq15_of_the_received_sensors() {
    let mut env = sim_env(SimConfig { seed: 3, ..SimConfig::default() }, quick());
    env.reset(None).unwrap();
    for k in 0..100 {
        let step = env.step(&[0.05, 0.6, -1.0]).unwrap();
        let s = env.last_sensors();
        let (vx, vy, th, tp) =
            (f64::from(s.speed_x), f64::from(s.speed_y), f64::from(s.angle), f64::from(s.track_pos));
        let want = vx * th.cos() - vy * th.sin() - vx * tp.abs();
        if step.terminated {
            assert_eq!(step.reward, -1.0);
            break;
        }
        assert!((step.reward - want).abs() < 1e-9, "step {k}: {} vs {want}", step.reward);
    }
}

#[test]
fn leaving_the_track_terminates_with_minus_one() {
    let mut env = sim_env(no_jitter(), quick());
    env.reset(None).unwrap();
    for _ in 0..2_000 {
        let step = env.step(&[1.0, 0.5, -1.0]).unwrap();
        if step.terminated {
            assert_eq!(step.reward, -1.0);
            assert!(step.info.collision && !step.truncated);
            let end = env.last_end().unwrap();
            assert!(matches!(end, EpisodeEnd::OffTrack | EpisodeEnd::TurnedAround | EpisodeEnd::Collision));
            if end == EpisodeEnd::OffTrack {
                assert!(env.last_sensors().track_pos.abs() > 1.0);
                assert_eq!(env.last_sensors().track, [-1.0; 19]);
            }
            assert!(matches!(env.step(&[0.0, 0.0, 0.0]), Err(rl_core::EnvError::NotRunning)));
            return;
        }
    }
    panic!("never left the track steering full left");
}

#[test]
fn standing_still_is_stuck_after_the_window() {
    // No throttle: the car never moves, so after exactly 50 steps it has raced 0 < 10 m.
    let mut env = sim_env(no_jitter(), quick().stuck(50, 10.0));
    env.reset(None).unwrap();
    for k in 1..=50 {
        let step = env.step(&[0.0, -1.0, 0.0]).unwrap();
        if k < 50 {
            assert!(!step.terminated, "step {k}");
            assert_eq!(step.reward, 0.0);
        } else {
            assert!(step.terminated && step.info.collision);
            assert_eq!(step.reward, -1.0);
            assert_eq!(env.last_end(), Some(EpisodeEnd::Stuck));
        }
    }
}

#[test]
fn max_steps_truncates_and_meta_restarts_a_new_race() {
    let mut env = sim_env(SimConfig::default(), quick().max_steps(30));
    for episode in 0..3 {
        env.reset(None).unwrap();
        let s = env.last_sensors();
        assert_eq!((s.dist_raced, s.cur_lap_time), (0.0, 0.0), "episode {episode} starts a new race");
        for k in 1..=30 {
            let step = env.step(&[0.0, 0.4, -1.0]).unwrap();
            assert_eq!(step.truncated, k == 30);
            assert!(!step.terminated);
        }
        assert_eq!(env.last_end(), Some(EpisodeEnd::MaxSteps));
    }
    assert_eq!(env.episodes(), 3);
}

#[test]
fn shutdown_truncates_and_the_next_reset_reidentifies() {
    let mut env = sim_env(SimConfig { race_steps: 20, ..SimConfig::default() }, quick());
    for _ in 0..2 {
        let obs = env.reset(None).unwrap();
        let mut last = obs;
        for k in 1..=20 {
            let step = env.step(&[0.0, 0.4, -1.0]).unwrap();
            if k < 20 {
                assert!(!step.truncated);
                last = step.obs;
            } else {
                assert!(step.truncated && !step.terminated && !step.info.collision);
                assert_eq!(step.reward, 0.0);
                assert_eq!(step.obs, last, "no sensors come with ***shutdown***");
            }
        }
        assert_eq!(env.last_end(), Some(EpisodeEnd::Shutdown));
    }
}

#[test]
fn persist_only_between_episodes() {
    let mut env = sim_env(SimConfig::default(), quick().max_steps(2));
    env.reset(None).unwrap();
    let mut buf = Vec::new();
    assert!(matches!(env.save_state(&mut buf), Err(PersistError::NotResumable { .. })));
    env.step(&[0.0, 0.0, 0.0]).unwrap();
    env.step(&[0.0, 0.0, 0.0]).unwrap();
    env.save_state(&mut buf).unwrap();
    let mut other = sim_env(SimConfig::default(), quick().max_steps(2));
    other.load_state(&mut buf.as_slice()).unwrap();
    assert_eq!(other.episodes(), 1);
}

#[test]
fn a_server_that_never_identifies_times_out() {
    let mute = UdpSocket::bind(loopback()).unwrap();
    let port = mute.local_addr().unwrap().port();
    let cfg = quick().port(port).timeouts_ms(400, 400, 400).check().unwrap();
    let mut env = TorcsEnv::new(cfg).unwrap();
    let t = Instant::now();
    let err = env.reset(None).unwrap_err().to_string();
    assert!(t.elapsed() < Duration::from_millis(3_000), "{:?}", t.elapsed());
    assert!(err.contains("identified"), "{err}");
    // It received the identification, resent every 100 ms.
    let mut buf = [0u8; 256];
    mute.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
    let (n, _) = mute.recv_from(&mut buf).unwrap();
    assert_eq!(&buf[..n], format_init("SCR", &DEFAULT_ANGLES).as_slice());
}

#[test]
fn a_dead_port_gives_an_error_in_time() {
    let port = UdpSocket::bind(loopback()).unwrap().local_addr().unwrap().port();
    let cfg = quick().port(port).timeouts_ms(300, 300, 300).check().unwrap();
    let mut env = TorcsEnv::new(cfg).unwrap();
    let t = Instant::now();
    assert!(env.reset(None).is_err());
    assert!(t.elapsed() < Duration::from_millis(3_000), "{:?}", t.elapsed());
}

#[test]
fn a_server_that_hangs_or_dies_mid_episode_truncates_in_time() {
    // Hangs after 5 steps.
    let mut env = sim_env(
        SimConfig { silent_after_steps: Some(5), ..SimConfig::default() },
        quick().timeouts_ms(300, 300, 300),
    );
    let first = env.reset(None).unwrap();
    let t = Instant::now();
    let mut failed = None;
    let mut prev = first;
    for k in 1..=10 {
        let step = env.step(&[0.0, 0.5, -1.0]).unwrap();
        if step.info.backend_restart {
            failed = Some((k, step, prev.clone()));
            break;
        }
        prev = step.obs;
    }
    let (k, step, prev) = failed.expect("a silent server must cut the episode short");
    assert_eq!(k, 5, "sensors stop after the 5th simulated step");
    assert!(step.truncated && !step.terminated && step.reward == 0.0);
    assert_eq!(step.obs, prev, "the last observation is repeated");
    assert_eq!(env.last_end(), Some(EpisodeEnd::ServerFailure));
    assert!(env.last_failure().unwrap().contains("no message from the server"));
    assert!(t.elapsed() < Duration::from_millis(3_000), "{:?}", t.elapsed());
    assert!(matches!(env.step(&[0.0, 0.0, 0.0]), Err(rl_core::EnvError::NotRunning)));

    // Dies: the simulator stops while the client waits.
    let sim = SimHandle::spawn(SimConfig::default(), loopback()).unwrap();
    let mut env =
        TorcsEnv::new(quick().port(sim.port()).timeouts_ms(300, 300, 300).check().unwrap()).unwrap();
    env.reset(None).unwrap();
    env.step(&[0.0, 0.5, -1.0]).unwrap();
    drop(sim);
    let t = Instant::now();
    let step = env.step(&[0.0, 0.5, -1.0]).unwrap();
    assert!(step.truncated && step.info.backend_restart);
    assert!(t.elapsed() < Duration::from_millis(3_000), "{:?}", t.elapsed());
    // Without a launch the reset can only re-identify: with nobody listening it fails after
    // max_consecutive_failures - 1 = 2 more attempts (the failed step counts as the first).
    let t = Instant::now();
    assert!(env.reset(None).is_err());
    assert!(t.elapsed() < Duration::from_millis(3_000), "{:?}", t.elapsed());
    assert_eq!((env.server_restarts(), env.consecutive_failures()), (2, 3));
}

#[test]
fn timed_mode_reuses_controls_and_the_client_answers_only_the_newest() {
    let cfg = SimConfig {
        mode: SimMode::Timed,
        reply_window_ms: 5,
        track: TrackShape::Oval,
        ..SimConfig::default()
    };
    let sim = SimHandle::spawn(cfg, loopback()).unwrap();
    let mut client = ScrClient::connect("127.0.0.1", sim.port()).unwrap();
    let mut alive = || Ok::<(), TorcsError>(());
    client
        .identify("SCR", &DEFAULT_ANGLES, Duration::from_millis(100), Duration::from_secs(2), &mut alive)
        .unwrap();
    // Silence for 200 ms: the server keeps stepping every 5 ms with the last controls.
    std::thread::sleep(Duration::from_millis(200));
    let msg = client.recv_latest(Duration::from_secs(1), &mut alive).unwrap();
    let ServerMessage::Sensors(s) = msg else { panic!("{msg:?}") };
    assert!(client.dropped() >= 3, "dropped {}", client.dropped());
    // The newest message is up to 200 ms / 5 ms = 40 steps of race time in (0.02 s each); on a
    // loaded machine fewer, but more than the 3 drained.
    assert!(s.cur_lap_time > 0.05, "{}", s.cur_lap_time);
    let stats = sim.stop().unwrap();
    assert!(stats.reused_controls >= 3, "{stats:?}");
}

#[test]
fn the_test_track_differs_from_the_training_track() {
    let first_obs = |shape| {
        let mut env = sim_env(SimConfig { track: shape, ..no_jitter() }, quick());
        env.reset(None).unwrap()
    };
    let (a, b) = (first_obs(TrackShape::AlpineLike), first_obs(TrackShape::RuudskogenLike));
    // Both start on the axis: the ±90° sensors see the half widths, 5.5 m and 6 m (obs = m / 200).
    assert!((a[1] - 5.5 / 200.0).abs() < 1e-3 && (a[19] - 5.5 / 200.0).abs() < 1e-3, "{a:?}");
    assert!((b[1] - 6.0 / 200.0).abs() < 1e-3 && (b[19] - 6.0 / 200.0).abs() < 1e-3, "{b:?}");
    assert_ne!(a[1..20], b[1..20]);
}

#[test]
fn timed_mode_consumes_late_replies_fifo_one_per_step() {
    let cfg = SimConfig { mode: SimMode::Timed, reply_window_ms: 300, ..SimConfig::default() };
    let sim = SimHandle::spawn(cfg, loopback()).unwrap();
    let sock = UdpSocket::bind(loopback()).unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    sock.connect(sim.addr()).unwrap();
    sock.send(&format_init("SCR", &DEFAULT_ANGLES)).unwrap();
    let mut buf = [0u8; 2048];
    let mut next = || {
        let n = sock.recv(&mut buf).unwrap();
        match parse_server_message(&buf[..n]).unwrap() {
            ServerMessage::Sensors(s) => Some(s.gear),
            _ => None,
        }
    };
    assert_eq!(next(), None, "***identified***");
    assert_eq!(next(), Some(0), "step 0");
    // No reply within 300 ms: step 1 reuses the last (initial) controls, gear 0.
    assert_eq!(next(), Some(0), "step 1");
    // Two replies at once: consumed in order, one per step.
    sock.send(b"(accel 1)(brake 0)(gear 1)(steer 0.0000)(clutch 0)(focus 0)(meta 0)").unwrap();
    sock.send(b"(accel 0)(brake 0)(gear -1)(steer 0.0000)(clutch 0)(focus 0)(meta 0)").unwrap();
    assert_eq!(next(), Some(1), "step 2 applies the first reply");
    assert_eq!(next(), Some(-1), "step 3 applies the second");
    // Then the window expires again and gear -1 is reused.
    assert_eq!(next(), Some(-1), "step 4 reuses the last controls");
    let stats = sim.stop().unwrap();
    assert!(stats.reused_controls >= 2, "{stats:?}");
}

#[test]
fn reset_seed_and_resume_reproduce_the_start_jitter() {
    let cfg = || quick().max_steps(3);
    let episode = |env: &mut TorcsEnv, seed: Option<u64>| {
        let obs = env.reset(seed).unwrap();
        for _ in 0..3 {
            env.step(&[0.0, 0.0, -1.0]).unwrap();
        }
        obs
    };
    // The same reset seed gives the same start whatever the simulator's own seed.
    let mut a = sim_env(SimConfig { seed: 1, ..SimConfig::default() }, cfg());
    let mut b = sim_env(SimConfig { seed: 2, ..SimConfig::default() }, cfg());
    assert_eq!(episode(&mut a, Some(42)), episode(&mut b, Some(42)));
    assert_ne!(episode(&mut a, None), episode(&mut b, None), "different simulator seeds jitter differently");
    // Uninterrupted: three episodes; resumed: one, checkpoint, a new env continues with two.
    let mut full = sim_env(SimConfig::default(), cfg());
    let starts: Vec<_> = (0..3).map(|_| episode(&mut full, None)).collect();
    let mut first = sim_env(SimConfig::default(), cfg());
    assert_eq!(episode(&mut first, None), starts[0]);
    let mut ckpt = Vec::new();
    first.save_state(&mut ckpt).unwrap();
    let mut resumed = sim_env(SimConfig::default(), cfg());
    resumed.load_state(&mut ckpt.as_slice()).unwrap();
    assert_eq!(episode(&mut resumed, None), starts[1]);
    assert_eq!(episode(&mut resumed, None), starts[2]);
}

#[test]
fn the_simulator_follows_the_restart_handshake_of_a_patched_torcs() {
    let sim = SimHandle::spawn(no_jitter(), loopback()).unwrap();
    let sock = UdpSocket::bind(loopback()).unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    sock.connect(sim.addr()).unwrap();
    let mut buf = [0u8; 2048];
    let mut recv = |sock: &UdpSocket| {
        let n = sock.recv(&mut buf).unwrap();
        parse_server_message(&buf[..n]).unwrap()
    };
    let init = format_init("SCR", &DEFAULT_ANGLES);
    let action = b"(accel 0.5)(brake 0)(gear 1)(steer 0.1000)(clutch 0)(focus 0)(meta 0)";
    sock.send(&init).unwrap();
    assert_eq!(recv(&sock), ServerMessage::Identified);
    let ServerMessage::Sensors(first) = recv(&sock) else { panic!("no first sensors") };
    sock.send(action).unwrap();
    let ServerMessage::Sensors(one) = recv(&sock) else { panic!("no sensors") };
    // A resent SCR(init) in place of an action: ***identified*** again, the same race goes on, and
    // the action that follows is the one applied (one step later, as without the duplicate).
    sock.send(&init).unwrap();
    assert_eq!(recv(&sock), ServerMessage::Identified);
    sock.send(action).unwrap();
    let ServerMessage::Sensors(two) = recv(&sock) else { panic!("no sensors") };
    assert!(two.dist_raced > one.dist_raced && one.dist_raced > first.dist_raced, "{two:?}");
    // meta 1 → ***restart***; a datagram that is not SCR(init) is skipped; one SCR(init) → a new race.
    sock.send(b"(accel 0.5)(brake 0)(gear 1)(steer 0.0000)(clutch 0)(focus 0)(meta 1)").unwrap();
    assert_eq!(recv(&sock), ServerMessage::Restart);
    sock.send(action).unwrap();
    sock.send(&init).unwrap();
    assert_eq!(recv(&sock), ServerMessage::Identified);
    let ServerMessage::Sensors(again) = recv(&sock) else { panic!("no first sensors") };
    assert_eq!(again, first, "the new race starts where the first one did (no jitter)");
    let stats = sim.stop().unwrap();
    assert_eq!((stats.races, stats.steps, stats.restarts, stats.resent_inits), (2, 2, 1, 1));
    assert_eq!(stats.bad_datagrams, 1, "the stale action between ***restart*** and SCR(init)");
}

#[test]
fn a_meta_reset_sends_one_identification() {
    // The env's meta reset against the simulator: meta 1, ***restart***, one SCR(init), no resend
    // (a resend would be counted by the simulator as a resent init or a bad datagram).
    let sim = SimHandle::spawn(no_jitter(), loopback()).unwrap();
    let mut env = TorcsEnv::new(quick().port(sim.port()).max_steps(20).check().unwrap()).unwrap();
    for _ in 0..5 {
        env.reset(None).unwrap();
        while !env.step(&[0.0, 0.2, -1.0]).map(|s| s.terminated || s.truncated).unwrap() {}
    }
    drop(env);
    let stats = sim.stop().unwrap();
    assert_eq!((stats.races, stats.restarts, stats.resent_inits, stats.bad_datagrams), (5, 4, 0, 0));
}
