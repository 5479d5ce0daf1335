//! What the DDPG and TD3 test files share: a toy task to run either agent on, the checks of
//! repeatability and resume, and reading and rewriting model files.
#![allow(dead_code, unreachable_pub)]

use std::path::{Path, PathBuf};

use ddpg::{Ddpg, Mlp, NoiseParams, Td3};
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, Mode, Persist, Transition, UpdateStats};

pub fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

pub fn tr<'a>(s: &'a [f32], a: &'a [f32], r: f32, s2: &'a [f32], terminated: bool) -> Transition<'a> {
    Transition { state: s, action: a, reward: f64::from(r), next_state: s2, terminated }
}

/// s' = clip(s + 0.3 a), r = −|s'|₁, terminated at the border.
pub fn toy_step(s: &[f32], a: &[f32]) -> (Vec<f32>, f32, bool) {
    let next: Vec<f32> =
        s.iter().enumerate().map(|(i, &x)| (x + 0.3 * a[i % a.len()]).clamp(-2.0, 2.0)).collect();
    let r = -next.iter().map(|x| x.abs()).sum::<f32>();
    let term = next[0].abs() >= 2.0;
    (next, r, term)
}

/// A fresh directory name for test `name` (one per test: tests run in parallel threads of one
/// process).
pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ddpg-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Both exploration noises.
pub fn noises() -> [NoiseParams; 2] {
    [
        NoiseParams::Gaussian { sigma: 0.2 },
        NoiseParams::OrnsteinUhlenbeck { theta: 0.15, sigma: 0.2, dt: 1.0 },
    ]
}

/// TD3's second critic loss, the only extra in its stats.
pub fn q2(st: &UpdateStats) -> f64 {
    let extra: Vec<_> = st.extra.iter().collect();
    assert_eq!(extra.len(), 1);
    assert_eq!(extra[0].0, "q2_loss");
    extra[0].1
}

/// An agent whose update stats a run logs.
pub trait Logged: Agent + Persist {
    /// Appends the bits of the losses in `st` to `log`, checking what the agent promises of them.
    fn log_stats(st: &UpdateStats, log: &mut Vec<u64>);
}

impl Logged for Ddpg {
    fn log_stats(st: &UpdateStats, log: &mut Vec<u64>) {
        log.push(st.q_loss.to_bits());
        log.push(st.policy_loss.expect("DDPG trains its actor at every update").to_bits());
    }
}

impl Logged for Td3 {
    /// A policy loss as its bits, or u64::MAX when the update did not train the actor.
    fn log_stats(st: &UpdateStats, log: &mut Vec<u64>) {
        log.push(st.q_loss.to_bits());
        log.push(q2(st).to_bits());
        log.push(st.policy_loss.map_or(u64::MAX, f64::to_bits));
    }
}

/// `n` act/step/observe/update cycles on the toy task, logging the bits of every action and loss.
pub fn run<A: Logged>(
    ag: &mut A,
    state: &mut Vec<f32>,
    rngs: &mut (RlRng, RlRng),
    n: usize,
    log: &mut Vec<u64>,
) {
    for _ in 0..n {
        let a = ag.act(state, Mode::Explore, &mut rngs.0).unwrap();
        let (next, r, term) = toy_step(state, &a);
        ag.observe(tr(state, &a, r, &next, term)).unwrap();
        log.extend(a.iter().map(|x| u64::from(x.to_bits())));
        if let Some(st) = ag.update(&mut rngs.1).unwrap() {
            A::log_stats(&st, log);
        }
        if term {
            ag.begin_episode();
            *state = vec![0.1; state.len()];
        } else {
            *state = next;
        }
    }
}

/// Two runs of 60 steps of an agent from `make` (state 3) give the same log and `fingerprint`;
/// returns the log's length.
pub fn run_twice<A: Logged, F: PartialEq + std::fmt::Debug>(
    make: impl Fn() -> A,
    fingerprint: impl Fn(&A) -> F,
) -> usize {
    let go = || {
        let mut ag = make();
        let mut log = Vec::new();
        run(&mut ag, &mut vec![0.1; 3], &mut (stream(9, "n"), stream(9, "r")), 60, &mut log);
        (log, fingerprint(&ag))
    };
    let (a, b) = (go(), go());
    assert_eq!(a, b);
    a.0.len()
}

/// Runs `total` steps uninterrupted, and `first` steps, a checkpoint (`at_checkpoint` sees the
/// agent first), then the rest on a fresh agent of another initialisation restored from it:
/// asserts the same logs and returns both agents (uninterrupted, resumed) and the checkpoint.
/// `make(seed)` builds an agent for state 3.
pub fn resume<A: Logged>(
    make: impl Fn(u64) -> A,
    first: usize,
    total: usize,
    at_checkpoint: impl FnOnce(&A),
) -> (A, A, Vec<u8>) {
    let mut whole = make(7);
    let mut state = vec![0.1; 3];
    let mut rngs = (stream(7, "n"), stream(7, "r"));
    let mut log_whole = Vec::new();
    run(&mut whole, &mut state, &mut rngs, total, &mut log_whole);
    let mut head = make(7);
    let mut state = vec![0.1; 3];
    let mut rngs = (stream(7, "n"), stream(7, "r"));
    let mut log = Vec::new();
    run(&mut head, &mut state, &mut rngs, first, &mut log);
    at_checkpoint(&head);
    let mut bytes = Vec::new();
    head.save_state(&mut bytes).unwrap();
    drop(head);
    let mut second = make(99);
    second.load_state(&mut bytes.as_slice()).unwrap();
    run(&mut second, &mut state, &mut rngs, total - first, &mut log);
    assert_eq!(log, log_whole);
    (whole, second, bytes)
}

