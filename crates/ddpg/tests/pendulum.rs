//! Learning proof: DDPG on Pendulum-v1 (a shorter version of the root example `pendulum`).

mod support;

use rl_core::{Env, Real};
use support::pendulum::*;

#[test]
fn dynamics_match_gym_pendulum_v1() {
    let mut env = Pendulum::new(0);
    env.set_state(0.5, -1.0);
    let step = env.step(&[0.25]).unwrap();
    // u = 0.5; cost = 0.25 + 0.1·1 + 0.001·0.25; θ̇' = −1 + (15 sin 0.5 + 3·0.5)·0.05; θ' = 0.5 + θ̇'·0.05.
    let thdot = -1.0 + (15.0 * 0.5f64.sin() + 1.5) * 0.05;
    let th = 0.5 + thdot * 0.05;
    assert!((step.reward - -(0.25 + 0.1 + 0.000_25)).abs() < 1e-12);
    assert_eq!(env.state(), (th, thdot));
    assert_eq!(step.obs, vec![th.cos() as Real, th.sin() as Real, thdot as Real]);
    // Speed clips at 8; angle cost uses θ normalised into [−π, π).
    env.set_state(3.0 * std::f64::consts::PI, 7.9);
    let step = env.step(&[1.0]).unwrap();
    assert_eq!(env.state().1, 8.0);
    assert!((step.reward - -(std::f64::consts::PI.powi(2) + 0.1 * 7.9 * 7.9 + 0.004)).abs() < 1e-9);
    // 200 steps, then truncated (never terminated).
    env.reset(Some(3)).unwrap();
    for k in 1..=200 {
        let s = env.step(&[0.0]).unwrap();
        assert!(!s.terminated);
        assert_eq!(s.truncated, k == 200);
    }
    assert!(env.step(&[0.0]).is_err());
}

#[test]
fn ddpg_learns_to_swing_up_the_pendulum() {
    let params = example_params().check().unwrap();
    // The untrained policy (μ ≈ 0: no torque) scores about −1,200 on the same evaluation episodes.
    let mut fresh = ddpg::Ddpg::new(params.clone(), 3, 1, &mut rl_core::rng::stream(0, "ddpg.init")).unwrap();
    let untrained = evaluate(&mut fresh, 10, 1_000_000);
    assert!(untrained < -700.0, "untrained {untrained}");
    // 8,000 steps (40 episodes): seed 0 reaches about −150 (seeds 1, 2: −172, −156).
    let r = train(params, 8_000, 0, 10);
    assert!(r.avg_episode_reward > -400.0, "avg_episode_reward {}", r.avg_episode_reward);
}

#[test]
fn td3_learns_to_swing_up_the_pendulum() {
    // The example's TD3 settings ([400, 300], batch 256, 10,000 warm-up steps) take minutes; this is
    // the DDPG test's smaller setting with TD3's mechanisms (twin critics, smoothing, delay 2).
    let d = example_params();
    let params = example_td3_params()
        .hidden(d.hidden)
        .batch_size(d.batch_size)
        .warmup_steps(d.warmup_steps)
        .check()
        .unwrap();
    let r = train_td3(params, 8_000, 0, 10);
    assert_eq!((r.updates, r.actor_updates), (7_001, 3_500));
    assert!(r.avg_episode_reward > -400.0, "avg_episode_reward {}", r.avg_episode_reward);
}
