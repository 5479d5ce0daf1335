//! `TorcsEnv`: rl-core's `Env` over the SCR client, with server process control and resets.

use std::io::{Read, Write};
use std::net::SocketAddr;
use std::time::Duration;

use rand::RngExt;
use rl_core::rng::RlRng;
use rl_core::{Env, EnvError, EnvSpec, Persist, PersistError, Real, Step, StepInfo, check_action};

use crate::action::Action;
use crate::client::ScrClient;
use crate::config::{Reset, TorcsConfig, ValidTorcsConfig};
use crate::episode::{
    ACT_DIM, EpisodeEnd, EpisodeTracker, OBS_DIM, map_action, obs_bounds, write_observation,
};
use crate::error::TorcsError;
use crate::process::ServerProcess;
use crate::sensors::{Sensors, ServerMessage};
use crate::sim::SimHandle;

const STATE_TAG: &[u8; 8] = b"TORCSENV";
const STATE_VERSION: u32 = 2;

/// Where the server stands between episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Link {
    /// No usable connection (never connected, or the last operation failed).
    Down,
    /// Identified and racing (an episode runs or just ended by a termination or max_steps).
    Racing,
    /// The server ended the race (`***shutdown***` / `***restart***`) and awaits a new identification.
    AwaitingIdentify,
}

/// The seeded steer perturbation of the current episode.
#[derive(Debug)]
struct Perturb {
    rng: RlRng,
    left: u32,
    steer: f32,
}

/// TORCS (or the loopback simulator) as an [`rl_core::Env`] (docs/DESIGN.md §7).
///
/// Observation (29) and action (3) as in [`crate::episode`]; reward eq. 15; terminated with −1 on
/// collision, leaving the track, turning around or getting stuck; truncated at `max_steps`,
/// `***shutdown***`, or a server failure (with `StepInfo::backend_restart`; the next `reset`
/// restarts the server). `reset(Some(seed))` seeds the start jitter of an in-process simulator's
/// next race and the steer perturbation (`perturb_steps`); SCR cannot seed TORCS itself.
#[derive(Debug)]
pub struct TorcsEnv {
    cfg: TorcsConfig,
    spec: EnvSpec,
    host: String,
    port: u16,
    sim: Option<SimHandle>,
    process: Option<ServerProcess>,
    client: Option<ScrClient>,
    link: Link,
    running: bool,
    tracker: EpisodeTracker,
    last: Sensors,
    last_obs: Vec<Real>,
    last_end: Option<EpisodeEnd>,
    episodes: u64,
    since_launch: u32,
    launches: u64,
    needs_relaunch: bool,
    failures: u32,
    server_restarts: u64,
    last_failure: Option<String>,
    perturb: Option<Perturb>,
}

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

impl TorcsEnv {
    /// An environment for `cfg`; nothing is launched or contacted until the first `reset`, except
    /// an in-process simulator (`cfg.simulator`), which is started now on an ephemeral loopback port.
    ///
    /// # Errors
    /// The simulator could not start.
    pub fn new(cfg: ValidTorcsConfig) -> Result<Self, TorcsError> {
        let cfg = cfg.0;
        let (low, high) = obs_bounds();
        let spec = EnvSpec::new(OBS_DIM, ACT_DIM, low, high).map_err(|e| TorcsError::Sim(e.to_string()))?;
        let (sim, host, port) = match &cfg.simulator {
            Some(sc) => {
                let bind: SocketAddr = ([127, 0, 0, 1], 0).into();
                let h = SimHandle::spawn(sc.clone(), bind)?;
                let port = h.port();
                (Some(h), "127.0.0.1".to_string(), port)
            }
            None => (None, cfg.host.clone(), cfg.port),
        };
        let tracker = EpisodeTracker::new(cfg.max_steps, cfg.stuck_steps, cfg.stuck_distance_m);
        Ok(Self {
            cfg,
            spec,
            host,
            port,
            sim,
            process: None,
            client: None,
            link: Link::Down,
            running: false,
            tracker,
            last: Sensors::default(),
            last_obs: vec![0.0; OBS_DIM],
            last_end: None,
            episodes: 0,
            since_launch: 0,
            launches: 0,
            needs_relaunch: false,
            failures: 0,
            server_restarts: 0,
            last_failure: None,
            perturb: None,
        })
    }

