//! The whole server group is owned: a launcher script that starts `scr-sim` as a grandchild (like
//! TORCS's `torcs` wrapper starts `torcs-bin`) leaves no process behind on a normal end, a relaunch,
//! an error, an interrupted run, a panic in the caller, or the owner killed with SIGKILL.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::{assert_all_gone, cfg, direct, free_port, launcher, marker, survivors};
use rl_core::Env;
use torcs_link::{Reset, ServerProcess, TorcsEnv, TorcsError, group_alive, port_is_free};

const GONE: Duration = Duration::from_secs(5);

fn episode(env: &mut TorcsEnv) {
    env.reset(None).unwrap();
    for k in 1..=10 {
        let step = env.step(&[0.0, 0.3, -1.0]).unwrap();
        assert!(!step.info.backend_restart);
        assert_eq!(step.truncated, k == 10);
    }
}

#[test]
fn normal_end_ends_the_grandchild_too() {
    let (port, m) = (free_port(), marker("normal"));
    let mut env = TorcsEnv::new(cfg(port, launcher("wait", port, &[], &m)).check().unwrap()).unwrap();
    episode(&mut env);
    let pgid = env.server_pgid().unwrap();
    // The launcher (sh) and scr-sim both run, in one group.
    assert_eq!(survivors(&m).len(), 2, "launcher and scr-sim");
    assert!(group_alive(pgid));
    assert!(!port_is_free(port));
    drop(env);
    // Drop is synchronous: nothing is left right after it.
    assert_all_gone(&m, Some(pgid), port, Duration::ZERO);
}

#[test]
fn a_launcher_that_exits_0_at_once_is_normal() {
    let (port, m) = (free_port(), marker("exit0"));
    let mut env = TorcsEnv::new(cfg(port, launcher("exit", port, &[], &m)).check().unwrap()).unwrap();
    episode(&mut env);
    episode(&mut env);
    let pgid = env.server_pgid().unwrap();
    // Only scr-sim is left of the group; the launcher exited 0, which is no error.
    assert_eq!(survivors(&m).len(), 1);
    assert_eq!(env.launches(), 1);
    drop(env);
    assert_all_gone(&m, Some(pgid), port, Duration::ZERO);
}

#[test]
fn relaunch_ends_the_old_group_and_frees_the_port() {
    // `--on-meta exit` is TORCS 1.3.7 console mode; Reset::Relaunch relaunches every episode.
    let (port, m) = (free_port(), marker("relaunch"));
    for mode in ["wait", "exit"] {
        let c = cfg(port, launcher(mode, port, &["--on-meta", "exit"], &m)).reset(Reset::Relaunch);
        let mut env = TorcsEnv::new(c.check().unwrap()).unwrap();
        let mut groups = Vec::new();
        for _ in 0..3 {
            episode(&mut env);
            let pgid = env.server_pgid().unwrap();
            for old in &groups {
                assert!(!group_alive(*old), "{mode}: old group {old} survived the relaunch");
            }
            groups.push(pgid);
        }
        assert_eq!(env.launches(), 3, "{:?}", env.last_failure());
        assert_eq!(env.server_restarts(), 0, "a planned relaunch is no restart after a failure");
        drop(env);
        assert_all_gone(&m, groups.last().copied(), port, Duration::ZERO);
    }
}

#[test]
fn a_failed_reset_leaves_nothing_behind() {
    // scr-sim listens on another port: identification times out; every attempt's group is ended.
    let (port, other, m) = (free_port(), free_port(), marker("error"));
    let c = cfg(port, launcher("wait", other, &[], &m)).timeouts_ms(300, 300, 300);
    let mut env = TorcsEnv::new(c.check().unwrap()).unwrap();
    let err = env.reset(None).unwrap_err().to_string();
    assert!(err.contains("no ***identified***"), "{err}");
    // The error quotes what the server printed (the launcher and scr-sim's banner).
    assert!(err.contains("server output") && err.contains("scr-sim (test peer, not TORCS)"), "{err}");
    assert_eq!((env.launches(), env.server_restarts(), env.consecutive_failures()), (3, 2, 3));
    assert_all_gone(&m, env.server_pgid(), other, Duration::ZERO);
    drop(env);
}

#[test]
fn an_interrupted_run_drops_the_env_mid_episode() {
    // Ctrl-C / SIGTERM in the runner: it stops stepping and drops the environment mid-episode.
    let (port, m) = (free_port(), marker("interrupt"));
    let mut env = TorcsEnv::new(cfg(port, launcher("wait", port, &[], &m)).check().unwrap()).unwrap();
    env.reset(None).unwrap();
    env.step(&[0.0, 0.3, -1.0]).unwrap();
    let pgid = env.server_pgid().unwrap();
    drop(env);
    assert_all_gone(&m, Some(pgid), port, Duration::ZERO);
}

#[test]
fn a_panic_in_the_caller_ends_the_group() {
    let (port, m) = (free_port(), marker("panic"));
    let (tx, rx) = std::sync::mpsc::channel();
    let l = launcher("wait", port, &[], &m);
    let t = std::thread::spawn(move || {
        let mut env = TorcsEnv::new(cfg(port, l).check().unwrap()).unwrap();
        env.reset(None).unwrap();
        tx.send(env.server_pgid().unwrap()).unwrap();
        panic!("the caller panics mid-episode");
    });
    assert!(t.join().is_err());
    let pgid = rx.recv().unwrap();
    assert_all_gone(&m, Some(pgid), port, Duration::ZERO);
    // And inside catch_unwind on this thread.
    let m2 = marker("catch-unwind");
    let l = launcher("exit", port, &[], &m2);
    let mut pg = None;
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut env = TorcsEnv::new(cfg(port, l).check().unwrap()).unwrap();
        env.reset(None).unwrap();
        pg = env.server_pgid();
        panic!("again");
    }));
    assert!(r.is_err());
    assert_all_gone(&m2, pg, port, Duration::ZERO);
}

