//! Parser errors name the field; no bytes make it panic (property tests over random bytes and
//! mutated real messages).

use proptest::prelude::*;
use torcs_link::{
    Action, ParseError, Sensors, parse_action, parse_sensors, parse_server_message, push_sensors,
};

const REAL: &str = "(angle 3.01992e-07)(curLapTime -0.982)(damage 0)(distFromStart 6351.65)(distRaced 0)(fuel 94)(gear 0)(lastLapTime 0)(opponents 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200 200)(racePos 1)(rpm 942.478)(speedX 0)(speedY 0)(speedZ -2.54862e-05)(track 3.99999 4.1411 4.6188 5.65685 7.99999 11.6952 15.4548 23.0351 45.8949 200 91.7895 46.0701 30.9096 23.3904 16 11.3137 9.23761 8.28222 8.00001)(trackPos 0.333334)(wheelSpinVel 0 0 0 0)(z 0.345258)(focus -1 -1 -1 -1 -1)";

fn with_nul(s: &str) -> Vec<u8> {
    let mut v = s.as_bytes().to_vec();
    v.push(0);
    v
}

#[test]
fn wrong_arity_names_the_field() {
    let bad = REAL.replace("(wheelSpinVel 0 0 0 0)", "(wheelSpinVel 0 0 0)");
    assert_eq!(
        parse_sensors(&with_nul(&bad)),
        Err(ParseError::Arity { field: "wheelSpinVel", expected: 4, found: 3 })
    );
    let bad = REAL.replace("(angle 3.01992e-07)", "(angle 1 2)");
    assert_eq!(
        parse_sensors(bad.as_bytes()),
        Err(ParseError::Arity { field: "angle", expected: 1, found: 2 })
    );
}

#[test]
fn missing_field_is_named() {
    let bad = REAL.replace("(rpm 942.478)", "");
    assert_eq!(parse_sensors(bad.as_bytes()), Err(ParseError::MissingField { field: "rpm" }));
}

#[test]
fn bad_number_names_field_index_and_offset() {
    let bad = REAL.replace("11.6952", "11.6x52");
    let offset = bad.find("11.6x52").unwrap();
    assert_eq!(
        parse_sensors(bad.as_bytes()),
        Err(ParseError::BadNumber { field: "track", index: 5, offset, text: "11.6x52".into() })
    );
    let bad = REAL.replace("(fuel 94)", "(fuel nan)");
    assert!(matches!(parse_sensors(bad.as_bytes()), Err(ParseError::BadNumber { field: "fuel", .. })));
    let bad = REAL.replace("(gear 0)", "(gear 1.5)");
    assert!(matches!(parse_sensors(bad.as_bytes()), Err(ParseError::BadNumber { field: "gear", .. })));
}

#[test]
fn structure_errors_carry_offsets() {
    let bad = format!("{REAL}x");
    assert_eq!(
        parse_sensors(bad.as_bytes()),
        Err(ParseError::UnexpectedByte { offset: REAL.len(), found: b'x', expected: "'('" })
    );
    let bad = &REAL[..REAL.len() - 1];
    let open = REAL.rfind('(').unwrap();
    assert_eq!(
        parse_sensors(bad.as_bytes()),
        Err(ParseError::Unterminated { name: "focus".into(), offset: open })
    );
    let bad = format!("{REAL}(z 1)");
    assert!(matches!(parse_sensors(bad.as_bytes()), Err(ParseError::DuplicateField { field: "z", .. })));
    assert_eq!(parse_sensors(b"()"), Err(ParseError::EmptyName { offset: 1 }));
    assert_eq!(parse_sensors(b"\0"), Err(ParseError::MissingField { field: "angle" }));
}

#[test]
fn unknown_fields_and_order_do_not_matter() {
    let moved = REAL.replace("(angle 3.01992e-07)", "") + "(angle 3.01992e-07)(newSensor 1 2 3)";
    let a = parse_sensors(moved.as_bytes()).unwrap();
    let b = parse_sensors(REAL.as_bytes()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn action_parser_errors() {
    assert_eq!(parse_action(b"(accel 1)(brake 0)(gear 1)"), Err(ParseError::MissingField { field: "steer" }));
    assert!(matches!(
        parse_action(b"(accel 1)(brake 0)(gear 1)(steer 0)(meta 2)"),
        Err(ParseError::BadNumber { field: "meta", .. })
    ));
    let a = parse_action(b"(accel 1)(brake 0)(gear 1)(steer -0.5)").unwrap();
    assert_eq!(a, Action { accel: 1.0, gear: 1, steer: -0.5, ..Action::default() });
}

fn finite() -> impl Strategy<Value = f32> {
    prop_oneof![-1.0e6f32..1.0e6, -1.0f32..1.0, Just(0.0), Just(-1.0), Just(200.0)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..700)) {
        let _ = parse_server_message(&bytes);
        let _ = parse_action(&bytes);
        let _ = torcs_link::parse_init(&bytes, "SCR");
    }

    #[test]
    fn paren_soup_never_panics(bytes in proptest::collection::vec(
        prop_oneof![Just(b'('), Just(b')'), Just(b' '), Just(b'1'), Just(b'e'), Just(b'-'), Just(b'.'), Just(0u8), Just(b'z')],
        0..300)) {
        let _ = parse_server_message(&bytes);
        let _ = parse_action(&bytes);
    }

    #[test]
    fn mutated_real_messages_never_panic(
        edits in proptest::collection::vec((0usize..REAL.len() + 1, any::<u8>(), 0u8..3), 1..8)
    ) {
        let mut msg = REAL.as_bytes().to_vec();
        for (pos, byte, kind) in edits {
            let pos = pos.min(msg.len());
            match kind {
                0 if pos < msg.len() => msg[pos] = byte,
                1 => msg.insert(pos, byte),
                _ if pos < msg.len() => { msg.remove(pos); }
                _ => {}
            }
        }
        let _ = parse_server_message(&msg);
    }

    #[test]
    fn formatting_is_idempotent_through_the_parser(
        v in proptest::collection::vec(finite(), 80), gear in -1i32..7
    ) {
        let mut s = Sensors { gear, ..Sensors::default() };
        s.angle = v[0]; s.cur_lap_time = v[1]; s.damage = v[2]; s.dist_from_start = v[3];
        s.dist_raced = v[4]; s.fuel = v[5]; s.last_lap_time = v[6]; s.rpm = v[7];
        s.speed_x = v[8]; s.speed_y = v[9]; s.speed_z = v[10]; s.track_pos = v[11]; s.z = v[12];
        s.opponents.copy_from_slice(&v[13..49]);
        s.track.copy_from_slice(&v[49..68]);
        s.wheel_spin_vel.copy_from_slice(&v[68..72]);
        s.focus.copy_from_slice(&v[72..77]);
        let mut once = Vec::new();
        push_sensors(&mut once, &s);
        let parsed = parse_sensors(&once).unwrap();
        let mut twice = Vec::new();
        push_sensors(&mut twice, &parsed);
        prop_assert_eq!(once, twice);
        // %g keeps 6 significant digits: relative error below 5e-6.
        prop_assert!((parsed.rpm - s.rpm).abs() <= 5e-6 * s.rpm.abs() + f32::MIN_POSITIVE);
    }
}
