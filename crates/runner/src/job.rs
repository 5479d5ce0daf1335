//! Which worker of the `--jobs` pool, and which run directory, the current thread serves: real
//! TORCS gives job k its own server (port 3001 + k) and writes the server's log into the run.

use std::cell::{Cell, RefCell};
use std::path::PathBuf;

thread_local! {
    static JOB: Cell<usize> = const { Cell::new(0) };
    static RUN_DIR: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
}

/// Marks the current thread as worker `job` (0-based) of the pool.
pub(crate) fn set_job(job: usize) {
    JOB.with(|j| j.set(job));
}

/// The current thread's worker index (0 outside a pool).
pub(crate) fn job() -> usize {
    JOB.with(Cell::get)
}

/// Sets (or clears) the run directory the current thread works in.
pub(crate) fn set_run_dir(dir: Option<PathBuf>) {
    RUN_DIR.with(|d| *d.borrow_mut() = dir);
}

/// The run directory the current thread works in, if any.
pub(crate) fn run_dir() -> Option<PathBuf> {
    RUN_DIR.with(|d| d.borrow().clone())
}
