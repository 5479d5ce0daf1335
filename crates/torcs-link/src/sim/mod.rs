//! The loopback SCR simulator: a **test peer**, not TORCS. It speaks the SCR protocol byte for byte
//! as the transcripts show (handshake and reply, NUL terminators, `%g` numbers, field order, the
//! reply window with reuse of the last controls, FIFO late replies, `meta 1` → `***restart***`,
//! `***shutdown***` at the end of the race) over a kinematic car on a closed track with real
//! track-edge sensors, so the whole TORCS pipeline runs in tests and CI.

mod car;
mod track;

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use rand::RngExt;
use serde::{Deserialize, Serialize};

pub use car::{Car, DT};
pub use track::{Projection, Track, TrackShape};

use crate::action::{Action, DEFAULT_ANGLES, parse_action, parse_init};
use crate::error::{ParamsError, TorcsError};
use crate::sensors::{IDENTIFIED, RESTART, SHUTDOWN, TRACK_SENSORS, push_sensors};

/// How the simulator waits for replies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SimMode {
    /// Wait for every reply before the next step: deterministic (tests, the runner).
    Lockstep,
    /// The real server's behaviour: wait `reply_window_ms`, then reuse the last controls.
    Timed,
}

/// What the simulator does on `meta 1`. With `restart` it follows the handshake of a patched TORCS
/// (scripts/torcs-patches/): `***restart***` on the same socket, then the next SCR(init) starts a
/// new race; datagrams other than SCR(init) are skipped until then.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OnMeta {
    /// vtorcs: send `***restart***` and wait for a new identification.
    Restart,
    /// TORCS 1.3.7 console mode: the server dies (the simulator stops; the binary exits).
    Exit,
}

/// What the simulator does after `***shutdown***`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnShutdown {
    /// Wait for a new identification and run a new race.
    NewRace,
    /// Stop (as TORCS 1.3.7 console mode does when its race is over).
    Exit,
}

/// Unchecked simulator configuration (TOML `[env.torcs.simulator]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Track shape.
    pub track: TrackShape,
    /// Reply handling.
    pub mode: SimMode,
    /// Reply window of `timed` mode (ms; TORCS 10, vtorcs 100).
    pub reply_window_ms: u64,
    /// Steps of a race before `***shutdown***`.
    pub race_steps: u64,
    /// Client id accepted in `ID(init …)`.
    pub client_id: String,
    /// Seed of the start-position jitter.
    pub seed: u64,
    /// Largest start offset from the axis, as a fraction of the half width (uniform, ±).
    pub start_jitter: f32,
    /// Largest start heading offset (rad, uniform, ±).
    pub start_heading_jitter: f32,
    /// Behaviour on `meta 1`.
    pub on_meta: OnMeta,
    /// Behaviour after the race ends.
    pub on_shutdown: OnShutdown,
    /// Fault injection: go silent (a hung server) after this many steps of a race.
    pub silent_after_steps: Option<u64>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            track: TrackShape::AlpineLike,
            mode: SimMode::Lockstep,
            reply_window_ms: 10,
            race_steps: 1_000_000,
            client_id: "SCR".into(),
            seed: 0,
            start_jitter: 0.2,
            start_heading_jitter: 0.05,
            on_meta: OnMeta::Restart,
            on_shutdown: OnShutdown::NewRace,
            silent_after_steps: None,
        }
    }
}

impl SimConfig {
    /// Validates the fields.
    ///
    /// # Errors
    /// The first invalid field.
    pub fn check(&self) -> Result<(), ParamsError> {
        let bad = |field, allowed, value: String| Err(ParamsError::OutOfRange { field, allowed, value });
        if !(1..=10_000).contains(&self.reply_window_ms) {
            return bad("simulator.reply_window_ms", "1..=10000", self.reply_window_ms.to_string());
        }
        if self.race_steps == 0 {
            return bad("simulator.race_steps", ">= 1", "0".into());
        }
        if !(0.0..=0.9).contains(&self.start_jitter) {
            return bad("simulator.start_jitter", "[0, 0.9]", self.start_jitter.to_string());
        }
        if !(0.0..=0.5).contains(&self.start_heading_jitter) {
            return bad("simulator.start_heading_jitter", "[0, 0.5]", self.start_heading_jitter.to_string());
        }
        if self.client_id.is_empty() {
            return Err(ParamsError::BadText {
                field: "simulator.client_id",
                allowed: "non-empty",
                value: String::new(),
            });
        }
        Ok(())
    }
}

/// Counters of one simulator run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SimStats {
    /// Races started (identifications accepted).
    pub races: u64,
    /// Steps simulated over all races.
    pub steps: u64,
    /// Steps whose reply missed the window, so the last controls were reused (timed mode).
    pub reused_controls: u64,
    /// Datagrams that were neither an action nor an identification.
    pub bad_datagrams: u64,
    /// `meta 1` requests.
    pub restarts: u64,
    /// SCR(init) datagrams of the racing client that arrived in place of an action (answered again).
    pub resent_inits: u64,
}

