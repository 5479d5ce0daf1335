//! Prints the crate README's baseline tables (markdown): every baseline on every built-in layout
//! (10 evaluation-jitter episodes, seeds 0..10), and `circle` for K = 1..=20.
//!
//! `cargo run --release -p sim2d --example baseline_table`
#![allow(clippy::print_stdout)]

use rl_core::rng::stream;
use sim2d::{
    Baseline, Jitter, Sim2d, Sim2dConfig, evaluate_baseline, layout_family, layout_set, run_episode,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = Sim2dConfig::default().check()?;
    let mut layouts = layout_set("training")?;
    layouts.extend(layout_family("generalization")?);
    layouts.extend(layout_family("generalization-dense")?);
    let policies = [Baseline::Reactive, Baseline::Straight, Baseline::Random, Baseline::Circle { after: 6 }];
    println!("| layout | reactive | straight | random | circle (K=6) |");
    println!("|---|---:|---:|---:|---:|");
    for l in &layouts {
        let mut row = format!("| {} |", l.name());
        for p in policies {
            let m = evaluate_baseline(&config, p, std::slice::from_ref(l), 10, 0)?.mean_reward;
            row += &format!(" {m:.1} |");
        }
        println!("{row}");
    }
    println!();
    let ks: Vec<u32> = (1..=20).collect();
    println!(
        "| layout | {} | max | exact-start max |",
        ks.iter().map(|k| format!("K={k}")).collect::<Vec<_>>().join(" | ")
    );
    println!("|---|{}---:|---:|", "---:|".repeat(20));
    for l in &layouts {
        let mut row = format!("| {} |", l.name());
        let mut worst: f64 = 0.0;
        let mut worst_exact: f64 = 0.0;
        let mut exact = Sim2d::new(l.clone(), config.physics(), Jitter::NONE, stream(0, "table"));
        for &k in &ks {
            let p = Baseline::Circle { after: k };
            let m = evaluate_baseline(&config, p, std::slice::from_ref(l), 10, 0)?.mean_reward;
            worst = worst.max(m);
            worst_exact = worst_exact.max(run_episode(&mut exact, p, None, None)?.reward);
            row += &format!(" {m:.0} |");
        }
        println!("{row} {worst:.0} | {worst_exact:.0} |");
    }
    Ok(())
}