    /// True when `cfg` drives the same server the same way as this environment: equal in every
    /// field but the launch's log file. Such a config can take this environment's server over: a
    /// meta-restarted race repeats a freshly launched one, so results do not change.
    pub fn serves(&self, cfg: &ValidTorcsConfig) -> bool {
        let strip = |c: &TorcsConfig| {
            let mut c = c.clone();
            if let Some(l) = c.launch.as_mut() {
                l.log = None;
            }
            c
        };
        self.cfg.simulator.is_none() && strip(&self.cfg) == strip(cfg.get())
    }

    /// The server address the environment talks to.
    pub fn server(&self) -> (String, u16) {
        (self.host.clone(), self.port)
    }

    /// The in-process simulator, when `cfg.simulator` is set.
    pub fn simulator(&self) -> Option<&SimHandle> {
        self.sim.as_ref()
    }

    /// Why the last episode ended (`None` while one runs or before the first).
    pub fn last_end(&self) -> Option<EpisodeEnd> {
        self.last_end
    }

    /// The sensors of the last message received.
    pub fn last_sensors(&self) -> &Sensors {
        &self.last
    }

    /// Episodes started so far.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Server processes launched so far.
    pub fn launches(&self) -> u64 {
        self.launches
    }

    /// OS process id of the launched server, if one runs.
    pub fn server_pid(&self) -> Option<u32> {
        self.process.as_ref().map(ServerProcess::id)
    }

    /// Process group id of the launched server (it and everything it started), if one runs.
    pub fn server_pgid(&self) -> Option<i32> {
        self.process.as_ref().map(ServerProcess::pgid)
    }

    /// The launched server's last output lines (empty without a launch).
    pub fn server_output(&self) -> crate::output::ServerOutput {
        self.process.as_ref().map(ServerProcess::output).unwrap_or_default()
    }

    /// Restarts after a server failure so far: every relaunch or re-identification attempted by
    /// `reset` because the previous step or attempt failed (checkpointed).
    pub fn server_restarts(&self) -> u64 {
        self.server_restarts
    }

    /// Server failures in a row so far (0 after a successful episode start).
    pub fn consecutive_failures(&self) -> u32 {
        self.failures
    }

    /// The last server failure, as text (kept until the next one).
    pub fn last_failure(&self) -> Option<&str> {
        self.last_failure.as_deref()
    }

    /// Ends the launched server's whole process group now (the next `reset` launches it again).
    pub fn kill_server(&mut self) {
        self.client = None;
        self.running = false;
        self.link = Link::Down;
        if let Some(mut p) = self.process.take() {
            p.kill();
        }
    }

    /// Marks the link down after a failure; a launched server's group is ended now (its output
    /// stays readable) and relaunched by the next reset.
    fn go_down(&mut self) {
        self.running = false;
        self.link = Link::Down;
        self.client = None;
        if self.cfg.launch.is_some() {
            self.needs_relaunch = true;
            if let Some(p) = self.process.as_mut() {
                p.kill();
            }
        }
    }

    fn record_failure(&mut self, e: &TorcsError) {
        self.failures = self.failures.saturating_add(1);
        self.last_failure = Some(e.to_string());
    }

    /// Adds the launched server's output to an identification timeout.
    fn annotate(&self, e: TorcsError) -> TorcsError {
        match e {
            TorcsError::IdentifyTimeout { addr, waited, attempts, output } if output.is_empty() => {
                TorcsError::IdentifyTimeout { addr, waited, attempts, output: self.server_output() }
            }
            other => other,
        }
    }

    /// Stale messages the client skipped to answer only the newest.
    pub fn dropped_messages(&self) -> u64 {
        self.client.as_ref().map_or(0, ScrClient::dropped)
    }

    fn relaunch(&mut self) -> Result<(), TorcsError> {
        let Some(launch) = self.cfg.launch.clone() else {
            return Ok(());
        };
        self.client = None;
        if let Some(mut p) = self.process.take() {
            p.kill();
        }
        self.process = Some(ServerProcess::spawn(&launch, Some(self.port))?);
        self.launches += 1;
        self.since_launch = 0;
        self.needs_relaunch = false;
        Ok(())
    }

