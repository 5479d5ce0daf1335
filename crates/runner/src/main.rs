//! `artpilot`: the command-line interface of the runner (under construction).

fn main() {}
