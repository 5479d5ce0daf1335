//! `scr-sim`: the loopback SCR simulator as a program (a test peer, not TORCS).
use std::net::{SocketAddr, UdpSocket};

use torcs_link::sim::{OnMeta, OnShutdown, SimConfig, SimControl, SimMode, TrackShape, serve};

const USAGE: &str =
    "usage: scr-sim [--host 127.0.0.1] [--port 3001] [--track alpine-like|ruudskogen-like|oval]
              [--mode lockstep|timed] [--reply-window-ms 10] [--race-steps N] [--seed N]
              [--on-meta restart|exit] [--on-shutdown new-race|exit] [--silent-after-steps N]
A loopback SCR server for tests (NOT TORCS): speaks the SCR protocol over a kinematic car.";

fn parse_args(args: &[String]) -> Result<(SocketAddr, SimConfig), String> {
    let mut cfg = SimConfig::default();
    let mut host = "127.0.0.1".to_string();
    let mut port: u16 = 3001;
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        if flag == "--help" || flag == "-h" {
            return Err(USAGE.into());
        }
        let value = it.next().ok_or_else(|| format!("{flag} needs a value\n{USAGE}"))?;
        let num = |v: &str| v.parse::<u64>().map_err(|_| format!("{flag}: {v:?} is not a number"));
        match flag.as_str() {
            "--host" => host = value.clone(),
            "--port" => port = value.parse().map_err(|_| format!("--port: {value:?} is not a port"))?,
            "--track" => {
                cfg.track =
                    TrackShape::from_name(value).ok_or_else(|| format!("--track: unknown {value:?}"))?
            }
            "--mode" => {
                cfg.mode = match value.as_str() {
                    "lockstep" => SimMode::Lockstep,
                    "timed" => SimMode::Timed,
                    _ => return Err(format!("--mode: {value:?} is not lockstep or timed")),
                }
            }
            "--reply-window-ms" => cfg.reply_window_ms = num(value)?,
            "--race-steps" => cfg.race_steps = num(value)?,
            "--seed" => cfg.seed = num(value)?,
            "--silent-after-steps" => cfg.silent_after_steps = Some(num(value)?),
            "--on-meta" => {
                cfg.on_meta = match value.as_str() {
                    "restart" => OnMeta::Restart,
                    "exit" => OnMeta::Exit,
                    _ => return Err(format!("--on-meta: {value:?} is not restart or exit")),
                }
            }
            "--on-shutdown" => {
                cfg.on_shutdown = match value.as_str() {
                    "new-race" => OnShutdown::NewRace,
                    "exit" => OnShutdown::Exit,
                    _ => return Err(format!("--on-shutdown: {value:?} is not new-race or exit")),
                }
            }
            other => return Err(format!("unknown option {other:?}\n{USAGE}")),
        }
    }
    cfg.check().map_err(|e| e.to_string())?;
    let addr = format!("{host}:{port}").parse().map_err(|_| format!("bad address {host}:{port}"))?;
    Ok((addr, cfg))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (addr, cfg) = match parse_args(&args) {
        Ok(v) => v,
        Err(msg) => {
            eprintln!("{msg}");
            std::process::exit(2);
        }
    };
    let socket = match UdpSocket::bind(addr) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("scr-sim: cannot bind {addr}: {e}");
            std::process::exit(1);
        }
    };
    eprintln!("scr-sim (test peer, not TORCS): {} on {addr}, {:?} mode", cfg.track.name(), cfg.mode);
    let control = SimControl::new();
    match serve(&cfg, &socket, &control) {
        Ok(stats) => eprintln!("scr-sim: done: {stats:?}"),
        Err(e) => {
            eprintln!("scr-sim: {e}");
            std::process::exit(1);
        }
    }
}
