//! The agent through its public API: warm-up, exploration, the update's maths, determinism,
//! resume, model files and error handling.

#[path = "support/common.rs"]
mod common;
#[path = "support/toy.rs"]
mod toy;

use common::*;
use ddpg::{Adam, Ddpg, DdpgError, DdpgParams, Mlp, NoiseParams, bellman_targets};
use rl_core::rng::stream;
use rl_core::{Agent, AgentError, Mode, Transition};
use toy::*;

fn agent(p: DdpgParams, s: usize, a: usize, seed: u64) -> Ddpg {
    Ddpg::new(p.check().unwrap(), s, a, &mut stream(seed, "init")).unwrap()
}

fn small() -> DdpgParams {
    DdpgParams::default().hidden(vec![16, 12]).batch_size(8).replay_capacity(100).warmup_steps(10)
}

#[test]
fn adam_matches_a_hand_computed_sequence() {
    // lr 0.1, β1 0.9, β2 0.999, ε 1e-8; g = 0.5, −1, 2 (worked out by hand with the bias corrections):
    // t=1: m = 0.05, v = 2.5e-4, m̂ = 0.5, v̂ = 0.25 → p = 1 − 0.1·0.5/0.5 = 0.9
    // t=2: m = −0.055, v = 1.24975e-3 → p = 0.93661035; t=3: m = 0.1505, v = 5.24850025e-3 → p = 0.89464479.
    let mut adam = Adam::new(1, 0.1, 0.9, 0.999, 1e-8);
    let mut p = [1.0f32];
    let want = [
        (0.05, 2.5e-4, 0.900_000_002),
        (-0.055, 1.249_75e-3, 0.936_610_354),
        (0.1505, 5.248_500_25e-3, 0.894_644_793),
    ];
    for (g, (m, v, pw)) in [0.5f32, -1.0, 2.0].into_iter().zip(want) {
        assert!(adam.step(&mut p, &[g]));
        assert!((f64::from(adam.first_moments()[0]) - m).abs() < 1e-6 * m.abs());
        // 0.999 is not exact in f32: 1 − β2 is off by 1.3e-5 relative, which bounds the tolerances.
        assert!((f64::from(adam.second_moments()[0]) - v).abs() < 3e-5 * v);
        assert!((f64::from(p[0]) - pw).abs() < 1e-6, "{} vs {pw}", p[0]);
    }
    assert_eq!(adam.steps(), 3);
}

#[test]
fn bellman_target_stops_at_terminated_and_bootstraps_through_truncated() {
    // y = r + γ (1 − d) q': terminated → r; not terminated (incl. truncated) → r + γ q'.
    let mut y = [0.0; 3];
    bellman_targets(&[1.0, 1.0, -2.0], &[1.0, 0.0, 0.0], &[5.0, 5.0, 4.0], 0.5, &mut y);
    assert_eq!(y, [1.0, 3.5, 0.0]);
}

/// One update on a buffer holding a single transition: q_loss must be (Q(s,a) − y)² with y from
/// the target networks, evaluated independently in f64.
fn single_transition_q_loss(terminated: bool) {
    let p = DdpgParams::default().hidden(vec![8, 6]).batch_size(1).replay_capacity(1).warmup_steps(0);
    let mut ag = agent(p, 2, 1, 5);
    let (s, a, r, s2) = ([0.3f32, -0.2], [0.5f32], 1.5f32, [0.1f32, 0.4]);
    ag.observe(Transition { state: &s, action: &a, reward: f64::from(r), next_state: &s2, terminated })
        .unwrap();
    let f =
        |m: &Mlp, x: &[f32]| forward64(m, &params64(m), &x.iter().map(|&v| f64::from(v)).collect::<Vec<_>>());
    let a2 = f(ag.actor_target(), &s2)[0] as f32;
    let q_next = f(ag.critic_target(), &[s2[0], s2[1], a2])[0];
    let y = f64::from(r) + if terminated { 0.0 } else { 0.99 * q_next };
    let q = f(ag.critic(), &[s[0], s[1], a[0]])[0];
    let stats = ag.update(&mut stream(1, "replay")).unwrap().unwrap();
    assert!((stats.q_loss - (q - y).powi(2)).abs() < 1e-5, "{} vs {}", stats.q_loss, (q - y).powi(2));
}

