//! Hand-written baseline policies: the sanity check that the world is neither trivial nor
//! impossible, and the reference row of the runner's report.

use rand::Rng;
use rl_core::rng::{RlRng, stream};
use rl_core::{Env, Real};

use crate::config::ValidSim2dConfig;
use crate::layout::Layout;
use crate::{Sim2d, Sim2dError};

/// Default `K` of the `circle` baseline (straight steps before turning).
pub const CIRCLE_AFTER_DEFAULT: u32 = 6;

/// A baseline policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum Baseline {
    /// Steer away from the side whose sensors read closer (see [`BaselinePolicy::act`]).
    Reactive,
    /// a = 0 for ever.
    Straight,
    /// a ~ U[-1, 1], seeded per episode (`stream(episode_seed, "sim2d.baseline.random")`).
    Random,
    /// a = 0 for `after` steps, then a = −1 for ever (θ decreases: the car turns towards the top
    /// of the field): the exploit of a survival-only reward.
    Circle {
        /// Straight steps K before turning.
        after: u32,
    },
}

impl std::fmt::Display for Baseline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Reactive => f.write_str("reactive"),
            Self::Straight => f.write_str("straight"),
            Self::Random => f.write_str("random"),
            Self::Circle { after } => write!(f, "circle(K={after})"),
        }
    }
}

impl std::str::FromStr for Baseline {
    type Err = String;
    /// `reactive`, `straight`, `random` or `circle` (K = 6).
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "reactive" => Ok(Self::Reactive),
            "straight" => Ok(Self::Straight),
            "random" => Ok(Self::Random),
            "circle" => Ok(Self::Circle { after: CIRCLE_AFTER_DEFAULT }),
            other => Err(format!("unknown policy {other:?}: expected reactive, straight, random or circle")),
        }
    }
}

/// A baseline with its per-episode state (step counter, random stream).
#[derive(Clone, Debug)]
pub struct BaselinePolicy {
    kind: Baseline,
    step: u32,
    rng: RlRng,
}

impl BaselinePolicy {
    /// A fresh episode of `kind`; `episode_seed` seeds the `random` policy.
    pub fn new(kind: Baseline, episode_seed: u64) -> Self {
        Self { kind, step: 0, rng: stream(episode_seed, "sim2d.baseline.random") }
    }

    /// The action for observation `obs` (the five readings, left to right).
    ///
    /// `reactive`: with left = r₀ + r₁ and right = r₃ + r₄ (free space on each side),
    /// a = clip(2·(right − left), −1, 1), so the car turns away from the closer side (a > 0 turns
    /// right, towards +90°); when something is ahead (r₂ < 1) and |a| < 0.5, a = +1 if right ≥ left
    /// else −1. Nothing in range: a = 0.
    pub fn act(&mut self, obs: &[Real]) -> Real {
        let a = match self.kind {
            Baseline::Straight => 0.0,
            Baseline::Random => {
                let u = (self.rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0);
                2.0 * u - 1.0
            }
            Baseline::Circle { after } => {
                if self.step < after {
                    0.0
                } else {
                    -1.0
                }
            }
            Baseline::Reactive => {
                let left = obs[0] + obs[1];
                let right = obs[3] + obs[4];
                let mut a = (2.0 * (right - left)).clamp(-1.0, 1.0);
                if obs[2] < 1.0 && a.abs() < 0.5 {
                    a = if right >= left { 1.0 } else { -1.0 };
                }
                a
            }
        };
        self.step += 1;
        a
    }
}

/// One finished episode.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EpisodeOutcome {
    /// Layout name.
    pub layout: String,
    /// The reset seed.
    pub seed: u64,
    /// External return (= steps survived without collision).
    pub reward: f64,
    /// Steps taken.
    pub steps: u32,
    /// The episode ended in a collision.
    pub collided: bool,
}

