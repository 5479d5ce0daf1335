//! The `[env.torcs]` configuration: connection, launch command, reset strategy, episode limits.

use std::collections::BTreeMap;
use std::num::NonZeroU32;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::action::DEFAULT_ANGLES;
use crate::error::ParamsError;
use crate::sensors::TRACK_SENSORS;
use crate::sim::SimConfig;

/// How an episode is reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reset {
    /// Send `meta 1`, expect `***restart***`, re-identify on the same socket: a TORCS 1.3.7
    /// patched by `scripts/install-torcs.sh` (in-process restarts), vtorcs, the loopback simulator.
    Meta,
    /// Kill the launched server process by its handle and launch it again (any server; the only
    /// choice for an unpatched TORCS 1.3.7, whose console mode dies on `meta 1`). Needs `launch`.
    Relaunch,
}

/// The command that starts a server (e.g. `torcs -r /abs/race.xml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaunchConfig {
    /// Program to run (a path, or a name looked up in `PATH`).
    pub program: PathBuf,
    /// Its arguments.
    #[serde(default)]
    pub args: Vec<String>,
    /// Extra environment variables.
    #[serde(default)]
    pub env: BTreeMap<String, String>,
    /// Working directory (default: the current one).
    #[serde(default)]
    pub cwd: Option<PathBuf>,
    /// File that receives the server's stdout and stderr (appended; rotated to `<log>.1` at 1 MiB).
    /// Unset: only the last 20 lines are kept in memory (they are quoted in errors either way).
    #[serde(default)]
    pub log: Option<PathBuf>,
    /// Make C stdio line-buffered in the server (coreutils' `libstdbuf.so` preloaded, as `stdbuf
    /// -oL -eL` does), so TORCS's output arrives line by line instead of in 4 KiB blocks lost when
    /// it is killed. Ignored when `libstdbuf.so` is not installed.
    #[serde(default = "yes")]
    pub line_buffered: bool,
}

fn yes() -> bool {
    true
}

impl LaunchConfig {
    /// `program` with `args`, no extra environment, the current directory, no log file, line-buffered.
    pub fn new(program: impl Into<PathBuf>, args: impl IntoIterator<Item = impl Into<String>>) -> Self {
        Self {
            program: program.into(),
            args: args.into_iter().map(Into::into).collect(),
            env: BTreeMap::new(),
            cwd: None,
            log: None,
            line_buffered: true,
        }
    }
}

/// Unchecked configuration of [`crate::TorcsEnv`] (TOML `[env.torcs]`); defaults are docs/DESIGN.md §7's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TorcsConfig {
    /// Server host (loopback by default).
    pub host: String,
    /// Server UDP port (3001 = scr_server car 0; vtorcs uses 3101).
    pub port: u16,
    /// Client id of the identification message.
    pub client_id: String,
    /// The 19 track-sensor angles (degrees, −180…180).
    pub angles: [f32; TRACK_SENSORS],
    /// Command that starts the server; `None` = connect to a server started by someone else.
    pub launch: Option<LaunchConfig>,
    /// Episode reset strategy.
    pub reset: Reset,
    /// With `reset = "meta"`, relaunch the server every this many episodes (TORCS leaks memory).
    pub relaunch_every: Option<NonZeroU32>,
    /// Deadline for `***identified***` (ms).
    pub identify_timeout_ms: u64,
    /// Interval between `SCR(init …)` resends after a refused one (ms; 1,000 in the SCR client, 50
    /// here: TORCS binds its port ~60 ms after start, and the first `SCR(init …)` usually goes out
    /// before that). After a send that was not refused the client waits 1 s (or this, if longer).
    pub identify_resend_ms: u64,
    /// Deadline for each sensor message (ms).
    pub step_timeout_ms: u64,
    /// Deadline for `***restart***` after `meta 1` (ms).
    pub restart_timeout_ms: u64,
    /// Episode length limit (steps; truncation).
    pub max_steps: u64,
    /// Window of the "stuck" termination (steps).
    pub stuck_steps: u32,
    /// Minimum distance raced within `stuck_steps` (m).
    pub stuck_distance_m: f32,
    /// Run the loopback simulator in-process (test peer) instead of connecting to `host:port`.
    pub simulator: Option<SimConfig>,
    /// Server failures in a row (a failed step, then failed relaunches/identifications in `reset`)
    /// after which `reset` returns the error instead of trying again (>= 1).
    pub max_consecutive_failures: u32,
    /// Seeded test perturbation: after `reset(Some(seed))`, the first this many steps add
    /// U(−`perturb_steer`, +`perturb_steer`) to the steer command (0 = off).
    pub perturb_steps: u32,
    /// Half-width of the steer perturbation (in [0, 1]).
    pub perturb_steer: f32,
}

