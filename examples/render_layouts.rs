//! Writes the analogues of the paper's Fig. 2 (the training layout) and Fig. 3 (the
//! generalization family, as a grid) into `docs/sim2d/`, as SVG and PNG, with the car at its start
//! pose, its five sensor rays and the trajectory of the `reactive` baseline.
//!
//! `cargo run --release --example render_layouts [-- --out docs/sim2d]`
#![allow(clippy::print_stdout)]

use std::path::PathBuf;

use anyhow::Context;
use sim2d::{Baseline, Scene, Sim2dConfig, layout_family, render_file, run_episode};

#[path = "support/cli.rs"]
mod cli;

fn main() -> std::process::ExitCode {
    cli::run(real_main)
}

fn real_main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let mut out = PathBuf::from("docs/sim2d");
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(args.next().context("--out needs a directory")?),
            "--help" | "-h" => {
                println!(
                    "render_layouts [--out DIR]\n\nWrites Fig. 2 (the training layout) and Fig. 3 (the generalization \
                     family) as SVG and PNG into DIR (default docs/sim2d), with the car's start pose, its sensor \
                     rays and the trajectory of the scripted `reactive` baseline."
                );
                return Ok(());
            }
            other => anyhow::bail!("unknown argument {other:?} (usage: render_layouts [--out DIR])"),
        }
    }
    std::fs::create_dir_all(&out)?;
    let config = Sim2dConfig::default().check()?;

    // Fig. 2: training layout, paper's exact start pose, reactive trajectory.
    let training = config.layout().clone();
    let mut env = config.training_env(rl_core::rng::stream(0, "render"));
    let mut path = Vec::new();
    let ep = run_episode(&mut env, Baseline::Reactive, None, Some(&mut path))?;
    let mut scene = Scene::new(&training);
    scene.trajectory = &path;
    scene.title = Some(format!("training (reactive baseline: {} steps)", ep.steps));
    for ext in ["svg", "png"] {
        let p = out.join(format!("fig2-training.{ext}"));
        render_file(&p, &[scene.clone()], 1)?;
        println!("wrote {}", p.display());
    }

    // Fig. 3: each family as a grid; member k with a jittered start (seed k − 1).
    for (family, file) in
        [("generalization", "fig3-generalization"), ("generalization-dense", "generalization-dense")]
    {
        let layouts = layout_family(family)?;
        let mut paths = Vec::new();
        let mut poses = Vec::new();
        let mut steps = Vec::new();
        for (k, l) in layouts.iter().enumerate() {
            let mut env = config.env_on(l);
            let mut p = Vec::new();
            let ep = run_episode(&mut env, Baseline::Reactive, Some(k as u64), Some(&mut p))?;
            env.reset_pose(Some(k as u64))?;
            poses.push(env.pose());
            paths.push(p);
            steps.push(ep.steps);
        }
        let scenes: Vec<Scene<'_>> = layouts
            .iter()
            .zip(&paths)
            .zip(poses.iter().zip(&steps))
            .map(|((l, p), (pose, s))| {
                let mut sc = Scene::new(l);
                sc.car = Some(*pose);
                sc.trajectory = p;
                sc.title = Some(format!("{}: reactive baseline, {s} steps", l.name()));
                sc
            })
            .collect();
        for ext in ["svg", "png"] {
            let p = out.join(format!("{file}.{ext}"));
            render_file(&p, &scenes, 5)?;
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}
