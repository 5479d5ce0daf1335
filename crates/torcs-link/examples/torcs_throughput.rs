//! Real TORCS throughput with each reset strategy, in one process: alpine-1 driven by a simple
//! steering controller, episodes truncated at 200 steps, `--steps` steps with `reset = "meta"`
//! (in-process restarts of a patched TORCS) and then as many with `reset = "relaunch"` (the
//! server's process group ended and launched again per episode).
//!
//! ```text
//! cargo run --release -p torcs-link --example torcs_throughput -- --torcs PREFIX --steps 20000 \
//!     [--race configs/torcs/race-alpine-1.xml] [--index 8] [--direct] [-t MICROS]
//!     [--block-buffered] [--resend-ms MS]
//! ```
//! `-t` defaults to 100000000 (the server waits for every answer, as the configs run it). A reset
//! is timed from the call to `reset` until its first observation; the first reset of each mode (the
//! initial launch) is left out of the median and of steps/s. Steps/s is steps over the wall time
//! of the resets and the steps. With `--memory RESTARTS` it measures torcs-bin's resident memory
//! instead: that many meta restarts of 10-step episodes, the VmRSS printed every 250 restarts, and
//! the growth per restart. Otherwise it prints these lines last:
//! `reset_ms_median[meta]`, `reset_ms_median[relaunch]`, `steps_per_s[meta]`, `steps_per_s[relaunch]`.
#![allow(clippy::print_stdout)]

use std::path::PathBuf;
use std::time::{Duration, Instant};

use rl_core::Env;
use torcs_link::{Install, Reset, Sensors, TorcsConfig, TorcsEnv, scr_port, write_race_file_for_index};

/// Steer to the track axis (the SCR SimpleDriver's rule); throttle by the free distance ahead.
fn controller(s: &Sensors) -> [f32; 3] {
    let steer = ((s.angle - 0.5 * s.track_pos) / 0.366).clamp(-1.0, 1.0);
    let target = (s.track[9] * 1.2).clamp(40.0, 180.0);
    let (accel, brake) = if s.speed_x < target { (0.8, 0.0) } else { (0.0, 0.2) };
    [steer, 2.0 * accel - 1.0, 2.0 * brake - 1.0]
}

