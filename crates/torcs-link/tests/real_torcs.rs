//! Against a real TORCS 1.3.7 + scr_server installed by `scripts/install-torcs.sh` (with its edits,
//! scripts/torcs-patches/), launched through its `PREFIX/bin/torcs` wrapper script. Every test is
//! `#[ignore = "needs ARTPILOT_TORCS"]`; run them with
//! `ARTPILOT_TORCS=/opt/torcs cargo test --release -p torcs-link --test real_torcs -- --ignored`
//! (with `--ignored` and the variable unset they fail, saying so). The tests take turns on one
//! scr_server robot, index `ARTPILOT_TORCS_INDEX` (default 8: UDP port 3009), and check after each
//! that no process of the server is left.
#![allow(clippy::print_stdout)]

mod common;

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use common::{assert_all_gone, marker, survivors};
use rl_core::Env;
use torcs_link::{
    EpisodeEnd, LaunchConfig, Reset, Sensors, TorcsConfig, TorcsEnv, TorcsError, group_alive,
    race_file_for_index, scr_port,
};

static TURN: Mutex<()> = Mutex::new(());

struct Torcs {
    prefix: PathBuf,
    index: u32,
    dir: PathBuf,
    _turn: MutexGuard<'static, ()>,
}

fn torcs(test: &str) -> Torcs {
    let prefix = std::env::var("ARTPILOT_TORCS").ok().filter(|p| !p.is_empty()).unwrap_or_else(|| {
        panic!(
            "needs ARTPILOT_TORCS: set ARTPILOT_TORCS=PREFIX, a TORCS installed by scripts/install-torcs.sh"
        )
    });
    let turn = TURN.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let index = std::env::var("ARTPILOT_TORCS_INDEX").map_or(8, |v| v.parse().expect("ARTPILOT_TORCS_INDEX"));
    let dir = std::env::temp_dir().join(format!("torcs-link-real-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    Torcs { prefix: PathBuf::from(prefix), index, dir, _turn: turn }
}

impl Torcs {
    fn port(&self) -> u16 {
        scr_port(self.index)
    }

    /// Writes the shipped race file `name`, for this robot index, with `edit` applied.
    fn race(&self, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
        let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name);
        let xml = race_file_for_index(&std::fs::read_to_string(src).unwrap(), self.index).unwrap();
        let path = self.dir.join(name);
        std::fs::write(&path, edit(xml)).unwrap();
        path
    }

    /// `PREFIX/bin/torcs -r RACE EXTRA…`, marked for the survivor scan, logged into the test's dir.
    fn launch(&self, race: &std::path::Path, extra: &[&str], m: &str) -> LaunchConfig {
        let mut args = vec!["-r".to_string(), race.display().to_string()];
        args.extend(extra.iter().map(|s| s.to_string()));
        let mut l = LaunchConfig::new(self.prefix.join("bin/torcs"), args);
        l.env.insert("TORCS_LINK_TEST_MARKER".into(), m.into());
        l.log = Some(self.dir.join("server.log"));
        l
    }

    fn cfg(&self, launch: LaunchConfig, max_steps: u64) -> TorcsConfig {
        TorcsConfig::default()
            .port(self.port())
            .reset(Reset::Relaunch)
            .launch(Some(launch))
            .timeouts_ms(30_000, 5_000, 5_000)
            .max_steps(max_steps)
    }
}

/// The SCR SimpleDriver's steering; throttle by the free distance ahead.
fn drive(s: &Sensors) -> [f32; 3] {
    let steer = ((s.angle - 0.5 * s.track_pos) / 0.366).clamp(-1.0, 1.0);
    let target = (s.track[9] * 1.2).clamp(40.0, 180.0);
    if s.speed_x < target { [steer, 0.6, -1.0] } else { [steer, -1.0, -0.6] }
}

/// torcs-bin processes of group `pgid` (from /proc).
fn torcs_bins(pgid: i32) -> Vec<i32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else { continue };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else { continue };
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else { continue };
        let comm = &stat[open + 1..close];
        let rest: Vec<&str> = stat[close + 1..].split_whitespace().collect();
        // Fields after the command: state, ppid, pgrp.
        if comm == "torcs-bin"
            && rest.get(2).and_then(|p| p.parse::<i32>().ok()) == Some(pgid)
            && rest[0] != "Z"
        {
            out.push(pid);
        }
    }
    out
}

