//! Quick wall-clock timing of `update` and `act` (the criterion bench is the root `benches/ddpg.rs`).
//! Arguments: none (both DDPG shapes), `small`, `big`, or `td3` (TD3 at the paper-2d shape).
#![allow(clippy::print_stdout, missing_docs)]
use std::time::Instant;

use ddpg::{Ddpg, DdpgParams};
use rand::RngExt;
use rl_core::{Agent, Mode, Transition};

fn setup(s: usize, a: usize, hidden: Vec<usize>) -> (Ddpg, rl_core::rng::RlRng) {
    let mut rng = rl_core::rng::stream(1, "bench");
    let p = DdpgParams::default().hidden(hidden).replay_capacity(10_000).warmup_steps(0).check().unwrap();
    let mut agent = Ddpg::new(p, s, a, &mut rng).unwrap();
    for _ in 0..2000 {
        let st: Vec<f32> = (0..s).map(|_| rng.random::<f32>()).collect();
        let ac: Vec<f32> = (0..a).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
        let nx: Vec<f32> = (0..s).map(|_| rng.random::<f32>()).collect();
        agent
            .observe(Transition {
                state: &st,
                action: &ac,
                reward: rng.random(),
                next_state: &nx,
                terminated: false,
            })
            .unwrap();
    }
    (agent, rng)
}

/// Nanoseconds this thread has run on a CPU (Linux schedstat), so other load on the machine does
/// not count; 0 where unavailable.
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(0)
}

/// The thin-layer kernel at the shapes of `--example mm`'s thin1/thin3/thin1s (fastest of 20 batches).
fn thin_layers() {
    for (inp, out) in [(600, 1), (600, 3), (64, 1)] {
        let mut m = ddpg::Mlp::new(&[inp, out], &[ddpg::Activation::Linear]).unwrap();
        m.init_uniform(&mut rl_core::rng::stream(0, "w"), 0.1);
        let mut ws = m.workspace(64);
        ws.input_mut(64).iter_mut().enumerate().for_each(|(i, x)| *x = (i as f32 * 0.1).sin());
        let mut best = f64::INFINITY;
        for _ in 0..20 {
            let t = Instant::now();
            for _ in 0..200 {
                m.forward(&mut ws, 64);
                std::hint::black_box(ws.output(64));
            }
            best = best.min(t.elapsed().as_secs_f64() / 200.0);
        }
        let gflops = 2.0 * (inp * out * 64) as f64 / best / 1e9;
        println!("thin layer {inp} -> {out}, batch 64: {:.2} us, {gflops:.1} GFLOP/s", best * 1e6);
    }
}

/// TD3's update at the paper-2d shape, each call timed on its own and split into the critic-only
/// updates and the delayed ones that also train the actor and move the targets.
fn td3_timing(n: usize) {
    let mut rng = rl_core::rng::stream(1, "bench");
    let p = ddpg::Td3Params::default().replay_capacity(10_000).warmup_steps(0).check().unwrap();
    let mut agent = ddpg::Td3::new(p, 10, 1, &mut rng).unwrap();
    for _ in 0..2000 {
        let st: Vec<f32> = (0..10).map(|_| rng.random::<f32>()).collect();
        let ac = [rng.random::<f32>() * 2.0 - 1.0];
        let nx: Vec<f32> = (0..10).map(|_| rng.random::<f32>()).collect();
        let t =
            Transition { state: &st, action: &ac, reward: rng.random(), next_state: &nx, terminated: false };
        agent.observe(t).unwrap();
    }
    for _ in 0..50 {
        agent.update(&mut rng).unwrap();
    }
    let (mut critic_only, mut with_actor) = (Vec::new(), Vec::new());
    let c0 = cpu_ns();
    for _ in 0..n {
        let t = Instant::now();
        let st = agent.update(&mut rng).unwrap().unwrap();
        let us = t.elapsed().as_secs_f64() * 1e6;
        if st.policy_loss.is_some() { with_actor.push(us) } else { critic_only.push(us) }
    }
    let cpu = (cpu_ns() - c0) as f64 / n as f64 / 1e3;
    let mean = (critic_only.iter().sum::<f64>() + with_actor.iter().sum::<f64>()) / n as f64;
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[0], v[v.len() / 10], v[v.len() / 2])
    };
    let (c, w) = (stats(&mut critic_only), stats(&mut with_actor));
    println!(
        "td3 update s10 a1 [64, 64]: wall mean {mean:.1} us, on-CPU mean {cpu:.1} us; critic-only min {:.1} / p10 {:.1} / median {:.1} us; with actor + targets min {:.1} / p10 {:.1} / median {:.1} us",
        c.0, c.1, c.2, w.0, w.1, w.2
    );
}

fn main() {
    thin_layers();
    if std::env::args().nth(1).as_deref() == Some("td3") {
        td3_timing(20000);
        return;
    }
    let which = std::env::args().nth(1).unwrap_or_default();
    for (s, a, h, n) in [(10, 1, vec![64, 64], 20000), (29, 3, vec![300, 600], 300)] {
        if (which == "small" && s != 10) || (which == "big" && s == 10) {
            continue;
        }
        let (mut agent, mut rng) = setup(s, a, h.clone());
        for _ in 0..50 {
            agent.update(&mut rng).unwrap();
        }
        let t = Instant::now();
        let c0 = cpu_ns();
        for _ in 0..n {
            agent.update(&mut rng).unwrap();
        }
        let dt = t.elapsed().as_secs_f64() / n as f64;
        let cpu = (cpu_ns() - c0) as f64 / n as f64 / 1e3;
        // Each call timed on its own: the minimum and the 10th percentile show the quiet moments
        // of a machine shared with other jobs.
        let mut each: Vec<f64> = (0..n)
            .map(|_| {
                let t = Instant::now();
                agent.update(&mut rng).unwrap();
                t.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        each.sort_by(f64::total_cmp);
        println!(
            "update s{s} a{a} {h:?}: wall mean {:.1} us, on-CPU mean {cpu:.1} us, per call min {:.1} / p10 {:.1} / median {:.1} us",
            dt * 1e6,
            each[0],
            each[n / 10],
            each[n / 2]
        );
        if std::env::args().nth(2).is_some() {
            continue;
        }
        let st = vec![0.3f32; s];
        let mut out = vec![0.0; a];
        let t = Instant::now();
        let c0 = cpu_ns();
        for _ in 0..20000 {
            agent.act_into(&st, Mode::Greedy, &mut rng, &mut out).unwrap();
        }
        let cpu = (cpu_ns() - c0) as f64 / 20000.0 / 1e3;
        println!("act: wall {:.2} us, on-CPU {cpu:.2} us", t.elapsed().as_secs_f64() / 20000.0 * 1e6);
    }
}
