//! The protocol functions against real TORCS 1.3.7 / vtorcs traffic: the transcripts recorded from
//! real servers in `tests/data/` and a fixture of real messages.

use torcs_link::number::format_g;
use torcs_link::{
    DEFAULT_ANGLES, EpisodeEnd, EpisodeTracker, Outcome, ServerMessage, format_action, format_init,
    parse_action, parse_init, parse_server_message, push_sensors,
};

/// One datagram of a transcript line `SECONDS DIR len=N nul=0|1 | PAYLOAD`.
struct Datagram {
    line: usize,
    to_server: bool,
    bytes: Vec<u8>,
    has_nul: bool,
}

fn read_transcript(text: &str) -> Vec<Datagram> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let Some((head, payload)) = line.split_once(" | ") else { continue };
        let parts: Vec<&str> = head.split_whitespace().collect();
        if parts.len() != 4 || !(parts[1] == "S>C" || parts[1] == "C>S") {
            continue;
        }
        let len: usize = parts[2].strip_prefix("len=").and_then(|v| v.parse().ok()).expect("len=");
        let nul = parts[3] == "nul=1";
        let mut bytes = payload.as_bytes().to_vec();
        if nul {
            bytes.push(0);
        }
        assert_eq!(bytes.len(), len, "line {}: length field", i + 1);
        out.push(Datagram { line: i + 1, to_server: parts[1] == "C>S", bytes, has_nul: nul });
    }
    out
}

/// Recorded from a real TORCS 1.3.7 + scr_server (console mode, race-alpine-1.xml, port 3001).
const ALPINE: &str = include_str!("data/transcript-alpine-1.txt");
/// Recorded from vtorcs-RL-color (`-T`, port 3101): `meta 1` answered with `***restart***`.
const VTORCS: &str = include_str!("data/transcript-vtorcs-alpine-1-restart.txt");

/// Every datagram is checked: server messages parse (the 1.3.7 ones re-format to the same bytes),
/// client actions re-format to the same bytes, and identifications equal `format_init`.
fn check_all(name: &str, text: &str, byte_exact_sensors: bool) -> (usize, usize) {
    let (mut server, mut client) = (0, 0);
    for d in read_transcript(text) {
        if d.to_server {
            client += 1;
            if d.bytes.starts_with(b"SCR(init") {
                assert_eq!(d.bytes, format_init("SCR", &DEFAULT_ANGLES), "{name}:{}", d.line);
                assert_eq!(parse_init(&d.bytes, "SCR").unwrap(), DEFAULT_ANGLES);
            } else {
                let a = parse_action(&d.bytes).unwrap_or_else(|e| panic!("{name}:{}: {e}", d.line));
                assert_eq!(
                    String::from_utf8_lossy(&format_action(&a)),
                    String::from_utf8_lossy(&d.bytes),
                    "{name}:{}",
                    d.line
                );
            }
            continue;
        }
        server += 1;
        assert!(d.has_nul, "{name}:{}: every server datagram is NUL-terminated", d.line);
        let msg = parse_server_message(&d.bytes).unwrap_or_else(|e| panic!("{name}:{}: {e}", d.line));
        if let ServerMessage::Sensors(s) = msg
            && byte_exact_sensors
        {
            let mut out = Vec::new();
            push_sensors(&mut out, &s);
            assert_eq!(String::from_utf8_lossy(&out), String::from_utf8_lossy(&d.bytes), "{name}:{}", d.line);
        }
    }
    (server, client)
}

#[test]
fn every_message_of_the_recorded_transcripts() {
    let (alpine, vtorcs) = (ALPINE, VTORCS);
    // The NOTE lines of the transcripts give these counts: S>C=503 C>S=252, S>C=454 C>S=424.
    assert_eq!(check_all("alpine-1", alpine, true), (503, 252));
    // vtorcs adds `totalDistFromStart`, which the parser ignores, so it does not re-format exactly.
    assert_eq!(check_all("vtorcs", vtorcs, false), (454, 424));
    // Every number the servers printed comes back identical from the %g formatter.
    let mut numbers = 0;
    for d in read_transcript(alpine).into_iter().chain(read_transcript(vtorcs)) {
        if d.to_server || d.bytes.starts_with(b"***") {
            continue;
        }
        let text = String::from_utf8(d.bytes[..d.bytes.len() - 1].to_vec()).unwrap();
        for tok in text.split([' ', '(', ')']) {
            if let Ok(v) = tok.parse::<f32>() {
                assert_eq!(format_g(f64::from(v)), tok, "line {}", d.line);
                numbers += 1;
            }
        }
    }
    assert!(numbers > 70_000, "{numbers}");
}

