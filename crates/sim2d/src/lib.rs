//! `sim2d`: under construction.
