//! artpilot: Fuzzy ART + DDPG (+ curiosity) obstacle avoidance, a reproduction of Ye & Zhou.
//!
//! This facade re-exports every crate of the workspace.

pub use assets;
pub use curiosity;
pub use ddpg;
pub use fuzzy_art;
pub use job_pool;
pub use report;
pub use rl_core;
pub use runner;
pub use sim2d;
pub use slurm_array;
pub use toml_keys;
pub use torcs_link;