const FIXTURE: &str = include_str!("fixtures/messages.txt");

#[test]
fn fixture_messages_parse_and_reformat() {
    let datagrams = read_transcript(FIXTURE);
    assert_eq!(datagrams.len(), 20);
    for d in &datagrams {
        let exact = !String::from_utf8_lossy(&d.bytes).contains("totalDistFromStart");
        check_all("fixture", FIXTURE.lines().nth(d.line - 1).unwrap(), exact);
    }
}

fn sensors_at(line: usize) -> Box<torcs_link::Sensors> {
    let d = read_transcript(FIXTURE).into_iter().find(|d| d.line == line).unwrap();
    match parse_server_message(&d.bytes).unwrap() {
        ServerMessage::Sensors(s) => s,
        other => panic!("{other:?}"),
    }
}

#[test]
fn first_message_field_by_field() {
    // Fixture line 2 = the first sensor message of the TORCS 1.3.7 transcript.
    let s = sensors_at(2);
    assert_eq!(s.angle, 3.01992e-07);
    assert_eq!(s.cur_lap_time, -0.982);
    assert_eq!(s.damage, 0.0);
    assert_eq!(s.dist_from_start, 6351.65);
    assert_eq!(s.dist_raced, 0.0);
    assert_eq!(s.fuel, 94.0);
    assert_eq!(s.gear, 0);
    assert_eq!(s.last_lap_time, 0.0);
    assert_eq!(s.opponents, [200.0; 36]);
    assert_eq!(s.race_pos, 1);
    assert_eq!(s.rpm, 942.478);
    assert_eq!((s.speed_x, s.speed_y, s.speed_z), (0.0, 0.0, -2.54862e-05));
    assert_eq!(
        s.track,
        [
            3.99999, 4.1411, 4.6188, 5.65685, 7.99999, 11.6952, 15.4548, 23.0351, 45.8949, 200.0, 91.7895,
            46.0701, 30.9096, 23.3904, 16.0, 11.3137, 9.23761, 8.28222, 8.00001
        ]
    );
    assert_eq!(s.track_pos, 0.333334);
    assert_eq!(s.wheel_spin_vel, [0.0; 4]);
    assert_eq!(s.z, 0.345258);
    assert_eq!(s.focus, [-1.0; 5]);
}

#[test]
fn vtorcs_messages_field_by_field() {
    // Line 12: vtorcs at 83 km/h, with the extra totalDistFromStart field and live focus sensors.
    let s = sensors_at(12);
    assert_eq!(s.dist_from_start, 153.915);
    assert_eq!(s.dist_raced, 157.915);
    assert_eq!(s.rpm, 9595.19);
    assert_eq!(s.speed_x, 83.3977);
    assert_eq!(s.wheel_spin_vel, [70.0718, 70.0706, 70.914, 70.9085]);
    assert_eq!(s.focus, [169.48, 200.0, 200.0, 200.0, 173.796]);
    // Line 9: after a crash: damage 182, angle 0.568005.
    let s = sensors_at(9);
    assert_eq!((s.damage, s.angle), (182.0, 0.568005));
    // Line 10: off the track, every track sensor is −1 and |trackPos| > 1.
    let s = sensors_at(10);
    assert_eq!(s.track, [-1.0; 19]);
    assert!(s.track_pos < -1.0);
}

#[test]
fn special_messages_are_recognised() {
    assert_eq!(parse_server_message(b"***identified***\0").unwrap(), ServerMessage::Identified);
    assert_eq!(parse_server_message(b"***restart***\0").unwrap(), ServerMessage::Restart);
    assert_eq!(parse_server_message(b"***shutdown***\0").unwrap(), ServerMessage::Shutdown);
    assert_eq!(torcs_link::IDENTIFIED.len(), 17);
    assert_eq!(torcs_link::RESTART.len(), 14);
    assert!(parse_server_message(b"***bogus***\0").is_err());
}