/// `other` (of another shape) refuses the checkpoint `bytes`, and it refuses them truncated.
pub fn assert_refuses<A: Persist>(other: &mut A, bytes: &[u8]) {
    assert!(other.load_state(&mut &bytes[..]).is_err());
    assert!(other.load_state(&mut &bytes[..bytes.len() - 3]).is_err());
}

/// Little-endian f32 values.
pub fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect()
}

/// The values of layer `l`'s weights of `m` as a model file stores them ([out, in] row-major, as
/// `torch.nn.Linear`), from ours (out × in column-major).
pub fn torch_weights(m: &Mlp, l: usize) -> Vec<f32> {
    let (inp, out) = (m.sizes()[l], m.sizes()[l + 1]);
    let ours = &m.params()[m.weight_range(l)];
    (0..out * inp).map(|k| ours[(k / inp) + (k % inp) * out]).collect()
}

/// The tensors of the weights file in `dir` as (name, shape, values).
pub fn read_weights(dir: &Path) -> Vec<(String, Vec<usize>, Vec<f32>)> {
    let bytes = std::fs::read(dir.join(ddpg::WEIGHTS_FILE)).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    st.tensors().into_iter().map(|(name, t)| (name, t.shape().to_vec(), f32s(t.data()))).collect()
}

/// Writes `tensors` (name, shape, values) as the weights file in `dir`, with its checksum (edited
/// on purpose, so it is not taken for damage).
pub fn write_weights<N: AsRef<str>>(dir: &Path, tensors: &[(N, Vec<usize>, Vec<f32>)]) {
    let bytes: Vec<Vec<u8>> =
        tensors.iter().map(|(_, _, v)| v.iter().flat_map(|x| x.to_le_bytes()).collect()).collect();
    let views: Vec<(String, safetensors::tensor::TensorView<'_>)> = tensors
        .iter()
        .zip(&bytes)
        .map(|((n, s, _), b)| {
            let view = safetensors::tensor::TensorView::new(safetensors::Dtype::F32, s.clone(), b).unwrap();
            (n.as_ref().to_string(), view)
        })
        .collect();
    let st = safetensors::serialize(views, None).unwrap();
    rl_core::io::write_atomic_checked(&dir.join(ddpg::WEIGHTS_FILE), &st).unwrap();
}

/// Saves `ag`'s model in a directory for test `name`, replaces each tensor's values by
/// `edit(name, values)` and loads the model back into `ag` (online and target networks).
pub fn edit_model<A: Agent>(ag: &mut A, name: &str, edit: impl Fn(&str, Vec<f32>) -> Vec<f32>) {
    let dir = tmpdir(name);
    ag.save(&dir).unwrap();
    let tensors: Vec<_> =
        read_weights(&dir).into_iter().map(|(n, s, v)| (n.clone(), s, edit(&n, v))).collect();
    write_weights(&dir, &tensors);
    ag.load(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `ag` after 20 steps of the toy task (state 3), its model saved in a directory for test `name`:
/// the directory and the bytes of its weights file.
pub fn trained_and_saved<A: Logged>(ag: &mut A, name: &str) -> (PathBuf, Vec<u8>) {
    let mut state = vec![0.1; 3];
    run(ag, &mut state, &mut (stream(3, "n"), stream(3, "r")), 20, &mut Vec::new());
    let dir = tmpdir(name);
    ag.save(&dir).unwrap();
    let bytes = std::fs::read(dir.join(ddpg::WEIGHTS_FILE)).unwrap();
    (dir, bytes)
}

/// Compiles only for `T: Send + Sync`.
pub fn is_send_sync<T: Send + Sync>() {}

/// A fresh agent that loaded `ag`'s model from `dir` acts greedily as `ag` does.
pub fn assert_acts_alike(fresh: &mut dyn Agent, ag: &mut dyn Agent) {
    let s = [0.3f32, 0.1, -0.5];
    let mut rng = stream(0, "x");
    assert_eq!(fresh.act(&s, Mode::Greedy, &mut rng).unwrap(), ag.act(&s, Mode::Greedy, &mut rng).unwrap());
}

/// `ag` (state 3) refuses a state of the wrong length and one holding `bad` at index 1.
pub fn assert_refuses_bad_states(ag: &mut dyn Agent, bad: f32) {
    let mut rng = stream(0, "x");
    assert!(matches!(
        ag.act(&[0.0, 0.0], Mode::Greedy, &mut rng),
        Err(rl_core::AgentError::Length(rl_core::LengthError { what: "state", got: 2, expected: 3 }))
    ));
    assert!(matches!(
        ag.act(&[0.0, bad, 0.0], Mode::Explore, &mut rng),
        Err(rl_core::AgentError::NonFinite(rl_core::NonFiniteError { what: "state", index: 1, .. }))
    ));
}

/// The warm-up action an Explore call draws from `rng` (uniform in [−1, 1]), drawn from a copy.
pub fn warmup_action(rng: &RlRng, action_dim: usize) -> Vec<f32> {
    use rand::RngExt;
    let mut check = rng.clone();
    (0..action_dim).map(|_| 2.0 * check.random::<f32>() - 1.0).collect()
}

/// The Explore action clip(μ(s) + σ N(0, 1), −1, 1) after warm-up, with the noise drawn from a copy
/// of `rng`.
pub fn noisy_action(mu: &[f32], sigma: f64, rng: &RlRng) -> Vec<f32> {
    let mut check = rng.clone();
    mu.iter().map(|&m| (m + (sigma * ddpg::standard_normal(&mut check)) as f32).clamp(-1.0, 1.0)).collect()
}
