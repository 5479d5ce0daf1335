//! TD3's update maths through its public API: the target (smoothing, clipped double-Q) on hand-set
//! networks, the gradients of both critics and the actor against finite differences of
//! independently computed losses, the delay schedule, acting and initialisation.

#[path = "support/common.rs"]
mod common;
#[path = "support/td3.rs"]
mod td3_support;
#[path = "support/toy.rs"]
mod toy;

use common::*;
use ddpg::{
    DdpgError, Mlp, NoiseParams, Td3, Td3Params, smoothed_target_actions, standard_normal,
    twin_bellman_targets,
};
use rand::RngExt;
use rl_core::rng::stream;
use rl_core::{Agent, AgentError, Mode, Transition};
use td3_support::*;
use toy::*;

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

/// Writes a model file whose tensors are `tensors` ((name, [out, in] shape, row-major values)) and
/// loads it into `ag` (online and target networks).
fn load_hand_weights(ag: &mut Td3, name: &str, tensors: &[(&str, Vec<usize>, Vec<f32>)]) {
    let dir = tmpdir(name);
    ag.save_model(&dir).unwrap();
    write_weights(&dir, tensors);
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
fn acting_follows_ddpg_s_rule_and_checks_inputs() {
    // Warm-up draws, Explore = clip(μ(s) + σ N(0, 1), −1, 1), Greedy = μ(s), as DDPG.
    let p = small().noise(NoiseParams::Gaussian { sigma: 0.3 }).warmup_steps(2);
    let mut ag = td3(p, 3, 2, 1);
    let mut rng = stream(2, "noise");
    let s = [0.2f32, -0.1, 0.4];
    for _ in 0..2 {
        let want = warmup_action(&rng, 2);
        assert_eq!(ag.act(&s, Mode::Explore, &mut rng).unwrap(), want);
    }
    let mu = ag.act(&s, Mode::Greedy, &mut rng).unwrap();
    let want = noisy_action(&mu, 0.3, &rng);
    assert_eq!(ag.act(&s, Mode::Explore, &mut rng).unwrap(), want);
    assert_eq!(ag.explore_steps(), 3);
    assert_refuses_bad_states(&mut ag, f32::INFINITY);
    let bad = tr(&[0.0; 3], &[0.0, 0.0], 0.0, &[0.0, f32::NAN, 0.0], false);
    assert!(matches!(
        ag.observe(bad),
        Err(AgentError::NonFinite(rl_core::NonFiniteError { what: "next_state", index: 1, .. }))
    ));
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
    is_send_sync::<Td3>();
    is_send_sync::<Td3Params>();
    is_send_sync::<ddpg::Td3ValidParams>();
}
