//! TD3 through its public API: the target (smoothing, clipped double-Q) on hand-set networks, the
//! gradients of both critics and the actor against finite differences of independently computed
//! losses, the delay schedule, determinism, resume, model files and errors.

#[path = "support/common.rs"]
mod common;

use common::*;
use ddpg::{
    Ddpg, DdpgError, DdpgParams, Mlp, NoiseParams, Td3, Td3Params, smoothed_target_actions, standard_normal,
    twin_bellman_targets,
};
use rand::RngExt;
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, AgentError, Mode, Persist, Transition, UpdateStats};

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn td3(p: Td3Params, s: usize, a: usize, seed: u64) -> Td3 {
    Td3::new(p.check().unwrap(), s, a, &mut stream(seed, "init")).unwrap()
}

fn small() -> Td3Params {
    Td3Params::default().hidden(vec![16, 12]).batch_size(8).replay_capacity(100).warmup_steps(10)
}

fn tr<'a>(s: &'a [f32], a: &'a [f32], r: f32, s2: &'a [f32], terminated: bool) -> Transition<'a> {
    Transition { state: s, action: a, reward: f64::from(r), next_state: s2, terminated }
}

/// s' = clip(s + 0.3 a), r = −|s'|₁, terminated at the border.
fn toy_step(s: &[f32], a: &[f32]) -> (Vec<f32>, f32, bool) {
    let next: Vec<f32> =
        s.iter().enumerate().map(|(i, &x)| (x + 0.3 * a[i % a.len()]).clamp(-2.0, 2.0)).collect();
    let r = -next.iter().map(|x| x.abs()).sum::<f32>();
    (next.clone(), r, next[0].abs() >= 2.0)
}

