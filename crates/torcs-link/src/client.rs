//! The SCR client over UDP: identification (a pure state machine driven by the socket loop),
//! actions, and receiving only the newest server message.

use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

use crate::action::{Action, format_init, push_action};
use crate::error::TorcsError;
use crate::sensors::{ServerMessage, TRACK_SENSORS, classify_special, parse_server_message};

/// The next thing the identification loop must do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IdentifyStep {
    /// Send `SCR(init …)` now.
    Send,
    /// Wait for a datagram at most this long, then poll again.
    Wait(Duration),
    /// `***identified***` arrived.
    Identified,
    /// The deadline passed.
    TimedOut,
}

/// Identification as a pure state machine: `SCR(init …)` is resent until `***identified***`
/// arrives or `deadline` passes; every other datagram (stale sensor messages of a restarted race,
/// say) is ignored. The resend comes `fast` after a send that was refused (nothing bound the port
/// yet: the datagram is gone, as when TORCS is still starting) and `slow` after one that was not
/// (it may be queued at the server: an early duplicate would be read later as an action, one step
/// out of turn, or start a new race of the simulator).
#[derive(Clone, Debug)]
pub struct Identify {
    fast: Duration,
    slow: Duration,
    deadline: Duration,
    last_sent: Option<Duration>,
    refused: bool,
    attempts: u32,
}

/// Resend interval after an identification that was not refused, unless `identify_resend_ms` is longer.
pub const SLOW_RESEND: Duration = Duration::from_millis(1000);

impl Identify {
    /// A new handshake; times are measured from its start.
    pub fn new(fast: Duration, slow: Duration, deadline: Duration) -> Self {
        Self { fast, slow: slow.max(fast), deadline, last_sent: None, refused: false, attempts: 0 }
    }

    /// Records that the last identification was refused (ICMP port unreachable): it never arrived.
    pub fn refused(&mut self) {
        self.refused = true;
    }

    fn interval(&self) -> Duration {
        if self.refused { self.fast } else { self.slow }
    }

    /// Number of identification messages the machine asked to send.
    pub fn attempts(&self) -> u32 {
        self.attempts
    }

    /// Advances the machine: `elapsed` since the start, and the datagram just received, if any.
    pub fn poll(&mut self, elapsed: Duration, received: Option<&[u8]>) -> IdentifyStep {
        if let Some(d) = received
            && matches!(classify_special(d), Ok(Some(ServerMessage::Identified)))
        {
            return IdentifyStep::Identified;
        }
        if elapsed >= self.deadline {
            return IdentifyStep::TimedOut;
        }
        let due = match self.last_sent {
            None => true,
            Some(t) => elapsed >= t + self.interval(),
        };
        if due {
            self.last_sent = Some(elapsed);
            self.refused = false;
            self.attempts += 1;
            return IdentifyStep::Send;
        }
        let next = self.last_sent.map_or(elapsed, |t| t + self.interval()).min(self.deadline);
        IdentifyStep::Wait(next.saturating_sub(elapsed).max(Duration::from_millis(1)))
    }
}

/// Longest slice a blocking receive waits before the liveness callback runs again.
const POLL_SLICE: Duration = Duration::from_millis(50);

/// A connected SCR client socket.
#[derive(Debug)]
pub struct ScrClient {
    socket: UdpSocket,
    addr: SocketAddr,
    buf: Vec<u8>,
    latest: Vec<u8>,
    out: Vec<u8>,
    dropped: u64,
}

/// `true` for the error kinds a read timeout produces.
fn is_timeout(e: &std::io::Error) -> bool {
    // EINTR (a signal such as SIGCHLD from the launched server) is retried like a timeout.
    matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted)
}

impl ScrClient {
    /// Resolves `host:port`, binds an ephemeral local port (loopback for a loopback server) and
    /// connects the socket, so only the server's datagrams arrive and a dead server shows up as
    /// "connection refused".
    ///
    /// # Errors
    /// Resolution or socket failures.
    pub fn connect(host: &str, port: u16) -> Result<Self, TorcsError> {
        let addr = (host, port)
            .to_socket_addrs()
            .map_err(|e| TorcsError::io(format!("resolving {host}:{port}"), e))?
            .next()
            .ok_or_else(|| {
                TorcsError::io(format!("resolving {host}:{port}"), std::io::Error::other("no address"))
            })?;
        let local: SocketAddr = match (addr.ip().is_loopback(), addr.is_ipv4()) {
            (true, true) => "127.0.0.1:0",
            (true, false) => "[::1]:0",
            (false, true) => "0.0.0.0:0",
            (false, false) => "[::]:0",
        }
        .parse()
        .map_err(|_| TorcsError::Sim("bad local address".into()))?;
        let socket = UdpSocket::bind(local).map_err(|e| TorcsError::io("binding the client socket", e))?;
        socket.connect(addr).map_err(|e| TorcsError::io(format!("connecting to {addr}"), e))?;
        Ok(Self {
            socket,
            addr,
            buf: vec![0; 65_536],
            latest: Vec::with_capacity(1024),
            out: Vec::with_capacity(128),
            dropped: 0,
        })
    }