/// Not a test of its own: the body of the owner process of `the_owner_killed_by_sigkill…`.
#[test]
#[allow(clippy::print_stdout)]
fn owner_process_helper() {
    let (Ok(port), Ok(m)) = (std::env::var("TL_OWNER_PORT"), std::env::var("TL_OWNER_MARKER")) else {
        return;
    };
    let port: u16 = port.parse().unwrap();
    let mut env = TorcsEnv::new(cfg(port, launcher("wait", port, &[], &m)).check().unwrap()).unwrap();
    env.reset(None).unwrap();
    env.step(&[0.0, 0.3, -1.0]).unwrap();
    println!("PGID {}", env.server_pgid().unwrap());
    std::thread::sleep(Duration::from_secs(60));
    panic!("the owner was not killed");
}

#[test]
fn the_owner_killed_by_sigkill_leaves_no_server() {
    let (port, m) = (free_port(), marker("sigkill"));
    let mut owner = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "owner_process_helper", "--nocapture", "--test-threads=1"])
        .env("TL_OWNER_PORT", port.to_string())
        .env("TL_OWNER_MARKER", &m)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(owner.stdout.take().unwrap()).lines();
    let pgid: i32 = loop {
        let line = lines.next().expect("the owner printed its server's group").unwrap();
        // libtest prints "test owner_process_helper ... " before the test's own output.
        if let Some(at) = line.find("PGID ") {
            break line[at + 5..].trim().parse().unwrap();
        }
    };
    assert!(group_alive(pgid));
    assert_eq!(survivors(&m).len(), 2);
    owner.kill().unwrap(); // SIGKILL: no destructor runs in the owner
    owner.wait().unwrap();
    // The watchdog notices the closed pipe: SIGTERM to the group at once (SIGKILL after 0.5 s).
    let took = assert_all_gone(&m, Some(pgid), port, GONE);
    eprintln!("server group gone {took:?} after the owner's SIGKILL");
}

#[test]
fn server_process_alone_quotes_the_output_of_a_server_that_exits() {
    // scr-sim refuses the flag and exits 2; the launcher still exits 0: the group is empty.
    let (port, m) = (free_port(), marker("exits"));
    let mut p =
        ServerProcess::spawn(&launcher("wait", port, &["--no-such-flag", "x"], &m), Some(port)).unwrap();
    let mut err = None;
    for _ in 0..500 {
        match p.check_alive() {
            Ok(()) => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => {
                err = Some(e);
                break;
            }
        }
    }
    let err = err.expect("the group ends");
    let TorcsError::ServerExited { status, output, .. } = &err else { panic!("{err}") };
    assert!(status.starts_with("exit status: 0"), "{status}");
    assert!(output.contains("unknown option \"--no-such-flag\""), "{output:?}");
    assert!(err.to_string().contains("server output (last"), "{err}");
    assert_all_gone(&m, Some(p.pgid()), port, Duration::ZERO);
}

#[test]
fn the_log_file_gets_the_output_of_every_launch() {
    let (port, m) = (free_port(), marker("log"));
    let dir = std::env::temp_dir().join(format!("torcs-link-log-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("server.log");
    let _ = std::fs::remove_file(&log);
    let mut l = launcher("wait", port, &["--on-meta", "exit"], &m);
    l.log = Some(log.clone());
    let mut env = TorcsEnv::new(cfg(port, l).reset(Reset::Relaunch).check().unwrap()).unwrap();
    episode(&mut env);
    episode(&mut env);
    drop(env);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(text.matches("--- torcs-link: launched /bin/sh").count(), 2, "{text}");
    assert_eq!(text.matches("launcher: starting scr-sim --port").count(), 2, "{text}");
    assert_eq!(text.matches("scr-sim (test peer, not TORCS): alpine-like").count(), 2, "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_busy_port_is_a_typed_error_naming_it() {
    let (port, m) = (free_port(), marker("busy"));
    let holder = std::net::UdpSocket::bind(("127.0.0.1", port)).unwrap();
    let c = cfg(port, direct(port, &[], &m)).max_consecutive_failures(1);
    let err = TorcsEnv::new(c.check().unwrap()).unwrap().reset(None).unwrap_err();
    let text = err.to_string();
    assert!(text.contains(&format!("UDP port {port} is still in use")), "{text}");
    assert!(survivors(&m).is_empty(), "nothing was launched");
    drop(holder);
}

#[test]
fn line_buffering_preloads_libstdbuf_when_installed() {
    let installed = ["/usr/libexec/coreutils/libstdbuf.so", "/usr/lib/coreutils/libstdbuf.so"]
        .iter()
        .any(|p| std::path::Path::new(p).is_file());
    for line_buffered in [true, false] {
        let mut l = torcs_link::LaunchConfig::new(
            "/bin/sh",
            ["-c", "echo \"out=[$_STDBUF_O] preload=[$LD_PRELOAD]\""],
        );
        l.line_buffered = line_buffered;
        let mut p = ServerProcess::spawn(&l, None).unwrap();
        let mut out = None;
        for _ in 0..500 {
            if let Err(TorcsError::ServerExited { output, .. }) = p.check_alive() {
                out = Some(output);
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let out = out.expect("sh exits");
        let on = line_buffered && installed;
        assert_eq!(out.contains("out=[L]"), on, "{out:?}");
        assert_eq!(out.contains("libstdbuf.so]"), on, "{out:?}");
    }
}
