//! Records transcripts of a real TORCS 1.3.7 + scr_server session with this crate's protocol
//! functions (a raw UDP socket, every datagram logged) in the line format of `tests/data/`:
//! `SECONDS DIRECTION len=BYTES nul=0|1 | PAYLOAD` (`C>S` client to server, `S>C` server to client,
//! the trailing NUL not shown) and `SECONDS NOTE | text`.
//!
//! ```text
//! cargo run --release -p torcs-link --example record -- --torcs /opt/torcs [--index 8] [--out DIR]
//! ```
//! Writes `transcript-real-alpine-1-offtrack-relaunch.txt` (handshake with 50 ms resends, a drive
//! that steers off the track after 300 steps, the server killed and relaunched, 100 more steps) and
//! `transcript-real-ruudskogen-race-end.txt` (a one-lap race to `***shutdown***`; all but the
//! first and last 200 steps are elided, a NOTE says how many datagrams). With `--meta` it writes
//! only `transcript-real-alpine-1-meta-restart.txt`, against a TORCS patched by
//! `scripts/install-torcs.sh` (scripts/torcs-patches/): 100 steps, `meta 1`, the restart handshake
//! on the same socket (one SCR(init), no resend), 100 steps of the new race with the same driver;
//! a resent SCR(init) in place of an action, answered with `***identified***`; then a drive off
//! the track, `meta 1` after the termination, and 100 steps again.
#![allow(clippy::print_stdout)]

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use torcs_link::episode::{EpisodeTracker, map_action};
use torcs_link::{
    DEFAULT_ANGLES, EpisodeEnd, LaunchConfig, Sensors, ServerMessage, ServerProcess, format_init,
    parse_server_message, push_action, race_file_for_index, scr_port,
};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

struct Recorder {
    t0: Instant,
    lines: Vec<String>,
    /// Index in `lines` where each step's action starts (for eliding the middle of a long race).
    marks: Vec<usize>,
}

impl Recorder {
    fn new() -> Self {
        Self { t0: Instant::now(), lines: Vec::new(), marks: Vec::new() }
    }

    fn note(&mut self, s: &str) {
        self.lines.push(format!("{:.6} NOTE | {s}", self.t0.elapsed().as_secs_f64()));
    }

    fn datagram(&mut self, dir: &str, bytes: &[u8]) {
        let nul = bytes.last() == Some(&0);
        let payload = if nul { &bytes[..bytes.len() - 1] } else { bytes };
        self.lines.push(format!(
            "{:.6} {dir} len={} nul={} | {}",
            self.t0.elapsed().as_secs_f64(),
            bytes.len(),
            u8::from(nul),
            String::from_utf8_lossy(payload)
        ));
    }

    /// Replaces the datagrams of steps `keep + 1 ..= last - keep` (of the steps marked since
    /// `first_mark`) by one NOTE.
    fn elide_middle(&mut self, first_mark: usize, keep: usize) {
        let marks = &self.marks[first_mark..];
        if marks.len() <= 2 * keep {
            return;
        }
        let (a, b) = (marks[keep], marks[marks.len() - keep]);
        let n = self.lines[a..b].iter().filter(|l| !l.contains(" NOTE | ")).count();
        let steps = marks.len() - 2 * keep;
        let note = format!(
            "{} NOTE | elided: {n} datagrams of steps {}-{} (one action, one sensor message each)",
            self.lines[a].split(' ').next().unwrap_or("0"),
            keep + 1,
            keep + steps
        );
        self.lines.splice(a..b, [note]);
    }

    fn text(&self) -> String {
        let mut t = self.lines.join("\n");
        t.push('\n');
        t
    }
}

struct Link {
    sock: UdpSocket,
    buf: Vec<u8>,
}

impl Link {
    fn new(port: u16) -> Res<Self> {
        let sock = UdpSocket::bind("127.0.0.1:0")?;
        sock.connect(("127.0.0.1", port))?;
        Ok(Self { sock, buf: vec![0; 65_536] })
    }

    fn send(&self, r: &mut Recorder, bytes: &[u8]) {
        r.datagram("C>S", bytes);
        let _ = self.sock.send(bytes);
    }

