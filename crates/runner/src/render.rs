//! `artpilot render`: one greedy episode of a sim2d run's saved model, drawn as SVG or PNG.

use std::path::Path;

use rl_core::Env;
use sim2d::Sim2dConfig;
use sim2d::experiment::env_named;

use crate::metrics::Model;
use crate::{BuildError, Registry, RunnerError};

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
    sim2d::image_format(out)?;
    let cfg = c.check().map_err(|e| BuildError::component("env.sim2d", e))?;
    let layout = layout.unwrap_or(cfg.layout().name()).to_string();
    let mut env = env_named(&cfg, &layout)?;
    let dir = run_dir.join(model.as_str());
    let (mut agent, mut clusterer) =
        crate::record::load_model(&valid, info.plan.arm, info.plan.seed, &dir, env.spec())?;
    let seed = seed.unwrap_or(info.plan.eval_seed);
    let mut traj = Vec::new();
    let ctx = format!("render {}", run_dir.display());
    let watch = &mut |e: &sim2d::Sim2d| traj.push((e.pose().x, e.pose().y));
    let o = crate::evaluate::greedy_episode(
        &mut env,
        agent.as_mut(),
        clusterer.as_deref_mut(),
        seed,
        &ctx,
        watch,
    )?;
    let (arm, run_seed, m) = (&info.plan.arm_name, info.plan.seed, model.as_str());
    let collision = if o.collided { ", collision" } else { "" };
    let title = format!(
        "{arm} seed {run_seed}, {m} model, layout {layout}, episode seed {seed}: {} steps{collision}",
        o.steps
    );
    sim2d::render_file(out, &[sim2d::Scene::of(&env, &traj, title)], 1)?;
    Ok((o.reward, o.steps, o.collided))
}
