//! Client → server messages: the action formatter and parser, and the `SCR(init …)` identification.

use crate::error::ParseError;
use crate::number::{push_fixed, push_g, push_int};
use crate::sensors::{TRACK_SENSORS, for_each_group, lossy, parse_number, payload, to_int};

/// The default 19 track-sensor angles (degrees) of docs/DESIGN.md §7.
pub const DEFAULT_ANGLES: [f32; TRACK_SENSORS] =
    [-90., -75., -60., -45., -30., -20., -15., -10., -5., 0., 5., 10., 15., 20., 30., 45., 60., 75., 90.];

/// One control message of the SCR protocol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Action {
    /// Throttle in [0, 1].
    pub accel: f32,
    /// Brake in [0, 1].
    pub brake: f32,
    /// Gear: −1 reverse, 0 neutral, 1…6.
    pub gear: i32,
    /// Steering in [−1, 1] (+1 = full left).
    pub steer: f32,
    /// Clutch in [0, 1].
    pub clutch: f32,
    /// Focus direction (degrees).
    pub focus: i32,
    /// `true` asks the server to restart the race (`meta 1`).
    pub meta: bool,
}

impl Default for Action {
    fn default() -> Self {
        Self { accel: 0.0, brake: 0.0, gear: 0, steer: 0.0, clutch: 0.0, focus: 0, meta: false }
    }
}

/// Appends `a` as `(accel a)(brake b)(gear g)(steer s)(clutch c)(focus f)(meta m)`, byte for byte as
/// the transcripts' client lines: accel, brake and clutch in `%g`, steer in `%.4f`, gear, focus and
/// meta as integers; no NUL terminator (the server does not need one).
pub fn push_action(out: &mut Vec<u8>, a: &Action) {
    out.extend_from_slice(b"(accel ");
    push_g(out, f64::from(a.accel));
    out.extend_from_slice(b")(brake ");
    push_g(out, f64::from(a.brake));
    out.extend_from_slice(b")(gear ");
    push_int(out, i64::from(a.gear));
    out.extend_from_slice(b")(steer ");
    push_fixed(out, f64::from(a.steer), 4);
    out.extend_from_slice(b")(clutch ");
    push_g(out, f64::from(a.clutch));
    out.extend_from_slice(b")(focus ");
    push_int(out, i64::from(a.focus));
    out.extend_from_slice(b")(meta ");
    out.push(if a.meta { b'1' } else { b'0' });
    out.push(b')');
}

/// [`push_action`] into a new buffer.
pub fn format_action(a: &Action) -> Vec<u8> {
    let mut out = Vec::with_capacity(80);
    push_action(&mut out, a);
    out
}

/// Parses a control message (the simulator's side). `accel`, `brake`, `gear` and `steer` are
/// required; `clutch`, `focus` and `meta` default to 0; unknown groups are ignored.
///
/// # Errors
/// A [`ParseError`] naming the field; `meta` must be 0 or 1.
pub fn parse_action(datagram: &[u8]) -> Result<Action, ParseError> {
    const NAMES: [&str; 7] = ["accel", "brake", "gear", "steer", "clutch", "focus", "meta"];
    let mut a = Action::default();
    let mut seen = [false; 7];
    for_each_group(payload(datagram), |name, name_offset, values| {
        let Some(fi) = NAMES.iter().position(|n| n.as_bytes() == name) else {
            return Ok(());
        };
        let field = NAMES[fi];
        if seen[fi] {
            return Err(ParseError::DuplicateField { field, offset: name_offset });
        }
        seen[fi] = true;
        let mut count = 0;
        let mut value = 0.0;
        let mut first: (usize, &[u8]) = (name_offset, &[]);
        for (offset, token) in values {
            if count == 0 {
                value = parse_number(token, field, 0, offset)?;
                first = (offset, token);
            }
            count += 1;
        }
        if count != 1 {
            return Err(ParseError::Arity { field, expected: 1, found: count });
        }
        match fi {
            0 => a.accel = value,
            1 => a.brake = value,
            2 => a.gear = to_int(value, first.1, field, first.0)?,
            3 => a.steer = value,
            4 => a.clutch = value,
            5 => a.focus = to_int(value, first.1, field, first.0)?,
            _ => {
                a.meta = match to_int(value, first.1, field, first.0)? {
                    0 => false,
                    1 => true,
                    _ => {
                        return Err(ParseError::BadNumber {
                            field,
                            index: 0,
                            offset: first.0,
                            text: lossy(first.1, 32),
                        });
                    }
                }
            }
        }
        Ok(())
    })?;
    for (i, name) in NAMES.iter().enumerate().take(4) {
        if !seen[i] {
            return Err(ParseError::MissingField { field: name });
        }
    }
    Ok(a)
}

/// The identification message `ID(init a1 … a19)`, angles in `%g` (no NUL), e.g. the transcripts'
/// 72-byte `SCR(init -90 -75 … 90)`.
pub fn format_init(client_id: &str, angles: &[f32; TRACK_SENSORS]) -> Vec<u8> {
    let mut out = Vec::with_capacity(96);
    out.extend_from_slice(client_id.as_bytes());
    out.extend_from_slice(b"(init");
    for &a in angles {
        out.push(b' ');
        push_g(&mut out, f64::from(a));
    }
    out.push(b')');
    out
}

/// Parses an identification message; returns the angles if it is `client_id(init …)` with 19 of them.
///
/// # Errors
/// [`ParseError::NotInit`] if it is not an init message of `client_id`; arity and number errors
/// for the angles.
pub fn parse_init(datagram: &[u8], client_id: &str) -> Result<[f32; TRACK_SENSORS], ParseError> {
    let p = payload(datagram);
    let Some(rest) = p.strip_prefix(client_id.as_bytes()) else {
        return Err(ParseError::NotInit);
    };
    let Some(body) = rest.strip_prefix(b"(init") else {
        return Err(ParseError::NotInit);
    };
    let Some(close) = body.iter().position(|&b| b == b')') else {
        return Err(ParseError::Unterminated { name: "init".into(), offset: client_id.len() });
    };
    let base = client_id.len() + 5;
    let mut angles = [0.0f32; TRACK_SENSORS];
    let mut count = 0;
    let mut i = 0;
    let body = &body[..close];
    while i < body.len() {
        while i < body.len() && body[i] == b' ' {
            i += 1;
        }
        if i == body.len() {
            break;
        }
        let start = i;
        while i < body.len() && body[i] != b' ' {
            i += 1;
        }
        if count < TRACK_SENSORS {
            angles[count] = parse_number(&body[start..i], "init", count, base + start)?;
        }
        count += 1;
    }
    if count != TRACK_SENSORS {
        return Err(ParseError::Arity { field: "init", expected: TRACK_SENSORS, found: count });
    }
    Ok(angles)
}
