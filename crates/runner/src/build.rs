//! The only module that names concrete crates: builds envs (sim2d, torcs-link in [`torcs`]), agents
//! (ddpg), clusterers (fuzzy-art) and shapers (curiosity) from an [`Experiment`], as a [`Factory`].

pub mod launch;
pub mod torcs;

use std::path::Path;

use curiosity::{CuriosityValidParams, PrototypeCuriosity, RewardShaper};
use ddpg::{Ddpg, DdpgValidParams};
use fuzzy_art::{FuzzyArt, FuzzyArtValidParams};
use rl_core::rng::{RlRng, stream};
use rl_core::{Agent, Clusterer, Env, Mode};
use sim2d::{Baseline, Sim2d, ValidSim2dConfig};

use crate::config::{ClustererConfig, EnvConfig};
use crate::metrics::Model;
use crate::train::{load_model, to_state};
use crate::{Experiment, Factory, RunnerError};

/// The `[agent]` section: DDPG hyper-parameters.
pub type AgentParams = ddpg::DdpgParams;
/// `clusterer = { fuzzy_art = { … } }`: Fuzzy ART parameters in f32 (the RL path's `Real`).
pub type ArtParams = fuzzy_art::FuzzyArtParams<f32>;
/// The `[env.sim2d]` section.
pub type Sim2dConfig = sim2d::Sim2dConfig;
pub use torcs::TorcsSection;

/// The checked environment of an experiment.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)] // one per experiment
enum EnvBuilt {
    Sim2d(ValidSim2dConfig),
    Torcs(torcs::TorcsBuilt),
}

pub(crate) fn check_agent(p: &AgentParams) -> Result<(), String> {
    p.clone().check().map(|_| ()).map_err(|e| e.to_string())
}

pub(crate) fn check_art(p: &ArtParams) -> Result<(), String> {
    p.check().map(|_| ()).map_err(|e| e.to_string())
}

pub(crate) fn check_sim2d(c: &Sim2dConfig) -> Result<(), String> {
    c.clone().check().map(|_| ()).map_err(|e| e.to_string())
}

pub(crate) fn check_baseline(b: &str) -> Result<(), String> {
    b.parse::<Baseline>().map(|_| ())
}

/// Components of every arm of an experiment, checked.
#[derive(Debug)]
pub struct Built {
    env: EnvBuilt,
    agent: DdpgValidParams,
    arts: Vec<Option<FuzzyArtValidParams<f32>>>,
    shapers: Vec<Option<CuriosityValidParams>>,
    baseline: Option<Baseline>,
}

fn build_err(what: &str, e: impl std::fmt::Display) -> RunnerError {
    RunnerError::Build(format!("{what}: {e}"))
}

impl Built {
    /// Checks every section of `exp` and keeps the checked parameters.
    ///
    /// # Errors
    /// An invalid section (normally caught by [`crate::config::load`] already).
    pub fn new(exp: &Experiment) -> Result<Self, RunnerError> {
        let env = match &exp.env {
            EnvConfig::Sim2d(c) => EnvBuilt::Sim2d(c.clone().check().map_err(|e| build_err("env.sim2d", e))?),
            EnvConfig::Torcs(c) => EnvBuilt::Torcs(torcs::TorcsBuilt::new(
                c,
                exp.eval.generalization_episodes,
                &exp.base_dir,
                &exp.dir(),
            )?),
        };
        let agent = exp.agent.clone().check().map_err(|e| build_err("agent", e))?;
        let mut arts = Vec::new();
        let mut shapers = Vec::new();
        for (i, a) in exp.arms.iter().enumerate() {
            arts.push(match &a.clusterer {
                Some(ClustererConfig::FuzzyArt(p)) => {
                    Some(p.check().map_err(|e| build_err(&format!("arms[{i}].clusterer.fuzzy_art"), e))?)
                }
                None => None,
            });
            shapers.push(match &a.curiosity {
                Some(p) => {
                    Some(p.clone().check().map_err(|e| build_err(&format!("arms[{i}].curiosity"), e))?)
                }
                None => None,
            });
        }
        let baseline = match &exp.report.baseline {
            Some(_) if matches!(env, EnvBuilt::Torcs(_)) => {
                return Err(build_err("report.baseline", "no baseline policy for torcs"));
            }
            Some(b) => Some(b.parse::<Baseline>().map_err(|e| build_err("report.baseline", e))?),
            None => None,
        };
        Ok(Self { env, agent, arts, shapers, baseline })
    }

    /// The sim2d configuration (an error for a torcs experiment).
    fn sim2d(&self) -> Result<&ValidSim2dConfig, RunnerError> {
        match &self.env {
            EnvBuilt::Sim2d(c) => Ok(c),
            EnvBuilt::Torcs(_) => Err(build_err("env", "this needs a sim2d experiment, not torcs")),
        }
    }

