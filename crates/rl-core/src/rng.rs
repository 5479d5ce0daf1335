//! Named, seedable random streams: one per consumer, so one component's draws never shift another's.

use rand::SeedableRng;

/// The PRNG every stream uses (portable, serialisable).
pub type RlRng = rand_pcg::Pcg64Mcg;

/// Derives the stream `name` of experiment seed `seed` (e.g. `stream(seed, "ddpg.noise")`).
pub fn stream(seed: u64, name: &str) -> RlRng {
    RlRng::seed_from_u64(stream_seed(seed, name))
}

/// The 64-bit seed of stream `name` under `seed`: FNV-1a of the name mixed with SplitMix64.
pub fn stream_seed(seed: u64, name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    splitmix64(seed ^ splitmix64(h))
}

/// One SplitMix64 output for `x` (a bijective 64-bit mixer).
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
