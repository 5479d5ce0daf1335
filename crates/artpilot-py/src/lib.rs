//! `artpilot._native`: the compiled half of the Python package `artpilot`.
//!
//! Two classes and one function, each a thin layer over a crate of the workspace:
//!
//! - [`art::FuzzyArtCore`]: `fuzzy_art::FuzzyArt` in `f32` or `f64` over numpy arrays (the Python
//!   class `artpilot.FuzzyART` wraps it as a scikit-learn estimator);
//! - [`sim::Sim2dCore`]: a `sim2d::Sim2d` environment (the Python class `artpilot.Sim2dEnv` wraps
//!   it as a `gymnasium.Env`);
//! - [`sim::sim2d_rollout`]: runs a `sim2d::Sim2d` through the `rl_core::Env` trait in a plain Rust
//!   loop, so a test can check that the Python wrapper's step loop gives the same trajectory.
//!
//! Errors: bad input is a `ValueError` naming the row, column and value (or field and value),
//! misuse (a step after the episode ended) a `RuntimeError`; nothing panics on user input.

use pyo3::prelude::*;

mod art;
mod sim;

/// The extension module `artpilot._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MODEL_FORMAT_VERSION", fuzzy_art::MODEL_FORMAT_VERSION)?;
    m.add_class::<art::FuzzyArtCore>()?;
    m.add_class::<sim::Sim2dCore>()?;
    m.add_function(wrap_pyfunction!(sim::sim2d_rollout, m)?)?;
    Ok(())
}