/// What one mode measured.
struct Figures {
    resets_ms: Vec<f64>,
    steps: u64,
    step_time: Duration,
    wall: Duration,
    launches: u64,
    failures: u64,
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

fn run(mode: Reset, steps: u64, a: &Args) -> Result<Figures, Box<dyn std::error::Error>> {
    let dir = std::env::temp_dir().join(format!("torcs-throughput-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let race = dir.join(format!("race-{}.xml", a.index));
    write_race_file_for_index(&a.race, a.index, &race)?;
    let install = Install::new(&a.prefix);
    let home = PathBuf::from(std::env::var("HOME").unwrap_or_else(|_| "/root".into()));
    let mut launch = if a.direct {
        install.direct_launch(&race, Some(&a.timeout_us), &home)
    } else {
        install.wrapper_launch(&race, Some(&a.timeout_us))
    };
    launch.log = Some(dir.join(format!("server-{mode:?}.log")));
    launch.line_buffered = a.line_buffered;
    let cfg = TorcsConfig::default()
        .port(scr_port(a.index))
        .reset(mode)
        .launch(Some(launch))
        .max_steps(200)
        .identify_resend_ms(a.resend_ms)
        .check()?;
    let mut env = TorcsEnv::new(cfg)?;
    let mut f = Figures {
        resets_ms: Vec::new(),
        steps: 0,
        step_time: Duration::ZERO,
        wall: Duration::ZERO,
        launches: 0,
        failures: 0,
    };
    let mut first = true;
    while f.steps < steps {
        let t = Instant::now();
        env.reset(None)?;
        let reset = t.elapsed();
        let t = Instant::now();
        let mut n = 0u64;
        loop {
            let step = env.step(&controller(env.last_sensors()))?;
            n += 1;
            if step.terminated || step.truncated {
                break;
            }
        }
        let stepping = t.elapsed();
        if first {
            first = false; // the initial launch: not a reset of a running server
            continue;
        }
        f.resets_ms.push(reset.as_secs_f64() * 1e3);
        f.steps += n;
        f.step_time += stepping;
        f.wall += reset + stepping;
    }
    f.launches = env.launches();
    f.failures = env.server_restarts();
    Ok(f)
}

/// The resident set size of process `pid`, in KiB (Linux `/proc`).
fn rss_kib(pid: u32) -> Result<u64, Box<dyn std::error::Error>> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).ok_or("no VmRSS")?;
    Ok(line.split_whitespace().nth(1).ok_or("bad VmRSS")?.parse()?)
}

/// Meta restarts of 10-step episodes; prints the server's RSS every 250 and the growth per restart.
fn memory(restarts: u64, a: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let race = std::env::temp_dir().join(format!("torcs-memory-{}-race.xml", std::process::id()));
    write_race_file_for_index(&a.race, a.index, &race)?;
    let launch = Install::new(&a.prefix).wrapper_launch(&race, Some(&a.timeout_us));
    let cfg = TorcsConfig::default().port(scr_port(a.index)).launch(Some(launch)).max_steps(10).check()?;
    let mut env = TorcsEnv::new(cfg)?;
    let mut first = None;
    for k in 0..=restarts {
        env.reset(None)?;
        loop {
            let step = env.step(&controller(env.last_sensors()))?;
            if step.terminated || step.truncated {
                break;
            }
        }
        if k % 250 == 0 {
            let pid = env.server_pid().ok_or("no server")?;
            let rss = rss_kib(pid)?;
            let base = *first.get_or_insert(rss);
            println!("restarts {k:>6}  torcs-bin VmRSS {rss:>8} KiB  (+{} KiB)", rss.saturating_sub(base));
            if k == restarts {
                println!(
                    "rss_growth_kib_per_restart: {:.2}  (launches {}, failures {})",
                    rss.saturating_sub(base) as f64 / restarts as f64,
                    env.launches(),
                    env.server_restarts()
                );
            }
        }
    }
    Ok(())
}

struct Args {
    prefix: PathBuf,
    race: PathBuf,
    index: u32,
    direct: bool,
    timeout_us: String,
    line_buffered: bool,
    resend_ms: u64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut it = std::env::args().skip(1);
    let mut steps: u64 = 20_000;
    let mut prefix = None;
    let mut race =
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/torcs/race-alpine-1.xml"));
    let (mut index, mut direct, mut timeout_us, mut line_buffered) =
        (8, false, "100000000".to_string(), true);
    let mut resend_ms = TorcsConfig::default().identify_resend_ms;
    let mut memory_restarts = None;
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--torcs" => prefix = Some(PathBuf::from(value()?)),
            "--steps" => steps = value()?.parse()?,
            "--race" => race = PathBuf::from(value()?),
            "--index" => index = value()?.parse()?,
            "-t" => timeout_us = value()?,
            "--direct" => direct = true,
            "--block-buffered" => line_buffered = false,
            "--resend-ms" => resend_ms = value()?.parse()?,
            "--memory" => memory_restarts = Some(value()?.parse()?),
            s => {
                return Err(format!(
                    "unknown argument {s:?} (see the header of examples/torcs_throughput.rs)"
                )
                .into());
            }
        }
    }
    let prefix =
        prefix.ok_or("--torcs PREFIX is required (a TORCS installed by scripts/install-torcs.sh)")?;
    let install = Install::new(&prefix);
    if let Err(p) = install.check() {
        return Err(install.explain(&p).into());
    }
    let race = std::fs::canonicalize(&race)?;
    let a = Args { prefix, race, index, direct, timeout_us, line_buffered, resend_ms };
    if let Some(n) = memory_restarts {
        return memory(n, &a);
    }
    let mut lines = Vec::new();
    for mode in [Reset::Meta, Reset::Relaunch] {
        let f = run(mode, steps, &a)?;
        let name = format!("{mode:?}").to_lowercase();
        let mut sorted = f.resets_ms.clone();
        sorted.sort_by(f64::total_cmp);
        println!(
            "{name}: {} episodes, {} steps; reset ms median {:.2} (min {:.2}, max {:.2}); step {:.1} µs without resets; \
             {} launches, {} restarts after failures",
            f.resets_ms.len(),
            f.steps,
            median(&f.resets_ms),
            sorted.first().copied().unwrap_or(f64::NAN),
            sorted.last().copied().unwrap_or(f64::NAN),
            f.step_time.as_secs_f64() * 1e6 / f.steps as f64,
            f.launches,
            f.failures
        );
        lines.push((name, median(&f.resets_ms), f.steps as f64 / f.wall.as_secs_f64()));
    }
    for (name, reset, _) in &lines {
        println!("reset_ms_median[{name}]: {reset:.2}");
    }
    for (name, _, sps) in &lines {
        println!("steps_per_s[{name}]: {sps:.0}");
    }
    Ok(())
}
