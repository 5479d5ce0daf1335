//! DDPG and TD3 benches (docs/DESIGN.md §9): one DDPG `update` at batch 64 for (state 10, action 1,
//! [64, 64]), (state 29, action 3, [64, 64]: configs/torcs-real.toml) and (state 29, action 3,
//! [300, 600]: the paper's TORCS nets); one TD3 `update` at the paper-2d shape (state 10,
//! action 1, [64, 64], batch 64; the mean over its delay cycle: every 2nd update also trains the
//! actor); `act` at batch 1; the actor forward pass at batch 1 and 64. One thread (`Par::Seq`).
//! Run: `cargo bench --bench ddpg`.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ddpg::{Ddpg, DdpgParams, Td3, Td3Params};
use rand::RngExt;
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, Mode, Transition};

/// A DDPG agent past warm-up with 10,000 random transitions stored and 100 updates done.
fn agent(s: usize, a: usize, hidden: &[usize]) -> (Ddpg, RlRng) {
    let mut rng = stream(1, "bench");
    let p = DdpgParams::default().hidden(hidden.to_vec()).replay_capacity(10_000).warmup_steps(0);
    let mut agent = Ddpg::new(p.check().expect("params"), s, a, &mut rng).expect("agent");
    fill(&mut agent, &mut rng);
    (agent, rng)
}

/// The same for TD3 (default delay 2, smoothing 0.2 / 0.5).
fn td3(s: usize, a: usize, hidden: &[usize]) -> (Td3, RlRng) {
    let mut rng = stream(1, "bench");
    let p = Td3Params::default().hidden(hidden.to_vec()).replay_capacity(10_000).warmup_steps(0);
    let mut agent = Td3::new(p.check().expect("params"), s, a, &mut rng).expect("agent");
    fill(&mut agent, &mut rng);
    (agent, rng)
}

/// Stores 10,000 random transitions and does 100 updates.
fn fill(agent: &mut dyn Agent, rng: &mut RlRng) {
    let (s, a) = (agent.state_dim(), agent.action_dim());
    for _ in 0..10_000 {
        let st: Vec<f32> = (0..s).map(|_| rng.random::<f32>()).collect();
        let ac: Vec<f32> = (0..a).map(|_| 2.0 * rng.random::<f32>() - 1.0).collect();
        let nx: Vec<f32> = (0..s).map(|_| rng.random::<f32>()).collect();
        let t = Transition {
            state: &st,
            action: &ac,
            reward: f64::from(rng.random::<f32>()),
            next_state: &nx,
            terminated: false,
        };
        agent.observe(t).expect("observe");
    }
    for _ in 0..100 {
        agent.update(rng).expect("update");
    }
}

const CASES: [(usize, usize, &[usize]); 3] = [(10, 1, &[64, 64]), (29, 3, &[64, 64]), (29, 3, &[300, 600])];

fn name(s: usize, a: usize, h: &[usize]) -> String {
    format!("s{s}_a{a}_{}", h.iter().map(|x| x.to_string()).collect::<Vec<_>>().join("x"))
}

fn bench_update(c: &mut Criterion) {
    let mut g = c.benchmark_group("update_batch64");
    for (s, a, h) in CASES {
        let (mut agent, mut rng) = agent(s, a, h);
        g.bench_function(BenchmarkId::new("update", name(s, a, h)), |b| {
            b.iter(|| black_box(agent.update(&mut rng).expect("update")))
        });
    }
    let (s, a, h) = CASES[0];
    let (mut agent, mut rng) = td3(s, a, h);
    g.bench_function(BenchmarkId::new("td3_update", name(s, a, h)), |b| {
        b.iter(|| black_box(agent.update(&mut rng).expect("update")))
    });
    g.finish();
}

fn bench_act(c: &mut Criterion) {
    let mut g = c.benchmark_group("act_batch1");
    for (s, a, h) in CASES {
        let (mut agent, mut rng) = agent(s, a, h);
        let state: Vec<f32> = (0..s).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut out = vec![0.0; a];
        for mode in [Mode::Greedy, Mode::Explore] {
            let id = BenchmarkId::new(format!("act_into_{mode:?}"), name(s, a, h));
            g.bench_function(id, |b| {
                b.iter(|| {
                    agent.act_into(black_box(&state), mode, &mut rng, &mut out).expect("act");
                    black_box(&out);
                })
            });
        }
        g.bench_function(BenchmarkId::new("act_trait", name(s, a, h)), |b| {
            b.iter(|| black_box(agent.act(black_box(&state), Mode::Greedy, &mut rng).expect("act")))
        });
    }
    g.finish();
}

fn bench_forward(c: &mut Criterion) {
    let mut g = c.benchmark_group("actor_forward");
    for (s, a, h) in CASES {
        let (agent, mut rng) = agent(s, a, h);
        let actor = agent.actor();
        for batch in [1, 64] {
            let mut ws = actor.workspace(batch);
            for x in ws.input_mut(batch) {
                *x = rng.random();
            }
            g.bench_function(BenchmarkId::new(format!("batch{batch}"), name(s, a, h)), |b| {
                b.iter(|| {
                    actor.forward(&mut ws, batch);
                    black_box(ws.output(batch));
                })
            });
        }
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(30)
}

criterion_group! { name = benches; config = config(); targets = bench_update, bench_act, bench_forward }
criterion_main!(benches);