    fn identify(&mut self, fresh_socket: bool) -> Result<(), TorcsError> {
        if fresh_socket || self.client.is_none() {
            self.client = Some(ScrClient::connect(&self.host, self.port)?);
        }
        let cfg = &self.cfg;
        let (client, process) = (self.client.as_mut(), &mut self.process);
        let client = client.ok_or_else(|| TorcsError::Sim("no client".into()))?;
        let mut alive = || process.as_mut().map_or(Ok(()), ServerProcess::check_alive);
        let r = client.identify(
            &cfg.client_id,
            &cfg.angles,
            ms(cfg.identify_resend_ms),
            ms(cfg.identify_timeout_ms),
            &mut alive,
        );
        r.map_err(|e| self.annotate(e))?;
        self.link = Link::Racing;
        Ok(())
    }

    fn recv(&mut self) -> Result<ServerMessage, TorcsError> {
        let timeout = ms(self.cfg.step_timeout_ms);
        let (client, process) = (self.client.as_mut(), &mut self.process);
        let client = client.ok_or_else(|| TorcsError::Sim("no client".into()))?;
        let mut alive = || process.as_mut().map_or(Ok(()), ServerProcess::check_alive);
        client.recv_latest(timeout, &mut alive)
    }

    fn start_race(&mut self) -> Result<Vec<Real>, TorcsError> {
        let relaunch_due = self.cfg.launch.is_some()
            && (self.process.is_none()
                || self.needs_relaunch
                || self.process.as_mut().is_some_and(|p| p.check_alive().is_err())
                || self.cfg.reset == Reset::Relaunch && self.episodes > 0
                || self.cfg.relaunch_every.is_some_and(|n| self.since_launch >= n.get()));
        if relaunch_due {
            self.relaunch()?;
            self.identify(true)?;
        } else {
            match self.link {
                Link::Down => self.identify(true)?,
                Link::AwaitingIdentify => self.identify(false)?,
                Link::Racing => {
                    // Meta restart: meta 1, ***restart***, re-identify (with retries).
                    let client = self.client.as_mut().ok_or_else(|| TorcsError::Sim("no client".into()))?;
                    client.send_action(&Action { meta: true, ..Action::default() })?;
                    let timeout = ms(self.cfg.restart_timeout_ms);
                    let process = &mut self.process;
                    let mut alive = || process.as_mut().map_or(Ok(()), ServerProcess::check_alive);
                    client.wait_restart(timeout, &mut alive)?;
                    self.link = Link::AwaitingIdentify;
                    self.identify(false)?;
                }
            }
        }
        let first = loop {
            match self.recv()? {
                ServerMessage::Sensors(s) => break s,
                // A late duplicate of the handshake reply: skip it.
                ServerMessage::Identified => {}
                ServerMessage::Shutdown => {
                    return Err(TorcsError::Protocol {
                        got: "***shutdown***",
                        while_doing: "starting a race",
                    });
                }
                ServerMessage::Restart => {
                    return Err(TorcsError::Protocol {
                        got: "***restart***",
                        while_doing: "starting a race",
                    });
                }
            }
        };
        self.last = *first;
        self.tracker.start(&self.last);
        write_observation(&self.last, &mut self.last_obs);
        self.episodes += 1;
        self.since_launch += 1;
        Ok(self.last_obs.clone())
    }

    /// Sends the controls for agent action `a` and receives the next message.
    fn exchange(&mut self, a: &[Real; ACT_DIM], clipped: u32) -> Result<Step, TorcsError> {
        let mut controls = map_action(a, &self.last);
        if let Some(p) = self.perturb.as_mut().filter(|p| p.left > 0) {
            p.left -= 1;
            let d: f32 = p.rng.random_range(-p.steer..=p.steer);
            // The SCR steer command is in [−1, 1]; the perturbed command is kept there.
            controls.steer = (controls.steer + d).clamp(-1.0, 1.0);
        }
        let client = self.client.as_mut().ok_or_else(|| TorcsError::Sim("no client".into()))?;
        client.send_action(&controls)?;
        // A late duplicate of the handshake reply (a resent SCR(init) that the server answered
        // twice, e.g. on a loaded machine) carries no sensors: skip it and take the next message.
        let msg = loop {
            match self.recv()? {
                ServerMessage::Identified => {}
                m => break m,
            }
        };
        let info = |collision| StepInfo { collision, action_clipped: clipped, backend_restart: false };
        match msg {
            ServerMessage::Sensors(s) => {
                self.last = *s;
                write_observation(&self.last, &mut self.last_obs);
                let out = self.tracker.step(&self.last);
                let terminal = out.end.is_some_and(EpisodeEnd::is_terminal);
                if out.end.is_some() {
                    self.running = false;
                    self.last_end = out.end;
                }
                Ok(Step {
                    obs: self.last_obs.clone(),
                    reward: out.reward,
                    terminated: terminal,
                    truncated: out.end == Some(EpisodeEnd::MaxSteps),
                    info: info(terminal),
                })
            }
            ServerMessage::Shutdown | ServerMessage::Restart => {
                self.running = false;
                self.link = Link::AwaitingIdentify;
                self.last_end = Some(EpisodeEnd::Shutdown);
                Ok(Step {
                    obs: self.last_obs.clone(),
                    reward: 0.0,
                    terminated: false,
                    truncated: true,
                    info: info(false),
                })
            }
            ServerMessage::Identified => unreachable!("skipped above"),
        }
    }
}

