//! curiosity-FARTDDPG (Algorithm 1) on a user's own environment, from the library crates alone:
//! `cargo run --release --example custom_env_fartddpg`. Prints the greedy evaluation last.
#![allow(clippy::print_stdout)]

use ddpg::{Ddpg, DdpgParams};
use fuzzy_art::{FuzzyArt, FuzzyArtParams};
use rl_core::episode::greedy_episodes;
use rl_core::train::{Flow, Pipeline, Trainer};
use rl_core::{Env, EnvError, EnvSpec, Persist, Real, RngExt, Step, StepInfo, rng::stream};

/// x ∈ [−1, 1] drifts by 0.02 a step; the action pushes it; reward 1 − |x|, 50 steps an episode.
struct Line(EnvSpec, f32, u32);

impl Persist for Line {} // a running episode is not saved (the documented default)

impl Env for Line {
    fn spec(&self) -> &EnvSpec {
        &self.0
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        (self.1, self.2) = (stream(seed.unwrap_or(0), "line").random_range(-0.5..0.5), 0);
        Ok(vec![self.1])
    }
    fn step(&mut self, a: &[Real]) -> Result<Step, EnvError> {
        (self.1, self.2) = (self.1 + 0.1 * a[0].clamp(-1.0, 1.0) + 0.02, self.2 + 1);
        let (out, reward) = (self.1.abs() > 1.0, f64::from(1.0 - self.1.abs()));
        let info = StepInfo { collision: out, ..StepInfo::default() };
        Ok(Step { obs: vec![self.1], reward, terminated: out, truncated: self.2 >= 50, info })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spec = EnvSpec::new(1, 1, vec![-1.0], vec![1.0])?;
    let (mut env, mut eval) = (Line(spec.clone(), 0.0, 0), Line(spec.clone(), 0.0, 0));
    let art = FuzzyArt::<f32>::new(FuzzyArtParams::default().vigilance(0.9).check()?, 1)?;
    let curiosity = curiosity::PrototypeCuriosity::new(curiosity::CuriosityParams::default().check()?);
    let pipeline = Pipeline::new(spec, Some(Box::new(art)), Some(Box::new(curiosity)))?;
    let params = DdpgParams { hidden: vec![32, 32], warmup_steps: 300, ..DdpgParams::default() };
    let mut agent = Ddpg::new(params.check()?, pipeline.state_dim(), 1, &mut stream(0, "ddpg.init"))?;
    let mut t = Trainer::new(pipeline, 0, "curiosity-FARTDDPG");
    let mut log =
        |t: &mut Trainer, _: &mut dyn rl_core::Agent| -> Result<Flow, rl_core::episode::ComponentError> {
            println!("step {}: {} episodes", t.counters.step, t.counters.episodes);
            Ok(Flow::Continue)
        };
    t.train(&mut env, &mut agent, 5_000, 1_000, &mut log)?;
    let art = t.pipeline.clusterer_mut();
    let runs = greedy_episodes(&mut eval, &mut agent, art, 10, 1_000, "evaluation")?;
    let mean = runs.iter().map(|o| o.reward).sum::<f64>() / runs.len() as f64;
    println!("avg_episode_reward: {mean:.3}");
    Ok(())
}