    fn recv(&mut self, r: &mut Recorder, wait: Duration) -> Option<Vec<u8>> {
        self.sock.set_read_timeout(Some(wait)).ok()?;
        match self.sock.recv(&mut self.buf) {
            Ok(n) => {
                let d = self.buf[..n].to_vec();
                r.datagram("S>C", &d);
                Some(d)
            }
            Err(_) => None,
        }
    }

    /// SCR(init …) every 50 ms until ***identified***; then the first sensor message.
    fn identify(&mut self, r: &mut Recorder) -> Res<Sensors> {
        let init = format_init("SCR", &DEFAULT_ANGLES);
        let start = Instant::now();
        'resend: loop {
            self.send(r, &init);
            let sent = Instant::now();
            // Until the next resend: "connection refused" (nothing bound yet) returns at once.
            while let Some(left) = Duration::from_millis(50).checked_sub(sent.elapsed()) {
                match self.recv(r, left.max(Duration::from_millis(1))) {
                    Some(d) if parse_server_message(&d)? == ServerMessage::Identified => break 'resend,
                    Some(_) => {}
                    None => std::thread::sleep(Duration::from_millis(1)),
                }
            }
            if start.elapsed() > Duration::from_secs(30) {
                return Err("no ***identified***".into());
            }
        }
        r.note(&format!(
            "identified {:.1} ms after the first SCR(init)",
            start.elapsed().as_secs_f64() * 1e3
        ));
        match self.recv(r, Duration::from_secs(5)).map(|d| parse_server_message(&d)) {
            Some(Ok(ServerMessage::Sensors(s))) => Ok(*s),
            other => Err(format!("expected the first sensors, got {other:?}").into()),
        }
    }
}

/// The SCR SimpleDriver's steering; throttle by the free distance ahead.
fn drive(s: &Sensors) -> [f32; 3] {
    let steer = ((s.angle - 0.5 * s.track_pos) / 0.366).clamp(-1.0, 1.0);
    let target = (s.track[9] * 1.2).clamp(40.0, 180.0);
    if s.speed_x < target { [steer, 0.6, -1.0] } else { [steer, -1.0, -0.6] }
}

/// Runs an episode in lockstep with `policy(step, sensors)` until the episode logic or the server
/// ends it; returns the end and the steps.
fn episode(
    link: &mut Link,
    r: &mut Recorder,
    first: Sensors,
    max_steps: u64,
    mut policy: impl FnMut(u64, &Sensors) -> [f32; 3],
) -> Res<(Option<EpisodeEnd>, u64, Sensors)> {
    let mut tracker = EpisodeTracker::new(max_steps, 2000, 10.0);
    tracker.start(&first);
    let mut last = first;
    let mut out = Vec::new();
    for step in 1..=max_steps {
        r.marks.push(r.lines.len());
        out.clear();
        push_action(&mut out, &map_action(&policy(step, &last), &last));
        link.send(r, &out);
        let d = link.recv(r, Duration::from_secs(5)).ok_or("no answer within 5 s")?;
        match parse_server_message(&d)? {
            ServerMessage::Sensors(s) => {
                last = *s;
                if let Some(end) = tracker.step(&last).end {
                    return Ok((Some(end), step, last));
                }
            }
            ServerMessage::Shutdown => return Ok((Some(EpisodeEnd::Shutdown), step, last)),
            other => return Err(format!("unexpected {other:?}").into()),
        }
    }
    Ok((None, max_steps, last))
}

fn launch(prefix: &Path, race: &Path) -> LaunchConfig {
    LaunchConfig::new(prefix.join("bin/torcs"), ["-r".to_string(), race.display().to_string()])
}

/// A new recording: the launch noted as `what`, the server launched with `extra` arguments, the
/// handshake (50 ms resends); returns the recorder, the server, the link and the first sensors.
fn start(
    prefix: &Path,
    race: &Path,
    extra: &[&str],
    port: u16,
    what: &str,
) -> Res<(Recorder, ServerProcess, Link, Sensors)> {
    let mut r = Recorder::new();
    r.note(&format!("phase launch: {}/bin/torcs {what}", prefix.display()));
    let mut l = launch(prefix, race);
    l.args.extend(extra.iter().map(|a| a.to_string()));
    let server = ServerProcess::spawn(&l, Some(port))?;
    let mut link = Link::new(port)?;
    r.note("phase handshake: id='SCR', resent every 50 ms");
    let first = link.identify(&mut r)?;
    Ok((r, server, link, first))
}