#[test]
fn update_uses_the_target_networks_and_terminated_flag() {
    single_transition_q_loss(true);
    single_transition_q_loss(false);
}

#[test]
fn warm_up_is_uniform_random_then_noisy_policy() {
    let p = small().noise(NoiseParams::Gaussian { sigma: 0.3 });
    let mut ag = agent(p, 3, 2, 1);
    let mut rng = stream(2, "noise");
    let s = [0.2f32, -0.1, 0.4];
    for k in 0..10 {
        let want = warmup_action(&rng, 2);
        let a = ag.act(&s, Mode::Explore, &mut rng).unwrap();
        assert_eq!(a, want, "warm-up step {k}");
        let (next, r, term) = toy_step(&s, &a);
        ag.observe(tr(&s, &a, r, &next, term)).unwrap();
        if k < 9 {
            assert!(ag.update(&mut stream(3, "replay")).unwrap().is_none());
        }
    }
    assert_eq!(ag.explore_steps(), 10);
    // Warm-up over and 10 ≥ batch 8 transitions: updates run.
    assert!(ag.update(&mut stream(3, "replay")).unwrap().is_some());
    // Explore = clip(μ(s) + σ N(0,1), −1, 1); Greedy = μ(s).
    let mut mu = [0.0f32; 2];
    ag.policy_batch(&s, &mut mu).unwrap();
    assert_eq!(ag.act(&s, Mode::Greedy, &mut rng).unwrap(), mu.to_vec());
    let want = noisy_action(&mu, 0.3, &rng);
    let a = ag.act(&s, Mode::Explore, &mut rng).unwrap();
    assert_eq!(a, want);
}

#[test]
fn targets_start_equal_and_follow_the_soft_update() {
    let p = small().tau(0.25).warmup_steps(0);
    let mut ag = agent(p, 3, 1, 4);
    assert_eq!(ag.actor_target(), ag.actor());
    assert_eq!(ag.critic_target(), ag.critic());
    let mut state = vec![0.1f32; 3];
    let mut rngs = (stream(1, "n"), stream(1, "r"));
    run(&mut ag, &mut state, &mut rngs, 8, &mut Vec::new());
    let (old_a, old_c) = (ag.actor_target().params().to_vec(), ag.critic_target().params().to_vec());
    assert!(ag.update(&mut rngs.1).unwrap().is_some());
    for (old, online, target) in [
        (&old_a, ag.actor().params(), ag.actor_target().params()),
        (&old_c, ag.critic().params(), ag.critic_target().params()),
    ] {
        for i in 0..old.len() {
            // θ' ← τ θ + (1 − τ) θ' with τ = 0.25, in f32.
            assert_eq!(target[i], 0.25 * online[i] + 0.75 * old[i]);
        }
    }
}

#[test]
fn same_seed_gives_bit_identical_runs() {
    let fingerprint = |ag: &Ddpg| (bits(ag.actor().params()), bits(ag.critic_target().params()));
    let len = run_twice(|| agent(small(), 3, 2, 9), fingerprint);
    assert!(len > 60 * 2 + 50 * 2 - 1);
}

#[test]
fn save_state_load_state_continues_bit_identically() {
    for noise in noises() {
        let p = small().noise(noise).replay_capacity(30);
        // 80 steps uninterrupted; 45 steps (replay wrapped), checkpoint, a fresh agent (other init)
        // restores and runs 35 more.
        let (whole, second, bytes) = resume(|seed| agent(p.clone(), 3, 2, seed), 45, 80, |_| {});
        assert_eq!(bits(second.critic().params()), bits(whole.critic().params()));
        assert_eq!(bits(second.actor_target().params()), bits(whole.actor_target().params()));
        // A state of another shape is refused.
        assert_refuses(&mut agent(p.hidden(vec![16, 13]), 3, 2, 7), &bytes);
    }
}

