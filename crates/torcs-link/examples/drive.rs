//! Drives the loopback simulator (a test peer, not TORCS) with a hand-written controller through
//! `TorcsEnv`, one episode per track, and prints what happened.
//!
//! `cargo run --release -p torcs-link --example drive [-- STEPS]`
#![allow(clippy::print_stdout)]

use rl_core::Env;
use torcs_link::sim::{SimConfig, TrackShape};
use torcs_link::{TorcsConfig, TorcsEnv};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: u64 = std::env::args().nth(1).map_or(Ok(3_000), |s| s.parse())?;
    for track in [TrackShape::AlpineLike, TrackShape::RuudskogenLike, TrackShape::Oval] {
        let sim = SimConfig { track, ..SimConfig::default() };
        let cfg = TorcsConfig::default().max_steps(steps).simulator(Some(sim)).check()?;
        let mut env = TorcsEnv::new(cfg)?;
        env.reset(None)?;
        let start = std::time::Instant::now();
        let (mut ret, mut n) = (0.0, 0u64);
        loop {
            let s = env.last_sensors();
            // Steer to the axis; throttle by the free distance ahead (brake when < 40 m).
            let steer = (s.angle - 0.4 * s.track_pos).clamp(-1.0, 1.0);
            let ahead = s.track[9];
            let target = (ahead * 2.0).clamp(50.0, 250.0);
            let (accel, brake) = if s.speed_x < target { (1.0, 0.0) } else { (0.0, 0.3) };
            let step = env.step(&[steer, 2.0 * accel - 1.0, 2.0 * brake - 1.0])?;
            ret += step.reward;
            n += 1;
            if step.terminated || step.truncated {
                break;
            }
        }
        let s = env.last_sensors();
        println!(
            "{:<16} steps {n:>5}  end {:?}  return {ret:>10.1}  raced {:>7.1} m  last lap {:.2} s  {:.0} steps/s",
            track.name(),
            env.last_end().unwrap(),
            s.dist_raced,
            s.last_lap_time,
            n as f64 / start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
