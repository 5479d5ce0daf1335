//! End-to-end tests of the artpilot workspace (one binary).

mod configs;
mod experiment;
mod torcs;