/// Shared control of a running simulator: the stop flag, the race counter (which, with the
/// config's seed, decides each race's start jitter) and a one-shot seed for the next race.
#[derive(Debug, Default)]
pub struct SimControl {
    stop: AtomicBool,
    races: AtomicU64,
    next_seed: AtomicU64,
    has_next_seed: AtomicBool,
}

impl SimControl {
    /// A control with no stop request, at race 0.
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks the simulator to stop.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }
    /// Races started so far.
    pub fn races(&self) -> u64 {
        self.races.load(Ordering::Relaxed)
    }
    /// Sets the race counter (restoring a checkpoint).
    pub fn set_races(&self, n: u64) {
        self.races.store(n, Ordering::Relaxed);
    }
    /// Makes the next race draw its start jitter from `seed` instead of (config seed, race index).
    pub fn seed_next_race(&self, seed: u64) {
        self.next_seed.store(seed, Ordering::Relaxed);
        self.has_next_seed.store(true, Ordering::Release);
    }
    fn race_rng(&self, cfg_seed: u64) -> rl_core::rng::RlRng {
        let index = self.races.fetch_add(1, Ordering::Relaxed);
        if self.has_next_seed.swap(false, Ordering::Acquire) {
            rl_core::rng::stream(self.next_seed.load(Ordering::Relaxed), "scr-sim.start")
        } else {
            rl_core::rng::stream(rl_core::rng::splitmix64(cfg_seed) ^ index, "scr-sim.start")
        }
    }
}

/// A simulator running on its own thread; stopped (and joined) on drop.
#[derive(Debug)]
pub struct SimHandle {
    addr: SocketAddr,
    control: Arc<SimControl>,
    thread: Option<JoinHandle<Result<SimStats, TorcsError>>>,
}

impl SimHandle {
    /// Binds `bind` (use `127.0.0.1:0` for an ephemeral loopback port) and starts serving.
    ///
    /// # Errors
    /// An invalid config or a socket error.
    pub fn spawn(cfg: SimConfig, bind: SocketAddr) -> Result<Self, TorcsError> {
        cfg.check().map_err(|e| TorcsError::Sim(e.to_string()))?;
        let socket = UdpSocket::bind(bind).map_err(|e| TorcsError::io(format!("binding {bind}"), e))?;
        let addr = socket.local_addr().map_err(|e| TorcsError::io("local_addr", e))?;
        let control = Arc::new(SimControl::new());
        let shared = Arc::clone(&control);
        let thread = std::thread::Builder::new()
            .name(format!("scr-sim:{}", addr.port()))
            .spawn(move || serve(&cfg, &socket, &shared))
            .map_err(|e| TorcsError::io("spawning the simulator thread", e))?;
        Ok(Self { addr, control, thread: Some(thread) })
    }

    /// The address it serves on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Its UDP port.
    pub fn port(&self) -> u16 {
        self.addr.port()
    }

    /// `true` once the serving thread has ended (after `meta 1` with `on_meta = "exit"`, say).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Its shared control (race counter, seed of the next race).
    pub fn control(&self) -> &SimControl {
        &self.control
    }

    /// Stops the simulator and returns its counters.
    ///
    /// # Errors
    /// The serving thread's socket error, if it had one.
    pub fn stop(mut self) -> Result<SimStats, TorcsError> {
        self.control.request_stop();
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(TorcsError::Sim("simulator thread panicked".into())),
            None => Ok(SimStats::default()),
        }
    }
}

