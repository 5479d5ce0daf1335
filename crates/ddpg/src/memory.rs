//! The most memory a [`crate::Ddpg`] or [`crate::Td3`] agent takes over a run, from its checked
//! parameters alone ([`rl_core::memory`]): what the constructors allocate, what filling the replay
//! buffer adds, and the copies that saving a model makes. `tests/memory.rs` checks it against the
//! bytes really allocated, under a counting allocator.

use rl_core::memory::{Bound, Bytes, MemoryNeed};

/// Bytes of a full replay buffer of `capacity` transitions: per transition the state, the next
/// state, the action, the reward and the terminated flag, all `f32`:
/// `capacity × (2·state_dim + action_dim + 2) × 4`.
pub fn replay_bytes(capacity: usize, state_dim: usize, action_dim: usize) -> Bytes {
    Bytes::f32s(per_transition(state_dim, action_dim)) * capacity as u64
}

fn per_transition(state_dim: usize, action_dim: usize) -> u64 {
    2 * state_dim as u64 + action_dim as u64 + 2
}

/// The widths of the actor (`state → hidden… → action`) and the critic (`state + action → hidden…
/// → 1`), as [`crate::Ddpg`] builds them.
fn widths(hidden: &[usize], state_dim: usize, action_dim: usize) -> [Vec<usize>; 2] {
    let with = |first, last| std::iter::once(first).chain(hidden.iter().copied()).chain([last]).collect();
    [with(state_dim, action_dim), with(state_dim + action_dim, 1)]
}

/// Parameters of an MLP of widths `sizes`: Σ (in + 1) × out.
fn params(sizes: &[usize]) -> u64 {
    sizes.windows(2).map(|w| (w[0] as u64 + 1).saturating_mul(w[1] as u64)).fold(0, u64::saturating_add)
}

/// Bytes of one [`crate::Mlp`]: its parameters, plus its widths, offsets and activations.
fn mlp_bytes(sizes: &[usize]) -> Bytes {
    Bytes::f32s(params(sizes)) + Bytes::of(2 * sizes.len() as u64, 8) + Bytes(sizes.len() as u64)
}

/// Bytes of an [`crate::MlpWorkspace`] for `batch` samples: every layer's activations, two
/// gradient buffers of the widest layer, the thin kernels' transposed weights and scratch.
fn workspace_bytes(sizes: &[usize], batch: usize) -> Bytes {
    let b = batch as u64;
    let widest = sizes.iter().copied().max().unwrap_or(0) as u64;
    let acts: u64 = sizes.iter().map(|&s| s as u64 * b).fold(0, u64::saturating_add);
    let thin = sizes.windows(2).filter(|w| w[1] <= crate::THIN_OUTPUTS).map(|w| (w[0] * w[1]) as u64).max();
    let headers = Bytes::of(sizes.len() as u64 + 1, 24) + Bytes::of(sizes.len() as u64, 8);
    Bytes::f32s(acts.saturating_add(2 * widest * b).saturating_add(2 * thin.unwrap_or(0))) + headers
}

/// The scratch of the matrix products, per thread: gemm (faer's kernels) packs into a slab of one
/// L2 cache as cpuid reports it, allocated at a thread's first product and kept. 4 MiB on the
/// project's VM (measured by `tests/memory.rs`), and gemm's default when it cannot tell; CPUs
/// whose L2 reports larger would need more.
pub const MATMUL_SCRATCH: Bytes = Bytes(4 << 20);

/// What saving or loading a model writes besides the weights (metadata, tensor names, paths).
const MODEL_METADATA: Bytes = Bytes(16 << 10);

/// The parameters that size an agent.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shape<'a> {
    pub(crate) hidden: &'a [usize],
    pub(crate) batch_size: usize,
    pub(crate) replay_capacity: usize,
}

