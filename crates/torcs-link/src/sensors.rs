//! Server → client messages: the sensor parser, its formatter (for the simulator) and the special
//! `***…***` messages.

use crate::error::ParseError;
use crate::number::{push_g, push_int};

/// Number of track-edge sensors (fixed by the SCR protocol).
pub const TRACK_SENSORS: usize = 19;
/// Number of opponent sensors.
pub const OPPONENT_SENSORS: usize = 36;
/// Number of focus sensors.
pub const FOCUS_SENSORS: usize = 5;
/// Number of wheels.
pub const WHEELS: usize = 4;

/// One sensor message of the SCR server (docs/DESIGN.md §7), every field it sends; units as the server's.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensors {
    /// Angle between the car's heading and the track axis (rad, positive = car points right of it).
    pub angle: f32,
    /// Time into the current lap (s).
    pub cur_lap_time: f32,
    /// Accumulated damage points.
    pub damage: f32,
    /// Distance from the start line along the track (m).
    pub dist_from_start: f32,
    /// Distance driven since the race start (m).
    pub dist_raced: f32,
    /// Fuel (l).
    pub fuel: f32,
    /// Gear: −1 reverse, 0 neutral, 1…6.
    pub gear: i32,
    /// Time of the last complete lap (s), 0 before the first.
    pub last_lap_time: f32,
    /// Distance to the nearest opponent in each 10° sector (m, 200 = none).
    pub opponents: [f32; OPPONENT_SENSORS],
    /// Position in the race.
    pub race_pos: i32,
    /// Engine speed (rpm).
    pub rpm: f32,
    /// Longitudinal speed (km/h).
    pub speed_x: f32,
    /// Transverse speed (km/h).
    pub speed_y: f32,
    /// Vertical speed (km/h).
    pub speed_z: f32,
    /// Distance to the track edge along each of the 19 configured angles (m, 200 max, all −1 off track).
    pub track: [f32; TRACK_SENSORS],
    /// Lateral position: 0 on the axis, +1 left edge, −1 right edge, beyond ±1 off track.
    pub track_pos: f32,
    /// Wheel spin velocities (rad/s): front left, front right, rear left, rear right.
    pub wheel_spin_vel: [f32; WHEELS],
    /// Height of the car's centre of mass above the track (m).
    pub z: f32,
    /// Focus sensors (m, −1 when not requested).
    pub focus: [f32; FOCUS_SENSORS],
}

impl Default for Sensors {
    fn default() -> Self {
        Self {
            angle: 0.0,
            cur_lap_time: 0.0,
            damage: 0.0,
            dist_from_start: 0.0,
            dist_raced: 0.0,
            fuel: 0.0,
            gear: 0,
            last_lap_time: 0.0,
            opponents: [200.0; OPPONENT_SENSORS],
            race_pos: 1,
            rpm: 0.0,
            speed_x: 0.0,
            speed_y: 0.0,
            speed_z: 0.0,
            track: [200.0; TRACK_SENSORS],
            track_pos: 0.0,
            wheel_spin_vel: [0.0; WHEELS],
            z: 0.0,
            focus: [-1.0; FOCUS_SENSORS],
        }
    }
}

/// A classified server datagram.
#[derive(Clone, Debug, PartialEq)]
pub enum ServerMessage {
    /// `***identified***`: the handshake succeeded.
    Identified,
    /// `***shutdown***`: the race is over.
    Shutdown,
    /// `***restart***`: the server restarts the race (answer to `meta 1`).
    Restart,
    /// A sensor message.
    Sensors(Box<Sensors>),
}

/// The `***identified***` reply, with its NUL terminator (17 bytes, as in the transcripts).
pub const IDENTIFIED: &[u8] = b"***identified***\0";
/// The `***shutdown***` message, with its NUL terminator.
pub const SHUTDOWN: &[u8] = b"***shutdown***\0";
/// The `***restart***` message, with its NUL terminator (14 bytes).
pub const RESTART: &[u8] = b"***restart***\0";

/// The part of a datagram before its first NUL byte (the server NUL-terminates every datagram).
pub fn payload(datagram: &[u8]) -> &[u8] {
    match datagram.iter().position(|&b| b == 0) {
        Some(i) => &datagram[..i],
        None => datagram,
    }
}