impl Drop for SimHandle {
    fn drop(&mut self) {
        self.control.request_stop();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Poll interval for the stop flag while blocked on the socket.
const POLL: Duration = Duration::from_millis(20);

enum Phase {
    /// Waiting for `ID(init …)`.
    Waiting,
    /// Racing: sensors for the current step have been sent.
    Running,
    /// Fault injection: hung.
    Silent,
}

fn send(socket: &UdpSocket, bytes: &[u8], to: SocketAddr) -> Result<(), TorcsError> {
    match socket.send_to(bytes, to) {
        Ok(_) => Ok(()),
        // The client may be gone; the server keeps going like TORCS does.
        Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
        Err(e) => Err(TorcsError::io(format!("sending to {to}"), e)),
    }
}

/// Receives one datagram waiting at most `wait`; `Ok(None)` on timeout.
fn recv(
    socket: &UdpSocket,
    buf: &mut [u8],
    wait: Duration,
) -> Result<Option<(usize, SocketAddr)>, TorcsError> {
    socket
        .set_read_timeout(Some(wait.max(Duration::from_millis(1))))
        .map_err(|e| TorcsError::io("timeout", e))?;
    match socket.recv_from(buf) {
        Ok(r) => Ok(Some(r)),
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::WouldBlock
                    | std::io::ErrorKind::TimedOut
                    | std::io::ErrorKind::Interrupted
                    | std::io::ErrorKind::ConnectionRefused
            ) =>
        {
            Ok(None)
        }
        Err(e) => Err(TorcsError::io("receiving", e)),
    }
}

/// Runs the simulator on `socket` until `control` asks it to stop (or an exit condition of the
/// config). Race k's start jitter comes from `stream(splitmix64(seed) ^ k, "scr-sim.start")`, or
/// from a seed given with [`SimControl::seed_next_race`].
///
/// # Errors
/// Socket errors.
pub fn serve(cfg: &SimConfig, socket: &UdpSocket, control: &SimControl) -> Result<SimStats, TorcsError> {
    let track = Track::new(cfg.track);
    let mut stats = SimStats::default();
    let mut buf = vec![0u8; 65_536];
    let mut out = Vec::with_capacity(1024);
    let mut scratch = Vec::new();
    let mut phase = Phase::Waiting;
    let mut peer: Option<SocketAddr> = None;
    let mut angles = DEFAULT_ANGLES;
    let mut car = Car::new(&track, 0.0, 0.0);
    let mut controls = Action::default();
    let mut race_step = 0u64;
    let window = Duration::from_millis(cfg.reply_window_ms);

    let new_race = || {
        let mut rng = control.race_rng(cfg.seed);
        let j = f64::from(cfg.start_jitter);
        let h = f64::from(cfg.start_heading_jitter);
        let lateral = if j > 0.0 { rng.random_range(-j..=j) } else { 0.0 } * track.half_width();
        let yaw = if h > 0.0 { rng.random_range(-h..=h) } else { 0.0 };
        Car::new(&track, lateral, yaw)
    };

    // An accepted identification (client, its sensor angles): a new race starts for it.
    let mut accepted: Option<(SocketAddr, [f32; TRACK_SENSORS])> = None;
    while !control.stop.load(Ordering::Relaxed) {
        if let Some((from, a)) = accepted.take() {
            angles = a;
            peer = Some(from);
            send(socket, IDENTIFIED, from)?;
            stats.races += 1;
            car = new_race();
            controls = Action::default();
            race_step = 0;
            out.clear();
            push_sensors(&mut out, &car.sensors(&track, &angles, &mut scratch));
            send(socket, &out, from)?;
            phase = Phase::Running;
            continue;
        }
        match phase {
            Phase::Silent => std::thread::sleep(POLL),
            Phase::Waiting => {
                let Some((n, from)) = recv(socket, &mut buf, POLL)? else { continue };
                match parse_init(&buf[..n], &cfg.client_id) {
                    Ok(a) => accepted = Some((from, a)),
                    Err(_) => stats.bad_datagrams += 1,
                }
            }
            Phase::Running => {
                let Some(to) = peer else {
                    phase = Phase::Waiting;
                    continue;
                };
                let reply = match cfg.mode {
                    SimMode::Lockstep => recv(socket, &mut buf, POLL)?,
                    SimMode::Timed => recv(socket, &mut buf, window)?,
                };
                match reply {
                    None if cfg.mode == SimMode::Lockstep => continue,
                    None => stats.reused_controls += 1,
                    Some((n, from)) => {
                        let d = &buf[..n];
                        if let Ok(a) = parse_init(d, &cfg.client_id) {
                            if Some(from) == peer {
                                // A resent SCR(init) of the racing client, in place of an action:
                                // answered again, and the action is still awaited (as the patched
                                // scr_server does; the client skips the duplicate reply).
                                stats.resent_inits += 1;
                                send(socket, IDENTIFIED, from)?;
                                continue;
                            }
                            // Identification by another client mid-race: a new race for it.
                            accepted = Some((from, a));
                            continue;
                        }
                        match parse_action(d) {
                            Ok(a) if a.meta => {
                                stats.restarts += 1;
                                if cfg.on_meta == OnMeta::Exit {
                                    return Ok(stats);
                                }
                                send(socket, RESTART, to)?;
                                phase = Phase::Waiting;
                                continue;
                            }
                            Ok(a) => controls = a,
                            Err(_) => stats.bad_datagrams += 1,
                        }
                    }
                }
                car.advance(&track, &controls);
                race_step += 1;
                stats.steps += 1;
                if race_step >= cfg.race_steps {
                    send(socket, SHUTDOWN, to)?;
                    if cfg.on_shutdown == OnShutdown::Exit {
                        return Ok(stats);
                    }
                    phase = Phase::Waiting;
                    continue;
                }
                if cfg.silent_after_steps.is_some_and(|k| race_step >= k) {
                    phase = Phase::Silent;
                    continue;
                }
                out.clear();
                push_sensors(&mut out, &car.sensors(&track, &angles, &mut scratch));
                send(socket, &out, to)?;
            }
        }
    }
    Ok(stats)
}
