//! `TorcsEnv`: rl-core's `Env` over the SCR client, with server process control and resets.

use std::io::{Read, Write};
use std::net::SocketAddr;
use std::time::Duration;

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
const STATE_VERSION: u32 = 1;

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

/// TORCS (or the loopback simulator) as an [`rl_core::Env`] (DESIGN §7).
///
/// Observation (29) and action (3) as in [`crate::episode`]; reward eq. 15; terminated with −1 on
/// collision, leaving the track, turning around or getting stuck; truncated at `max_steps` or
/// `***shutdown***`. `reset(Some(seed))` seeds the start jitter of an in-process simulator's next
/// race; with a real server the seed is ignored (SCR cannot seed TORCS).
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
        })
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
        self.process = Some(ServerProcess::spawn(&launch)?);
        self.launches += 1;
        self.since_launch = 0;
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
        client.identify(
            &cfg.client_id,
            &cfg.angles,
            ms(cfg.identify_resend_ms),
            ms(cfg.identify_timeout_ms),
            &mut alive,
        )?;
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

    fn do_step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        let mut a = [0.0; ACT_DIM];
        let clipped = check_action(action, ACT_DIM, &mut a)?;
        let controls = map_action(&a, &self.last);
        let client = self.client.as_mut().ok_or(EnvError::NotRunning)?;
        client.send_action(&controls)?;
        let msg = self.recv()?;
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
            ServerMessage::Identified => {
                Err(TorcsError::Protocol { got: "***identified***", while_doing: "stepping" }.into())
            }
        }
    }
}

impl Env for TorcsEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        self.running = false;
        if let (Some(seed), Some(sim)) = (seed, &self.sim) {
            sim.control().seed_next_race(seed);
        }
        self.last_end = None;
        match self.start_race() {
            Ok(obs) => {
                self.running = true;
                Ok(obs)
            }
            Err(e) => {
                self.link = Link::Down;
                self.client = None;
                Err(e.into())
            }
        }
    }

    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        let r = self.do_step(action);
        if let Err(e) = &r {
            if !matches!(e, EnvError::ActionLength { .. } | EnvError::ActionNan { .. }) {
                self.running = false;
                self.link = Link::Down;
                self.client = None;
            }
        }
        r
    }
}

impl Persist for TorcsEnv {
    /// Between episodes: the episode and relaunch counters (they decide when to relaunch) and the
    /// in-process simulator's race counter (it decides the next start jitter).
    /// Mid-episode: [`PersistError::NotResumable`] (a live race cannot be captured).
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        if self.running {
            return Err(PersistError::NotResumable { what: "TorcsEnv" });
        }
        rl_core::persist::write_header(w, STATE_TAG, STATE_VERSION)?;
        rl_core::persist::write_u64(w, self.episodes)?;
        rl_core::persist::write_u64(w, u64::from(self.since_launch))?;
        rl_core::persist::write_u64(w, self.sim.as_ref().map_or(0, |s| s.control().races()))?;
        Ok(())
    }

    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        rl_core::persist::read_header(r, STATE_TAG, STATE_VERSION, "TorcsEnv")?;
        let episodes = rl_core::persist::read_u64(r)?;
        let since = rl_core::persist::read_u64(r)?;
        let races = rl_core::persist::read_u64(r)?;
        if let Some(sim) = &self.sim {
            sim.control().set_races(races);
        }
        self.episodes = episodes;
        self.since_launch = u32::try_from(since).map_err(|_| PersistError::Format {
            what: "TorcsEnv",
            detail: format!("since_launch {since}"),
        })?;
        self.running = false;
        Ok(())
    }
}
