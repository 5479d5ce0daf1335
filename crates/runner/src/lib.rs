//! `runner`: under construction.
