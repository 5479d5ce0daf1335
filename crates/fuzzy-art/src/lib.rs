//! `fuzzy-art`: under construction.
