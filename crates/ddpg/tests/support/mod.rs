//! Shared test support.
pub mod pendulum;
