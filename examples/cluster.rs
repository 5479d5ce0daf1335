//! Fuzzy ART on a CSV file, in f64 (the reference precision; docs/DESIGN.md §3).
//!
//! ```text
//! cargo run --release --example cluster -- --rho R --alpha A --beta B [--epochs E] [--weights W.csv] DATA.csv
//! ```
//!
//! DATA.csv: headerless, one row per sample, every value in [0, 1]. Trains online in file order and
//! prints, one per line on stdout and nothing else, the 0-based category of each row at the time it
//! was presented; with `--epochs E` the file is presented E times and E × rows labels are printed,
//! epoch after epoch. `--weights W.csv` writes the final prototypes (one category per row, 2d
//! columns, shortest round-trip decimals) atomically. A malformed line is an error naming its line
//! number (stderr, non-zero exit).
#![allow(clippy::print_stdout)]

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Parser;
use fuzzy_art::{FuzzyArt, FuzzyArtParams};

/// Fuzzy ART (f64) over a headerless CSV of rows in [0, 1].
#[derive(Parser)]
struct Args {
    /// Vigilance ρ ∈ [0, 1].
    #[arg(long, default_value_t = 0.9)]
    rho: f64,
    /// Choice parameter α > 0.
    #[arg(long, default_value_t = 0.001)]
    alpha: f64,
    /// Learning rate β ∈ (0, 1].
    #[arg(long, default_value_t = 1.0)]
    beta: f64,
    /// Passes over the file (labels of every presentation are printed).
    #[arg(long, default_value_t = 1)]
    epochs: usize,
    /// Where to write the final weights (one category per row, 2d columns).
    #[arg(long)]
    weights: Option<PathBuf>,
    /// The data file.
    data: PathBuf,
}

/// Parses the CSV into row-major values, checking every line.
fn read_rows(text: &str) -> anyhow::Result<(Vec<f64>, usize)> {
    let mut values = Vec::new();
    let mut dim = None;
    // Blank lines at the end of the file are fine (editors add them); one in the middle is an error.
    let lines: Vec<&str> = text.lines().map(|l| l.trim_end_matches('\r')).collect();
    let last = lines.iter().rposition(|l| !l.trim().is_empty()).map_or(0, |i| i + 1);
    for (k, &line) in lines[..last].iter().enumerate() {
        let number = k + 1;
        if line.trim().is_empty() {
            bail!("line {number}: empty line (blank lines are allowed only at the end of the file)");
        }
        let mut count = 0;
        for (c, field) in line.split(',').enumerate() {
            let field = field.trim();
            let v: f64 = field
                .parse()
                .map_err(|_| anyhow::anyhow!("line {number}: column {}: {field:?} is not a number", c + 1))?;
            if !(0.0..=1.0).contains(&v) {
                bail!("line {number}: column {}: {v} is not a finite value in [0, 1]", c + 1);
            }
            values.push(v);
            count += 1;
        }
        match dim {
            None => dim = Some(count),
            Some(d) if d != count => bail!("line {number}: {count} columns, expected {d} (as on line 1)"),
            Some(_) => {}
        }
    }
    let dim = dim.context("no rows")?;
    Ok((values, dim))
}

#[path = "support/cli.rs"]
mod cli;

fn main() -> std::process::ExitCode {
    cli::run(real_main)
}

fn real_main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.epochs == 0 {
        bail!("--epochs must be at least 1");
    }
    let params = FuzzyArtParams::<f64>::default()
        .vigilance(args.rho)
        .choice(args.alpha)
        .learning_rate(args.beta)
        .check()?;
    let text =
        std::fs::read_to_string(&args.data).with_context(|| format!("reading {}", args.data.display()))?;
    let (rows, dim) = read_rows(&text).with_context(|| args.data.display().to_string())?;
    let mut art = FuzzyArt::new(params, dim)?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    for _ in 0..args.epochs {
        for x in rows.chunks_exact(dim) {
            writeln!(out, "{}", art.learn(x)?.category)?;
        }
    }
    out.flush()?;
    if let Some(path) = &args.weights {
        rl_core::io::write_atomic_with(path, |w| -> std::io::Result<()> {
            for p in art.prototypes() {
                let line: Vec<String> = p.iter().map(|v| format!("{v:?}")).collect();
                writeln!(w, "{}", line.join(","))?;
            }
            Ok(())
        })
        .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
