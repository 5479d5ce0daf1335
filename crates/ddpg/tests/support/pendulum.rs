//! Classic Pendulum-v1 (gym) as an `rl_core::Env`, and a DDPG / TD3 training loop on it. Shared by
//! the root example `pendulum` (through `#[path]`) and the crate's learning test.
#![allow(dead_code, unreachable_pub)]

use std::f64::consts::PI;
use std::io::{Read, Write};

use ddpg::{Ddpg, DdpgValidParams, Td3, Td3ValidParams};
use rand::RngExt;
use rl_core::persist::{read_value, write_value};
use rl_core::rng::{RlRng, stream, stream_seed};
use rl_core::{Agent, Env, EnvError, EnvSpec, Mode, Persist, PersistError, Real, Step, StepInfo, Transition};

/// gym's Pendulum-v1: g = 10, m = 1, l = 1, dt = 0.05, max torque 2, max speed 8, 200 steps.
pub struct Pendulum {
    spec: EnvSpec,
    theta: f64,
    theta_dot: f64,
    t: u32,
    running: bool,
    rng: RlRng,
}

const G: f64 = 10.0;
const M: f64 = 1.0;
const L: f64 = 1.0;
const DT: f64 = 0.05;
const MAX_TORQUE: f64 = 2.0;
const MAX_SPEED: f64 = 8.0;
/// Episode length (steps), then truncated.
pub const EPISODE_STEPS: u32 = 200;

/// θ mapped into [−π, π).
pub fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// A pendulum whose `reset(None)` draws from `seed`.
    pub fn new(seed: u64) -> Self {
        let spec = EnvSpec::new(3, 1, vec![-1.0, -1.0, -8.0], vec![1.0, 1.0, 8.0]).expect("valid spec");
        Self { spec, theta: 0.0, theta_dot: 0.0, t: 0, running: false, rng: stream(seed, "pendulum") }
    }

    fn obs(&self) -> Vec<Real> {
        vec![self.theta.cos() as Real, self.theta.sin() as Real, self.theta_dot as Real]
    }

    /// The state (θ, θ̇).
    pub fn state(&self) -> (f64, f64) {
        (self.theta, self.theta_dot)
    }

    /// Sets the state (for tests).
    pub fn set_state(&mut self, theta: f64, theta_dot: f64) {
        self.theta = theta;
        self.theta_dot = theta_dot;
        self.t = 0;
        self.running = true;
    }
}

impl Persist for Pendulum {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_value(w, &(self.theta, self.theta_dot, self.t, self.running, &self.rng))
    }
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        (self.theta, self.theta_dot, self.t, self.running, self.rng) = read_value(r, "pendulum")?;
        Ok(())
    }
}

impl Env for Pendulum {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        if let Some(s) = seed {
            self.rng = stream(s, "pendulum");
        }
        self.theta = self.rng.random_range(-PI..=PI);
        self.theta_dot = self.rng.random_range(-1.0..=1.0);
        self.t = 0;
        self.running = true;
        Ok(self.obs())
    }

    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        let mut a = [0.0];
        let clipped = rl_core::check_action(action, 1, &mut a)?;
        let u = f64::from(a[0]) * MAX_TORQUE;
        let (th, thdot) = (self.theta, self.theta_dot);
        let cost = angle_normalize(th).powi(2) + 0.1 * thdot * thdot + 0.001 * u * u;
        let new_thdot = (thdot + (3.0 * G / (2.0 * L) * th.sin() + 3.0 / (M * L * L) * u) * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        self.t += 1;
        let truncated = self.t >= EPISODE_STEPS;
        self.running = !truncated;
        Ok(Step {
            obs: self.obs(),
            reward: -cost,
            terminated: false,
            truncated,
            info: StepInfo { collision: false, action_clipped: clipped, backend_restart: false },
        })
    }
}

