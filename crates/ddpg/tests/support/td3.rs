//! Helpers shared by the TD3 test files (with `toy.rs`).
#![allow(dead_code, unreachable_pub)]

use ddpg::{Td3, Td3Params};
use rl_core::rng::stream;

pub fn td3(p: Td3Params, s: usize, a: usize, seed: u64) -> Td3 {
    Td3::new(p.check().unwrap(), s, a, &mut stream(seed, "init")).unwrap()
}

pub fn small() -> Td3Params {
    Td3Params::default().hidden(vec![16, 12]).batch_size(8).replay_capacity(100).warmup_steps(10)
}