/// The special message a datagram is, if it is one (`None` for anything that is not `***…***`).
///
/// # Errors
/// [`ParseError::UnknownSpecial`] for a `***…***` text that is none of the three.
pub fn classify_special(datagram: &[u8]) -> Result<Option<ServerMessage>, ParseError> {
    let p = trim_ascii(payload(datagram));
    if !p.starts_with(b"***") {
        return Ok(None);
    }
    match p {
        b"***identified***" => Ok(Some(ServerMessage::Identified)),
        b"***shutdown***" => Ok(Some(ServerMessage::Shutdown)),
        b"***restart***" => Ok(Some(ServerMessage::Restart)),
        other => Err(ParseError::UnknownSpecial { text: lossy(other, 40) }),
    }
}

/// Parses any server datagram: a special message or a sensor message.
///
/// # Errors
/// Any [`ParseError`]; never panics, whatever the bytes.
pub fn parse_server_message(datagram: &[u8]) -> Result<ServerMessage, ParseError> {
    if let Some(special) = classify_special(datagram)? {
        return Ok(special);
    }
    parse_sensors(datagram).map(|s| ServerMessage::Sensors(Box::new(s)))
}

fn trim_ascii(mut s: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = s {
        if first.is_ascii_whitespace() {
            s = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = s {
        if last.is_ascii_whitespace() {
            s = rest;
        } else {
            break;
        }
    }
    s
}

pub(crate) fn lossy(b: &[u8], max: usize) -> String {
    String::from_utf8_lossy(&b[..b.len().min(max)]).into_owned()
}

/// Index of each known field in the `seen` mask and its arity.
const FIELDS: [(&str, usize); 19] = [
    ("angle", 1),
    ("curLapTime", 1),
    ("damage", 1),
    ("distFromStart", 1),
    ("distRaced", 1),
    ("fuel", 1),
    ("gear", 1),
    ("lastLapTime", 1),
    ("opponents", OPPONENT_SENSORS),
    ("racePos", 1),
    ("rpm", 1),
    ("speedX", 1),
    ("speedY", 1),
    ("speedZ", 1),
    ("track", TRACK_SENSORS),
    ("trackPos", 1),
    ("wheelSpinVel", WHEELS),
    ("z", 1),
    ("focus", FOCUS_SENSORS),
];

fn field_index(name: &[u8]) -> Option<usize> {
    FIELDS.iter().position(|(n, _)| n.as_bytes() == name)
}

fn is_separator(b: u8) -> bool {
    b == b' ' || b == b'\t' || b == b'\n' || b == b'\r'
}

/// Exact powers of ten in f32.
const POW10_F32: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Clinger's fast path: a decimal `[-]digits[.digits][e[-]digits]` whose significand fits in 24 bits
/// and whose exponent is within ±10 converts with one correctly rounded f32 operation, so the result
/// equals `str::parse::<f32>`. `None` for anything else (the caller then uses `str::parse`).
fn parse_fast(t: &[u8]) -> Option<f32> {
    let (neg, mut i) = match t.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    let mut m: u64 = 0;
    let mut exp: i32 = 0;
    let mut digits = 0;
    while i < t.len() && t[i].is_ascii_digit() {
        m = m * 10 + u64::from(t[i] - b'0');
        digits += 1;
        i += 1;
        if digits > 18 {
            return None;
        }
    }
    if i < t.len() && t[i] == b'.' {
        i += 1;
        while i < t.len() && t[i].is_ascii_digit() {
            m = m * 10 + u64::from(t[i] - b'0');
            exp -= 1;
            digits += 1;
            i += 1;
            if digits > 18 {
                return None;
            }
        }
    }
    if digits == 0 {
        return None;
    }
    if i < t.len() && (t[i] == b'e' || t[i] == b'E') {
        i += 1;
        let eneg = match t.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        let mut e: i32 = 0;
        while i < t.len() && t[i].is_ascii_digit() {
            e = e.checked_mul(10)?.checked_add(i32::from(t[i] - b'0'))?;
            i += 1;
        }
        if i == start || e > 1000 {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    if i != t.len() || m >= 1 << 24 || exp.unsigned_abs() as usize >= POW10_F32.len() {
        return None;
    }
    let p = POW10_F32[exp.unsigned_abs() as usize];
    let v = if exp >= 0 { m as f32 * p } else { m as f32 / p };
    Some(if neg { -v } else { v })
}

/// Parses one number token as `f32`, rejecting non-finite values.
pub(crate) fn parse_number(
    token: &[u8],
    field: &'static str,
    index: usize,
    offset: usize,
) -> Result<f32, ParseError> {
    let bad = || ParseError::BadNumber { field, index, offset, text: lossy(token, 32) };
    if let Some(v) = parse_fast(token) {
        return Ok(v);
    }
    let text = std::str::from_utf8(token).map_err(|_| bad())?;
    let v: f32 = text.parse().map_err(|_| bad())?;
    if v.is_finite() { Ok(v) } else { Err(bad()) }
}

/// Converts a parsed number to an integer field, which must be integral and in i32 range.
pub(crate) fn to_int(v: f32, token: &[u8], field: &'static str, offset: usize) -> Result<i32, ParseError> {
    if v.fract() == 0.0 && v.abs() <= 1.0e9 {
        Ok(v as i32)
    } else {
        Err(ParseError::BadNumber { field, index: 0, offset, text: lossy(token, 32) })
    }
}

/// How a group's value list ended.
#[derive(Clone, Copy, PartialEq, Eq)]
enum End {
    /// Still inside the group.
    Open,
    /// At its `)` (byte offset).
    Closed(usize),
    /// A `(` inside the group (byte offset).
    Nested(usize),
    /// The input ended inside the group.
    Eof,
}

/// The whitespace-separated values of one group, as `(byte offset, token)`, found in one pass that
/// also finds the group's end.
pub(crate) struct Tokens<'a> {
    bytes: &'a [u8],
    i: usize,
    end: End,
}

impl<'a> Iterator for Tokens<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        if self.end != End::Open {
            return None;
        }
        let b = self.bytes;
        let mut i = self.i;
        while i < b.len() && is_separator(b[i]) {
            i += 1;
        }
        if i == b.len() {
            self.end = End::Eof;
            return None;
        }
        match b[i] {
            b')' => {
                self.end = End::Closed(i);
                return None;
            }
            b'(' => {
                self.end = End::Nested(i);
                return None;
            }
            _ => {}
        }
        let start = i;
        while i < b.len() && !is_separator(b[i]) && b[i] != b')' && b[i] != b'(' {
            i += 1;
        }
        self.i = i;
        Some((start, &b[start..i]))
    }
}