impl Default for TorcsConfig {
    fn default() -> Self {
        Self {
            host: "127.0.0.1".into(),
            port: 3001,
            client_id: "SCR".into(),
            angles: DEFAULT_ANGLES,
            launch: None,
            reset: Reset::Meta,
            relaunch_every: None,
            identify_timeout_ms: 30_000,
            identify_resend_ms: 50,
            step_timeout_ms: 5_000,
            restart_timeout_ms: 5_000,
            max_steps: 10_000,
            stuck_steps: 2_000,
            stuck_distance_m: 10.0,
            simulator: None,
            max_consecutive_failures: 3,
            perturb_steps: 0,
            perturb_steer: 0.0,
        }
    }
}

/// A [`TorcsConfig`] that passed [`TorcsConfig::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidTorcsConfig(pub(crate) TorcsConfig);

impl ValidTorcsConfig {
    /// The checked values.
    pub fn get(&self) -> &TorcsConfig {
        &self.0
    }
}

fn range(
    field: &'static str,
    allowed: &'static str,
    ok: bool,
    value: impl ToString,
) -> Result<(), ParamsError> {
    if ok { Ok(()) } else { Err(ParamsError::OutOfRange { field, allowed, value: value.to_string() }) }
}

impl TorcsConfig {
    /// Sets `host`.
    pub fn host(mut self, v: impl Into<String>) -> Self {
        self.host = v.into();
        self
    }
    /// Sets `port`.
    pub fn port(mut self, v: u16) -> Self {
        self.port = v;
        self
    }
    /// Sets `launch`.
    pub fn launch(mut self, v: Option<LaunchConfig>) -> Self {
        self.launch = v;
        self
    }
    /// Sets `reset`.
    pub fn reset(mut self, v: Reset) -> Self {
        self.reset = v;
        self
    }
    /// Sets `relaunch_every`.
    pub fn relaunch_every(mut self, v: Option<NonZeroU32>) -> Self {
        self.relaunch_every = v;
        self
    }
    /// Sets all deadlines at once: identification, step and restart (ms).
    pub fn timeouts_ms(mut self, identify: u64, step: u64, restart: u64) -> Self {
        self.identify_timeout_ms = identify;
        self.step_timeout_ms = step;
        self.restart_timeout_ms = restart;
        self
    }
    /// Sets `identify_resend_ms`.
    pub fn identify_resend_ms(mut self, v: u64) -> Self {
        self.identify_resend_ms = v;
        self
    }
    /// Sets `max_steps`.
    pub fn max_steps(mut self, v: u64) -> Self {
        self.max_steps = v;
        self
    }
    /// Sets `stuck_steps` and `stuck_distance_m`.
    pub fn stuck(mut self, steps: u32, distance_m: f32) -> Self {
        self.stuck_steps = steps;
        self.stuck_distance_m = distance_m;
        self
    }
    /// Sets `simulator`.
    pub fn simulator(mut self, v: Option<SimConfig>) -> Self {
        self.simulator = v;
        self
    }
    /// Sets `max_consecutive_failures`.
    pub fn max_consecutive_failures(mut self, v: u32) -> Self {
        self.max_consecutive_failures = v;
        self
    }
    /// Sets `perturb_steps` and `perturb_steer`.
    pub fn perturb(mut self, steps: u32, steer: f32) -> Self {
        self.perturb_steps = steps;
        self.perturb_steer = steer;
        self
    }