fn race_file(dir: &Path, name: &str, index: u32, edit: impl Fn(String) -> String) -> Res<PathBuf> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name);
    let xml = race_file_for_index(&std::fs::read_to_string(src)?, index)?;
    let path = dir.join(name);
    std::fs::write(&path, edit(xml))?;
    Ok(path)
}

/// After `meta 1`: `***restart***`, then one SCR(init) (resent only after 1 s) and the first
/// sensor message of the new race.
fn restart(link: &mut Link, r: &mut Recorder) -> Res<Sensors> {
    let mut out = Vec::new();
    push_action(&mut out, &torcs_link::Action { meta: true, ..torcs_link::Action::default() });
    let t = Instant::now();
    link.send(r, &out);
    loop {
        let d = link.recv(r, Duration::from_secs(5)).ok_or("no ***restart*** within 5 s")?;
        if parse_server_message(&d)? == ServerMessage::Restart {
            break;
        }
    }
    r.note(&format!("***restart*** {:.1} ms after meta 1", t.elapsed().as_secs_f64() * 1e3));
    let init = format_init("SCR", &DEFAULT_ANGLES);
    loop {
        link.send(r, &init);
        match link.recv(r, Duration::from_secs(1)).map(|d| parse_server_message(&d)) {
            Some(Ok(ServerMessage::Identified)) => break,
            Some(other) => return Err(format!("expected ***identified***, got {other:?}").into()),
            None => r.note("no answer in 1 s: resending"),
        }
    }
    r.note(&format!("identified {:.1} ms after meta 1", t.elapsed().as_secs_f64() * 1e3));
    match link.recv(r, Duration::from_secs(5)).map(|d| parse_server_message(&d)) {
        Some(Ok(ServerMessage::Sensors(s))) => {
            r.note(&format!("first sensors {:.1} ms after meta 1", t.elapsed().as_secs_f64() * 1e3));
            Ok(*s)
        }
        other => Err(format!("expected the first sensors, got {other:?}").into()),
    }
}

fn meta_restarts(prefix: &Path, index: u32, dir: &Path, out: &Path) -> Res<()> {
    let port = scr_port(index);
    let race = race_file(dir, "race-alpine-1.xml", index, |x| x)?;
    let what = format!(
        "-r race-alpine-1.xml -t 100000000 (patched: scripts/torcs-patches/; scr_server index {index}, port {port})"
    );
    let (mut r, mut server, mut link, first) = start(prefix, &race, &["-t", "100000000"], port, &what)?;
    r.note("phase drive: SimpleDriver steering for 100 steps");
    episode(&mut link, &mut r, first, 100, |_, s| drive(s))?;
    r.note("phase restart: meta 1 in place of the answer to the last message");
    let first = restart(&mut link, &mut r)?;
    r.note("phase drive: the same driver for 100 steps (the new race repeats the first one)");
    let (_, _, last) = episode(&mut link, &mut r, first, 100, |_, s| drive(s))?;
    r.note("phase resent init: SCR(init) in place of an answer, then the answer");
    link.send(&mut r, &format_init("SCR", &DEFAULT_ANGLES));
    let d = link.recv(&mut r, Duration::from_secs(5)).ok_or("no reply to the resent SCR(init)")?;
    if parse_server_message(&d)? != ServerMessage::Identified {
        return Err("the resent SCR(init) was not answered with ***identified***".into());
    }
    let (_, _, last) = episode(&mut link, &mut r, last, 1, |_, s| drive(s))?;
    r.note("phase off track: steer -0.5 (right) until the episode ends, then meta 1");
    let (end, steps, _) = episode(&mut link, &mut r, last, 5_000, |_, s| {
        let mut a = drive(s);
        a[0] = -0.5;
        a
    })?;
    r.note(&format!("episode end: {end:?} after {steps} steps"));
    let first = restart(&mut link, &mut r)?;
    episode(&mut link, &mut r, first, 100, |_, s| drive(s))?;
    r.note("done");
    server.kill();
    let p = out.join("transcript-real-alpine-1-meta-restart.txt");
    rl_core::io::write_atomic(&p, r.text().as_bytes())?;
    println!("{}: two meta restarts, {end:?} after {steps} steps before the second", p.display());
    std::fs::remove_dir_all(dir)?;
    Ok(())
}

