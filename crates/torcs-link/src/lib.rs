#![doc = include_str!("../README.md")]

mod action;
mod client;
mod config;
mod env;
pub mod episode;
mod error;
pub mod experiment;
pub mod install;
pub mod launch;
pub mod number;
mod output;
pub mod process;
mod race;
mod sensors;
pub mod sim;

pub use action::{Action, DEFAULT_ANGLES, format_action, format_init, parse_action, parse_init, push_action};
pub use client::{Identify, IdentifyStep, SLOW_RESEND, ScrClient};
pub use config::{LaunchConfig, Reset, TorcsConfig, ValidTorcsConfig};
pub use env::TorcsEnv;
pub use episode::{EpisodeEnd, EpisodeTracker, Outcome};
pub use error::{ParamsError, ParseError, TorcsError};
pub use install::{Install, InstallProblem};
pub use output::{LOG_MAX_BYTES, ServerOutput, TAIL_LINES};
pub use process::{ServerProcess, group_alive, port_is_free, wait_port_free};
pub use race::{
    RaceFileError, RaceTrack, SCR_BASE_PORT, SCR_MAX_INDEX, check_track, race_file_for_index, race_track,
    scr_port, write_race_file_for_index,
};
pub use sensors::{
    FOCUS_SENSORS, IDENTIFIED, OPPONENT_SENSORS, RESTART, SHUTDOWN, Sensors, ServerMessage, TRACK_SENSORS,
    WHEELS, classify_special, parse_sensors, parse_server_message, payload, push_sensors,
};
pub use sim::{SimConfig, SimHandle, SimMode, TrackShape};

/// The rl-core crate whose traits the environment implements, so users need no dependency of their own.
pub use rl_core;

/// What a user of the SCR client calls: the environment and its configuration, the install and its
/// launches, the loopback simulator, and the rl-core traits and types its API uses.
pub mod prelude {
    pub use crate::sim::{SimConfig, SimHandle, SimMode, TrackShape};
    pub use crate::{
        EpisodeEnd, Install, LaunchConfig, Reset, Sensors, TorcsConfig, TorcsEnv, TorcsError,
        ValidTorcsConfig,
    };
    pub use rl_core::{Env, EnvSpec, Persist, Real, Step, StepInfo};
}