    fn layout(&self, name: &str) -> Result<&sim2d::Layout, RunnerError> {
        let env = self.sim2d()?;
        if name == env.layout().name() {
            return Ok(env.layout());
        }
        env.generalization_layouts().iter().find(|l| l.name() == name).ok_or_else(|| {
            RunnerError::Build(format!(
                "unknown layout {name:?}: this experiment has {} and {}",
                env.layout().name(),
                self.layouts().join(", ")
            ))
        })
    }

    /// A sim2d environment with the evaluation jitter on `name` (training or generalization layout,
    /// or any built-in name such as `generalization-dense:3`).
    ///
    /// # Errors
    /// An unknown layout.
    pub fn sim_on(&self, name: &str) -> Result<Sim2d, RunnerError> {
        let env = self.sim2d()?;
        match self.layout(name) {
            Ok(l) => Ok(env.env_on(l)),
            Err(e) => match sim2d::Layout::named(name) {
                Ok(l) => Ok(env.env_on(&l)),
                Err(_) => Err(e),
            },
        }
    }
}

impl Factory for Built {
    fn train_env(&self) -> Result<Box<dyn Env>, RunnerError> {
        match &self.env {
            // Every training episode is reset with a seed from the run's "env" stream.
            EnvBuilt::Sim2d(c) => Ok(Box::new(c.training_env(stream(0, "env.unused")))),
            EnvBuilt::Torcs(t) => t.train_env(),
        }
    }

    fn eval_env(&self) -> Result<Box<dyn Env>, RunnerError> {
        match &self.env {
            EnvBuilt::Sim2d(c) => Ok(Box::new(c.evaluation_env())),
            EnvBuilt::Torcs(t) => t.eval_env(),
        }
    }

    fn layouts(&self) -> Vec<String> {
        match &self.env {
            EnvBuilt::Sim2d(c) => c.generalization_layouts().iter().map(|l| l.name().to_string()).collect(),
            EnvBuilt::Torcs(t) => t.layouts(),
        }
    }

    fn layout_env(&self, layout: &str) -> Result<Box<dyn Env>, RunnerError> {
        match &self.env {
            EnvBuilt::Sim2d(_) => Ok(Box::new(self.sim_on(layout)?)),
            EnvBuilt::Torcs(t) => t.layout_env(layout),
        }
    }

    fn shares_server(&self) -> bool {
        matches!(&self.env, EnvBuilt::Torcs(t) if t.shares_server())
    }

    fn agent(
        &self,
        _arm: usize,
        state_dim: usize,
        action_dim: usize,
        init: &mut RlRng,
    ) -> Result<Box<dyn Agent>, RunnerError> {
        let a =
            Ddpg::new(self.agent.clone(), state_dim, action_dim, init).map_err(|e| build_err("agent", e))?;
        Ok(Box::new(a))
    }

    fn clusterer(&self, arm: usize, input_dim: usize) -> Result<Option<Box<dyn Clusterer>>, RunnerError> {
        match &self.arts[arm] {
            Some(p) => {
                let art = FuzzyArt::<f32>::new(*p, input_dim)
                    .map_err(|e| build_err(&format!("arms[{arm}].clusterer"), e))?;
                Ok(Some(Box::new(art)))
            }
            None => Ok(None),
        }
    }

    fn shaper(&self, arm: usize) -> Result<Option<Box<dyn RewardShaper>>, RunnerError> {
        Ok(self.shapers[arm].clone().map(|p| Box::new(PrototypeCuriosity::new(p)) as Box<dyn RewardShaper>))
    }

    fn baseline(&self, layout: &str, episodes: u32, seed: u64) -> Result<Option<Vec<f64>>, RunnerError> {
        let Some(kind) = self.baseline else { return Ok(None) };
        let l = self.layout(layout)?.clone();
        let s = sim2d::evaluate_baseline(self.sim2d()?, kind, &[l], episodes as usize, seed)
            .map_err(|e| build_err("baseline", e))?;
        Ok(Some(s.episodes.iter().map(|e| e.reward).collect()))
    }
}

