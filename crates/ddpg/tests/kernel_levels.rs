//! Whole DDPG and TD3 runs give the same bits at every kernel level this CPU has (the portable
//! fallback forced with `ops::with_kernel_level` against the SIMD levels).

use ddpg::ops::{KernelLevel, detected_kernel_level, with_kernel_level};
use ddpg::{Ddpg, DdpgParams, Td3, Td3Params};
use rl_core::rng::stream;
use rl_core::{Agent, Mode, Transition};

/// 120 act/observe/update steps on a toy task; the bits of every action and loss, then of the
/// agent's saved training state (all networks, moments and counters).
fn run(agent: &mut dyn Agent) -> Vec<u64> {
    let (mut noise, mut replay) = (stream(3, "n"), stream(3, "r"));
    let mut s = vec![0.1f32; agent.state_dim()];
    let mut log = Vec::new();
    for _ in 0..120 {
        let a = agent.act(&s, Mode::Explore, &mut noise).unwrap();
        let next: Vec<f32> =
            s.iter().enumerate().map(|(i, &x)| (x + 0.3 * a[i % a.len()]).clamp(-2.0, 2.0)).collect();
        let r = -next.iter().map(|x| x.abs()).sum::<f32>();
        agent
            .observe(Transition {
                state: &s,
                action: &a,
                reward: f64::from(r),
                next_state: &next,
                terminated: false,
            })
            .unwrap();
        log.extend(a.iter().map(|x| u64::from(x.to_bits())));
        if let Some(st) = agent.update(&mut replay).unwrap() {
            log.push(st.q_loss.to_bits());
            log.push(st.policy_loss.map_or(u64::MAX, f64::to_bits));
            log.extend(st.extra.iter().map(|(_, v)| v.to_bits()));
        }
        s = next;
    }
    let mut state = Vec::new();
    agent.save_state(&mut state).unwrap();
    log.extend(state.chunks(8).map(|c| c.iter().fold(0u64, |h, &b| (h << 8) | u64::from(b))));
    log
}

fn ddpg() -> Box<dyn Agent> {
    let p = DdpgParams::default().hidden(vec![40, 24]).batch_size(16).replay_capacity(100).warmup_steps(20);
    Box::new(Ddpg::new(p.check().unwrap(), 7, 3, &mut stream(1, "init")).unwrap())
}

fn td3() -> Box<dyn Agent> {
    let p = Td3Params::default().hidden(vec![40, 24]).batch_size(16).replay_capacity(100).warmup_steps(20);
    Box::new(Td3::new(p.check().unwrap(), 7, 3, &mut stream(1, "init")).unwrap())
}

#[test]
fn ddpg_and_td3_runs_are_bit_identical_at_every_kernel_level() {
    let levels: Vec<KernelLevel> = [KernelLevel::Portable, KernelLevel::Avx2, KernelLevel::Avx512]
        .into_iter()
        .filter(|&l| l <= detected_kernel_level())
        .collect();
    for make in [ddpg as fn() -> Box<dyn Agent>, td3] {
        let portable = with_kernel_level(KernelLevel::Portable, || run(make().as_mut())).unwrap();
        assert!(portable.len() > 120 * 3 + 100 * 2);
        for &level in &levels {
            let got = with_kernel_level(level, || run(make().as_mut())).unwrap();
            assert_eq!(got, portable, "{level:?} vs the portable fallback");
        }
        // And the default (detected) level.
        assert_eq!(run(make().as_mut()), portable);
    }
}
