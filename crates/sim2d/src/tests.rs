//! Unit tests of crate-private pieces.

use super::*;

#[test]
fn public_types_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Sim2d>();
    check::<World>();
    check::<Layout>();
    check::<ValidSim2dConfig>();
    check::<Sim2dError>();
}

#[test]
fn wrap_angle_keeps_minus_pi_to_pi() {
    use std::f64::consts::PI;
    assert_eq!(geometry::wrap_angle(0.5), 0.5);
    assert!((geometry::wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    assert!((geometry::wrap_angle(-PI) - PI).abs() < 1e-15);
    assert_eq!(geometry::wrap_angle(PI), PI);
}

#[test]
fn sim2d_errors_convert_to_env_errors() {
    let e: rl_core::EnvError = Sim2dError::NoFreeStart { layout: "x".into(), tries: 3 }.into();
    assert!(matches!(e, rl_core::EnvError::Backend(_)));
    assert!(e.to_string().contains("no collision-free"));
}

#[cfg(feature = "render")]
#[test]
fn bundled_font_parses() {
    let bytes: &'static [u8] = assets::DEJAVU_SANS;
    assert!(plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, bytes).is_ok());
}
