//! The shared `main` of the root examples: a user error prints its chain alone (no backtrace, even
//! with RUST_BACKTRACE set) and exits 2.

use std::process::ExitCode;

/// Runs `body`; on error prints `error: …` with every cause on stderr and returns exit code 2.
pub(crate) fn run(body: impl FnOnce() -> anyhow::Result<()>) -> ExitCode {
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
