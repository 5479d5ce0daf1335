//! The agent through its public API: warm-up, exploration, the update's maths, determinism,
//! resume, model files and error handling.

#[path = "support/common.rs"]
mod common;

use common::*;
use ddpg::{Adam, Ddpg, DdpgError, DdpgParams, Mlp, NoiseParams, bellman_targets, standard_normal};
use rand::RngExt;
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, AgentError, Mode, Persist, Transition, UpdateStats};

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn agent(p: DdpgParams, s: usize, a: usize, seed: u64) -> Ddpg {
    Ddpg::new(p.check().unwrap(), s, a, &mut stream(seed, "init")).unwrap()
}

fn small() -> DdpgParams {
    DdpgParams::default().hidden(vec![16, 12]).batch_size(8).replay_capacity(100).warmup_steps(10)
}

/// A toy environment step driven by `rng` (so runs are repeatable): s' = clip(s + a), r = −|s'|.
fn toy_step(s: &[f32], a: &[f32]) -> (Vec<f32>, f32, bool) {
    let next: Vec<f32> =
        s.iter().enumerate().map(|(i, &x)| (x + 0.3 * a[i % a.len()]).clamp(-2.0, 2.0)).collect();
    let r = -next.iter().map(|x| x.abs()).sum::<f32>();
    let term = next[0].abs() >= 2.0;
    (next, r, term)
}

/// Runs `n` act/step/observe/update cycles, recording bits of every action and loss.
fn run(agent: &mut Ddpg, state: &mut Vec<f32>, rngs: &mut (RlRng, RlRng), n: usize, log: &mut Vec<u64>) {
    for _ in 0..n {
        let a = agent.act(state, Mode::Explore, &mut rngs.0).unwrap();
        let (next, r, term) = toy_step(state, &a);
        agent
            .observe(Transition {
                state,
                action: &a,
                reward: f64::from(r),
                next_state: &next,
                terminated: term,
            })
            .unwrap();
        log.extend(a.iter().map(|x| u64::from(x.to_bits())));
        if let Some(UpdateStats { q_loss, policy_loss, .. }) = agent.update(&mut rngs.1).unwrap() {
            log.push(q_loss.to_bits());
            log.push(policy_loss.expect("DDPG trains its actor at every update").to_bits());
        }
        if term {
            agent.begin_episode();
            *state = vec![0.1; state.len()];
        } else {
            *state = next;
        }
    }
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
        let mut check = rng.clone();
        let a = ag.act(&s, Mode::Explore, &mut rng).unwrap();
        let want: Vec<f32> = (0..2).map(|_| 2.0 * check.random::<f32>() - 1.0).collect();
        assert_eq!(a, want, "warm-up step {k}");
        let (next, r, term) = toy_step(&s, &a);
        ag.observe(Transition {
            state: &s,
            action: &a,
            reward: f64::from(r),
            next_state: &next,
            terminated: term,
        })
        .unwrap();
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
    let mut check = rng.clone();
    let a = ag.act(&s, Mode::Explore, &mut rng).unwrap();
    let want: Vec<f32> =
        mu.iter().map(|&m| (m + (0.3 * standard_normal(&mut check)) as f32).clamp(-1.0, 1.0)).collect();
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
    let go = || {
        let mut ag = agent(small(), 3, 2, 9);
        let mut log = Vec::new();
        run(&mut ag, &mut vec![0.1; 3], &mut (stream(9, "n"), stream(9, "r")), 60, &mut log);
        (log, bits(ag.actor().params()), bits(ag.critic_target().params()))
    };
    let (a, b) = (go(), go());
    assert!(a.0.len() > 60 * 2 + 50 * 2 - 1);
    assert_eq!(a, b);
}