/// What an agent with `critics` critics (DDPG 1, TD3 2) takes, by part, with keys relative to its
/// section: `replay_capacity` (the full ring, however lazily it fills), `hidden` (every network
/// with its target, gradient and two Adam moments, and the copies saving a model makes) and
/// `batch_size` (the mini-batch, the workspaces and the per-batch vectors).
pub(crate) fn agent_memory(
    shape: Shape<'_>,
    critics: usize,
    state_dim: usize,
    action_dim: usize,
) -> Vec<MemoryNeed> {
    let p = shape;
    let [actor, critic] = widths(p.hidden, state_dim, action_dim);
    let c = critics as u64;
    // Online and target nets, then the gradient and Adam's m and v of each.
    let trained = |sizes: &[usize]| mlp_bytes(sizes) * 2 + Bytes::f32s(params(sizes)) * 3;
    // Saving a model holds the online nets' weights twice more (as tensors, then as the file);
    // loading one holds the file, a copy of the nets and one layer's decoded weights; both write
    // a little metadata besides.
    let online = params(&actor).saturating_add(c.saturating_mul(params(&critic)));
    let layer = actor.windows(2).chain(critic.windows(2)).map(params).max().unwrap_or(0);
    let model = Bytes::f32s(online) * 2 + Bytes::f32s(layer) + MODEL_METADATA;
    let nets = trained(&actor) + trained(&critic) * c + model + MATMUL_SCRATCH;
    let (b, a) = (p.batch_size as u64, action_dim as u64);
    // The batch (s, a, r, s', terminated and the sampled indices), then dloss/da and the targets;
    // TD3 also keeps the smoothing noise, the target actions and Q1(s', a').
    let batch = Bytes::f32s(per_transition(state_dim, action_dim) * b) + Bytes::of(b, 8);
    let vectors = Bytes::f32s(a * b + b) + if critics > 1 { Bytes::f32s(2 * a * b + b) } else { Bytes(0) };
    let explorer = workspace_bytes(&actor, 1) + Bytes::of(a, 4 + 8);
    let work = workspace_bytes(&actor, p.batch_size) + workspace_bytes(&critic, p.batch_size);
    let critics_what = if critics == 1 { "critic".to_string() } else { format!("{critics} critics") };
    // A checkpoint writes (and a resume reads) every vector through one buffer of at most 2^16 f32.
    let longest =
        [(p.replay_capacity as u64).saturating_mul(state_dim as u64), params(&actor), params(&critic)];
    let io = Bytes::f32s(longest.into_iter().max().unwrap_or(0).min(1 << 16));
    vec![
        MemoryNeed::new(
            "replay_capacity",
            "the replay buffer",
            Bound::AtMost(replay_bytes(p.replay_capacity, state_dim, action_dim) + io),
        ),
        MemoryNeed::new(
            "hidden",
            format!("the actor and {critics_what} (targets, gradients, Adam moments)"),
            Bound::AtMost(nets),
        ),
        MemoryNeed::new(
            "batch_size",
            "the mini-batch and the workspaces",
            Bound::AtMost(batch + vectors + explorer + work),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replay_bytes_by_hand() {
        // 200,000 transitions of the 2D world's FARTDDPG arm: state 2 × 9 = 18, action 2:
        // (2·18 + 2 + 2) = 40 f32 = 160 bytes each.
        assert_eq!(replay_bytes(200_000, 18, 2), Bytes(200_000 * 160));
        // 10^11 transitions do not overflow; absurd ones saturate.
        assert_eq!(replay_bytes(100_000_000_000, 18, 2), Bytes(16_000_000_000_000));
        assert_eq!(replay_bytes(usize::MAX, 18, 2), Bytes(u64::MAX));
    }

    #[test]
    fn network_bytes_by_hand() {
        // state 3, action 1, hidden [4]: actor 3→4→1 has (3+1)·4 + (4+1)·1 = 21 parameters,
        // critic 4→4→1 has (4+1)·4 + (4+1)·1 = 25.
        let [a, c] = widths(&[4], 3, 1);
        assert_eq!((a.as_slice(), c.as_slice()), (&[3, 4, 1][..], &[4, 4, 1][..]));
        assert_eq!((params(&a), params(&c)), (21, 25));
        let p = Shape { hidden: &[4], batch_size: 2, replay_capacity: 10 };
        let needs = agent_memory(p, 1, 3, 1);
        let by = |k: &str| needs.iter().find(|n| n.key == k).unwrap().bytes().0;
        // The ring, and the checkpoint's buffer for its longest vector (10 states of 3).
        assert_eq!(by("replay_capacity"), 10 * (2 * 3 + 1 + 2) * 4 + 30 * 4);
        // Each net: online + target (parameters and 3 widths, 3 offsets as u64, 2 activations),
        // then gradient, m and v; for the model files two copies of the online weights, the
        // largest layer (critic 4→4: 20) and the metadata; the matmul scratch.
        let meta = 6 * 8 + 3;
        let files = 2 * (21 + 25) * 4 + 20 * 4 + (16 << 10);
        let nets =
            (2 * (21 * 4 + meta) + 3 * 21 * 4) + (2 * (25 * 4 + meta) + 3 * 25 * 4) + files + (4 << 20);
        assert_eq!(by("hidden"), nets);
        // Batch of 2: 2 × 9 f32 + 2 indices; dloss/da and targets 2 × (1 + 1) f32; the explorer's
        // noise (f32 and f64 per action); workspaces: actor at 1 and 2, critic at 2 (activations,
        // 2 × widest, twice the largest thin layer (≤ 4 outputs: actor 3×4, critic 4×4), headers).
        let ws = |sizes: [u64; 3], b: u64, thin: u64| {
            (sizes.iter().sum::<u64>() * b + 2 * 4 * b + 2 * thin) * 4 + 4 * 24 + 3 * 8
        };
        let work = ws([3, 4, 1], 1, 12) + ws([3, 4, 1], 2, 12) + ws([4, 4, 1], 2, 16);
        assert_eq!(by("batch_size"), 2 * 9 * 4 + 2 * 8 + 4 * 4 + 12 + work);
        // TD3: a second critic, and 2·a·b + b more floats.
        let td3 = agent_memory(p, 2, 3, 1);
        let td3_nets = nets + 2 * (25 * 4 + meta) + 3 * 25 * 4 + 2 * 25 * 4;
        assert_eq!(td3[1].bytes().0, td3_nets);
        assert_eq!(td3[2].bytes().0, by("batch_size") + (2 * 2 + 2) * 4);
        assert!(td3[1].what.contains("2 critics"), "{}", td3[1].what);
    }
}
