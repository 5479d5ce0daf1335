//! Learning proof for the `ddpg` crate: DDPG or TD3 on the classic Pendulum-v1 dynamics (gym).
//!
//! `cargo run --release --example pendulum -- [--agent td3] --steps 20000 --seed N` trains (DDPG by
//! default), then prints as its last line `avg_episode_reward: X`, the mean return of 10 greedy
//! evaluation episodes.
#![allow(clippy::print_stdout)]

#[path = "../crates/ddpg/tests/support/pendulum.rs"]
mod pendulum_env;

use clap::Parser;

/// Which agent to train.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum AgentKind {
    /// DDPG (Lillicrap et al. 2015), the default.
    Ddpg,
    /// TD3 (Fujimoto et al. 2018) with rl-zoo's Pendulum-v1 settings.
    Td3,
}

/// Train DDPG or TD3 on Pendulum-v1 and evaluate it greedily.
#[derive(Parser, Debug)]
struct Args {
    /// The agent; each has its own defaults for the flags below (see the crate README).
    #[arg(long, value_enum, default_value_t = AgentKind::Ddpg)]
    agent: AgentKind,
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
    /// Replay capacity.
    #[arg(long)]
    replay: Option<usize>,
    /// Gaussian exploration σ.
    #[arg(long)]
    sigma: Option<f64>,
    /// TD3: train the actor and the targets every this many updates.
    #[arg(long)]
    policy_delay: Option<u64>,
    /// TD3: σ̃ of the target policy smoothing noise.
    #[arg(long)]
    target_noise: Option<f64>,
    /// TD3: clip of the target policy smoothing noise.
    #[arg(long)]
    target_noise_clip: Option<f64>,
    /// Write the trained model (safetensors + JSON) into this directory.
    #[arg(long)]
    save: Option<std::path::PathBuf>,
}

/// Applies the flags shared by both agents to `p` (DDPG's parameter struct, the shared fields of TD3).
fn shared_overrides(args: &Args, mut p: ddpg::DdpgParams) -> ddpg::DdpgParams {
    if let Some(h) = &args.hidden {
        p = p.hidden(h.clone());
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
    if let Some(v) = args.replay {
        p = p.replay_capacity(v);
    }
    if let Some(sigma) = args.sigma {
        p = p.noise(ddpg::NoiseParams::Gaussian { sigma });
    }
    p
}

/// Prints the run's summary, saves the model if asked, and returns the evaluation figure.
fn finish<A: rl_core::Agent + Clone>(
    args: &Args,
    report: pendulum_env::TrainReport<A>,
    start: std::time::Instant,
) -> anyhow::Result<f64> {
    println!(
        "seed {}: {} steps, {} episodes, {} updates ({} of the actor), last-10 training return {:.1}, {:.1} s",
        args.seed,
        args.steps,
        report.episodes,
        report.updates,
        report.actor_updates,
        report.last_train_returns,
        start.elapsed().as_secs_f64()
    );
    if let Some(dir) = &args.save {
        report.agent.save(dir)?;
        let mut agent = report.agent.clone();
        let mut rng = rl_core::rng::stream(0, "unused");
        let a = agent.act(&[1.0, 0.0, 0.5], rl_core::Mode::Greedy, &mut rng)?;
        println!("model saved to {}; greedy action at obs (1, 0, 0.5): {:.7}", dir.display(), a[0]);
    }
    Ok(report.avg_episode_reward)
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let start = std::time::Instant::now();
    let avg = match args.agent {
        AgentKind::Ddpg => {
            for (flag, set) in [
                ("--policy-delay", args.policy_delay.is_some()),
                ("--target-noise", args.target_noise.is_some()),
                ("--target-noise-clip", args.target_noise_clip.is_some()),
            ] {
                anyhow::ensure!(!set, "{flag} applies to --agent td3 only");
            }
            let p = shared_overrides(&args, pendulum_env::example_params());
            println!("params: {}", serde_json::to_string(&p)?);
            let report = pendulum_env::train(p.check()?, args.steps, args.seed, args.eval_episodes);
            finish(&args, report, start)?
        }
        AgentKind::Td3 => {
            let d = pendulum_env::example_td3_params();
            let s = shared_overrides(&args, d.shared());
            let mut p = ddpg::Td3Params {
                hidden: s.hidden,
                actor_lr: s.actor_lr,
                critic_lr: s.critic_lr,
                adam_beta1: s.adam_beta1,
                adam_beta2: s.adam_beta2,
                adam_eps: s.adam_eps,
                gamma: s.gamma,
                tau: s.tau,
                batch_size: s.batch_size,
                replay_capacity: s.replay_capacity,
                warmup_steps: s.warmup_steps,
                noise: s.noise,
                ..d
            };
            if let Some(v) = args.policy_delay {
                p = p.policy_delay(v);
            }
            if let Some(v) = args.target_noise {
                p = p.target_noise(v);
            }
            if let Some(v) = args.target_noise_clip {
                p = p.target_noise_clip(v);
            }
            println!("params: {}", serde_json::to_string(&p)?);
            let report = pendulum_env::train_td3(p.check()?, args.steps, args.seed, args.eval_episodes);
            finish(&args, report, start)?
        }
    };
    println!("avg_episode_reward: {avg:.2}");
    Ok(())
}
