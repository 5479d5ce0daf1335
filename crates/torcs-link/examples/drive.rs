//! Drives with a hand-written controller through `TorcsEnv` and prints what happened: by default
//! one episode per loopback-simulator track (a test peer, not TORCS); with `--torcs PREFIX` real
//! TORCS 1.3.7 + scr_server, relaunched per episode, with the time of each relaunch.
//!
//! ```text
//! cargo run --release -p torcs-link --example drive [-- STEPS]
//! cargo run --release -p torcs-link --example drive -- STEPS --torcs /opt/torcs \
//!     [--race configs/torcs/race-alpine-1.xml] [--index 8] [--episodes 3] [--direct] [-t MICROS]
//!     [--block-buffered] [--resend-ms MS]
//! ```
//! `--index k` runs scr_server robot k (UDP 3001 + k); `--direct` launches `torcs-bin` itself
//! instead of the `bin/torcs` wrapper script; `-t` is passed to TORCS (its wait for each answer);
//! `--block-buffered` sets `line_buffered = false`; `--resend-ms` sets `identify_resend_ms`.
#![allow(clippy::print_stdout)]

use std::path::PathBuf;
use std::time::Instant;

use rl_core::Env;
use torcs_link::sim::{SimConfig, TrackShape};
use torcs_link::{Install, Reset, Sensors, TorcsConfig, TorcsEnv, scr_port, write_race_file_for_index};

/// The simulator's controller: steer to the axis; throttle by the free distance ahead (brake when < 40 m).
fn sim_controller(s: &Sensors) -> [f32; 3] {
    let steer = (s.angle - 0.4 * s.track_pos).clamp(-1.0, 1.0);
    let target = (s.track[9] * 2.0).clamp(50.0, 250.0);
    let (accel, brake) = if s.speed_x < target { (1.0, 0.0) } else { (0.0, 0.3) };
    [steer, 2.0 * accel - 1.0, 2.0 * brake - 1.0]
}

/// Real TORCS: steer to the track axis (the SCR SimpleDriver's rule); throttle by the free distance ahead.
fn controller(s: &Sensors) -> [f32; 3] {
    let steer = ((s.angle - 0.5 * s.track_pos) / 0.366).clamp(-1.0, 1.0);
    let ahead = s.track[9];
    let target = (ahead * 1.2).clamp(40.0, 180.0);
    let (accel, brake) = if s.speed_x < target { (0.8, 0.0) } else { (0.0, 0.2) };
    [steer, 2.0 * accel - 1.0, 2.0 * brake - 1.0]
}

/// Runs one episode from a done reset; returns (steps, return, seconds).
fn episode(
    env: &mut TorcsEnv,
    controller: fn(&Sensors) -> [f32; 3],
) -> Result<(u64, f64, f64), Box<dyn std::error::Error>> {
    let start = Instant::now();
    let (mut ret, mut n) = (0.0, 0u64);
    loop {
        let step = env.step(&controller(env.last_sensors()))?;
        ret += step.reward;
        n += 1;
        if step.terminated || step.truncated {
            return Ok((n, ret, start.elapsed().as_secs_f64()));
        }
    }
}

fn simulator(steps: u64) -> Result<(), Box<dyn std::error::Error>> {
    for track in [TrackShape::AlpineLike, TrackShape::RuudskogenLike, TrackShape::Oval] {
        let sim = SimConfig { track, ..SimConfig::default() };
        let cfg = TorcsConfig::default().max_steps(steps).simulator(Some(sim)).check()?;
        let mut env = TorcsEnv::new(cfg)?;
        env.reset(None)?;
        let (n, ret, secs) = episode(&mut env, sim_controller)?;
        let s = env.last_sensors();
        println!(
            "{:<16} steps {n:>5}  end {:?}  return {ret:>10.1}  raced {:>7.1} m  last lap {:.2} s  {:.0} steps/s",
            track.name(),
            env.last_end().unwrap(),
            s.dist_raced,
            s.last_lap_time,
            n as f64 / secs
        );
    }
    Ok(())
}

struct Real {
    prefix: PathBuf,
    race: PathBuf,
    index: u32,
    episodes: u32,
    direct: bool,
    timeout_us: Option<String>,
    line_buffered: bool,
    resend_ms: u64,
}

fn real(steps: u64, r: Real) -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::temp_dir().join(format!("torcs-link-drive-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let stem = r.race.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let race = dir.join(format!("{stem}-{}.xml", r.index));
    write_race_file_for_index(&r.race, r.index, &race)?;
    let install = Install::new(&r.prefix);
    let home = PathBuf::from(std::env::var("HOME").unwrap_or_else(|_| "/root".into()));
    let mut launch = if r.direct {
        install.direct_launch(&race, r.timeout_us.as_deref(), &home)
    } else {
        install.wrapper_launch(&race, r.timeout_us.as_deref())
    };
    launch.log = Some(dir.join("server.log"));
    launch.line_buffered = r.line_buffered;
    let cfg = TorcsConfig::default()
        .port(scr_port(r.index))
        .reset(Reset::Relaunch)
        .launch(Some(launch))
        .max_steps(steps)
        .identify_resend_ms(r.resend_ms)
        .check()?;
    let mut env = TorcsEnv::new(cfg)?;
    let (mut total_steps, mut total_secs) = (0u64, 0.0);
    for e in 0..r.episodes {
        let t0 = Instant::now();
        env.kill_server();
        let killed = t0.elapsed();
        let t1 = Instant::now();
        env.reset(None)?;
        let started = t1.elapsed();
        let (n, ret, secs) = episode(&mut env, controller)?;
        total_steps += n;
        total_secs += secs;
        let s = env.last_sensors();
        println!(
            "{stem} episode {e}: kill {:>5.1} ms  launch+identify+first message {:>6.1} ms  steps {n:>5}  end {:?}  \
             return {ret:>10.1}  raced {:>7.1} m  {:.0} steps/s",
            killed.as_secs_f64() * 1e3,
            started.as_secs_f64() * 1e3,
            env.last_end().unwrap(),
            s.dist_raced,
            n as f64 / secs
        );
    }
    println!(
        "{stem}: {} episodes, {total_steps} steps, {:.0} steps/s over the episodes; launches {}, restarts after failures {}; \
         server log {}",
        r.episodes,
        total_steps as f64 / total_secs,
        env.launches(),
        env.server_restarts(),
        dir.join("server.log").display()
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut steps: u64 = 3_000;
    let mut prefix = None;
    let mut race =
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/torcs/race-alpine-1.xml"));
    let (mut index, mut episodes, mut direct, mut timeout_us, mut line_buffered) = (8, 3, false, None, true);
    let mut resend_ms = TorcsConfig::default().identify_resend_ms;
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--torcs" => prefix = Some(PathBuf::from(value()?)),
            "--race" => race = PathBuf::from(value()?),
            "--index" => index = value()?.parse()?,
            "--episodes" => episodes = value()?.parse()?,
            "-t" => timeout_us = Some(value()?),
            "--direct" => direct = true,
            "--block-buffered" => line_buffered = false,
            "--resend-ms" => resend_ms = value()?.parse()?,
            s => steps = s.parse().map_err(|_| format!("unknown argument {s:?}"))?,
        }
    }
    match prefix {
        None => simulator(steps),
        Some(prefix) => {
            let race = std::fs::canonicalize(&race)?;
            real(steps, Real { prefix, race, index, episodes, direct, timeout_us, line_buffered, resend_ms })
        }
    }
}
