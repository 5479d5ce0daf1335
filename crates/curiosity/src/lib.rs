//! `curiosity`: under construction.
