//! Progress bars (indicatif): one per running job with steps/s. When stderr is not a terminal the
//! bars hide themselves, and [`Bar::line`] prints plain lines instead.

use std::io::IsTerminal as _;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

/// The bars of a pool.
#[derive(Debug)]
pub(crate) struct Progress {
    multi: Option<MultiProgress>,
    total: Option<ProgressBar>,
    plain: bool,
}

/// One job's bar.
#[derive(Debug)]
pub struct Bar {
    bar: Option<ProgressBar>,
    total: Option<ProgressBar>,
    plain: bool,
}

/// Steps per second, rounded (`22684/s`).
fn rate(state: &ProgressState, w: &mut dyn std::fmt::Write) {
    let _ = write!(w, "{:.0}/s", state.per_sec());
}

impl Progress {
    /// Bars if `on` (indicatif hides them itself when stderr is not a terminal).
    pub(crate) fn new(on: bool, runs: usize) -> Self {
        if !on {
            return Self { multi: None, total: None, plain: false };
        }
        if !std::io::stderr().is_terminal() {
            return Self { multi: None, total: None, plain: true };
        }
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let total = multi.add(ProgressBar::new(runs as u64));
        total.set_style(
            ProgressStyle::with_template("runs {pos}/{len} {wide_bar} elapsed {elapsed_precise}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Self { multi: Some(multi), total: Some(total), plain: false }
    }

    /// A bar for a job of `steps` steps.
    pub(crate) fn start(&self, label: &str, steps: u64) -> Bar {
        let bar = self.multi.as_ref().map(|m| {
            let b = m.add(ProgressBar::new(steps));
            b.set_style(
                ProgressStyle::with_template(
                    "{prefix:>28} {bar:30} {pos:>7}/{len} {rate:>9} eta {eta} {msg}",
                )
                .map(|s| s.with_key("rate", rate))
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b.set_prefix(label.to_string());
            b
        });
        Bar { bar, total: self.total.clone(), plain: self.plain }
    }
}

impl Bar {
    /// Steps done.
    pub fn set(&self, step: u64) {
        if let Some(b) = &self.bar {
            b.set_position(step);
        }
    }

    /// A line about the job: above the bars on a terminal, alone when stderr is redirected.
    pub fn line(&self, text: &str) {
        if self.plain {
            eprintln!("{text}");
        } else if let Some(b) = &self.bar {
            b.println(text);
        }
    }

    /// Ends the bar with a message.
    pub fn finish(&self, msg: &'static str) {
        if let Some(b) = &self.bar {
            b.finish_with_message(msg);
        }
        if let Some(t) = &self.total {
            t.inc(1);
        }
    }
}