/// Splits `(name v1 v2 …)(…)` groups, calling `group(name, name_offset, values)` for each; `values`
/// yields `(offset, token)`. Shared by the sensor and the action parser.
pub(crate) fn for_each_group(
    bytes: &[u8],
    mut group: impl FnMut(&[u8], usize, &mut Tokens<'_>) -> Result<(), ParseError>,
) -> Result<(), ParseError> {
    let n = bytes.len();
    let mut pos = 0;
    loop {
        while pos < n && is_separator(bytes[pos]) {
            pos += 1;
        }
        if pos == n {
            return Ok(());
        }
        if bytes[pos] != b'(' {
            return Err(ParseError::UnexpectedByte { offset: pos, found: bytes[pos], expected: "'('" });
        }
        let open = pos;
        pos += 1;
        let name_start = pos;
        while pos < n && !is_separator(bytes[pos]) && bytes[pos] != b')' && bytes[pos] != b'(' {
            pos += 1;
        }
        let name = &bytes[name_start..pos];
        if name.is_empty() {
            return Err(ParseError::EmptyName { offset: name_start });
        }
        let mut values = Tokens { bytes, i: pos, end: End::Open };
        let result = group(name, name_start, &mut values);
        // Structural errors come first; then the group's own (its values were all seen).
        for _ in values.by_ref() {}
        match values.end {
            End::Closed(close) => pos = close + 1,
            End::Nested(at) => {
                return Err(ParseError::UnexpectedByte { offset: at, found: b'(', expected: "')'" });
            }
            End::Eof | End::Open => {
                return Err(ParseError::Unterminated { name: lossy(name, 40), offset: open });
            }
        }
        result?;
    }
}

/// Parses a sensor message (with or without its NUL terminator) into [`Sensors`].
///
/// Groups may come in any order; unknown groups (e.g. vtorcs's `totalDistFromStart`) are skipped.
///
/// # Errors
/// A [`ParseError`] naming the field (and byte offset) that is malformed, has the wrong number of
/// values, is missing, or appears twice. Never panics.
pub fn parse_sensors(datagram: &[u8]) -> Result<Sensors, ParseError> {
    let bytes = payload(datagram);
    let mut s = Sensors::default();
    let mut seen = [false; FIELDS.len()];
    let mut vals = [0.0f32; OPPONENT_SENSORS];
    for_each_group(bytes, |name, name_offset, values| {
        let Some(fi) = field_index(name) else {
            return Ok(());
        };
        let (field, arity) = FIELDS[fi];
        if seen[fi] {
            return Err(ParseError::DuplicateField { field, offset: name_offset });
        }
        seen[fi] = true;
        let mut count = 0;
        let mut first_token: (usize, &[u8]) = (name_offset, &[]);
        for (offset, token) in values {
            if count < arity {
                vals[count] = parse_number(token, field, count, offset)?;
                if count == 0 {
                    first_token = (offset, token);
                }
            }
            count += 1;
        }
        if count != arity {
            return Err(ParseError::Arity { field, expected: arity, found: count });
        }
        let v = vals[0];
        match fi {
            0 => s.angle = v,
            1 => s.cur_lap_time = v,
            2 => s.damage = v,
            3 => s.dist_from_start = v,
            4 => s.dist_raced = v,
            5 => s.fuel = v,
            6 => s.gear = to_int(v, first_token.1, field, first_token.0)?,
            7 => s.last_lap_time = v,
            8 => s.opponents.copy_from_slice(&vals[..OPPONENT_SENSORS]),
            9 => s.race_pos = to_int(v, first_token.1, field, first_token.0)?,
            10 => s.rpm = v,
            11 => s.speed_x = v,
            12 => s.speed_y = v,
            13 => s.speed_z = v,
            14 => s.track.copy_from_slice(&vals[..TRACK_SENSORS]),
            15 => s.track_pos = v,
            16 => s.wheel_spin_vel.copy_from_slice(&vals[..WHEELS]),
            17 => s.z = v,
            _ => s.focus.copy_from_slice(&vals[..FOCUS_SENSORS]),
        }
        Ok(())
    })?;
    if let Some(missing) = seen.iter().position(|&x| !x) {
        return Err(ParseError::MissingField { field: FIELDS[missing].0 });
    }
    Ok(s)
}

fn push_group(out: &mut Vec<u8>, name: &str, values: &[f32]) {
    out.push(b'(');
    out.extend_from_slice(name.as_bytes());
    for &v in values {
        out.push(b' ');
        push_g(out, f64::from(v));
    }
    out.push(b')');
}

/// Appends `s` as the SCR server sends it: the 19 groups in the server's order, `%g` numbers,
/// integers for `gear` and `racePos`, and the NUL terminator.
pub fn push_sensors(out: &mut Vec<u8>, s: &Sensors) {
    push_group(out, "angle", &[s.angle]);
    push_group(out, "curLapTime", &[s.cur_lap_time]);
    push_group(out, "damage", &[s.damage]);
    push_group(out, "distFromStart", &[s.dist_from_start]);
    push_group(out, "distRaced", &[s.dist_raced]);
    push_group(out, "fuel", &[s.fuel]);
    out.extend_from_slice(b"(gear ");
    push_int(out, i64::from(s.gear));
    out.push(b')');
    push_group(out, "lastLapTime", &[s.last_lap_time]);
    push_group(out, "opponents", &s.opponents);
    out.extend_from_slice(b"(racePos ");
    push_int(out, i64::from(s.race_pos));
    out.push(b')');
    push_group(out, "rpm", &[s.rpm]);
    push_group(out, "speedX", &[s.speed_x]);
    push_group(out, "speedY", &[s.speed_y]);
    push_group(out, "speedZ", &[s.speed_z]);
    push_group(out, "track", &s.track);
    push_group(out, "trackPos", &[s.track_pos]);
    push_group(out, "wheelSpinVel", &s.wheel_spin_vel);
    push_group(out, "z", &[s.z]);
    push_group(out, "focus", &s.focus);
    out.push(0);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_number_path_equals_std_parse() {
        // A second implementation to compare with: core's `str::parse::<f32>`.
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut text = String::new();
        for i in 0..200_000 {
            x = rl_core::rng::splitmix64(x);
            let digits = (x % 9) as usize + 1;
            let int = (x >> 8) % 10u64.pow(digits as u32);
            let point = ((x >> 40) % (digits as u64 + 1)) as usize;
            text.clear();
            if i % 3 == 0 {
                text.push('-');
            }
            let s = format!("{int:0digits$}");
            text.push_str(&s[..digits - point]);
            if point > 0 {
                text.push('.');
                text.push_str(&s[digits - point..]);
            }
            if i % 5 == 0 {
                text.push_str(&format!("e{}", (x >> 50) as i32 % 12 - 6));
            }
            let want: f32 = text.parse().unwrap();
            let got = parse_number(text.as_bytes(), "x", 0, 0).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "{text}");
        }
        for bad in ["", "-", ".", "1e", "1e+", "--1", "1.2.3", "0x10", "inf", "NaN", "1e999"] {
            assert!(parse_number(bad.as_bytes(), "x", 0, 0).is_err(), "{bad}");
        }
        assert_eq!(parse_number(b".5", "x", 0, 0), Ok(0.5));
    }
}