const GONE: Duration = Duration::from_secs(3);

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn identifies_and_drives_1000_steps() {
    let t = torcs("drive");
    let m = marker("real-drive");
    let race = t.race("race-alpine-1.xml", |x| x);
    let mut env = TorcsEnv::new(t.cfg(t.launch(&race, &[], &m), 1000).check().unwrap()).unwrap();
    let start = Instant::now();
    let obs = env.reset(None).unwrap();
    let identified = start.elapsed();
    assert_eq!(obs.len(), 29);
    let pgid = env.server_pgid().unwrap();
    assert_eq!(torcs_bins(pgid).len(), 1, "the wrapper's torcs-bin runs in our group");
    let first = env.last_sensors().clone();
    assert!(first.dist_raced == 0.0 && first.speed_x.abs() < 1.0, "{first:?}");
    let (mut ret, mut n) = (0.0, 0);
    let t0 = Instant::now();
    loop {
        let step = env.step(&drive(env.last_sensors())).unwrap();
        assert!(!step.info.backend_restart);
        ret += step.reward;
        n += 1;
        if step.terminated || step.truncated {
            break;
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    assert_eq!((n, env.last_end()), (1000, Some(EpisodeEnd::MaxSteps)));
    let s = env.last_sensors();
    assert!(s.dist_raced > 100.0 && s.speed_x > 20.0 && ret > 0.0, "{s:?} return {ret}");
    println!("launch+identify {identified:?}; 1000 steps in {secs:.3} s = {:.0} steps/s", 1000.0 / secs);
    drop(env);
    assert_all_gone(&m, Some(pgid), t.port(), GONE);
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn relaunch_per_episode_ends_the_old_torcs() {
    let t = torcs("relaunch");
    let m = marker("real-relaunch");
    let race = t.race("race-alpine-1.xml", |x| x);
    let mut env = TorcsEnv::new(t.cfg(t.launch(&race, &[], &m), 100).check().unwrap()).unwrap();
    let mut groups: Vec<i32> = Vec::new();
    let mut times = Vec::new();
    for _ in 0..4 {
        let t0 = Instant::now();
        env.reset(None).unwrap();
        times.push(t0.elapsed());
        let pgid = env.server_pgid().unwrap();
        for old in &groups {
            assert!(!group_alive(*old) && torcs_bins(*old).is_empty(), "group {old} survived");
        }
        groups.push(pgid);
        for _ in 0..100 {
            assert!(!env.step(&drive(env.last_sensors())).unwrap().info.backend_restart);
        }
        assert_eq!(survivors(&m).len(), 1, "the wrapper execs torcs-bin: one process");
    }
    assert_eq!((env.launches(), env.server_restarts()), (4, 0));
    println!("reset (kill + launch + identify + first message): {times:?}");
    drop(env);
    assert_all_gone(&m, groups.last().copied(), t.port(), GONE);
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn the_race_end_is_a_shutdown_and_the_next_reset_relaunches() {
    let t = torcs("shutdown");
    let m = marker("real-shutdown");
    // One lap of ruudskogen (about 9,300 steps with this driver).
    let race = t.race("race-ruudskogen.xml", |x| {
        x.replace(r#"<attnum name="laps" val="2"/>"#, r#"<attnum name="laps" val="1"/>"#)
    });
    let mut env = TorcsEnv::new(t.cfg(t.launch(&race, &[], &m), 30_000).check().unwrap()).unwrap();
    env.reset(None).unwrap();
    let mut n = 0;
    let last = loop {
        let step = env.step(&drive(env.last_sensors())).unwrap();
        n += 1;
        if step.terminated || step.truncated {
            break step;
        }
    };
    assert_eq!(env.last_end(), Some(EpisodeEnd::Shutdown), "after {n} steps: {:?}", env.last_sensors());
    assert!(last.truncated && !last.info.backend_restart && last.reward == 0.0);
    assert!(env.last_sensors().last_lap_time > 0.0, "{:?}", env.last_sensors());
    println!("race end after {n} steps, lap {:.2} s", env.last_sensors().last_lap_time);
    env.reset(None).unwrap();
    env.step(&drive(env.last_sensors())).unwrap();
    assert_eq!(env.launches(), 2);
    let pgid = env.server_pgid();
    drop(env);
    assert_all_gone(&m, pgid, t.port(), GONE);
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn a_killed_torcs_bin_truncates_and_the_next_reset_works() {
    let t = torcs("killed");
    let m = marker("real-killed");
    let race = t.race("race-alpine-1.xml", |x| x);
    let mut env = TorcsEnv::new(t.cfg(t.launch(&race, &[], &m), 5_000).check().unwrap()).unwrap();
    env.reset(None).unwrap();
    for _ in 0..50 {
        env.step(&drive(env.last_sensors())).unwrap();
    }
    let pgid = env.server_pgid().unwrap();
    let bins = torcs_bins(pgid);
    assert_eq!(bins.len(), 1);
    // SAFETY: kill(2) on the torcs-bin of the group this test launched.
    assert_eq!(unsafe { libc::kill(bins[0], libc::SIGKILL) }, 0);
    let t0 = Instant::now();
    let mut k = 0;
    let step = loop {
        let step = env.step(&drive(env.last_sensors())).unwrap();
        k += 1;
        if step.truncated || step.terminated {
            break step;
        }
    };
    assert!(step.truncated && step.info.backend_restart, "{step:?}");
    assert_eq!(env.last_end(), Some(EpisodeEnd::ServerFailure));
    println!("noticed after {k} step(s), {:?}: {}", t0.elapsed(), env.last_failure().unwrap());
    assert!(!group_alive(pgid));
    env.reset(None).unwrap();
    for _ in 0..50 {
        assert!(!env.step(&drive(env.last_sensors())).unwrap().info.backend_restart);
    }
    assert_eq!((env.launches(), env.server_restarts(), env.consecutive_failures()), (2, 1, 0));
    let pgid = env.server_pgid();
    drop(env);
    assert_all_gone(&m, pgid, t.port(), GONE);
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn a_wrong_race_file_quotes_torcs() {
    let t = torcs("wrong-race");
    let m = marker("real-wrong");
    let missing = t.dir.join("no-such-race.xml");
    let c = t.cfg(t.launch(&missing, &[], &m), 10).max_consecutive_failures(1);
    let err = TorcsEnv::new(c.check().unwrap()).unwrap().reset(None).unwrap_err();
    let text = err.to_string();
    println!("{text}");
    assert!(text.contains(&format!("Could not open file: {}", missing.display())), "{text}");
    let inner = err.source_backend();
    assert!(matches!(inner, Some(TorcsError::ServerExited { .. })), "{inner:?}");
    assert_all_gone(&m, None, t.port(), GONE);
}

/// `err`'s TorcsError, if it is a backend error.
trait SourceBackend {
    fn source_backend(&self) -> Option<&TorcsError>;
}

impl SourceBackend for rl_core::EnvError {
    fn source_backend(&self) -> Option<&TorcsError> {
        match self {
            rl_core::EnvError::Backend(b) => b.downcast_ref::<TorcsError>(),
            _ => None,
        }
    }
}

/// One seeded 2,000-step drive (steer perturbed for the first 200 steps): the observations.
fn seeded_drive(t: &Torcs, extra: &[&str], m: &str) -> Vec<Vec<f32>> {
    let race = t.race("race-alpine-1.xml", |x| x);
    let c = t.cfg(t.launch(&race, extra, m), 2_000).perturb(200, 0.2);
    let mut env = TorcsEnv::new(c.check().unwrap()).unwrap();
    let mut trace = vec![env.reset(Some(42)).unwrap()];
    loop {
        let step = env.step(&drive(env.last_sensors())).unwrap();
        assert!(!step.info.backend_restart);
        trace.push(step.obs);
        if step.terminated || step.truncated {
            return trace;
        }
    }
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn with_a_long_t_the_server_waits_and_runs_repeat_exactly() {
    let t = torcs("determinism");
    let m = marker("real-det");
    // -t is the scr_server's wait for each answer in microseconds (select() timeout; default
    // 10,000): with 1,000 s it never reuses old controls, so the race is a function of the answers.
    let runs: Vec<_> = (0..3).map(|_| seeded_drive(&t, &["-t", "1000000000"], &m)).collect();
    assert_eq!(runs[0].len(), 2_001);
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
    // The perturbation mattered: an unperturbed drive differs.
    let race = t.race("race-alpine-1.xml", |x| x);
    let mut env =
        TorcsEnv::new(t.cfg(t.launch(&race, &["-t", "1000000000"], &m), 300).check().unwrap()).unwrap();
    let mut plain = vec![env.reset(None).unwrap()];
    for _ in 0..300 {
        plain.push(env.step(&drive(env.last_sensors())).unwrap().obs);
    }
    assert_ne!(plain[..301], runs[0][..301]);
    drop(env);
    // Without -t (10 ms per answer) on this loaded machine: reported, not asserted.
    let a = seeded_drive(&t, &[], &m);
    let b = seeded_drive(&t, &[], &m);
    let first_diff = a.iter().zip(&b).position(|(x, y)| x != y);
    println!(
        "default -t: two seeded runs {}",
        match first_diff {
            None => "identical".to_string(),
            Some(k) => format!("differ from step {k}"),
        }
    );
    assert_all_gone(&m, None, t.port(), GONE);
}

/// One episode after a reset with `seed` (steer perturbed for the first 150 steps): the observations.
fn seeded_episode(env: &mut TorcsEnv, seed: u64) -> (Vec<Vec<f32>>, Duration) {
    let t0 = Instant::now();
    let mut trace = vec![env.reset(Some(seed)).unwrap()];
    let reset = t0.elapsed();
    loop {
        let step = env.step(&drive(env.last_sensors())).unwrap();
        assert!(!step.info.backend_restart);
        trace.push(step.obs);
        if step.terminated || step.truncated {
            return (trace, reset);
        }
    }
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn a_meta_restart_stays_in_the_process_and_repeats_a_freshly_launched_race() {
    let t = torcs("meta");
    let m = marker("real-meta");
    let race = t.race("race-alpine-1.xml", |x| x);
    let cfg = |every| {
        t.cfg(t.launch(&race, &["-t", "100000000"], &m), 400)
            .reset(Reset::Meta)
            .relaunch_every(std::num::NonZeroU32::new(every))
            .perturb(150, 0.3)
            .check()
            .unwrap()
    };
    let mut env = TorcsEnv::new(cfg(0)).unwrap();
    let (fresh, _) = seeded_episode(&mut env, 7);
    assert_eq!(fresh.len(), 401);
    let pgid = env.server_pgid().unwrap();
    let bins = torcs_bins(pgid);
    // Into the grass and out: terminated, then a restart of the same process.
    env.reset(None).unwrap();
    let end = loop {
        let step = env.step(&[-0.6, 0.6, -1.0]).unwrap();
        if step.terminated || step.truncated {
            break env.last_end();
        }
    };
    assert_eq!(end, Some(EpisodeEnd::OffTrack));
    let mut times = Vec::new();
    for _ in 0..5 {
        let (trace, reset) = seeded_episode(&mut env, 7);
        assert!(trace == fresh, "a meta-restarted race differs from the freshly launched one");
        times.push(reset);
    }
    assert_eq!((env.launches(), env.server_restarts()), (1, 0));
    assert_eq!(env.server_pgid(), Some(pgid));
    assert_eq!(torcs_bins(pgid), bins, "the same torcs-bin served every race");
    // Another seed perturbs differently.
    assert!(seeded_episode(&mut env, 8).0 != fresh);
    // A new process (what a resumed run starts with) gives the same race again.
    env.kill_server();
    assert!(seeded_episode(&mut env, 7).0 == fresh);
    assert_eq!(env.launches(), 2);
    let pgid = env.server_pgid();
    drop(env);
    // With a relaunch every 2 episodes in between: every race is the same.
    let mut env = TorcsEnv::new(cfg(2)).unwrap();
    for _ in 0..4 {
        assert!(seeded_episode(&mut env, 7).0 == fresh);
    }
    assert_eq!(env.launches(), 2);
    println!("meta resets (meta 1 .. first observation): {times:?}");
    let last = env.server_pgid();
    drop(env);
    assert_all_gone(&m, pgid, t.port(), GONE);
    assert_all_gone(&m, last, t.port(), GONE);
}

#[test]
#[ignore = "needs ARTPILOT_TORCS"]
fn a_crashed_torcs_bin_is_reported_as_a_crash() {
    let t = torcs("crash");
    let m = marker("real-crash");
    // TORCS 1.3.7 segfaults on a race whose track is not installed (check --runnable catches it first).
    let race = t.race("race-alpine-1.xml", |x| x.replace(r#"val="alpine-1""#, r#"val="no-such-track""#));
    let c = t.cfg(t.launch(&race, &[], &m), 10).max_consecutive_failures(1);
    let err = TorcsEnv::new(c.check().unwrap()).unwrap().reset(None).unwrap_err();
    let text = err.to_string();
    println!("{text}");
    // The wrapper execs torcs-bin, so its status is torcs-bin's: killed by SIGSEGV, not "exit status: 0".
    assert!(text.contains("signal: 11"), "{text}");
    assert_all_gone(&m, None, t.port(), GONE);
}
