//! Helpers shared by the process tests: a launcher script that starts `scr-sim` as a grandchild,
//! free ports, and a scan of /proc for any process that carries a test's marker.
#![allow(dead_code)]

use std::net::UdpSocket;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use torcs_link::{LaunchConfig, TorcsConfig, group_alive, port_is_free};

/// A UDP port that was free a moment ago (the server binds it), below the kernel's ephemeral range
/// (32768–60999) so that no client socket of a parallel test can take it in between.
pub(crate) fn free_port() -> u16 {
    use std::sync::atomic::{AtomicU32, Ordering};
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let base = 20_000 + (std::process::id() % 400) * 25;
    loop {
        let port = (base + NEXT.fetch_add(1, Ordering::Relaxed) % 10_000) as u16;
        if UdpSocket::bind(("0.0.0.0", port)).is_ok() {
            return port;
        }
    }
}

/// A marker unique to this test process and `tag`, put into the server's environment.
pub(crate) fn marker(tag: &str) -> String {
    format!("{}-{tag}", std::process::id())
}

/// `sh tests/fixtures/launcher.sh MODE --port PORT EXTRA…`: starts scr-sim as a grandchild
/// (`mode` = "wait": the launcher waits for it and exits 0; "exit": it exits 0 at once).
pub(crate) fn launcher(mode: &str, port: u16, extra: &[&str], marker: &str) -> LaunchConfig {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/launcher.sh");
    let mut args: Vec<String> =
        vec![script.display().to_string(), mode.into(), "--port".into(), port.to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    LaunchConfig {
        program: "/bin/sh".into(),
        args,
        env: [
            ("SCR_SIM".to_string(), env!("CARGO_BIN_EXE_scr-sim").to_string()),
            ("TORCS_LINK_TEST_MARKER".to_string(), marker.to_string()),
        ]
        .into(),
        cwd: Some(std::env::temp_dir()),
        log: None,
        line_buffered: true,
    }
}

/// `scr-sim --port PORT EXTRA…` launched directly.
pub(crate) fn direct(port: u16, extra: &[&str], marker: &str) -> LaunchConfig {
    let mut args: Vec<String> = vec!["--port".into(), port.to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    LaunchConfig {
        program: env!("CARGO_BIN_EXE_scr-sim").into(),
        args,
        env: [("TORCS_LINK_TEST_MARKER".to_string(), marker.to_string())].into(),
        cwd: None,
        log: None,
        line_buffered: true,
    }
}

/// A quick config for a launched server on `port`.
pub(crate) fn cfg(port: u16, launch: LaunchConfig) -> TorcsConfig {
    TorcsConfig::default().port(port).launch(Some(launch)).timeouts_ms(3_000, 2_000, 1_000).max_steps(10)
}

/// Live (non-zombie) processes whose environment holds `TORCS_LINK_TEST_MARKER=marker`.
pub(crate) fn survivors(marker: &str) -> Vec<u32> {
    let needle = format!("TORCS_LINK_TEST_MARKER={marker}");
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(env) = std::fs::read(entry.path().join("environ")) else { continue };
        if env.split(|&b| b == 0).any(|kv| kv == needle.as_bytes()) {
            let stat = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
            let state = stat.rsplit(')').next().and_then(|r| r.split_whitespace().next());
            if state != Some("Z") {
                out.push(pid);
            }
        }
    }
    out
}

/// Asserts that nothing of the server remains: no process with the marker, the group (if known)
/// empty, the port free. Waits at most `wait` for it (the watchdog acts asynchronously).
pub(crate) fn assert_all_gone(marker: &str, pgid: Option<i32>, port: u16, wait: Duration) -> Duration {
    let start = Instant::now();
    loop {
        let left = survivors(marker);
        let group = pgid.is_some_and(group_alive);
        let port_free = port_is_free(port);
        if left.is_empty() && !group && port_free {
            return start.elapsed();
        }
        assert!(
            start.elapsed() < wait,
            "after {:?}: survivors {left:?}, group {pgid:?} alive {group}, port {port} free {port_free}",
            start.elapsed()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}
