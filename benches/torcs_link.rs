//! torcs-link: parse + format of one real TORCS 1.3.7 message (docs/DESIGN.md §9 target ≤ 5 µs per step),
//! the parts alone, one simulator step, and one `TorcsEnv` step against the in-process loopback
//! simulator over real UDP (lockstep).
//!
//! `cargo bench --bench torcs_link -- --warm-up-time 1 --measurement-time 3`
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rl_core::Env;
use torcs_link::episode::{map_action, write_observation};
use torcs_link::sim::{SimConfig, TrackShape};
use torcs_link::{Action, Sensors, TorcsConfig, TorcsEnv, parse_sensors, push_action, push_sensors};

/// A real sensor message (transcript-alpine-1.txt, 3.042913 S>C, 600 bytes with its NUL).
const REAL: &[u8] = b"(angle 0.00446811)(curLapTime 9.61)(damage 0)(distFromStart 74.3525)(distRaced 78.3527)(fuel 94)(gear 1)(lastLapTime 0)(opponents 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200)(racePos 1)(rpm 7563.99)(speedX 65.4278)(speedY 0.0115032)(speedZ -0.0016226)(track 5.23492 5.42608 6.06039 7.43652 10.5515 15.4961 20.5692 30.9305 63.2965 200 73.8504 37.9964 25.71 19.5403 13.4265 9.52488 7.79169 6.99548 6.7652)(trackPos 0.127523)(wheelSpinVel 54.9739 54.948 56.036 56.0117)(z 0.34325)(focus -1 -1 -1 -1 -1)\0";

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("torcs_link");
    let mut out = Vec::with_capacity(128);
    let mut obs = [0.0f32; 29];
    group.bench_function(BenchmarkId::new("parse+format", REAL.len()), |b| {
        b.iter(|| {
            let s = parse_sensors(black_box(REAL)).unwrap();
            write_observation(&s, &mut obs);
            let a = map_action(&[obs[0], 0.2, -1.0], &s);
            out.clear();
            push_action(&mut out, &a);
            black_box(out.len())
        })
    });
    group.bench_function(BenchmarkId::new("parse", REAL.len()), |b| {
        b.iter(|| black_box(parse_sensors(black_box(REAL)).unwrap().rpm))
    });
    let a = Action { accel: 0.3, gear: 1, steer: -0.0333, ..Action::default() };
    group.bench_function(BenchmarkId::new("format_action", 70), |b| {
        b.iter(|| {
            out.clear();
            push_action(&mut out, black_box(&a));
            black_box(out.len())
        })
    });
    let s: Sensors = parse_sensors(REAL).unwrap();
    let mut msg = Vec::with_capacity(1024);
    group.bench_function(BenchmarkId::new("format_sensors", REAL.len()), |b| {
        b.iter(|| {
            msg.clear();
            push_sensors(&mut msg, black_box(&s));
            black_box(msg.len())
        })
    });
    for shape in [TrackShape::AlpineLike, TrackShape::Oval] {
        let sim = SimConfig { track: shape, ..SimConfig::default() };
        let cfg = TorcsConfig::default().max_steps(1_000_000).simulator(Some(sim)).check().unwrap();
        let mut env = TorcsEnv::new(cfg).unwrap();
        env.reset(None).unwrap();
        group.bench_function(BenchmarkId::new("env_step_udp_lockstep", shape.name()), |b| {
            b.iter(|| {
                // Gentle throttle, steering to the axis: keeps the car on the track for long.
                let l = env.last_sensors();
                let steer = (l.angle - 0.5 * l.track_pos).clamp(-1.0, 1.0);
                let step = env.step(black_box(&[steer, -0.6, -1.0])).unwrap();
                if step.terminated || step.truncated {
                    env.reset(None).unwrap();
                }
                black_box(step.reward)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
