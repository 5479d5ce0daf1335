//! A user's own environment trained by the runner: a toy `Env` registered as `[env.drift]` beside
//! the built-in `sim2d` and `torcs`, with the same TOML for everything else (agents, arms, eval),
//! every arm trained (DDPG, FARTDDPG, TD3) and the normal report written.
//!
//! `cargo run --release --example custom_env` finishes in seconds; results and report.md go to a
//! temporary directory (printed). Its last line, `avg_episode_reward: X`, is the generalization
//! mean of the last arm (TD3): the final model's mean return over the drift layouts and seeds.
#![allow(clippy::print_stdout)]

use std::io::{Read, Write};
use std::path::Path;
use std::sync::atomic::AtomicBool;

use rl_core::persist::{read_value, write_value};
use rl_core::rng::stream;
use rl_core::{Env, EnvError, EnvSpec, Persist, PersistError, Real, Step, StepInfo};
use runner::{EnvContext, EnvFactory, FieldError, Overrides, Registry, RunOptions, config};

const CONFIG: &str = r#"
name = "custom-env"
seeds = [0, 1]
[train]
steps = 3000
[eval]
every = 1000
episodes = 3
generalization_episodes = 2
[env.drift]                 # the section of the registered entry below (DriftConfig)
drift = 0.0
test_drifts = [0.02, -0.02, 0.04]
[agent]                     # DDPG for every arm without its own agent
hidden = [32, 32]
batch_size = 32
replay_capacity = 3000
warmup_steps = 200
[[arms]]
name = "DDPG"
[[arms]]
name = "FARTDDPG"
clusterer = { fuzzy_art = { vigilance = 0.9 } }
[[arms]]
name = "TD3"
agent = { td3 = { hidden = [32, 32], batch_size = 32, replay_capacity = 3000, warmup_steps = 200 } }
"#;

/// `[env.drift]`: a point on a line pushed by `drift` per step; the agent steers it back to 0.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
struct DriftConfig {
    /// Drift per step while training.
    drift: f64,
    /// The generalization layouts `drift:1`, `drift:2`, …: one drift each.
    test_drifts: Vec<f64>,
    /// Steps per episode (then truncated).
    max_steps: u32,
}

impl Default for DriftConfig {
    fn default() -> Self {
        Self { drift: 0.0, test_drifts: vec![0.02], max_steps: 50 }
    }
}

/// x ∈ [−1, 1], x ← x + 0.1·a + drift, reward 1 − |x|; leaving [−1, 1] ends the episode (a collision).
struct Drift {
    spec: EnvSpec,
    drift: f64,
    max_steps: u32,
    x: f64,
    t: u32,
}

impl Persist for Drift {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_value(w, &(self.x, self.t))
    }
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        (self.x, self.t) = read_value(r, "drift")?;
        Ok(())
    }
}

impl Env for Drift {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        use rand::RngExt;
        self.x = seed.map_or(0.0, |s| stream(s, "drift").random_range(-0.5..=0.5));
        self.t = 0;
        Ok(vec![self.x as Real])
    }
    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        let mut a = [0.0];
        let action_clipped = rl_core::check_action(action, 1, &mut a)?;
        self.x += 0.1 * f64::from(a[0]) + self.drift;
        self.t += 1;
        let collision = self.x.abs() > 1.0;
        Ok(Step {
            obs: vec![self.x as Real],
            reward: if collision { 0.0 } else { 1.0 - self.x.abs() },
            terminated: collision,
            truncated: !collision && self.t >= self.max_steps,
            info: StepInfo { collision, action_clipped, backend_restart: false },
        })
    }
}

impl DriftConfig {
    fn env(&self, drift: f64) -> Box<dyn Env> {
        let spec = EnvSpec::new(1, 1, vec![-1.0], vec![1.0]).expect("valid bounds");
        Box::new(Drift { spec, drift, max_steps: self.max_steps, x: 0.0, t: 0 })
    }
}

impl EnvFactory for DriftConfig {
    fn train_env(
        &self,
        _run: &rl_core::experiment::RunContext<'_>,
    ) -> Result<Box<dyn Env>, runner::BuildError> {
        Ok(self.env(self.drift))
    }
    fn eval_env(
        &self,
        _run: &rl_core::experiment::RunContext<'_>,
    ) -> Result<Box<dyn Env>, runner::BuildError> {
        Ok(self.env(self.drift))
    }
    fn layouts(&self) -> Vec<String> {
        (1..=self.test_drifts.len()).map(|k| format!("drift:{k}")).collect()
    }
    fn layout_env(
        &self,
        layout: &str,
        _run: &rl_core::experiment::RunContext<'_>,
    ) -> Result<Box<dyn Env>, runner::BuildError> {
        let k: usize = layout.strip_prefix("drift:").and_then(|k| k.parse().ok()).unwrap_or(0);
        let known = self.layouts();
        let d = k.checked_sub(1).and_then(|i| self.test_drifts.get(i));
        let d = d.ok_or_else(|| runner::BuildError::UnknownLayout { layout: layout.into(), known })?;
        Ok(self.env(*d))
    }
}

/// The registry entry: checks the section (errors name its field, the runner adds file and line).
fn drift_entry(c: DriftConfig, _ctx: &EnvContext<'_>) -> Result<Box<dyn EnvFactory>, FieldError> {
    if c.max_steps == 0 {
        return Err(FieldError::new("max_steps", "must be at least 1, got 0"));
    }
    if let Some(i) = c.test_drifts.iter().position(|d| !d.is_finite()) {
        return Err(FieldError::new(format!("test_drifts[{i}]"), "must be a finite number"));
    }
    if c.test_drifts.is_empty() {
        return Err(FieldError::new("test_drifts", "must list at least one drift"));
    }
    Ok(Box::new(c))
}

fn main() -> anyhow::Result<()> {
    let out = std::env::temp_dir().join(format!("artpilot-custom-env-{}", std::process::id()));
    let registry = Registry::default().env("drift", drift_entry);
    let overrides = Overrides { out: Some(out.clone()), ..Overrides::default() };
    let valid = config::parse(CONFIG, Path::new("custom_env.toml"), &overrides, &registry)?;
    let stop = AtomicBool::new(false);
    let opts = RunOptions { jobs: 2, resume: false, stop: &stop, stop_at: None, progress: false };
    let started = std::time::Instant::now();
    let outcome = runner::run_experiment(&valid, &opts)?;
    let (report, files) = runner::write_report(&valid)?;
    let md = files.iter().find(|f| f.ends_with("report.md")).expect("report.md");
    println!(
        "{} runs in {:.1} s; report: {}",
        outcome.runs.len(),
        started.elapsed().as_secs_f64(),
        md.display()
    );
    for arm in &report.arms {
        let g = &arm.generalization[0].final_model.summary;
        println!("{:<9} generalization (final model) mean {:.2} over {} seeds", arm.name, g.mean, g.n);
    }
    let last = report.arms.last().expect("three arms");
    println!("avg_episode_reward: {:.2}", last.generalization[0].final_model.summary.mean);
    Ok(())
}
