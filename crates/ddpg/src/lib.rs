//! `ddpg`: under construction.
