//! `[env.sim2d]`: the 2D obstacle world, its scripted baselines (`report.baseline`) and the drawing
//! of a trained policy's trajectory (`artpilot render`).

use std::path::Path;

use rl_core::Env;
use rl_core::rng::stream;
use sim2d::{Baseline, Layout, Sim2d, Sim2dConfig, ValidSim2dConfig};

use crate::factory::{EnvContext, EnvFactory, EnvFacts};
use crate::metrics::Model;
use crate::{BuildError, FieldError, Registry, RunnerError};

/// The environments of a sim2d experiment.
struct Sim2dEnvs {
    cfg: ValidSim2dConfig,
    baseline: Option<(String, Baseline)>,
}

/// The registry entry: checks `[env.sim2d]` and `report.baseline`.
pub(crate) fn build(c: Sim2dConfig, ctx: &EnvContext<'_>) -> Result<Box<dyn EnvFactory>, FieldError> {
    let cfg = c.check().map_err(|e| {
        let field = match &e {
            sim2d::ParamsError::OutOfRange { field, .. } | sim2d::ParamsError::Layout { field, .. } => field,
            _ => "",
        };
        FieldError::new(field, e)
    })?;
    let baseline = match ctx.baseline {
        Some(b) => {
            Some((b.to_string(), b.parse().map_err(|m: String| FieldError::root("report.baseline", m))?))
        }
        None => None,
    };
    Ok(Box::new(Sim2dEnvs { cfg, baseline }))
}

/// A sim2d environment with the evaluation jitter on `name`: the training or a generalization
/// layout, or any built-in layout name (`generalization-dense:3`).
fn sim_on(cfg: &ValidSim2dConfig, name: &str) -> Result<Sim2d, BuildError> {
    let mut all = std::iter::once(cfg.layout()).chain(cfg.generalization_layouts());
    match all.find(|l| l.name() == name) {
        Some(l) => Ok(cfg.env_on(l)),
        None => Layout::named(name).map(|l| cfg.env_on(&l)).map_err(|_| BuildError::UnknownLayout {
            layout: name.to_string(),
            known: std::iter::once(cfg.layout())
                .chain(cfg.generalization_layouts())
                .map(|l| l.name().into())
                .collect(),
        }),
    }
}

impl EnvFactory for Sim2dEnvs {
    fn train_env(&self) -> Result<Box<dyn Env>, RunnerError> {
        // Every training episode is reset with a seed from the run's "env" stream.
        Ok(Box::new(self.cfg.training_env(stream(0, "env.unused"))))
    }

    fn eval_env(&self) -> Result<Box<dyn Env>, RunnerError> {
        Ok(Box::new(self.cfg.evaluation_env()))
    }

    fn layouts(&self) -> Vec<String> {
        self.cfg.generalization_layouts().iter().map(|l| l.name().to_string()).collect()
    }

    fn layout_env(&self, layout: &str) -> Result<Box<dyn Env>, RunnerError> {
        Ok(Box::new(sim_on(&self.cfg, layout)?))
    }

    /// A layout, or a whole family (`generalization-dense`).
    fn named_envs(&self, name: &str) -> Result<crate::factory::NamedEnvs, RunnerError> {
        match sim_on(&self.cfg, name) {
            Ok(e) => Ok(vec![(name.to_string(), Box::new(e))]),
            Err(first) => {
                let set = sim2d::layout_set(name).map_err(|_| first)?;
                Ok(set
                    .iter()
                    .map(|l| (l.name().to_string(), Box::new(self.cfg.env_on(l)) as Box<dyn Env>))
                    .collect())
            }
        }
    }

    fn facts(&self, episodes: u32, seed: u64) -> Result<EnvFacts, RunnerError> {
        let mut baseline = None;
        if let Some((name, kind)) = &self.baseline {
            let mut per_layout = std::collections::BTreeMap::new();
            for l in self.cfg.generalization_layouts() {
                let s = sim2d::evaluate_baseline(
                    &self.cfg,
                    *kind,
                    std::slice::from_ref(l),
                    episodes as usize,
                    seed,
                )
                .map_err(|e| BuildError::component("report.baseline", e))?;
                let v: Vec<f64> = s.episodes.iter().map(|e| e.reward).collect();
                per_layout.insert(l.name().to_string(), v.iter().sum::<f64>() / v.len() as f64);
            }
            baseline = Some(report::BaselineSpec { name: name.clone(), per_layout });
        }
        Ok(EnvFacts { kind: report::EnvKind::Sim2d, baseline })
    }
}

/// Draws one greedy episode of a run's saved model on `layout` (default the training layout;
/// episode seed `seed`, default `eval.seed`) as SVG or PNG (by `out`'s extension); returns
/// (reward, steps, collided).
///
/// # Errors
/// Not a sim2d run, a missing model, an unknown layout, or a drawing failure.
pub fn render_run(
    run_dir: &Path,
    model: Model,
    layout: Option<&str>,
    seed: Option<u64>,
    out: &Path,
) -> Result<(f64, u64, bool), RunnerError> {
    let (info, valid) = crate::evaluate::open_run(run_dir, &Registry::default())?;
    crate::evaluate::check_model(run_dir, model)?;
    let exp = valid.experiment();
    let wrong = || BuildError::WrongEnv {
        command: "render",
        needs: "sim2d",
        found: exp.env_tag().unwrap_or("").into(),
    };
    let c: Sim2dConfig = exp.env_section("sim2d").ok().flatten().ok_or_else(wrong)?;
    let bad_output = |message: String| RunnerError::Output { path: out.to_path_buf(), message };
    let png = match out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => true,
        Some("svg") => false,
        Some(other) => return Err(bad_output(format!("unknown image format .{other}: use .svg or .png"))),
        None => return Err(bad_output("has no extension: name a .svg or .png file".into())),
    };
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        return Err(bad_output(format!("the folder {} does not exist", parent.display())));
    }
    let cfg = c.check().map_err(|e| BuildError::component("env.sim2d", e))?;
    let layout = layout.unwrap_or(cfg.layout().name()).to_string();
    let mut env = sim_on(&cfg, &layout)?;
    let dir = run_dir.join(model.as_str());
    let (mut agent, mut clusterer) =
        crate::record::load_model(&valid, info.plan.arm, info.plan.seed, &dir, env.spec())?;
    let seed = seed.unwrap_or(info.plan.eval_seed);
    let mut traj = Vec::new();
    let ctx = format!("render {}", run_dir.display());
    let o = crate::evaluate::greedy_episode(
        &mut env,
        agent.as_mut(),
        clusterer.as_deref_mut(),
        seed,
        &ctx,
        &mut |e: &Sim2d| {
            traj.push((e.pose().x, e.pose().y));
        },
    )?;
    let l = env.layout().clone();
    let mut scene = sim2d::Scene::new(&l);
    scene.car = Some(env.pose());
    scene.trajectory = &traj;
    scene.sensor_range = cfg.physics().sensor_range();
    let collision = if o.collided { ", collision" } else { "" };
    scene.title = Some(format!(
        "{} seed {}, {} model, layout {layout}, episode seed {seed}: {} steps{collision}",
        info.plan.arm_name,
        info.plan.seed,
        model.as_str(),
        o.steps
    ));
    let r = if png { sim2d::render_png(out, &[scene], 1) } else { sim2d::render_svg(out, &[scene], 1) };
    r.map_err(|e| bad_output(e.to_string()))?;
    Ok((o.reward, o.steps, o.collided))
}
