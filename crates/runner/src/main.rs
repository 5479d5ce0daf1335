//! `artpilot`: the command-line interface of the runner.
#![allow(clippy::print_stdout)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand, ValueEnum};
use runner::build::{self, Built};
use runner::metrics::Model;
use runner::{Overrides, RunOptions, RunStatus, config};

/// `println!` that ignores a closed stdout (e.g. `artpilot run … | head`) instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// Fuzzy ART + DDPG (+ curiosity) experiments from one TOML file.
#[derive(Parser, Debug)]
#[command(name = "artpilot", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModelArg {
    Final,
    Best,
}

impl From<ModelArg> for Model {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Final => Model::Final,
            ModelArg::Best => Model::Best,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Runs every arm × seed of an experiment, then writes report.md, summary.json and the plots.
    Run {
        /// The experiment file (e.g. configs/paper-2d.toml).
        config: PathBuf,
        /// Base output directory (replaces the config's `output`; results go to DIR/NAME/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at a time (each run uses one thread).
        #[arg(long, default_value_t = default_jobs())]
        jobs: usize,
        /// Keep only the first N seeds of the config.
        #[arg(long)]
        seeds: Option<usize>,
        /// Training steps per run (replaces train.steps).
        #[arg(long)]
        steps: Option<u64>,
        /// Continue unfinished runs from their checkpoints (finished runs are always skipped).
        #[arg(long)]
        resume: bool,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
        /// Stop every run (with a checkpoint) once it reaches this step: for testing resume.
        #[arg(long, hide = true)]
        stop_at_step: Option<u64>,
    },
    /// Parses and validates an experiment file without running anything.
    Check {
        /// The experiment file.
        config: PathBuf,
    },
    /// Evaluates a run's saved model (greedy, external reward) on layouts.
    Eval {
        /// A run directory (runs/EXPERIMENT/ARM/seed-K).
        run_dir: PathBuf,
        /// A layout (`training`, `generalization:3`) or family (`generalization-dense`); default:
        /// the experiment's generalization layouts.
        #[arg(long)]
        layout: Option<String>,
        /// Episodes per layout (default: the experiment's generalization_episodes).
        #[arg(long)]
        episodes: Option<u32>,
        /// Which saved model.
        #[arg(long, value_enum, default_value = "final")]
        model: ModelArg,
    },
    /// Rebuilds report.md, summary.json and the figures of an experiment directory from its files.
    Report {
        /// The experiment directory, <out>/<name> (report-spec.json and ARM/seed-K/ results).
        dir: PathBuf,
        /// First write DIR/report-spec.json from this experiment file (for a directory from before
        /// the spec existed; e.g. DIR/experiment.toml).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Draws a trained policy's trajectory on a layout (SVG, or PNG by extension).
    Render {
        /// A run directory.
        run_dir: PathBuf,
        /// Output file (.svg or .png).
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// Layout (default: the training layout).
        #[arg(long)]
        layout: Option<String>,
        /// Which saved model.
        #[arg(long, value_enum, default_value = "final")]
        model: ModelArg,
        /// Episode seed (default: the experiment's eval.seed).
        #[arg(long)]
        seed: Option<u64>,
    },
}

fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

static STOP: AtomicBool = AtomicBool::new(false);

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn real_main(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Check { config } => {
            let exp = config::load(&config, &Overrides::default())?;
            Built::new(&exp)?;
            outln!(
                "{}: ok — experiment {:?}: {} arms × {} seeds × {} steps, records every {} steps, output {}",
                config.display(),
                exp.name,
                exp.arms.len(),
                exp.seeds.len(),
                exp.train.steps,
                exp.eval.every,
                exp.dir().display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Run { config, out, jobs, seeds, steps, resume, quiet, stop_at_step } => {
            let exp = config::load(&config, &Overrides { seeds, steps, out })?;
            let built = Built::new(&exp)?;
            ctrlc::set_handler(|| {
                if STOP.swap(true, Ordering::SeqCst) {
                    std::process::exit(130);
                }
                eprintln!("\nstopping: every run checkpoints at its next step (Ctrl-C again to quit now)");
            })
            .map_err(|e| anyhow::anyhow!("installing the Ctrl-C handler: {e}"))?;
            eprintln!(
                "experiment {}: {} arms × {} seeds × {} steps on {} threads → {}",
                exp.name,
                exp.arms.len(),
                exp.seeds.len(),
                exp.train.steps,
                jobs,
                exp.dir().display()
            );
            let started = std::time::Instant::now();
            let opts = RunOptions { jobs, resume, stop: &STOP, stop_at: stop_at_step, progress: !quiet };
            let outcome = runner::run_experiment(&exp, &built, &opts)?;
            let count = |s| outcome.runs.iter().filter(|(_, st)| *st == s).count();
            outln!(
                "runs: {} trained, {} skipped (already finished), {} interrupted in {:.1} s",
                count(RunStatus::Finished),
                count(RunStatus::Skipped),
                count(RunStatus::Interrupted),
                started.elapsed().as_secs_f64()
            );
            if outcome.interrupted() {
                outln!(
                    "interrupted: checkpoints written under {}; continue with: artpilot run {} --resume",
                    outcome.dir.display(),
                    config.display()
                );
                return Ok(ExitCode::from(130));
            }
            let (r, files) = runner::write_report(&exp, &built)?;
            outln!("{}", report::console_summary(&r, &files));
            Ok(ExitCode::SUCCESS)
        }
        Command::Report { dir, config } => {
            if let Some(c) = config {
                outln!("wrote {}", runner::spec::write_spec_from_config(&dir, &c)?.display());
            }
            let (r, files) = report::report_dir(&dir)?;
            outln!("{}", report::console_summary(&r, &files));
            Ok(ExitCode::SUCCESS)
        }
        Command::Eval { run_dir, layout, episodes, model } => {
            let res = build::eval_run(&run_dir, model.into(), layout.as_deref(), episodes)?;
            let mut all = Vec::new();
            for (name, eps) in &res {
                let v: Vec<f64> = eps.iter().map(|e| e.reward).collect();
                let coll = eps.iter().filter(|e| e.collided).count();
                outln!(
                    "{name:<28} mean {:>8.2} over {} episodes ({} collisions)",
                    v.iter().sum::<f64>() / v.len().max(1) as f64,
                    v.len(),
                    coll
                );
                all.extend(v);
            }
            outln!("avg_episode_reward: {:.2}", all.iter().sum::<f64>() / all.len().max(1) as f64);
            Ok(ExitCode::SUCCESS)
        }
        Command::Render { run_dir, output, layout, model, seed } => {
            let (reward, steps, collided) =
                build::render_run(&run_dir, model.into(), layout.as_deref(), seed, &output)?;
            outln!(
                "wrote {} ({steps} steps{})",
                output.display(),
                if collided { ", ended in a collision" } else { "" }
            );
            outln!("avg_episode_reward: {reward:.2}");
            Ok(ExitCode::SUCCESS)
        }
    }
}
