//! The calibration search of docs/DESIGN.md §6 that chose the built-in seeds (crate README).
//!
//! For each built-in (training: 15 obstacles; generalization: 20; generalization-dense: 30),
//! candidate seeds are tried in increasing order from a base (training 1000, generalization
//! 2000, generalization-dense 3000); a seed is kept when, for every K in 1..=20, the `circle`
//! baseline scores below 200 both from the exact start pose and as the mean of 10
//! evaluation-jitter episodes (seeds 0..10) — docs/DESIGN.md §6's rule — and, so that no layout is
//! impossible, the `reactive` baseline averages at least 100 over the same 10 jittered episodes.
//! The first 1 / 10 / 10 kept seeds are the built-ins.
//!
//! `cargo run --release -p sim2d --example calibrate`
#![allow(clippy::print_stdout)]

use sim2d::{
    Baseline, GeneratorSpec, Jitter, LayoutSpec, Sim2d, Sim2dConfig, evaluate_baseline, run_episode,
};

fn passes(config: &sim2d::ValidSim2dConfig, layout: &sim2d::Layout) -> Result<bool, sim2d::Sim2dError> {
    let reactive = evaluate_baseline(config, Baseline::Reactive, std::slice::from_ref(layout), 10, 0)?;
    if reactive.mean_reward < 100.0 {
        return Ok(false);
    }
    let mut exact = Sim2d::new(layout.clone(), config.physics(), Jitter::NONE, rl_core::rng::stream(0, "x"));
    for k in 1..=20 {
        let kind = Baseline::Circle { after: k };
        if run_episode(&mut exact, kind, None, None)?.reward >= 200.0 {
            return Ok(false);
        }
        if evaluate_baseline(config, kind, std::slice::from_ref(layout), 10, 0)?.mean_reward >= 200.0 {
            return Ok(false);
        }
    }
    Ok(true)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = Sim2dConfig::default().check()?;
    for (name, count, base, want) in [
        ("training", 15, 1000u64, 1usize),
        ("generalization", 20, 2000, 10),
        ("generalization-dense", 30, 3000, 10),
    ] {
        let mut kept = Vec::new();
        let mut seed = base;
        while kept.len() < want {
            let layout = LayoutSpec::Generator(GeneratorSpec::new(seed, count)).build(name)?;
            if passes(&config, &layout)? {
                kept.push(seed);
            }
            seed += 1;
        }
        println!("{name}: tried {} seeds, kept {kept:?}", seed - base);
    }
    Ok(())
}
