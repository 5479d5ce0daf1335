//! `torcs-link`: under construction.