/// Recorded with `examples/record.rs` from a real TORCS 1.3.7 + scr_server (port 3009):
/// alpine-1, off the track after 343 steps, the server killed and relaunched, 100 more steps.
const REAL_OFFTRACK: &str = include_str!("data/transcript-real-alpine-1-offtrack-relaunch.txt");
/// The same recorder on ruudskogen, one lap to `***shutdown***` (steps 201–9061 elided).
const REAL_RACE_END: &str = include_str!("data/transcript-real-ruudskogen-race-end.txt");

/// The value of `(name v)` in a payload, read with plain string operations (not the crate's parser).
fn field(payload: &[u8], name: &str) -> f32 {
    let text = std::str::from_utf8(payload).unwrap();
    let start = text.find(&format!("({name} ")).unwrap() + name.len() + 2;
    text[start..].split(')').next().unwrap().parse().unwrap()
}

/// Episodes of a transcript: the sensor messages after each `***identified***`, up to the next
/// handshake or special message, and the special message that ended it, if any.
fn episodes(text: &str) -> Vec<(Vec<Datagram>, Option<ServerMessage>)> {
    let mut out: Vec<(Vec<Datagram>, Option<ServerMessage>)> = Vec::new();
    for d in read_transcript(text) {
        if d.to_server {
            continue;
        }
        match parse_server_message(&d.bytes).unwrap() {
            ServerMessage::Identified => out.push((Vec::new(), None)),
            ServerMessage::Sensors(_) => out.last_mut().unwrap().0.push(d),
            special => out.last_mut().unwrap().1 = Some(special),
        }
    }
    out
}

#[test]
fn recorded_real_transcripts_parse_and_reformat_byte_for_byte() {
    // Counts by `grep -c ' S>C '` / `grep -c ' C>S '` on the files.
    assert_eq!(check_all("real-alpine-1", REAL_OFFTRACK, true), (447, 452));
    assert_eq!(check_all("real-ruudskogen", REAL_RACE_END, true), (402, 404));
}

#[test]
fn recorded_off_track_end_matches_the_episode_logic() {
    let eps = episodes(REAL_OFFTRACK);
    assert_eq!(eps.len(), 2, "the relaunch identifies a second time");
    let (msgs, special) = &eps[0];
    assert!(special.is_none());
    // The first message after each identification is the same standing start (TORCS cannot be seeded).
    assert_eq!(eps[0].0[0].bytes, eps[1].0[0].bytes);
    // By hand from the text: the first step message with |trackPos| > 1, and no damage before it.
    let first_off = msgs.iter().skip(1).position(|d| field(&d.bytes, "trackPos").abs() > 1.0).unwrap() + 1;
    assert_eq!(first_off, 343);
    assert!(msgs.iter().all(|d| field(&d.bytes, "damage") == 0.0));
    let sensors = |d: &Datagram| match parse_server_message(&d.bytes).unwrap() {
        ServerMessage::Sensors(s) => *s,
        other => panic!("{other:?}"),
    };
    let mut tracker = EpisodeTracker::new(10_000, 2_000, 10.0);
    tracker.start(&sensors(&msgs[0]));
    for (k, d) in msgs.iter().enumerate().skip(1) {
        let out = tracker.step(&sensors(d));
        if k < first_off {
            assert_eq!(out.end, None, "step {k}");
            assert!(out.reward.is_finite());
        } else {
            assert_eq!(out, Outcome { reward: -1.0, end: Some(EpisodeEnd::OffTrack) }, "step {k}");
            break;
        }
    }
    assert_eq!(msgs.len(), first_off + 1, "the recorder stopped at the end");
    // After the relaunch: 100 steps, the standing start again.
    assert_eq!(eps[1].0.len(), 101);
}

#[test]
fn recorded_handshakes_resend_every_50_ms_and_the_race_ends_with_shutdown() {
    for text in [REAL_OFFTRACK, REAL_RACE_END] {
        let all = read_transcript(text);
        let secs = |d: &Datagram| -> f64 {
            text.lines().nth(d.line - 1).unwrap().split(' ').next().unwrap().parse().unwrap()
        };
        // Consecutive SCR(init) without an answer in between are at least 50 ms apart.
        let mut last_init: Option<f64> = None;
        for d in &all {
            if d.to_server && d.bytes.starts_with(b"SCR(init") {
                if let Some(t) = last_init {
                    assert!(secs(d) - t >= 0.049, "line {}: {} s after the previous", d.line, secs(d) - t);
                }
                last_init = Some(secs(d));
            } else if !d.to_server {
                last_init = None;
            }
        }
    }
    let eps = episodes(REAL_RACE_END);
    assert_eq!(eps.len(), 1);
    assert_eq!(eps[0].1, Some(ServerMessage::Shutdown));
    let last = eps[0].0.last().unwrap();
    // The lap was completed: lastLapTime is set in the last messages (191.56 s by the recorder's NOTE).
    assert_eq!(field(&last.bytes, "lastLapTime"), 191.56);
    // The start, steps 1–200, steps 9062–9260; step 9261 was answered with ***shutdown***.
    assert_eq!(eps[0].0.len(), 1 + 200 + 199);
}

