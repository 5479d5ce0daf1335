//! The protocol functions against real TORCS 1.3.7 / vtorcs traffic: the transcripts recorded from
//! real servers in `tests/data/` and a fixture of real messages.

use torcs_link::number::format_g;
use torcs_link::{
    DEFAULT_ANGLES, ServerMessage, format_action, format_init, parse_action, parse_init,
    parse_server_message, push_sensors,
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