/// Mean external return of `episodes` greedy episodes, episode k started with seed `eval_seed + k`.
pub fn evaluate(agent: &mut dyn Agent, episodes: u64, eval_seed: u64) -> f64 {
    let mut env = Pendulum::new(eval_seed);
    let mut rng = stream(eval_seed, "eval");
    let mut total = 0.0;
    for k in 0..episodes {
        let mut obs = env.reset(Some(eval_seed + k)).expect("reset");
        loop {
            let a = agent.act(&obs, Mode::Greedy, &mut rng).expect("act");
            let step = env.step(&a).expect("step");
            total += step.reward;
            obs = step.obs;
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    total / episodes as f64
}

/// Result of [`train`].
pub struct TrainReport<A> {
    /// The trained agent.
    pub agent: A,
    /// Mean greedy return over the evaluation episodes.
    pub avg_episode_reward: f64,
    /// Training episodes finished.
    pub episodes: u64,
    /// Updates done (each trains the critic or critics).
    pub updates: u64,
    /// Updates that trained the actor (all of them for DDPG; every `policy_delay`-th for TD3).
    pub actor_updates: u64,
    /// Mean return of the last 10 training episodes.
    pub last_train_returns: f64,
}

/// Trains DDPG for `steps` env steps from `seed` (streams "ddpg.init", "ddpg.noise", "ddpg.replay",
/// "env"), then evaluates `eval_episodes` greedy episodes (seeds 1_000_000 + k).
pub fn train(params: DdpgValidParams, steps: u64, seed: u64, eval_episodes: u64) -> TrainReport<Ddpg> {
    let agent = Ddpg::new(params, 3, 1, &mut stream(seed, "ddpg.init")).expect("agent");
    train_agent(agent, "ddpg", steps, seed, eval_episodes)
}

/// [`train`] for TD3 (streams "td3.init", "td3.noise", "td3.replay", "env").
pub fn train_td3(params: Td3ValidParams, steps: u64, seed: u64, eval_episodes: u64) -> TrainReport<Td3> {
    let agent = Td3::new(params, 3, 1, &mut stream(seed, "td3.init")).expect("agent");
    train_agent(agent, "td3", steps, seed, eval_episodes)
}

/// The training loop: one act, one env step, one observe and one update per step; the agent's
/// streams are "{prefix}.noise" and "{prefix}.replay".
pub fn train_agent<A: Agent>(
    mut agent: A,
    prefix: &str,
    steps: u64,
    seed: u64,
    eval_episodes: u64,
) -> TrainReport<A> {
    let mut noise_rng = stream(seed, &format!("{prefix}.noise"));
    let mut replay_rng = stream(seed, &format!("{prefix}.replay"));
    let mut env = Pendulum::new(stream_seed(seed, "env"));
    let mut obs = env.reset(None).expect("reset");
    agent.begin_episode();
    let (mut episodes, mut ret, mut updates, mut actor_updates) = (0u64, 0.0, 0u64, 0u64);
    let mut returns = Vec::new();
    for _ in 0..steps {
        let a = agent.act(&obs, Mode::Explore, &mut noise_rng).expect("act");
        let step = env.step(&a).expect("step");
        ret += step.reward;
        agent
            .observe(Transition {
                state: &obs,
                action: &a,
                reward: step.reward,
                next_state: &step.obs,
                terminated: step.terminated,
            })
            .expect("observe");
        if let Some(stats) = agent.update(&mut replay_rng).expect("update") {
            updates += 1;
            actor_updates += u64::from(stats.policy_loss.is_some());
        }
        if step.terminated || step.truncated {
            episodes += 1;
            returns.push(ret);
            ret = 0.0;
            obs = env.reset(None).expect("reset");
            agent.begin_episode();
        } else {
            obs = step.obs;
        }
    }
    let tail = &returns[returns.len().saturating_sub(10)..];
    let last_train_returns = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    let avg_episode_reward = evaluate(&mut agent, eval_episodes, 1_000_000);
    TrainReport { agent, avg_episode_reward, episodes, updates, actor_updates, last_train_returns }
}

/// The DDPG settings the example uses by default (README: figures for seeds 0–4).
pub fn example_params() -> ddpg::DdpgParams {
    ddpg::DdpgParams::default()
        .hidden(vec![64, 64])
        .actor_lr(1e-3)
        .critic_lr(1e-3)
        .gamma(0.98)
        .tau(0.005)
        .warmup_steps(1_000)
        .batch_size(64)
        .replay_capacity(200_000)
}

/// The TD3 settings of the example: Stable-Baselines3 rl-zoo's TD3 Pendulum-v1 entry (net_arch
/// [400, 300], learning rate 1e-3, γ 0.98, buffer 200,000, learning_starts 10,000, normal noise σ 0.1)
/// with SB3's TD3 defaults for the rest (batch 256, τ 0.005, policy_delay 2, target noise 0.2 clipped
/// at 0.5). One update per env step (the zoo trains once per 200-step episode with as many gradient
/// steps as the episode had env steps: the same count).
pub fn example_td3_params() -> ddpg::Td3Params {
    ddpg::Td3Params::default()
        .hidden(vec![400, 300])
        .actor_lr(1e-3)
        .critic_lr(1e-3)
        .gamma(0.98)
        .tau(0.005)
        .warmup_steps(10_000)
        .batch_size(256)
        .replay_capacity(200_000)
        .noise(ddpg::NoiseParams::Gaussian { sigma: 0.1 })
        .policy_delay(2)
        .target_noise(0.2)
        .target_noise_clip(0.5)
}
