//! `artpilot`: the command-line interface of the runner.
#![allow(clippy::print_stdout)]
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand};
use report::run_dir::Invocation;
use rl_core::memory::Available;
use runner::metrics::Model;
use runner::{Overrides, Registry, RunOptions, RunStatus};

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

/// The experiment file and its overrides (`run`, `submit`).
#[derive(clap::Args, Debug)]
struct ExperimentArgs {
    /// The experiment file (e.g. configs/paper-2d.toml).
    config: PathBuf,
    /// Base output directory (replaces the config's `output`; results go to DIR/NAME/; for `submit`,
    /// on a filesystem every node shares).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Keep only the first N seeds of the config.
    #[arg(long)]
    seeds: Option<usize>,
    /// Training steps per run (replaces train.steps).
    #[arg(long)]
    steps: Option<u64>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Runs every arm × seed of an experiment, then writes report.md, summary.json and the plots.
    Run {
        #[command(flatten)]
        exp: ExperimentArgs,
        /// Runs at a time (each run uses one thread).
        #[arg(long, default_value_t = default_jobs(), value_parser = at_least_one)]
        jobs: usize,
        /// Continue unfinished runs from their checkpoints (finished runs are always skipped).
        #[arg(long)]
        resume: bool,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
        /// Stop every run (with a checkpoint) once it reaches this step: for testing resume.
        #[arg(long, hide = true)]
        stop_at_step: Option<u64>,
        /// Run only this run, `ARM/seed-K` (`POINT/ARM/seed-K` in a sweep): resumed from its
        /// checkpoint if it has one, nothing if it is finished; no report (a Slurm task).
        #[arg(long, value_name = "[POINT/]ARM/seed-K")]
        only: Option<String>,
    },
    /// Submits every unfinished run to Slurm as one job array (`artpilot run --only` per task),
    /// then a report job after it (afterany); prints the job ids.
    Submit {
        #[command(flatten)]
        exp: ExperimentArgs,
        /// Slurm partition (default: the `[slurm]` table's, else the cluster's default).
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per task, e.g. 0:10:00 (default: `[slurm] time`, else the partition's).
        #[arg(long)]
        time: Option<String>,
        /// Memory per task, e.g. 2G (default: `[slurm] mem`, else the cluster's).
        #[arg(long)]
        mem: Option<String>,
        /// CPUs per task (default: `[slurm] cpus_per_task`, else 1: a run is single-threaded).
        #[arg(long)]
        cpus_per_task: Option<u32>,
        /// Print the sbatch scripts; submit nothing.
        #[arg(long)]
        dry_run: bool,
    },
    /// Shows every run of an experiment or sweep directory: finished, checkpoint at step k, failed
    /// (with its error), or not started; with Slurm's queue where squeue is available.
    Status {
        /// The directory, OUT/NAME.
        dir: PathBuf,
    },
    /// Parses and validates an experiment file without running anything: `ok`, or `valid; not
    /// runnable here:` and a `KEY = VALUE: reason` line for each thing this machine lacks (e.g. TORCS).
    Check {
        /// The experiment file.
        config: PathBuf,
        /// Exit 2 when the experiment cannot run on this machine (a missing program, race file or
        /// TORCS prefix), not only when its schema is invalid.
        #[arg(long)]
        runnable: bool,
        /// Runs at a time the memory check assumes (as `run --jobs`).
        #[arg(long, default_value_t = default_jobs(), value_parser = at_least_one)]
        jobs: usize,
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
        #[arg(long, value_parser = at_least_one_u32)]
        episodes: Option<u32>,
        /// Which saved model.
        #[arg(long, default_value = "final", value_parser = model)]
        model: Model,
    },
    /// Rebuilds report.md, summary.json and the figures of an experiment directory from its files.
    Report {
        /// The experiment directory, OUT/NAME (report-spec.json and ARM/seed-K/ results).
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
        #[arg(long, default_value = "final", value_parser = model)]
        model: Model,
        /// Episode seed (default: the experiment's eval.seed).
        #[arg(long)]
        seed: Option<u64>,
    },
}

/// `--model final|best`.
fn model(s: &str) -> Result<Model, String> {
    s.parse().map_err(|()| "final or best".to_string())
}

fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

fn at_least_one_u32(s: &str) -> Result<u32, String> {
    at_least_one(s).and_then(|n| u32::try_from(n).map_err(|e| e.to_string()))
}

/// The command that continues an interrupted run, to paste into this shell: this program as it was
/// invoked (`cargo run …` when cargo built it), the environment variables the config depends on.
fn resume_command(study: &runner::Study, args: &ExperimentArgs, inv: &Invocation, jobs: usize) -> String {
    let mut vars: Vec<_> = study.experiments.iter().flat_map(|v| v.envs().env_vars()).collect();
    vars.dedup();
    let program = report::run_dir::this_program(env!("CARGO_PKG_NAME"));
    inv.resume_command(&vars, &program, &args.config, args.out.as_deref(), jobs)
}

impl ExperimentArgs {
    /// Checks the flags the config file is not to blame for, then loads the study with them.
    fn load(&self) -> anyhow::Result<runner::Study> {
        let (config, registry) = (&self.config, Registry::default());
        if self.seeds == Some(0) {
            anyhow::bail!("--seeds 0: must be at least 1");
        }
        if self.steps == Some(0) {
            anyhow::bail!("--steps 0: must be at least 1");
        }
        if let Some(n) = self.seeds {
            let study = runner::study::load(config, &Overrides::default(), &registry)?;
            let all = &study.experiments[0].experiment().seeds;
            if n > all.len() {
                let (c, k) = (config.display(), all.len());
                anyhow::bail!("--seeds {n}: {c} lists only {k} seed(s) ({all:?}); use --seeds {k} or fewer");
            }
        }
        let o = Overrides { seeds: self.seeds, steps: self.steps, out: self.out.clone() };
        Ok(runner::study::load(config, &o, &registry)?)
    }
}

fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

static STOP: AtomicBool = AtomicBool::new(false);

/// `artpilot run --only`: one run, resumed if it has a checkpoint; exit 130 when stopped.
fn run_only(
    study: &runner::Study,
    config: &std::path::Path,
    label: &str,
    stop_at: Option<u64>,
) -> anyhow::Result<ExitCode> {
    let problems = study.not_runnable();
    if !problems.is_empty() {
        let problems: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
        anyhow::bail!("{}: {}", config.display(), problems.join("; "));
    }
    study.memory(1, &Available::read())?;
    ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst))
        .map_err(|e| anyhow::anyhow!("installing the signal handler: {e}"))?;
    let opts = RunOptions { jobs: 1, resume: true, stop: &STOP, stop_at, progress: false };
    match study.run_only(label, &opts)? {
        RunStatus::Skipped => outln!("{label}: already finished"),
        RunStatus::Finished => outln!("{label}: finished"),
        RunStatus::Interrupted | RunStatus::NotStarted => {
            outln!("{label}: stopped with a checkpoint; run the same command to continue it");
            return Ok(ExitCode::from(130));
        }
    }
    Ok(ExitCode::SUCCESS)
}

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
        Command::Check { config, runnable, jobs } => {
            let study = runner::study::load(&config, &Overrides::default(), &Registry::default())?;
            if let Some(s) = &study.sweep {
                for (i, p) in s.points.iter().enumerate() {
                    let set: Vec<String> = p.settings.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                    outln!("point {}: {} ({})", i + 1, p.name, set.join(", "));
                }
            }
            let (every, dir) = (study.experiments[0].experiment().eval.every, study.dir.display());
            let mem = study.memory(jobs, &Available::read())?;
            let what = format!("{}, records every {every} steps, output {dir}; {mem}", study.size());
            let problems = study.not_runnable();
            if problems.is_empty() {
                outln!("{}: ok — {what}", config.display());
                return Ok(ExitCode::SUCCESS);
            }
            outln!("{}: valid — {what}; not runnable here:", config.display());
            for p in &problems {
                outln!("  {} = {:?}: {}", p.key, p.value, p.reason);
            }
            if runnable {
                let n = problems.len();
                eprintln!(
                    "error: {}: {n} problem(s) keep this experiment from running here",
                    config.display()
                );
                return Ok(ExitCode::from(2));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Submit { exp: args, partition, time, mem, cpus_per_task, dry_run } => {
            let study = args.load()?;
            let flags = slurm_array::SlurmConfig { partition, time, mem, cpus_per_task };
            if let Err(e) = flags.check() {
                anyhow::bail!("--{} {}: {}", e.field.replace('_', "-"), e.value, e.reason);
            }
            let base = study.experiments[0].experiment().slurm.clone().unwrap_or_default();
            let task_flags = Invocation { seeds: args.seeds, steps: args.steps }.flags();
            let resources =
                base.overridden_by(&flags).with_mem_floor(study.memory(1, &Available::default())?.total)?;
            let o = runner::slurm::submit(&study, &args.config, &task_flags, resources, dry_run)?;
            if dry_run {
                for (path, text) in &o.scripts {
                    outln!("# {}\n{text}", path.display());
                }
                outln!("dry run: {} task(s); nothing submitted", o.tasks.len());
                return Ok(ExitCode::SUCCESS);
            }
            let Some(sub) = o.submitted else {
                outln!(
                    "every run of {} is finished: nothing to submit (the report: artpilot report {})",
                    study.dir.display(),
                    study.dir.display()
                );
                return Ok(ExitCode::SUCCESS);
            };
            for (id, tasks) in &sub.arrays {
                outln!("submitted job array {id}: {} task(s)", tasks.len());
            }
            let ids: Vec<&str> = sub.arrays.iter().map(|(id, _)| id.as_str()).collect();
            outln!("submitted report job {} (afterany:{})", sub.report, ids.join(":"));
            outln!("follow it with: artpilot status {}", study.dir.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Status { dir } => {
            let (lines, read_queue) = runner::slurm::status(&dir)?;
            for l in &lines {
                let q = l.queued.as_ref().map(|q| format!("; slurm: {q}")).unwrap_or_default();
                outln!("{:<48} {}{q}", l.label, l.state);
            }
            let queued = lines.iter().filter(|l| l.queued.is_some()).count();
            let slurm =
                if read_queue { format!("; {queued} queued or running in Slurm") } else { String::new() };
            outln!("{}{slurm}", report::run_dir::summary(lines.iter().map(|l| &l.state)));
            Ok(ExitCode::SUCCESS)
        }
        Command::Run { exp: args, jobs, resume, quiet, stop_at_step, only } => {
            let study = args.load()?;
            let config = &args.config;
            if let Some(label) = only {
                return run_only(&study, config, &label, stop_at_step);
            }
            let inv = Invocation { seeds: args.seeds, steps: args.steps };
            if resume
                && let Some(before) = Invocation::read(&study.dir)?
                && before != inv
            {
                let again = resume_command(&study, &args, &before, jobs);
                anyhow::bail!(
                    "{} was started with other flags; continue it with: {again}",
                    study.dir.display()
                );
            }
            let problems = study.not_runnable();
            if !problems.is_empty() {
                for p in &problems {
                    eprintln!("{}: {p}", config.display());
                }
                eprintln!(
                    "error: {}: nothing was launched; fix the above (see `artpilot check --runnable`)",
                    config.display()
                );
                return Ok(ExitCode::from(2));
            }
            ctrlc::set_handler(|| {
                if STOP.swap(true, Ordering::SeqCst) {
                    std::process::exit(130);
                }
                eprintln!("\nstopping: every run checkpoints at its next step (Ctrl-C again to quit now)");
            })
            .map_err(|e| anyhow::anyhow!("installing the Ctrl-C handler: {e}"))?;
            let mem = study.memory(jobs, &Available::read())?;
            eprintln!("{} on {jobs} threads → {}; {mem}", study.size(), study.dir.display());
            inv.write(&study.dir)?;
            let started = std::time::Instant::now();
            let opts = RunOptions { jobs, resume, stop: &STOP, stop_at: stop_at_step, progress: !quiet };
            let (outcome, failed) = match study.run(&opts) {
                Err(runner::RunnerError::RunsFailed(f)) => *f,
                r => (r?, Vec::new()),
            };
            outln!(
                "runs: {} trained, {} skipped (already finished), {} interrupted, {} not started, {} failed in {:.1} s",
                outcome.count(RunStatus::Finished),
                outcome.count(RunStatus::Skipped),
                outcome.count(RunStatus::Interrupted),
                outcome.count(RunStatus::NotStarted),
                failed.len(),
                started.elapsed().as_secs_f64()
            );
            for (label, e) in &failed {
                eprintln!("failed {label}: {}", e.to_string().lines().next().unwrap_or_default());
            }
            if !failed.is_empty() {
                let (n, dir) = (failed.len(), outcome.dir.display());
                anyhow::bail!("{n} run(s) failed (above; every run's state: artpilot status {dir})");
            }
            if outcome.interrupted() {
                outln!(
                    "interrupted: checkpoints written under {}; continue with: {}",
                    outcome.dir.display(),
                    resume_command(&study, &args, &inv, jobs)
                );
                return Ok(ExitCode::from(130));
            }
            outln!("{}", study.write_reports()?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Report { dir, config } => {
            if let Some(c) = config {
                outln!(
                    "wrote {}",
                    runner::spec::write_spec_from_config(&dir, &c, &Registry::default())?.display()
                );
            }
            outln!("{}", report::rebuild(&dir)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Eval { run_dir, layout, episodes, model } => {
            let res = runner::evaluate::eval_run(
                &run_dir,
                model,
                layout.as_deref(),
                episodes,
                &Registry::default(),
            )?;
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
                runner::render::render_run(&run_dir, model, layout.as_deref(), seed, &output)?;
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
