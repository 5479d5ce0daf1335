//! Learning proof for the `ddpg` crate: DDPG on the classic Pendulum-v1 dynamics (gym).
//!
//! `cargo run --release --example pendulum -- --steps 20000 --seed N` trains, then prints as its
//! last line `avg_episode_reward: X`, the mean return of 10 greedy evaluation episodes.
#![allow(clippy::print_stdout)]

#[path = "../crates/ddpg/tests/support/pendulum.rs"]
mod pendulum_env;

use clap::Parser;

/// Train DDPG on Pendulum-v1 and evaluate it greedily.
#[derive(Parser, Debug)]
struct Args {
    /// Environment steps of training (one update per step after warm-up).
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Seed of every random stream (init, noise, replay, env).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Greedy evaluation episodes.
    #[arg(long, default_value_t = 10)]
    eval_episodes: u64,
    /// Hidden layer widths, comma-separated.
    #[arg(long, value_delimiter = ',')]
    hidden: Option<Vec<usize>>,
    /// Actor learning rate.
    #[arg(long)]
    actor_lr: Option<f32>,
    /// Critic learning rate.
    #[arg(long)]
    critic_lr: Option<f32>,
    /// Discount.
    #[arg(long)]
    gamma: Option<f32>,
    /// Soft update rate.
    #[arg(long)]
    tau: Option<f32>,
    /// Mini-batch size.
    #[arg(long)]
    batch: Option<usize>,
    /// Warm-up steps of uniform random actions.
    #[arg(long)]
    warmup: Option<u64>,
    /// Gaussian exploration σ.
    #[arg(long)]
    sigma: Option<f64>,
    /// Write the trained model (safetensors + JSON) into this directory.
    #[arg(long)]
    save: Option<std::path::PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut p = pendulum_env::example_params();
    if let Some(h) = args.hidden {
        p = p.hidden(h);
    }
    if let Some(v) = args.actor_lr {
        p = p.actor_lr(v);
    }
    if let Some(v) = args.critic_lr {
        p = p.critic_lr(v);
    }
    if let Some(v) = args.gamma {
        p = p.gamma(v);
    }
    if let Some(v) = args.tau {
        p = p.tau(v);
    }
    if let Some(v) = args.batch {
        p = p.batch_size(v);
    }
    if let Some(v) = args.warmup {
        p = p.warmup_steps(v);
    }
    if let Some(sigma) = args.sigma {
        p = p.noise(ddpg::NoiseParams::Gaussian { sigma });
    }
    println!("params: {}", serde_json::to_string(&p)?);
    let start = std::time::Instant::now();
    let report = pendulum_env::train(p.check()?, args.steps, args.seed, args.eval_episodes);
    println!(
        "seed {}: {} steps, {} episodes, {} updates, last-10 training return {:.1}, {:.1} s",
        args.seed,
        args.steps,
        report.episodes,
        report.agent.updates(),
        report.last_train_returns,
        start.elapsed().as_secs_f64()
    );
    if let Some(dir) = &args.save {
        use rl_core::Agent;
        report.agent.save(dir)?;
        let mut agent = report.agent.clone();
        let mut rng = rl_core::rng::stream(0, "unused");
        let a = agent.act(&[1.0, 0.0, 0.5], rl_core::Mode::Greedy, &mut rng)?;
        println!("model saved to {}; greedy action at obs (1, 0, 0.5): {:.7}", dir.display(), a[0]);
    }
    println!("avg_episode_reward: {:.2}", report.avg_episode_reward);
    Ok(())
}
