//! sim2d `step` (move, exact collision test, five ray casts) on the training layout (15 obstacles +
//! 4 borders) and on a 200-obstacle layout; plus the collision test and the sensors alone.
//! docs/DESIGN.md §9 target: `step` on the training layout ≤ 1.5 µs on one core.
//!
//! `cargo bench --bench sim2d -- --warm-up-time 1 --measurement-time 3`
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::Rng;
use rl_core::Env;
use rl_core::rng::stream;
use sim2d::{GeneratorSpec, Jitter, Layout, LayoutSpec, Physics, Pose, Sim2d};

fn layouts() -> Vec<(&'static str, Layout)> {
    vec![
        ("training", Layout::named("training").unwrap()),
        ("200-obstacles", LayoutSpec::Generator(GeneratorSpec::new(7, 200)).build("200-obstacles").unwrap()),
    ]
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim2d");
    for (name, layout) in layouts() {
        // Seeded steering actions in [-1, 1], built outside the timed loop.
        let mut rng = stream(1, "bench");
        let actions: Vec<f32> =
            (0..4096).map(|_| 2.0 * ((rng.next_u32() >> 8) as f32 / 16_777_216.0) - 1.0).collect();
        let mut env = Sim2d::new(layout.clone(), Physics::paper(), Jitter::EVALUATION, stream(2, "env"));
        env.reset(None).unwrap();
        let mut i = 0usize;
        group.bench_function(BenchmarkId::new("step", name), |b| {
            b.iter(|| {
                let a = actions[i & 4095];
                i = i.wrapping_add(1);
                let s = env.step(black_box(&[a])).unwrap();
                if s.terminated || s.truncated {
                    env.reset(None).unwrap();
                }
                black_box(s.reward)
            })
        });
        // Poses spread over the field for the component benches.
        let poses: Vec<Pose> = (0..1024)
            .map(|_| {
                let u = |r: &mut rl_core::rng::RlRng| (r.next_u32() >> 8) as f64 / 16_777_216.0;
                Pose {
                    x: 30.0 + 540.0 * u(&mut rng),
                    y: 30.0 + 540.0 * u(&mut rng),
                    theta: std::f64::consts::TAU * u(&mut rng) - std::f64::consts::PI,
                }
            })
            .collect();
        let world = env.world().clone();
        let mut j = 0usize;
        group.bench_function(BenchmarkId::new("collides", name), |b| {
            b.iter(|| {
                j = j.wrapping_add(1);
                black_box(world.collides(black_box(&poses[j & 1023])))
            })
        });
        let mut out = [0.0f32; 5];
        group.bench_function(BenchmarkId::new("readings", name), |b| {
            b.iter(|| {
                j = j.wrapping_add(1);
                world.readings(black_box(&poses[j & 1023]), 60.0, &mut out);
                black_box(out)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