/// Draws one greedy episode of a run's saved model on `layout` (episode seed `seed`) as SVG or PNG
/// (by `out`'s extension); returns (reward, steps, collided).
///
/// # Errors
/// A missing model, an unknown layout, or a drawing failure.
pub fn render_run(
    run_dir: &Path,
    model: Model,
    layout: Option<&str>,
    seed: Option<u64>,
    out: &Path,
) -> Result<(f64, u64, bool), RunnerError> {
    let info = crate::experiment::read_run_info(run_dir)?;
    let built = Built::new(&info.experiment)?;
    let layout = layout.map_or_else(
        || Ok(built.sim2d()?.layout().name().to_string()),
        |l| Ok::<_, RunnerError>(l.to_string()),
    )?;
    let mut env = built.sim_on(&layout)?;
    let spec = env.spec().clone();
    let (mut agent, mut clusterer) =
        load_model(&built, info.plan.arm, info.plan.seed, &run_dir.join(model.as_str()), &spec)?;
    let seed = seed.unwrap_or(info.plan.eval_seed);
    let ctx = format!("render {}", run_dir.display());
    let env_err = |source| RunnerError::Env { context: ctx.clone(), source };
    let mut obs = env.reset(Some(seed)).map_err(env_err)?;
    let mut traj = vec![(env.pose().x, env.pose().y)];
    let sdim = agent.state_dim();
    let (mut unit, mut enc, mut s) = (vec![0.0; spec.obs_dim], vec![0.0; sdim], vec![0.0; sdim]);
    let mut rng = stream(seed, "eval");
    let mut reward = 0.0;
    let collided = loop {
        to_state(&spec, clusterer.as_deref_mut(), false, &obs, &mut unit, &mut enc, &mut s, &ctx)?;
        let a = agent
            .act(&s, Mode::Greedy, &mut rng)
            .map_err(|source| RunnerError::Agent { context: ctx.clone(), source })?;
        let st = env.step(&a).map_err(env_err)?;
        reward += st.reward;
        traj.push((env.pose().x, env.pose().y));
        if st.terminated || st.truncated {
            break st.info.collision;
        }
        obs = st.obs;
    };
    let steps = (traj.len() - 1) as u64;
    let l = env.layout().clone();
    let mut scene = sim2d::Scene::new(&l);
    scene.car = Some(env.pose());
    scene.trajectory = &traj;
    scene.sensor_range = built.sim2d()?.physics().sensor_range();
    scene.title = Some(format!(
        "{} model, {layout}: {steps} steps{}",
        model.as_str(),
        if collided { ", collision" } else { "" }
    ));
    let r = match out.extension().and_then(|e| e.to_str()) {
        Some("png") => sim2d::render_png(out, &[scene], 1),
        _ => sim2d::render_svg(out, &[scene], 1),
    };
    r.map_err(|e| build_err("render", e))?;
    Ok((reward, steps, collided))
}

/// Greedy episodes of a run's saved model: on `layout` (a layout name, `FAMILY:k`, or a family for
/// all its members; default the experiment's generalization layouts), `episodes` each (default the
/// experiment's `generalization_episodes`), seeds `eval.seed + k`. Returns (layout, outcomes).
///
/// # Errors
/// A missing model or run.json, or an unknown layout.
pub fn eval_run(
    run_dir: &Path,
    model: Model,
    layout: Option<&str>,
    episodes: Option<u32>,
) -> Result<Vec<(String, Vec<crate::train::EpisodeOutcome>)>, RunnerError> {
    let info = crate::experiment::read_run_info(run_dir)?;
    let built = Built::new(&info.experiment)?;
    let envs: Vec<(String, Box<dyn Env>)> = match (&built.env, layout) {
        (_, None) => built
            .layouts()
            .into_iter()
            .map(|n| built.layout_env(&n).map(|e| (n, e)))
            .collect::<Result<_, _>>()?,
        (EnvBuilt::Torcs(t), Some(name)) => vec![(name.to_string(), t.layout_env(name)?)],
        (EnvBuilt::Sim2d(c), Some(name)) => match built.sim_on(name) {
            Ok(e) => vec![(name.to_string(), Box::new(e) as Box<dyn Env>)],
            Err(first) => {
                let set = sim2d::layout_set(name).map_err(|_| first)?;
                set.iter().map(|l| (l.name().to_string(), Box::new(c.env_on(l)) as Box<dyn Env>)).collect()
            }
        },
    };
    let episodes = episodes.unwrap_or(info.plan.generalization_episodes);
    let mut out = Vec::new();
    for (name, mut env) in envs {
        let spec = env.spec().clone();
        let (mut agent, mut clusterer) =
            load_model(&built, info.plan.arm, info.plan.seed, &run_dir.join(model.as_str()), &spec)?;
        let mut v = Vec::new();
        for k in 0..episodes {
            let ctx = format!("eval {} on {name}", run_dir.display());
            v.push(crate::train::greedy_episode(
                env.as_mut(),
                agent.as_mut(),
                clusterer.as_deref_mut(),
                info.plan.eval_seed + u64::from(k),
                &ctx,
            )?);
        }
        out.push((name, v));
    }
    Ok(out)
}
