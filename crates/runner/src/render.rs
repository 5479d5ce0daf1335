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
    let mut env = env_named(&cfg, &layout)?;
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
        &mut |e: &sim2d::Sim2d| {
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
