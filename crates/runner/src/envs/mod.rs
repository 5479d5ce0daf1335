//! The environments the runner knows: `[env.sim2d]` and `[env.torcs]` (entries of
//! [`crate::Registry::default`]), and real-TORCS launches.

pub mod launch;
pub mod sim2d;
pub mod torcs;