/// Recorded with `examples/record.rs --meta` from a real TORCS 1.3.7 + scr_server patched by
/// `scripts/install-torcs.sh` (scripts/torcs-patches/), `-t 100000000`, port 3009: 100 steps,
/// `meta 1`, 100 steps of the new race, a resent SCR(init), a drive off the track, `meta 1`, 100 steps.
const REAL_META: &str = include_str!("data/transcript-real-alpine-1-meta-restart.txt");

#[test]
fn recorded_meta_restart_handshake_of_a_patched_torcs() {
    // Counts by `grep -c ' S>C '` / `grep -c ' C>S '` on the file.
    assert_eq!(check_all("real-meta", REAL_META, true), (367, 365));
    let all = read_transcript(REAL_META);
    let msg = |d: &Datagram| parse_server_message(&d.bytes).unwrap();
    let is_init = |d: &Datagram| d.to_server && d.bytes.starts_with(b"SCR(init");
    let metas: Vec<usize> = (0..all.len())
        .filter(|&i| all[i].to_server && !is_init(&all[i]) && parse_action(&all[i].bytes).unwrap().meta)
        .collect();
    assert_eq!(metas.len(), 2);
    // The handshake: meta 1 → ***restart*** → one SCR(init), no resend → ***identified*** → sensors.
    for &i in &metas {
        assert_eq!(msg(&all[i + 1]), ServerMessage::Restart, "line {}", all[i + 1].line);
        assert!(is_init(&all[i + 2]), "line {}", all[i + 2].line);
        assert_eq!(msg(&all[i + 3]), ServerMessage::Identified, "line {}", all[i + 3].line);
        assert!(matches!(msg(&all[i + 4]), ServerMessage::Sensors(_)), "line {}", all[i + 4].line);
    }
    // The sensor messages of the freshly launched race and of each restarted one.
    let first_sensors =
        all.iter().position(|d| !d.to_server && msg(d) == ServerMessage::Identified).unwrap() + 1;
    let race =
        |from: usize| -> Vec<&Datagram> { all[from..].iter().filter(|d| !d.to_server).take(101).collect() };
    let (fresh, second, third) = (race(first_sensors), race(metas[0] + 4), race(metas[1] + 4));
    // No countdown: the first message is the car at rest, engine idle, just after t = 0.
    let first = fresh[0];
    assert_eq!((field(&first.bytes, "speedX"), field(&first.bytes, "distRaced")), (0.0, 0.0));
    assert!((0.0..0.03).contains(&field(&first.bytes, "curLapTime")), "line {}", first.line);
    // A restarted race repeats the fresh one byte for byte under the same driver, also after a
    // drive into the grass (the third race follows an off-track termination).
    for (k, (a, b)) in fresh.iter().zip(&second).enumerate() {
        assert_eq!(a.bytes, b.bytes, "step {k}: lines {} and {}", a.line, b.line);
    }
    for (k, (a, b)) in fresh.iter().zip(&third).enumerate() {
        assert_eq!(a.bytes, b.bytes, "step {k}: lines {} and {}", a.line, b.line);
    }
    // A resent SCR(init) mid-race is answered with ***identified*** and not read as an action:
    // the answer that follows advances the race by one robot step (0.02 s), not two.
    let dup = (metas[0] + 4..metas[1]).find(|&i| is_init(&all[i])).unwrap();
    assert_eq!(msg(&all[dup + 1]), ServerMessage::Identified);
    assert!(all[dup + 2].to_server && !is_init(&all[dup + 2]));
    let before = all[..dup].iter().rev().find(|d| !d.to_server).unwrap();
    let dt = field(&all[dup + 3].bytes, "curLapTime") - field(&before.bytes, "curLapTime");
    assert!((0.015..0.025).contains(&dt), "{dt} s between lines {} and {}", before.line, all[dup + 3].line);
}