/// `n` act/step/observe/update cycles, logging the bits of every action and loss (a policy loss as
/// its bits, or u64::MAX when the update did not train the actor).
fn run(ag: &mut Td3, state: &mut Vec<f32>, rngs: &mut (RlRng, RlRng), n: usize, log: &mut Vec<u64>) {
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

fn q2(st: &UpdateStats) -> f64 {
    let extra: Vec<_> = st.extra.iter().collect();
    assert_eq!(extra.len(), 1);
    assert_eq!(extra[0].0, "q2_loss");
    extra[0].1
}

#[test]
fn smoothing_and_twin_targets_on_hand_values() {
    // a' = clip(μ' + clip(ε, −0.5, 0.5), −1, 1): 0.9 + 0.3 → 1.2 → 1; −0.2 − 0.5 (ε −0.7 clipped) = −0.7;
    // 0.125 + 0.25 = 0.375; −0.75 − 0.5 → −1.25 → −1.
    let mut out = [0.0f32; 4];
    smoothed_target_actions(&[0.9, -0.2, 0.125, -0.75], &[0.3, -0.7, 0.25, -3.0], 0.5, &mut out);
    assert_eq!(out, [1.0, -0.2 - 0.5, 0.375, -1.0]);
    // y = r + γ (1 − d) min(q1, q2), γ = 0.5: 1 + 0.5·4 = 3; terminated → 1; −2 + 0.5·(−1) = −2.5.
    let mut y = [0.0f32; 3];
    twin_bellman_targets(
        &[1.0, 1.0, -2.0],
        &[0.0, 1.0, 0.0],
        &[5.0, 3.0, -1.0],
        &[4.0, 6.0, 2.0],
        0.5,
        &mut y,
    );
    assert_eq!(y, [3.0, 1.0, -2.5]);
    // A NaN in either critic is not hidden by the min.
    twin_bellman_targets(&[0.0, 0.0], &[0.0, 0.0], &[f32::NAN, 1.0], &[1.0, f32::NAN], 0.5, &mut y[..2]);
    assert!(y[0].is_nan() && y[1].is_nan());
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("td3-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Writes a model file whose tensors are `tensors` ((name, [out, in] shape, row-major values)) and
/// loads it into `ag` (online and target networks).
fn load_hand_weights(ag: &mut Td3, name: &str, tensors: &[(&str, Vec<usize>, Vec<f32>)]) {
    let dir = tmpdir(name);
    ag.save_model(&dir).unwrap();
    let bytes: Vec<Vec<u8>> =
        tensors.iter().map(|(_, _, v)| v.iter().flat_map(|x| x.to_le_bytes()).collect()).collect();
    let views: Vec<(String, safetensors::tensor::TensorView<'_>)> = tensors
        .iter()
        .zip(&bytes)
        .map(|((n, s, _), b)| {
            let view = safetensors::tensor::TensorView::new(safetensors::Dtype::F32, s.clone(), b).unwrap();
            (n.to_string(), view)
        })
        .collect();
    std::fs::write(dir.join(ddpg::WEIGHTS_FILE), safetensors::serialize(views, None).unwrap()).unwrap();
    ag.load_model(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn target_takes_the_smaller_of_two_hand_set_critics() {
    // State 1, action 1, one hidden unit. Actor: h = relu(0·s + 1), μ = tanh(0·h + 10) = 1 (in f32).
    // Critic 1: Q1 = 2·relu(s + a). Critic 2: Q2 = relu(2s) + 1. No smoothing noise (σ̃ = 0), so a' = 1.
    let p = Td3Params::default()
        .hidden(vec![1])
        .batch_size(3)
        .replay_capacity(3)
        .warmup_steps(0)
        .gamma(0.5)
        .target_noise(0.0);
    let mut ag = td3(p, 1, 1, 1);
    let t = |n: &'static str, shape: &[usize], v: &[f32]| (n, shape.to_vec(), v.to_vec());
    load_hand_weights(
        &mut ag,
        "hand",
        &[
            t("actor.0.weight", &[1, 1], &[0.0]),
            t("actor.0.bias", &[1], &[1.0]),
            t("actor.1.weight", &[1, 1], &[0.0]),
            t("actor.1.bias", &[1], &[10.0]),
            t("critic1.0.weight", &[1, 2], &[1.0, 1.0]),
            t("critic1.0.bias", &[1], &[0.0]),
            t("critic1.1.weight", &[1, 1], &[2.0]),
            t("critic1.1.bias", &[1], &[0.0]),
            t("critic2.0.weight", &[1, 2], &[2.0, 0.0]),
            t("critic2.0.bias", &[1], &[0.0]),
            t("critic2.1.weight", &[1, 1], &[1.0]),
            t("critic2.1.bias", &[1], &[1.0]),
        ],
    );
    // A: s 0.25, a 0.5, r 1, s' 0.5: Q1' = 2·1.5 = 3, Q2' = 1 + 1 = 2 → y = 1 + 0.5·2 = 2 (critic 2 smaller);
    //    Q1 = 2·0.75 = 1.5, Q2 = 0.5 + 1 = 1.5: errors −0.5, −0.5.
    // B: s 1, a −0.5, r −1, s' −0.75: Q1' = 2·0.25 = 0.5, Q2' = 0 + 1 = 1 → y = −1 + 0.25 = −0.75 (critic 1);
    //    Q1 = 2·0.5 = 1, Q2 = 2 + 1 = 3: errors 1.75, 3.75.
    // C: B terminated → y = −1: errors 2, 4.
    let sq1 = [0.25, 1.75 * 1.75, 4.0];
    let sq2 = [0.25, 3.75 * 3.75, 16.0];
    ag.observe(tr(&[0.25], &[0.5], 1.0, &[0.5], false)).unwrap();
    ag.observe(tr(&[1.0], &[-0.5], -1.0, &[-0.75], false)).unwrap();
    ag.observe(tr(&[1.0], &[-0.5], -1.0, &[-0.75], true)).unwrap();
    assert_eq!(ag.actor().params()[ag.actor().bias_range(1)], [10.0]);
    let mut rng = stream(4, "replay");
    // The batch indices, drawn as the replay buffer documents (one random_range(0..len) per sample).
    let mut check = rng.clone();
    let idx: Vec<usize> = (0..3).map(|_| check.random_range(0..3usize)).collect();
    let stats = ag.update(&mut rng).unwrap().unwrap();
    // Every value above is exact in binary, so the means agree to the bit.
    let mean = |sq: &[f64; 3]| idx.iter().map(|&i| sq[i]).sum::<f64>() / 3.0;
    assert_eq!(stats.q_loss, mean(&sq1), "indices {idx:?}");
    assert_eq!(q2(&stats), mean(&sq2), "indices {idx:?}");
    // The first update is not a delayed one (policy_delay 2).
    assert_eq!(stats.policy_loss, None);
}

/// f64 forward pass of `m` on one f32 input.
fn f64_forward(m: &Mlp, p: &[f64], x: &[f32]) -> Vec<f64> {
    forward64(m, p, &x.iter().map(|&v| f64::from(v)).collect::<Vec<_>>())
}

#[test]
fn gradients_of_both_critics_and_the_actor_match_finite_differences() {
    // β1 = 0 makes Adam's first moment the gradient itself (m = 0·m + 1·g), so the gradients the
    // agent stepped on can be read back after the update.
    let (s, a, bs) = (3, 2, 6);
    let p = Td3Params::default()
        .hidden(vec![10, 8])
        .batch_size(bs)
        .replay_capacity(50)
        .warmup_steps(0)
        .adam_beta1(0.0)
        .gamma(0.9)
        .tau(0.3)
        .target_noise(0.4)
        .target_noise_clip(0.3);
    let mut ag = td3(p, s, a, 11);
    let mut state = vec![0.1; s];
    let mut rngs = (stream(11, "n"), stream(11, "r"));
    // 3 updates first: the online critics and (after update 2) the targets have moved apart.
    // Updates start once the replay holds a batch: at step bs.
    run(&mut ag, &mut state, &mut rngs, 2 + bs, &mut Vec::new());
    assert_eq!(ag.updates(), 3);
    assert_ne!(ag.critic(1), ag.critic_target(1));
    // The batch and smoothing noise of update 4, drawn as `update_step` documents.
    let mut check = rngs.1.clone();
    let len = ag.replay().len();
    let idx: Vec<usize> = (0..bs).map(|_| check.random_range(0..len)).collect();
    let eps: Vec<f64> = (0..a * bs).map(|_| 0.4 * standard_normal(&mut check)).collect();
    let (actor_t, c1_t, c2_t) =
        (ag.actor_target().clone(), ag.critic_target(1).clone(), ag.critic_target(2).clone());
    let (actor0, c1_0, c2_0) = (ag.actor().clone(), ag.critic(1).clone(), ag.critic(2).clone());
    // y in f64: a' = clip(μ'(s') + clip(ε, −c, c), −1, 1), y = r + γ (1 − d) min(Q1', Q2').
    let batch: Vec<Transition<'_>> = idx.iter().map(|&i| ag.replay().get(i).unwrap()).collect();
    let ys: Vec<f64> = batch
        .iter()
        .enumerate()
        .map(|(b, t)| {
            let mu = f64_forward(&actor_t, &params64(&actor_t), t.next_state);
            let mut x: Vec<f64> = t.next_state.iter().map(|&v| f64::from(v)).collect();
            x.extend((0..a).map(|k| (mu[k] + eps[b * a + k].clamp(-0.3, 0.3)).clamp(-1.0, 1.0)));
            let q1 = forward64(&c1_t, &params64(&c1_t), &x)[0];
            let q2 = forward64(&c2_t, &params64(&c2_t), &x)[0];
            t.reward + if t.terminated { 0.0 } else { 0.9 * q1.min(q2) }
        })
        .collect();
    let inputs: Vec<Vec<f32>> = batch.iter().map(|t| [t.state, t.action].concat()).collect();
    let states: Vec<Vec<f32>> = batch.iter().map(|t| t.state.to_vec()).collect();
    drop(batch);
    let critic_loss = |m: &Mlp, p: &[f64]| -> f64 {
        inputs.iter().zip(&ys).map(|(x, y)| (f64_forward(m, p, x)[0] - y).powi(2)).sum::<f64>() / bs as f64
    };
    let stats = ag.update(&mut rngs.1).unwrap().unwrap();
    for (i, net, loss) in [(1, &c1_0, stats.q_loss), (2, &c2_0, q2(&stats))] {
        let mut p = params64(net);
        let want = critic_loss(net, &p);
        assert!((loss - want).abs() <= 1e-5 * want.max(1.0), "critic {i} loss {loss} vs {want}");
        let fd: Vec<f64> =
            (0..p.len()).map(|k| central(&mut p, k, 1e-6, &mut |q| critic_loss(net, q))).collect();
        assert_close(&format!("critic {i} gradient"), ag.critic_adam(i).first_moments(), &fd, 1e-4);
    }
    // Update 4 trains the actor through critic 1 as it is after this update's critic step.
    let c1_after = ag.critic(1).clone();
    let pc = params64(&c1_after);
    let objective = |p: &[f64]| -> f64 {
        let sum: f64 = states
            .iter()
            .map(|st| {
                let mut x: Vec<f64> = st.iter().map(|&v| f64::from(v)).collect();
                x.extend(f64_forward(&actor0, p, st));
                forward64(&c1_after, &pc, &x)[0]
            })
            .sum();
        -sum / bs as f64
    };
    let mut p = params64(&actor0);
    let want = objective(&p);
    let got = stats.policy_loss.expect("update 4 trains the actor");
    assert!((got - want).abs() <= 1e-5 * want.abs().max(1.0), "policy_loss {got} vs {want}");
    let fd: Vec<f64> = (0..p.len()).map(|k| central(&mut p, k, 1e-6, &mut |q| objective(q))).collect();
    assert_close("actor gradient", ag.actor_adam().first_moments(), &fd, 1e-4);
}

#[test]
fn actor_and_targets_change_only_on_every_policy_delay_th_update() {
    for delay in [1u64, 2, 3] {
        let tau = 0.25f32;
        let mut ag = td3(small().warmup_steps(0).tau(tau).policy_delay(delay), 3, 1, 5);
        let mut state = vec![0.1; 3];
        let mut rngs = (stream(5, "n"), stream(5, "r"));
        run(&mut ag, &mut state, &mut rngs, 7, &mut Vec::new());
        let done = ag.updates();
        assert_eq!(done, 0, "batch 8 needs 8 transitions");
        for k in 1..=9u64 {
            let before = ag.clone();
            let a = ag.act(&state, Mode::Explore, &mut rngs.0).unwrap();
            let (next, r, term) = toy_step(&state, &a);
            ag.observe(tr(&state, &a, r, &next, term)).unwrap();
            state = next;
            let st = ag.update(&mut rngs.1).unwrap().unwrap();
            let delayed = k % delay == 0;
            assert_eq!(st.policy_loss.is_some(), delayed, "delay {delay}, update {k}");
            assert_eq!(ag.actor_updates(), k / delay);
            for i in [1, 2] {
                assert_ne!(ag.critic(i), before.critic(i), "critic {i} trains at every update");
            }
            assert_eq!(ag.actor() != before.actor(), delayed, "delay {delay}, update {k}: actor");
            let pairs = [
                (ag.actor_target(), before.actor_target(), ag.actor()),
                (ag.critic_target(1), before.critic_target(1), ag.critic(1)),
                (ag.critic_target(2), before.critic_target(2), ag.critic(2)),
            ];
            for (j, (new, old, online)) in pairs.into_iter().enumerate() {
                if delayed {
                    // θ' ← τθ + (1 − τ)θ' with the online network after this update, in f32.
                    for ((&n, &o), &th) in new.params().iter().zip(old.params()).zip(online.params()) {
                        assert_eq!(n.to_bits(), (tau * th + (1.0 - tau) * o).to_bits(), "target {j}");
                    }
                } else {
                    assert_eq!(new, old, "delay {delay}, update {k}: target {j} must not move");
                }
            }
        }
    }
}

#[test]
fn same_seed_gives_bit_identical_runs() {
    let go = || {
        let mut ag = td3(small(), 3, 2, 9);
        let mut log = Vec::new();
        run(&mut ag, &mut vec![0.1; 3], &mut (stream(9, "n"), stream(9, "r")), 60, &mut log);
        (log, bits(ag.actor().params()), bits(ag.critic_target(2).params()))
    };
    let (a, b) = (go(), go());
    assert!(a.0.len() > 60 * 2 + 50 * 3 - 1);
    assert_eq!(a, b);
}

#[test]
fn save_state_load_state_continues_bit_identically() {
    for noise in [
        NoiseParams::Gaussian { sigma: 0.2 },
        NoiseParams::OrnsteinUhlenbeck { theta: 0.15, sigma: 0.2, dt: 1.0 },
    ] {
        // Delay 3; updates start at step 10 (warm-up), so the checkpoint after 44 steps follows 35
        // updates: mid-cycle (35 % 3 = 2).
        let p = small().noise(noise).replay_capacity(30).policy_delay(3);
        let mut whole = td3(p.clone(), 3, 2, 7);
        let mut state = vec![0.1; 3];
        let mut rngs = (stream(7, "n"), stream(7, "r"));
        let mut log_whole = Vec::new();
        run(&mut whole, &mut state, &mut rngs, 80, &mut log_whole);
        let mut first = td3(p.clone(), 3, 2, 7);
        let mut state = vec![0.1; 3];
        let mut rngs = (stream(7, "n"), stream(7, "r"));
        let mut log = Vec::new();
        run(&mut first, &mut state, &mut rngs, 44, &mut log);
        assert_eq!(first.updates() % 3, 2);
        let mut bytes = Vec::new();
        first.save_state(&mut bytes).unwrap();
        drop(first);
        let mut second = td3(p.clone(), 3, 2, 99);
        second.load_state(&mut bytes.as_slice()).unwrap();
        run(&mut second, &mut state, &mut rngs, 36, &mut log);
        assert_eq!(log, log_whole);
        for i in [1, 2] {
            assert_eq!(bits(second.critic(i).params()), bits(whole.critic(i).params()));
            assert_eq!(bits(second.critic_target(i).params()), bits(whole.critic_target(i).params()));
            assert_eq!(second.critic_adam(i), whole.critic_adam(i));
        }
        assert_eq!(bits(second.actor_target().params()), bits(whole.actor_target().params()));
        assert_eq!((second.updates(), second.actor_updates()), (whole.updates(), whole.actor_updates()));
        // Another shape, a truncated state and a DDPG state are refused.
        let mut other = td3(p.clone().hidden(vec![16, 13]), 3, 2, 7);
        assert!(other.load_state(&mut bytes.as_slice()).is_err());
        assert!(other.load_state(&mut &bytes[..bytes.len() - 3]).is_err());
        let ddpg = Ddpg::new(DdpgParams::default().check().unwrap(), 3, 2, &mut stream(0, "i")).unwrap();
        let mut dbytes = Vec::new();
        ddpg.save_state(&mut dbytes).unwrap();
        let e = td3(p, 3, 2, 7).load_state(&mut dbytes.as_slice()).unwrap_err().to_string();
        assert!(e.contains("TD3STATE"), "{e}");
    }
}

#[test]
fn model_files_hold_the_actor_and_both_critics() {
    let mut ag = td3(small(), 3, 2, 3);
    let mut state = vec![0.1; 3];
    run(&mut ag, &mut state, &mut (stream(3, "n"), stream(3, "r")), 20, &mut Vec::new());
    let dir = tmpdir("model");
    ag.save(&dir).unwrap();
    let bytes = std::fs::read(dir.join(ddpg::WEIGHTS_FILE)).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut names: Vec<String> = st.names().into_iter().map(String::from).collect();
    names.sort();
    let mut want = Vec::new();
    for net in ["actor", "critic1", "critic2"] {
        for l in 0..3 {
            want.push(format!("{net}.{l}.bias"));
            want.push(format!("{net}.{l}.weight"));
        }
    }
    want.sort();
    assert_eq!(names, want);
    assert_eq!(st.tensor("critic2.0.weight").unwrap().shape(), &[16, 5]);
    let w = st.tensor("critic2.1.weight").unwrap();
    let vals: Vec<f32> =
        w.data().chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
    let ours = &ag.critic(2).params()[ag.critic(2).weight_range(1)];
    for o in 0..12 {
        for i in 0..16 {
            assert_eq!(vals[o * 16 + i], ours[o + i * 12], "row-major [out, in] in the file");
        }
    }
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(ddpg::METADATA_FILE)).unwrap()).unwrap();
    assert_eq!(meta["format_version"], 1);
    assert_eq!(meta["algorithm"], "td3");
    assert_eq!(meta["critic"]["sizes"], serde_json::json!([5, 16, 12, 1]));
    let mut fresh = td3(small(), 3, 2, 4);
    fresh.load(&dir).unwrap();
    let s = [0.3f32, 0.1, -0.5];
    let mut rng = stream(0, "x");
    assert_eq!(fresh.act(&s, Mode::Greedy, &mut rng).unwrap(), ag.act(&s, Mode::Greedy, &mut rng).unwrap());
    for i in [1, 2] {
        assert_eq!(fresh.critic(i), ag.critic(i));
        assert_eq!(fresh.critic_target(i), ag.critic(i));
    }
    assert_eq!(fresh.actor_target(), ag.actor());
    // A DDPG agent of the same shape refuses a TD3 model, and the other way round.
    let mut d =
        Ddpg::new(DdpgParams::default().hidden(vec![16, 12]).check().unwrap(), 3, 2, &mut stream(0, "i"))
            .unwrap();
    let e = d.load_model(&dir).unwrap_err().to_string();
    assert!(e.contains("algorithm \"td3\""), "{e}");
    let ddir = tmpdir("ddpg-model");
    d.save_model(&ddir).unwrap();
    let e = fresh.load_model(&ddir).unwrap_err().to_string();
    assert!(e.contains("algorithm \"ddpg\""), "{e}");
    std::fs::remove_dir_all(&ddir).unwrap();
    let mut wide = td3(small().hidden(vec![16, 13]), 3, 2, 4);
    assert!(wide.load(&dir).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn non_finite_critic_loss_stops_the_update_and_changes_nothing() {
    let mut ag = td3(small().warmup_steps(0), 3, 2, 1);
    let mut state = vec![0.1; 3];
    run(&mut ag, &mut state, &mut (stream(1, "n"), stream(1, "r")), 8, &mut Vec::new());
    // Critic 2's weights ±1e30: its output overflows to ±inf, critic 1 stays finite.
    let dir = tmpdir("poison");
    ag.save_model(&dir).unwrap();
    let bytes = std::fs::read(dir.join(ddpg::WEIGHTS_FILE)).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let owned: Vec<(String, Vec<usize>, Vec<u8>)> = st
        .tensors()
        .into_iter()
        .map(|(name, t)| {
            let data = if name.starts_with("critic2") && name.ends_with("weight") {
                t.data()
                    .chunks_exact(4)
                    .flat_map(|b| (f32::from_le_bytes(b.try_into().unwrap()).signum() * 1e30).to_le_bytes())
                    .collect()
            } else {
                t.data().to_vec()
            };
            (name, t.shape().to_vec(), data)
        })
        .collect();
    let views: Vec<_> = owned
        .iter()
        .map(|(n, s, d)| {
            (n.clone(), safetensors::tensor::TensorView::new(safetensors::Dtype::F32, s.clone(), d).unwrap())
        })
        .collect();
    std::fs::write(dir.join(ddpg::WEIGHTS_FILE), safetensors::serialize(views, None).unwrap()).unwrap();
    ag.load_model(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let before = ag.clone();
    let e = ag.update_step(&mut stream(1, "r")).unwrap_err();
    // Critic 2's target value is not finite, so neither is the shared target y: critic 1's loss is
    // the first one checked. (Update 0 ran at step 8.)
    assert!(matches!(e, DdpgError::NonFiniteLoss { which: "q_loss", update: 1, .. }), "{e}");
    for i in [1, 2] {
        assert_eq!(bits(ag.critic(i).params()), bits(before.critic(i).params()));
        assert_eq!(ag.critic_adam(i), before.critic_adam(i));
    }
    assert_eq!(ag.updates(), 1);
}

#[test]
fn acting_follows_ddpg_s_rule_and_checks_inputs() {
    // Warm-up draws, Explore = clip(μ(s) + σ N(0, 1), −1, 1), Greedy = μ(s), as DDPG.
    let p = small().noise(NoiseParams::Gaussian { sigma: 0.3 }).warmup_steps(2);
    let mut ag = td3(p, 3, 2, 1);
    let mut rng = stream(2, "noise");
    let s = [0.2f32, -0.1, 0.4];
    for _ in 0..2 {
        let mut check = rng.clone();
        let want: Vec<f32> = (0..2).map(|_| 2.0 * check.random::<f32>() - 1.0).collect();
        assert_eq!(ag.act(&s, Mode::Explore, &mut rng).unwrap(), want);
    }
    let mu = ag.act(&s, Mode::Greedy, &mut rng).unwrap();
    let mut check = rng.clone();
    let want: Vec<f32> =
        mu.iter().map(|&m| (m + (0.3 * standard_normal(&mut check)) as f32).clamp(-1.0, 1.0)).collect();
    assert_eq!(ag.act(&s, Mode::Explore, &mut rng).unwrap(), want);
    assert_eq!(ag.explore_steps(), 3);
    assert!(matches!(
        ag.act(&[0.0, 0.0], Mode::Greedy, &mut rng),
        Err(AgentError::Length { what: "state", got: 2, expected: 3 })
    ));
    assert!(matches!(
        ag.act(&[0.0, f32::INFINITY, 0.0], Mode::Explore, &mut rng),
        Err(AgentError::NonFinite { what: "state", index: 1, .. })
    ));
    let bad = tr(&[0.0; 3], &[0.0, 0.0], 0.0, &[0.0, f32::NAN, 0.0], false);
    assert!(matches!(ag.observe(bad), Err(AgentError::NonFinite { what: "next_state", index: 1, .. })));
    assert!(matches!(
        Td3::new(small().check().unwrap(), 3, 0, &mut rng),
        Err(DdpgError::ZeroDim { what: "action_dim" })
    ));
}

#[test]
fn initialisation_is_pytorch_s_default_for_every_layer() {
    let ag = td3(Td3Params::default(), 10, 1, 1);
    let max = |m: &Mlp, l: usize| {
        m.params()[m.weight_range(l).start..m.bias_range(l).end].iter().fold(0.0f32, |x, v| x.max(v.abs()))
    };
    // U(±1/√fan_in): fan-in 10 → 0.316; 64 → 0.125 (the output layers too); critics' first layer 11 → 0.302.
    let a = ag.actor();
    assert!(max(a, 0) <= 1.0 / 10f32.sqrt() && max(a, 0) > 0.3);
    assert!(max(a, 2) <= 0.125 && max(a, 2) > 0.12);
    for i in [1, 2] {
        assert!(max(ag.critic(i), 0) <= 1.0 / 11f32.sqrt() && max(ag.critic(i), 0) > 0.28);
        assert!(max(ag.critic(i), 2) <= 0.125 && max(ag.critic(i), 2) > 0.11);
        assert_eq!(ag.critic_target(i), ag.critic(i));
    }
    assert_ne!(ag.critic(1), ag.critic(2), "the critics are drawn independently");
}

#[test]
fn public_types_are_send_and_sync() {
    fn is<T: Send + Sync>() {}
    is::<Td3>();
    is::<Td3Params>();
    is::<ddpg::Td3ValidParams>();
}