#[test]
fn save_state_load_state_continues_bit_identically() {
    for noise in [
        NoiseParams::Gaussian { sigma: 0.2 },
        NoiseParams::OrnsteinUhlenbeck { theta: 0.15, sigma: 0.2, dt: 1.0 },
    ] {
        let p = small().noise(noise).replay_capacity(30);
        // Uninterrupted: 80 steps.
        let mut whole = agent(p.clone(), 3, 2, 7);
        let mut state = vec![0.1; 3];
        let mut rngs = (stream(7, "n"), stream(7, "r"));
        let mut log_whole = Vec::new();
        run(&mut whole, &mut state, &mut rngs, 80, &mut log_whole);
        // 45 steps (replay wrapped), checkpoint, a fresh agent (other init) restores and runs 35 more.
        let mut first = agent(p.clone(), 3, 2, 7);
        let mut state = vec![0.1; 3];
        let mut rngs = (stream(7, "n"), stream(7, "r"));
        let mut log = Vec::new();
        run(&mut first, &mut state, &mut rngs, 45, &mut log);
        let mut bytes = Vec::new();
        first.save_state(&mut bytes).unwrap();
        drop(first);
        let mut second = agent(p.clone(), 3, 2, 99);
        second.load_state(&mut bytes.as_slice()).unwrap();
        run(&mut second, &mut state, &mut rngs, 35, &mut log);
        assert_eq!(log, log_whole);
        assert_eq!(bits(second.critic().params()), bits(whole.critic().params()));
        assert_eq!(bits(second.actor_target().params()), bits(whole.actor_target().params()));
        // A state of another shape is refused.
        let mut other = agent(p.hidden(vec![16, 13]), 3, 2, 7);
        assert!(other.load_state(&mut bytes.as_slice()).is_err());
        assert!(other.load_state(&mut &bytes[..bytes.len() - 3]).is_err());
    }
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ddpg-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn model_files_are_safetensors_with_torch_layout() {
    let mut ag = agent(small(), 3, 2, 3);
    let mut state = vec![0.1; 3];
    run(&mut ag, &mut state, &mut (stream(3, "n"), stream(3, "r")), 20, &mut Vec::new());
    let dir = tmpdir("model");
    ag.save(&dir).unwrap();
    let bytes = std::fs::read(dir.join(ddpg::WEIGHTS_FILE)).unwrap();
    // Header: u64 little-endian length, then JSON.
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    assert_eq!(header["actor.0.weight"]["dtype"], "F32");
    assert_eq!(header["actor.0.weight"]["shape"], serde_json::json!([16, 3]));
    assert_eq!(header["critic.2.weight"]["shape"], serde_json::json!([1, 12]));
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let w = st.tensor("actor.1.weight").unwrap();
    assert_eq!(w.shape(), &[12, 16]);
    let vals: Vec<f32> =
        w.data().chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
    let ours = &ag.actor().params()[ag.actor().weight_range(1)];
    for o in 0..12 {
        for i in 0..16 {
            // Row-major [out, in] in the file; column-major out × in in memory.
            assert_eq!(vals[o * 16 + i], ours[o + i * 12]);
        }
    }
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(ddpg::METADATA_FILE)).unwrap()).unwrap();
    assert_eq!(meta["format_version"], 1);
    assert_eq!(meta["actor"]["activations"], serde_json::json!(["relu", "relu", "tanh"]));
    assert_eq!(meta["critic"]["sizes"], serde_json::json!([5, 16, 12, 1]));
    // A fresh agent loads the model and acts the same.
    let mut fresh = agent(small(), 3, 2, 4);
    fresh.load(&dir).unwrap();
    let s = [0.3f32, 0.1, -0.5];
    let mut rng = stream(0, "x");
    assert_eq!(fresh.act(&s, Mode::Greedy, &mut rng).unwrap(), ag.act(&s, Mode::Greedy, &mut rng).unwrap());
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
    // One directory per test: tests run in parallel threads of one process.
    let dir = tmpdir(name);
    ag.save_model(&dir).unwrap();
    let bytes = std::fs::read(dir.join(ddpg::WEIGHTS_FILE)).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut owned: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
    for (name, t) in st.tensors() {
        let layer: usize = name.split('.').nth(1).unwrap().parse().unwrap();
        let data: Vec<u8> = if name.starts_with("critic") && name.ends_with("weight") {
            t.data()
                .chunks_exact(4)
                .flat_map(|b| f(layer, f32::from_le_bytes(b.try_into().unwrap())).to_le_bytes())
                .collect()
        } else {
            t.data().to_vec()
        };
        owned.push((name, t.shape().to_vec(), data));
    }
    let views: Vec<(String, safetensors::tensor::TensorView<'_>)> = owned
        .iter()
        .map(|(n, s, d)| {
            (n.clone(), safetensors::tensor::TensorView::new(safetensors::Dtype::F32, s.clone(), d).unwrap())
        })
        .collect();
    // Edited on purpose: with its checksum, so it is not taken for damage.
    let st = safetensors::serialize(views, None).unwrap();
    rl_core::io::write_atomic_checked(&dir.join(ddpg::WEIGHTS_FILE), &st).unwrap();
    ag.load_model(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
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
    assert!(matches!(
        ag.act(&[0.0, 0.0], Mode::Greedy, &mut rng),
        Err(AgentError::Length(rl_core::LengthError { what: "state", got: 2, expected: 3 }))
    ));
    assert!(matches!(
        ag.act(&[0.0, f32::NAN, 0.0], Mode::Explore, &mut rng),
        Err(AgentError::NonFinite(rl_core::NonFiniteError { what: "state", index: 1, .. }))
    ));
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
    fn is<T: Send + Sync>() {}
    is::<Ddpg>();
    is::<Mlp>();
    is::<ddpg::MlpWorkspace>();
    is::<ddpg::ReplayBuffer>();
    is::<DdpgError>();
    is::<ddpg::ParamsError>();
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