    /// Validates every field.
    ///
    /// # Errors
    /// The first invalid field, with its allowed range and value.
    pub fn check(self) -> Result<ValidTorcsConfig, ParamsError> {
        if self.host.trim().is_empty() {
            return Err(ParamsError::BadText {
                field: "host",
                allowed: "a host name or IP address",
                value: self.host,
            });
        }
        if self.client_id.is_empty()
            || !self.client_id.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        {
            return Err(ParamsError::BadText {
                field: "client_id",
                allowed: "non-empty ASCII letters, digits, '_' or '-'",
                value: self.client_id,
            });
        }
        range("port", "1..=65535", self.port != 0 || self.simulator.is_some(), self.port)?;
        for a in self.angles {
            range("angles", "finite degrees in [-180, 180]", a.is_finite() && a.abs() <= 180.0, a)?;
        }
        range(
            "identify_timeout_ms",
            "1..=3600000",
            (1..=3_600_000).contains(&self.identify_timeout_ms),
            self.identify_timeout_ms,
        )?;
        range(
            "identify_resend_ms",
            "1..=60000",
            (1..=60_000).contains(&self.identify_resend_ms),
            self.identify_resend_ms,
        )?;
        range(
            "step_timeout_ms",
            "1..=600000",
            (1..=600_000).contains(&self.step_timeout_ms),
            self.step_timeout_ms,
        )?;
        range(
            "restart_timeout_ms",
            "1..=600000",
            (1..=600_000).contains(&self.restart_timeout_ms),
            self.restart_timeout_ms,
        )?;
        range("max_steps", ">= 1", self.max_steps >= 1, self.max_steps)?;
        range("stuck_steps", ">= 1", self.stuck_steps >= 1, self.stuck_steps)?;
        range(
            "stuck_distance_m",
            "finite, >= 0",
            self.stuck_distance_m.is_finite() && self.stuck_distance_m >= 0.0,
            self.stuck_distance_m,
        )?;
        range(
            "max_consecutive_failures",
            "1..=1000",
            (1..=1000).contains(&self.max_consecutive_failures),
            self.max_consecutive_failures,
        )?;
        range("perturb_steer", "[0, 1]", (0.0..=1.0).contains(&self.perturb_steer), self.perturb_steer)?;
        if let Some(l) = &self.launch
            && l.program.as_os_str().is_empty()
        {
            return Err(ParamsError::BadText {
                field: "launch.program",
                allowed: "a program path or name",
                value: String::new(),
            });
        }
        if self.reset == Reset::Relaunch && self.launch.is_none() {
            return Err(ParamsError::Inconsistent {
                field: "reset",
                reason: "reset = \"relaunch\" needs a [launch] command",
            });
        }
        if self.relaunch_every.is_some() && self.launch.is_none() {
            return Err(ParamsError::Inconsistent {
                field: "relaunch_every",
                reason: "relaunch_every needs a [launch] command",
            });
        }
        if self.simulator.is_some() && self.launch.is_some() {
            return Err(ParamsError::Inconsistent {
                field: "simulator",
                reason: "an in-process simulator and a launch command exclude each other",
            });
        }
        if let Some(sim) = &self.simulator {
            sim.check()?;
            if sim.client_id != self.client_id {
                return Err(ParamsError::Inconsistent {
                    field: "simulator.client_id",
                    reason: "must equal client_id",
                });
            }
        }
        Ok(ValidTorcsConfig(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimMode, TrackShape};

    #[test]
    fn defaults_are_design_values_and_valid() {
        let c = TorcsConfig::default();
        assert_eq!(
            (c.host.as_str(), c.port, c.stuck_steps, c.stuck_distance_m),
            ("127.0.0.1", 3001, 2000, 10.0)
        );
        assert_eq!(c.angles[0], -90.0);
        assert_eq!(c.angles[18], 90.0);
        assert!(c.check().is_ok());
    }

    #[test]
    fn out_of_range_names_field_range_and_value() {
        let e = TorcsConfig::default().max_steps(0).check().unwrap_err();
        assert_eq!(e, ParamsError::OutOfRange { field: "max_steps", allowed: ">= 1", value: "0".into() });
        let e = TorcsConfig::default().stuck(10, f32::NAN).check().unwrap_err();
        assert!(matches!(e, ParamsError::OutOfRange { field: "stuck_distance_m", .. }));
        let mut c = TorcsConfig::default();
        c.angles[3] = 270.0;
        assert!(matches!(c.check(), Err(ParamsError::OutOfRange { field: "angles", .. })));
        let e = TorcsConfig::default().port(0).check().unwrap_err();
        assert!(matches!(e, ParamsError::OutOfRange { field: "port", .. }));
        let e = TorcsConfig::default().timeouts_ms(0, 1, 1).check().unwrap_err();
        assert!(matches!(e, ParamsError::OutOfRange { field: "identify_timeout_ms", .. }));
        let e = TorcsConfig::default().max_consecutive_failures(0).check().unwrap_err();
        assert_eq!(
            e,
            ParamsError::OutOfRange {
                field: "max_consecutive_failures",
                allowed: "1..=1000",
                value: "0".into()
            }
        );
        let e = TorcsConfig::default().perturb(10, 1.5).check().unwrap_err();
        assert_eq!(
            e,
            ParamsError::OutOfRange { field: "perturb_steer", allowed: "[0, 1]", value: "1.5".into() }
        );
        let e = TorcsConfig::default().perturb(10, f32::NAN).check().unwrap_err();
        assert!(matches!(e, ParamsError::OutOfRange { field: "perturb_steer", .. }));
        assert!(TorcsConfig::default().perturb(10, 1.0).check().is_ok());
    }

    #[test]
    fn bad_text_names_the_field() {
        let e = TorcsConfig::default().host(" ").check().unwrap_err();
        assert!(matches!(e, ParamsError::BadText { field: "host", .. }));
        let c = TorcsConfig { client_id: "S C(R".into(), ..TorcsConfig::default() };
        assert!(matches!(c.check(), Err(ParamsError::BadText { field: "client_id", .. })));
    }

    #[test]
    fn inconsistent_combinations_are_refused() {
        let e = TorcsConfig::default().reset(Reset::Relaunch).check().unwrap_err();
        assert!(matches!(e, ParamsError::Inconsistent { field: "reset", .. }));
        let e = TorcsConfig::default().relaunch_every(NonZeroU32::new(3)).check().unwrap_err();
        assert!(matches!(e, ParamsError::Inconsistent { field: "relaunch_every", .. }));
        let launch = LaunchConfig {
            program: "torcs".into(),
            args: vec![],
            env: BTreeMap::new(),
            cwd: None,
            log: None,
            line_buffered: true,
        };
        let e = TorcsConfig::default()
            .launch(Some(launch))
            .simulator(Some(SimConfig::default()))
            .check()
            .unwrap_err();
        assert!(matches!(e, ParamsError::Inconsistent { field: "simulator", .. }));
    }

    #[test]
    fn simulator_fields_are_checked() {
        let sim = SimConfig { reply_window_ms: 0, ..SimConfig::default() };
        let e = TorcsConfig::default().simulator(Some(sim)).check().unwrap_err();
        assert!(matches!(e, ParamsError::OutOfRange { field: "simulator.reply_window_ms", .. }));
    }

    #[test]
    fn toml_shape_of_env_torcs() {
        let text = r#"
            host = "127.0.0.1"
            port = 3001
            reset = "relaunch"
            relaunch_every = 50
            max_steps = 5000
            identify_timeout_ms = 20000
            [launch]
            program = "/usr/local/bin/torcs"
            args = ["-r", "/abs/race-alpine-1.xml"]
            cwd = "/usr/local/share/games/torcs"
            log = "/tmp/run/server.log"
            [launch.env]
            LD_LIBRARY_PATH = "/usr/local/lib/torcs/lib"
        "#;
        let c: TorcsConfig = toml::from_str(text).unwrap();
        assert_eq!(c.reset, Reset::Relaunch);
        assert_eq!(c.launch.as_ref().unwrap().args[1], "/abs/race-alpine-1.xml");
        assert_eq!(
            c.launch.as_ref().unwrap().log.as_deref(),
            Some(std::path::Path::new("/tmp/run/server.log"))
        );
        assert_eq!(
            (c.max_consecutive_failures, c.perturb_steps, c.perturb_steer, c.identify_resend_ms),
            (3, 0, 0.0, 50)
        );
        assert!(c.clone().check().is_ok());
        let sim: TorcsConfig = toml::from_str(
            "max_steps = 100\n[simulator]\ntrack = \"ruudskogen-like\"\nmode = \"timed\"\nseed = 4\n",
        )
        .unwrap();
        let s = sim.simulator.clone().unwrap();
        assert_eq!((s.track, s.mode, s.seed), (TrackShape::RuudskogenLike, SimMode::Timed, 4));
        assert!(sim.check().is_ok());
        assert!(toml::from_str::<TorcsConfig>("prot = 3001").is_err(), "unknown keys are refused");
        assert!(toml::from_str::<TorcsConfig>("[simulator]\ntrak = \"oval\"").is_err());
        assert!(toml::from_str::<TorcsConfig>("reset = \"reboot\"").is_err());
    }

    #[test]
    fn env_types_are_send_and_sync() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<crate::TorcsEnv>();
        send_sync::<TorcsConfig>();
        send_sync::<crate::SimHandle>();
    }
}