    /// The server address.
    pub fn server_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Stale server messages skipped so far because a newer one was queued behind them.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    fn send(&self, bytes: &[u8], what: &str) -> Result<(), TorcsError> {
        let mut sent = self.socket.send(bytes);
        if matches!(&sent, Err(e) if e.kind() == ErrorKind::Interrupted) {
            sent = self.socket.send(bytes);
        }
        match sent {
            Ok(_) => Ok(()),
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                Err(TorcsError::ServerGone { addr: self.addr.to_string() })
            }
            Err(e) => Err(TorcsError::io(format!("sending {what} to {}", self.addr), e)),
        }
    }

    /// Receives one datagram into `self.buf`, waiting at most `wait`; `Ok(None)` on timeout.
    fn recv_one(&mut self, wait: Duration) -> Result<Option<usize>, TorcsError> {
        self.socket
            .set_read_timeout(Some(wait.max(Duration::from_millis(1))))
            .map_err(|e| TorcsError::io("setting the read timeout", e))?;
        match self.socket.recv(&mut self.buf) {
            Ok(n) => Ok(Some(n)),
            Err(e) if is_timeout(&e) => Ok(None),
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                Err(TorcsError::ServerGone { addr: self.addr.to_string() })
            }
            Err(e) => Err(TorcsError::io(format!("receiving from {}", self.addr), e)),
        }
    }

    /// Identifies with `SCR(init …)` until `***identified***` or `deadline`: resent `resend` after
    /// a refused send ("connection refused": the server is not up yet), [`SLOW_RESEND`] (or
    /// `resend` if longer) after one that may have arrived. `alive` runs between waits (e.g. to
    /// notice that a launched server exited) and aborts with its error.
    ///
    /// # Errors
    /// [`TorcsError::IdentifyTimeout`], socket errors, or `alive`'s error.
    pub fn identify(
        &mut self,
        client_id: &str,
        angles: &[f32; TRACK_SENSORS],
        resend: Duration,
        deadline: Duration,
        alive: &mut dyn FnMut() -> Result<(), TorcsError>,
    ) -> Result<u32, TorcsError> {
        let init = format_init(client_id, angles);
        let start = Instant::now();
        let mut machine = Identify::new(resend, SLOW_RESEND, deadline);
        let mut received: Option<usize> = None;
        loop {
            let step = machine.poll(start.elapsed(), received.map(|n| &self.buf[..n]));
            received = None;
            match step {
                IdentifyStep::Identified => return Ok(machine.attempts()),
                IdentifyStep::TimedOut => {
                    return Err(TorcsError::IdentifyTimeout {
                        addr: self.addr.to_string(),
                        waited: start.elapsed(),
                        attempts: machine.attempts(),
                        output: crate::output::ServerOutput::default(),
                    });
                }
                IdentifyStep::Send => match self.send(&init, "SCR(init)") {
                    Ok(()) => {}
                    Err(TorcsError::ServerGone { .. }) => machine.refused(),
                    Err(e) => return Err(e),
                },
                IdentifyStep::Wait(w) => {
                    alive()?;
                    match self.recv_one(w.min(POLL_SLICE)) {
                        Ok(r) => received = r,
                        Err(TorcsError::ServerGone { .. }) => {
                            machine.refused();
                            // The refusal arrives at once; do not spin until the fast resend.
                            std::thread::sleep(Duration::from_millis(1));
                        }
                        Err(e) => return Err(e),
                    }
                }
            }
        }
    }

    /// Sends one action.
    ///
    /// # Errors
    /// Socket errors; [`TorcsError::ServerGone`] if nothing listens any more.
    pub fn send_action(&mut self, action: &Action) -> Result<(), TorcsError> {
        let mut out = std::mem::take(&mut self.out);
        out.clear();
        push_action(&mut out, action);
        let r = self.send(&out, "an action");
        self.out = out;
        r
    }

    /// Waits at most `timeout` for a server message, then drains the socket so that only the newest
    /// is returned (a special message among the drained ones wins: it must not be lost).
    ///
    /// # Errors
    /// [`TorcsError::StepTimeout`], [`TorcsError::ServerGone`], a parse error of the newest
    /// message, or `alive`'s error.
    pub fn recv_latest(
        &mut self,
        timeout: Duration,
        alive: &mut dyn FnMut() -> Result<(), TorcsError>,
    ) -> Result<ServerMessage, TorcsError> {
        let start = Instant::now();
        let first = loop {
            let left = timeout.saturating_sub(start.elapsed());
            if left.is_zero() {
                return Err(TorcsError::StepTimeout { addr: self.addr.to_string(), waited: start.elapsed() });
            }
            if let Some(n) = self.recv_one(left.min(POLL_SLICE))? {
                break n;
            }
            alive()?;
        };
        self.latest.clear();
        self.latest.extend_from_slice(&self.buf[..first]);
        let mut special = classify_special(&self.latest).ok().flatten();
        self.socket.set_nonblocking(true).map_err(|e| TorcsError::io("set_nonblocking", e))?;
        let drained = loop {
            match self.socket.recv(&mut self.buf) {
                Ok(n) => {
                    self.dropped += 1;
                    let d = &self.buf[..n];
                    if special.is_none() {
                        special = classify_special(d).ok().flatten();
                    }
                    self.latest.clear();
                    self.latest.extend_from_slice(d);
                }
                Err(e) if is_timeout(&e) => break Ok(()),
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                    break Err(TorcsError::ServerGone { addr: self.addr.to_string() });
                }
                Err(e) => break Err(TorcsError::io("draining the socket", e)),
            }
        };
        self.socket.set_nonblocking(false).map_err(|e| TorcsError::io("set_nonblocking", e))?;
        drained?;
        if let Some(s) = special {
            return Ok(s);
        }
        Ok(parse_server_message(&self.latest)?)
    }

    /// After `meta 1`: waits for `***restart***`, skipping sensor messages still in flight.
    ///
    /// # Errors
    /// [`TorcsError::RestartTimeout`], [`TorcsError::ServerGone`] or `alive`'s error.
    pub fn wait_restart(
        &mut self,
        timeout: Duration,
        alive: &mut dyn FnMut() -> Result<(), TorcsError>,
    ) -> Result<(), TorcsError> {
        let start = Instant::now();
        loop {
            let left = timeout.saturating_sub(start.elapsed());
            if left.is_zero() {
                return Err(TorcsError::RestartTimeout { waited: start.elapsed() });
            }
            if let Some(n) = self.recv_one(left.min(POLL_SLICE))? {
                if matches!(classify_special(&self.buf[..n]), Ok(Some(ServerMessage::Restart))) {
                    return Ok(());
                }
            } else {
                alive()?;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    #[test]
    fn identify_resends_every_period_until_the_deadline() {
        let mut m = Identify::new(ms(1000), ms(1000), ms(2500));
        assert_eq!(m.poll(ms(0), None), IdentifyStep::Send);
        assert_eq!(m.poll(ms(10), None), IdentifyStep::Wait(ms(990)));
        assert_eq!(m.poll(ms(999), Some(b"(angle 0)\0")), IdentifyStep::Wait(ms(1)));
        assert_eq!(m.poll(ms(1000), None), IdentifyStep::Send);
        assert_eq!(m.poll(ms(2000), None), IdentifyStep::Send);
        assert_eq!(m.poll(ms(2400), None), IdentifyStep::Wait(ms(100)));
        assert_eq!(m.poll(ms(2500), None), IdentifyStep::TimedOut);
        assert_eq!(m.attempts(), 3);
    }

    #[test]
    fn identify_resends_fast_only_after_a_refusal() {
        let mut m = Identify::new(ms(50), ms(1000), ms(5000));
        assert_eq!(m.poll(ms(0), None), IdentifyStep::Send);
        m.refused(); // nothing listened: the next send is due 50 ms later
        assert_eq!(m.poll(ms(10), None), IdentifyStep::Wait(ms(40)));
        assert_eq!(m.poll(ms(50), None), IdentifyStep::Send);
        // Not refused this time (the port is bound): the next resend waits the slow 1000 ms.
        assert_eq!(m.poll(ms(60), None), IdentifyStep::Wait(ms(990)));
        assert_eq!(m.poll(ms(1049), None), IdentifyStep::Wait(ms(1)));
        assert_eq!(m.poll(ms(1050), None), IdentifyStep::Send);
        m.refused();
        assert_eq!(m.poll(ms(1100), None), IdentifyStep::Send);
        assert_eq!(m.poll(ms(1101), Some(b"***identified***\0")), IdentifyStep::Identified);
        assert_eq!(m.attempts(), 4);
        // A slow interval shorter than the fast one is raised to it.
        let mut m = Identify::new(ms(2000), ms(1000), ms(5000));
        assert_eq!(m.poll(ms(0), None), IdentifyStep::Send);
        assert_eq!(m.poll(ms(1), None), IdentifyStep::Wait(ms(1999)));
    }

    #[test]
    fn identify_stops_at_identified_even_late() {
        let mut m = Identify::new(ms(1000), ms(1000), ms(2500));
        assert_eq!(m.poll(ms(0), None), IdentifyStep::Send);
        assert_eq!(m.poll(ms(5), Some(b"***restart***\0")), IdentifyStep::Wait(ms(995)));
        assert_eq!(m.poll(ms(3000), Some(b"***identified***\0")), IdentifyStep::Identified);
    }
}