fn main() -> Res<()> {
    let mut args = std::env::args().skip(1);
    let (mut prefix, mut index, mut out) =
        (None, 8u32, PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")));
    let mut meta = false;
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--torcs" => prefix = Some(PathBuf::from(value()?)),
            "--index" => index = value()?.parse()?,
            "--out" => out = PathBuf::from(value()?),
            "--meta" => meta = true,
            other => return Err(format!("unknown argument {other:?}").into()),
        }
    }
    let prefix = prefix.ok_or("--torcs PREFIX is required")?;
    let port = scr_port(index);
    let dir = std::env::temp_dir().join(format!("torcs-link-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    if meta {
        return meta_restarts(&prefix, index, &dir, &out);
    }

    // 1. alpine-1: handshake, drive 300 steps, then steer gently right until off the track;
    //    kill the server, relaunch, 100 steps.
    let race = race_file(&dir, "race-alpine-1.xml", index, |x| x)?;
    let what = format!("-r race-alpine-1.xml (scr_server index {index}, port {port})");
    let (mut r, mut server, mut link, first) = start(&prefix, &race, &[], port, &what)?;
    r.note(
        "phase drive: SimpleDriver steering for 300 steps, then steer -0.3 (right) until the episode ends",
    );
    let (end, steps, _) = episode(&mut link, &mut r, first, 5_000, |k, s| {
        let mut a = drive(s);
        if k > 300 {
            a[0] = -0.3;
        }
        a
    })?;
    r.note(&format!("episode end: {end:?} after {steps} steps"));
    let t = Instant::now();
    server.kill();
    r.note(&format!(
        "phase relaunch: server group ended in {:.1} ms; launching again",
        t.elapsed().as_secs_f64() * 1e3
    ));
    let mut server = ServerProcess::spawn(&launch(&prefix, &race), Some(port))?;
    let mut link = Link::new(port)?;
    let first = link.identify(&mut r)?;
    let (end2, steps2, _) = episode(&mut link, &mut r, first, 100, |_, s| drive(s))?;
    r.note(&format!("episode end: {end2:?} after {steps2} steps; done"));
    server.kill();
    let p1 = out.join("transcript-real-alpine-1-offtrack-relaunch.txt");
    rl_core::io::write_atomic(&p1, r.text().as_bytes())?;
    println!("{}: {end:?} after {steps} steps, then {steps2} steps after the relaunch", p1.display());

    // 2. ruudskogen, one lap, to ***shutdown***: the first and last 200 steps are kept.
    let race = race_file(&dir, "race-ruudskogen.xml", index, |x| {
        x.replace(r#"<attnum name="laps" val="2"/>"#, r#"<attnum name="laps" val="1"/>"#)
    })?;
    let what = format!("-r race-ruudskogen.xml with laps = 1 (port {port})");
    let (mut r, mut server, mut link, first) = start(&prefix, &race, &[], port, &what)?;
    r.note(
        "phase drive: SimpleDriver steering to the end of the race (the middle of the lap is elided below)",
    );
    let mark = r.marks.len();
    let (end, steps, last) = episode(&mut link, &mut r, first, 30_000, |_, s| drive(s))?;
    r.elide_middle(mark, 200);
    r.note(&format!("episode end: {end:?} after {steps} steps; last lap {:.2} s; done", last.last_lap_time));
    server.kill();
    let p2 = out.join("transcript-real-ruudskogen-race-end.txt");
    rl_core::io::write_atomic(&p2, r.text().as_bytes())?;
    println!(
        "{}: {end:?} after {steps} steps (steps 201 to {} elided)",
        p2.display(),
        steps.saturating_sub(200)
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
