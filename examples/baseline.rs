//! Runs a hand-written baseline policy on a built-in layout or family with the evaluation jitter
//! and prints the mean external return.
//!
//! `cargo run --release --example baseline -- --policy reactive|straight|random|circle
//!  [--circle-after K] --layout training|generalization|generalization-dense|NAME:k
//!  --episodes N --seed S`
//!
//! Episode k (0-based) runs on member k mod (number of layouts) with reset seed S + k. The last
//! line is `avg_episode_reward: X`.
#![allow(clippy::print_stdout)]

use anyhow::Context;
use clap::Parser;
use sim2d::{Baseline, CIRCLE_AFTER_DEFAULT, Sim2dConfig, evaluate_baseline, layout_set};

/// Evaluate a sim2d baseline policy.
#[derive(Parser, Debug)]
struct Args {
    /// reactive, straight, random or circle.
    #[arg(long)]
    policy: String,
    /// K for circle: straight steps before turning.
    #[arg(long, default_value_t = CIRCLE_AFTER_DEFAULT)]
    circle_after: u32,
    /// A layout or family name, or FAMILY:k (1-based).
    #[arg(long, default_value = "training")]
    layout: String,
    /// Number of episodes (spread over a family's members).
    #[arg(long, default_value_t = 10)]
    episodes: usize,
    /// Seed of episode 0 (episode k uses seed + k).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print every episode.
    #[arg(long)]
    verbose: bool,
}

#[path = "support/cli.rs"]
mod cli;

fn main() -> std::process::ExitCode {
    cli::run(real_main)
}

fn real_main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut policy: Baseline = args.policy.parse().map_err(anyhow::Error::msg)?;
    if let Baseline::Circle { after } = &mut policy {
        *after = args.circle_after;
    }
    let layouts = layout_set(&args.layout).with_context(|| format!("--layout {}", args.layout))?;
    let config = Sim2dConfig::default().check()?;
    let summary = evaluate_baseline(&config, policy, &layouts, args.episodes, args.seed)?;
    if args.verbose {
        for e in &summary.episodes {
            println!(
                "{} seed {}: reward {} steps {} collided {}",
                e.layout, e.seed, e.reward, e.steps, e.collided
            );
        }
    }
    println!(
        "policy {policy} on {} ({} layouts), {} episodes, seeds {}..{}",
        args.layout,
        layouts.len(),
        args.episodes,
        args.seed,
        args.seed + args.episodes as u64
    );
    println!("avg_episode_reward: {}", summary.mean_reward);
    Ok(())
}
