//! Helpers shared by the TD3 test files.
#![allow(dead_code, unreachable_pub)]

use ddpg::{Td3, Td3Params};
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, Mode, Transition, UpdateStats};

pub fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

pub fn td3(p: Td3Params, s: usize, a: usize, seed: u64) -> Td3 {
    Td3::new(p.check().unwrap(), s, a, &mut stream(seed, "init")).unwrap()
}

pub fn small() -> Td3Params {
    Td3Params::default().hidden(vec![16, 12]).batch_size(8).replay_capacity(100).warmup_steps(10)
}

pub fn tr<'a>(s: &'a [f32], a: &'a [f32], r: f32, s2: &'a [f32], terminated: bool) -> Transition<'a> {
    Transition { state: s, action: a, reward: f64::from(r), next_state: s2, terminated }
}

/// s' = clip(s + 0.3 a), r = −|s'|₁, terminated at the border.
pub fn toy_step(s: &[f32], a: &[f32]) -> (Vec<f32>, f32, bool) {
    let next: Vec<f32> =
        s.iter().enumerate().map(|(i, &x)| (x + 0.3 * a[i % a.len()]).clamp(-2.0, 2.0)).collect();
    let r = -next.iter().map(|x| x.abs()).sum::<f32>();
    (next.clone(), r, next[0].abs() >= 2.0)
}

/// `n` act/step/observe/update cycles, logging the bits of every action and loss (a policy loss as
/// its bits, or u64::MAX when the update did not train the actor).
pub fn run(ag: &mut Td3, state: &mut Vec<f32>, rngs: &mut (RlRng, RlRng), n: usize, log: &mut Vec<u64>) {
    for _ in 0..n {
        let a = ag.act(state, Mode::Explore, &mut rngs.0).unwrap();
        let (next, r, term) = toy_step(state, &a);
        ag.observe(tr(state, &a, r, &next, term)).unwrap();
        log.extend(a.iter().map(|x| u64::from(x.to_bits())));
        if let Some(st) = ag.update(&mut rngs.1).unwrap() {
            log.push(st.q_loss.to_bits());
            log.push(q2(&st).to_bits());
            log.push(st.policy_loss.map_or(u64::MAX, f64::to_bits));
        }
        if term {
            ag.begin_episode();
            *state = vec![0.1; state.len()];
        } else {
            *state = next;
        }
    }
}

pub fn q2(st: &UpdateStats) -> f64 {
    let extra: Vec<_> = st.extra.iter().collect();
    assert_eq!(extra.len(), 1);
    assert_eq!(extra[0].0, "q2_loss");
    extra[0].1
}

pub fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("td3-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}