impl Env for TorcsEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        self.running = false;
        self.last_end = None;
        self.perturb = match seed {
            Some(seed) if self.cfg.perturb_steps > 0 && self.cfg.perturb_steer > 0.0 => Some(Perturb {
                rng: rl_core::rng::stream(seed, "torcs.perturb"),
                left: self.cfg.perturb_steps,
                steer: self.cfg.perturb_steer,
            }),
            _ => None,
        };
        loop {
            if let (Some(seed), Some(sim)) = (seed, &self.sim) {
                sim.control().seed_next_race(seed);
            }
            if self.failures > 0 {
                self.server_restarts += 1;
            }
            match self.start_race() {
                Ok(obs) => {
                    self.failures = 0;
                    self.running = true;
                    return Ok(obs);
                }
                Err(e) => {
                    self.go_down();
                    if !e.is_server_failure() {
                        return Err(e.into());
                    }
                    self.record_failure(&e);
                    if self.failures >= self.cfg.max_consecutive_failures {
                        return Err(e.into());
                    }
                }
            }
        }
    }

    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        let mut a = [0.0; ACT_DIM];
        let clipped = check_action(action, ACT_DIM, &mut a)?;
        match self.exchange(&a, clipped) {
            Ok(step) => Ok(step),
            Err(e) if e.is_server_failure() => {
                // A crash is an event: truncate the episode; the next reset restarts the server.
                self.go_down();
                self.record_failure(&e);
                self.last_end = Some(EpisodeEnd::ServerFailure);
                Ok(Step {
                    obs: self.last_obs.clone(),
                    reward: 0.0,
                    terminated: false,
                    truncated: true,
                    info: StepInfo { collision: false, action_clipped: clipped, backend_restart: true },
                })
            }
            Err(e) => {
                self.go_down();
                Err(e.into())
            }
        }
    }
}

impl Persist for TorcsEnv {
    /// Between episodes: the episode and relaunch counters (they decide when to relaunch), the
    /// in-process simulator's race counter (it decides the next start jitter), the server-restart
    /// counter and the count of failures in a row.
    /// Mid-episode: [`PersistError::NotResumable`] (a live race cannot be captured).
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        if self.running {
            return Err(PersistError::NotResumable { what: "TorcsEnv" });
        }
        rl_core::persist::write_header(w, STATE_TAG, STATE_VERSION)?;
        rl_core::persist::write_u64(w, self.episodes)?;
        rl_core::persist::write_u64(w, u64::from(self.since_launch))?;
        rl_core::persist::write_u64(w, self.sim.as_ref().map_or(0, |s| s.control().races()))?;
        rl_core::persist::write_u64(w, self.server_restarts)?;
        rl_core::persist::write_u64(w, u64::from(self.failures))?;
        Ok(())
    }

    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        rl_core::persist::read_header(r, STATE_TAG, STATE_VERSION, "TorcsEnv")?;
        let episodes = rl_core::persist::read_u64(r)?;
        let since = rl_core::persist::read_u64(r)?;
        let races = rl_core::persist::read_u64(r)?;
        let restarts = rl_core::persist::read_u64(r)?;
        let failures = rl_core::persist::read_u64(r)?;
        let failures = u32::try_from(failures).map_err(|_| PersistError::Format {
            what: "TorcsEnv",
            detail: format!("consecutive failures {failures}"),
        })?;
        if let Some(sim) = &self.sim {
            sim.control().set_races(races);
        }
        self.episodes = episodes;
        self.since_launch = u32::try_from(since).map_err(|_| PersistError::Format {
            what: "TorcsEnv",
            detail: format!("since_launch {since}"),
        })?;
        self.server_restarts = restarts;
        self.failures = failures;
        self.running = false;
        Ok(())
    }
}