/// Runs one episode of `kind` on `env` from `reset(seed)`; the random policy is seeded with
/// `seed.unwrap_or(0)`. Records the trajectory of centres into `trajectory` if given.
///
/// # Errors
/// A start pose that cannot be found, or an environment error.
pub fn run_episode(
    env: &mut Sim2d,
    kind: Baseline,
    seed: Option<u64>,
    mut trajectory: Option<&mut Vec<(f64, f64)>>,
) -> Result<EpisodeOutcome, Sim2dError> {
    let mut obs = env.reset(seed)?;
    let mut policy = BaselinePolicy::new(kind, seed.unwrap_or(0));
    let mut reward = 0.0;
    if let Some(t) = trajectory.as_deref_mut() {
        t.push((env.pose().x, env.pose().y));
    }
    loop {
        let a = policy.act(&obs);
        let step = env.step(&[a])?;
        reward += step.reward;
        obs = step.obs;
        if let Some(t) = trajectory.as_deref_mut() {
            t.push((env.pose().x, env.pose().y));
        }
        if step.terminated || step.truncated {
            return Ok(EpisodeOutcome {
                layout: env.layout().name().to_string(),
                seed: seed.unwrap_or(0),
                reward,
                steps: env.steps(),
                collided: step.info.collision,
            });
        }
    }
}

/// Result of [`evaluate_baseline`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BaselineSummary {
    /// Mean external return over all episodes (the report's `avg_episode_reward`).
    pub mean_reward: f64,
    /// Every episode, in order.
    pub episodes: Vec<EpisodeOutcome>,
}

/// Evaluates `kind` for `episodes` episodes spread over `layouts`: episode k runs on
/// `layouts[k % layouts.len()]` with the config's physics and evaluation jitter, reset with seed
/// `seed + k`. This is the `baseline` example's figure and the report's reference row.
///
/// # Errors
/// No layouts or no episodes ([`Sim2dError::Params`]), or an environment error.
pub fn evaluate_baseline(
    config: &ValidSim2dConfig,
    kind: Baseline,
    layouts: &[Layout],
    episodes: usize,
    seed: u64,
) -> Result<BaselineSummary, Sim2dError> {
    if layouts.is_empty() || episodes == 0 {
        return Err(crate::ParamsError::OutOfRange {
            field: if layouts.is_empty() { "layouts" } else { "episodes" },
            allowed: ">= 1",
            value: 0.0,
        }
        .into());
    }
    let mut envs: Vec<Sim2d> = layouts.iter().map(|l| config.env_on(l)).collect();
    let mut out = Vec::with_capacity(episodes);
    for k in 0..episodes {
        let n = envs.len();
        let env = &mut envs[k % n];
        out.push(run_episode(env, kind, Some(seed.wrapping_add(k as u64)), None)?);
    }
    let mean_reward = out.iter().map(|e| e.reward).sum::<f64>() / out.len() as f64;
    Ok(BaselineSummary { mean_reward, episodes: out })
}

/// The largest `circle` mean reward over K = 1..=20 on `layout` under the calibration rule of
/// docs/DESIGN.md §6 as this crate applies it (crate README): for each K, both the episode from the
/// paper's exact start pose and the mean of 10 evaluation-jitter episodes (seeds 0..10) count.
/// Returns (worst K, its reward). The rule holds when the reward is below 200.
///
/// # Errors
/// An environment error.
pub fn circle_calibration(config: &ValidSim2dConfig, layout: &Layout) -> Result<(u32, f64), Sim2dError> {
    let mut worst = (0, f64::NEG_INFINITY);
    let mut exact =
        Sim2d::new(layout.clone(), config.physics(), crate::Jitter::NONE, stream(0, "sim2d.calibration"));
    for k in 1..=20 {
        let kind = Baseline::Circle { after: k };
        let nominal = run_episode(&mut exact, kind, None, None)?.reward;
        let jittered = evaluate_baseline(config, kind, std::slice::from_ref(layout), 10, 0)?.mean_reward;
        let r = nominal.max(jittered);
        if r > worst.1 {
            worst = (k, r);
        }
    }
    Ok(worst)
}