#[test]
fn model_files_are_safetensors_with_torch_layout() {
    let mut ag = agent(small(), 3, 2, 3);
    let (dir, bytes) = trained_and_saved(&mut ag, "model");
    // Header: u64 little-endian length, then JSON.
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    assert_eq!(header["actor.0.weight"]["dtype"], "F32");
    assert_eq!(header["actor.0.weight"]["shape"], serde_json::json!([16, 3]));
    assert_eq!(header["critic.2.weight"]["shape"], serde_json::json!([1, 12]));
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let w = st.tensor("actor.1.weight").unwrap();
    assert_eq!(w.shape(), &[12, 16]);
    // Row-major [out, in] in the file; column-major out × in in memory.
    assert_eq!(f32s(w.data()), torch_weights(ag.actor(), 1));
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(ddpg::METADATA_FILE)).unwrap()).unwrap();
    assert_eq!(meta["format_version"], 1);
    assert_eq!(meta["actor"]["activations"], serde_json::json!(["relu", "relu", "tanh"]));
    assert_eq!(meta["critic"]["sizes"], serde_json::json!([5, 16, 12, 1]));
    // A fresh agent loads the model and acts the same.
    let mut fresh = agent(small(), 3, 2, 4);
    fresh.load(&dir).unwrap();
    assert_acts_alike(&mut fresh, &mut ag);
    assert_eq!(fresh.critic(), ag.critic());
    assert_eq!(fresh.critic_target(), ag.critic());
    // Other shapes and versions are refused.
    let mut wide = agent(small().hidden(vec![16, 13]), 3, 2, 4);
    assert!(wide.load(&dir).is_err());
    let text = std::fs::read_to_string(dir.join(ddpg::METADATA_FILE)).unwrap();
    let edited = text.replace("\"format_version\": 1", "\"format_version\": 2");
    rl_core::io::write_atomic_checked(&dir.join(ddpg::METADATA_FILE), edited.as_bytes()).unwrap();
    let e = fresh.load(&dir).unwrap_err().to_string();
    assert!(e.contains("format_version 2"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Rewrites the critic's weights in a saved model with `f(layer, old)` and loads it back.
fn poison_critic(ag: &mut Ddpg, name: &str, f: impl Fn(usize, f32) -> f32) {
    edit_model(ag, name, |tensor, values| {
        if !(tensor.starts_with("critic") && tensor.ends_with("weight")) {
            return values;
        }
        let layer: usize = tensor.split('.').nth(1).unwrap().parse().unwrap();
        values.into_iter().map(|w| f(layer, w)).collect()
    });
}

fn filled(seed: u64) -> Ddpg {
    let mut ag = agent(small().warmup_steps(0), 3, 2, seed);
    let mut state = vec![0.1; 3];
    run(&mut ag, &mut state, &mut (stream(seed, "n"), stream(seed, "r")), 8, &mut Vec::new());
    ag
}

#[test]
fn non_finite_loss_stops_update_and_changes_nothing() {
    let mut ag = filled(1);
    poison_critic(&mut ag, "poison-loss", |_, w| w.signum() * 1e30);
    let before = ag.critic().params().to_vec();
    let e = ag.update_step(&mut stream(1, "r")).unwrap_err();
    assert!(matches!(e, DdpgError::NonFiniteLoss { which: "q_loss", .. }), "{e}");
    assert_eq!(bits(ag.critic().params()), bits(&before));
}

#[test]
fn non_finite_gradient_is_named_by_net_and_layer() {
    let mut ag = filled(2);
    // Hidden weights 1e15 keep the forward pass and the loss finite (activations ≲ 1e31), but the last
    // layer's weight gradient dz·h overflows.
    poison_critic(&mut ag, "poison-grad", |l, w| if l < 2 { w.signum() * 1e15 } else { w });
    let e = ag.update_step(&mut stream(2, "r")).unwrap_err();
    match e {
        DdpgError::NonFiniteParam { what: "gradient", net: "critic", layer, tensor, .. } => {
            assert!(layer <= 2 && (tensor == "weight" || tensor == "bias"));
        }
        other => panic!("unexpected {other}"),
    }
}

#[test]
fn malformed_inputs_are_errors() {
    let mut ag = agent(small(), 3, 2, 1);
    let mut rng = stream(0, "x");
    assert_refuses_bad_states(&mut ag, f32::NAN);
    let t = Transition {
        state: &[0.0; 3],
        action: &[0.0, 2.0],
        reward: f64::NAN,
        next_state: &[0.0; 3],
        terminated: false,
    };
    assert!(matches!(
        ag.observe(t),
        Err(AgentError::NonFinite(rl_core::NonFiniteError { what: "reward", .. }))
    ));
    let t = Transition {
        state: &[0.0; 3],
        action: &[0.0],
        reward: 0.0,
        next_state: &[0.0; 3],
        terminated: false,
    };
    assert!(matches!(
        ag.observe(t),
        Err(AgentError::Length(rl_core::LengthError { what: "action", got: 1, expected: 2 }))
    ));
    assert!(matches!(
        Ddpg::new(small().check().unwrap(), 0, 1, &mut rng),
        Err(DdpgError::ZeroDim { what: "state_dim" })
    ));
    assert_eq!(ag.explore_steps(), 0);
}

#[test]
fn initialisation_follows_ddpg_bounds() {
    let ag = agent(DdpgParams::default(), 10, 1, 1);
    let a = ag.actor();
    // Hidden layers U(±1/√fan_in): fan_in 10 → 0.316, 64 → 0.125; final layer U(±3e-3).
    let max = |m: &Mlp, l: usize| {
        m.params()[m.weight_range(l).start..m.bias_range(l).end].iter().fold(0.0f32, |x, v| x.max(v.abs()))
    };
    assert!(max(a, 0) <= 1.0 / 10f32.sqrt() && max(a, 0) > 0.3);
    assert!(max(a, 1) <= 0.125 && max(a, 1) > 0.12);
    assert!(max(a, 2) <= 3e-3 && max(a, 2) > 2.5e-3);
    assert!(max(ag.critic(), 0) <= 1.0 / 11f32.sqrt());
    assert!(max(ag.critic(), 2) <= 3e-3);
    assert_eq!(ag.critic().sizes(), &[11, 64, 64, 1]);
}

#[test]
fn public_types_are_send_and_sync() {
    is_send_sync::<Ddpg>();
    is_send_sync::<Mlp>();
    is_send_sync::<ddpg::MlpWorkspace>();
    is_send_sync::<ddpg::ReplayBuffer>();
    is_send_sync::<DdpgError>();
    is_send_sync::<ddpg::ParamsError>();
}

#[test]
fn policy_batch_equals_greedy_acts() {
    let mut ag = agent(small(), 3, 2, 8);
    let states = values(3 * 5, 1);
    let mut out = vec![0.0; 2 * 5];
    ag.policy_batch(&states, &mut out).unwrap();
    let mut rng = stream(0, "x");
    for b in 0..5 {
        let a = ag.act(&states[3 * b..3 * b + 3], Mode::Greedy, &mut rng).unwrap();
        // faer sums a matrix-vector product (batch 1) in another order than a matrix product, so
        // the two agree to rounding, not to the bit.
        for (x, y) in a.iter().zip(&out[2 * b..2 * b + 2]) {
            assert!((x - y).abs() <= 1e-6 * (1.0 + y.abs()), "{x} vs {y}");
        }
    }
    assert!(ag.policy_batch(&states[..4], &mut out).is_err());
}
