use super::*;
use rl_core::{Persist, Resonance};

fn res(p: f32) -> Resonance {
    Resonance { category: 3, match_value: p, created: false, resonant: true }
}

/// Hand-worked example (all values dyadic, so exact in f32 and f64):
/// x = (0.25, 0.75) → I = (0.25, 0.75, 0.75, 0.25); prototype after learning w_J = (0.25, 0.5, 0.75, 0);
/// I − w_J = (0, 0.25, 0, 0.25) → C = √0.125 = 0.353553390593…; P_J = 0.75.
const I: [f32; 4] = [0.25, 0.75, 0.75, 0.25];
const W: [f32; 4] = [0.25, 0.5, 0.75, 0.0];
const C: f64 = 0.353_553_390_593_273_8;

fn paper() -> PrototypeCuriosity {
    PrototypeCuriosity::new(CuriosityParams::default().check().unwrap())
}

fn input(external: f64, p: f32) -> ShapeInput<'static> {
    ShapeInput { external, resonance: res(p), encoded: &I, prototype: &W }
}

#[test]
fn distance_is_euclidean() {
    assert!((curiosity_distance(&I, &W).unwrap() - C).abs() < 1e-15);
    assert_eq!(curiosity_distance(&I, &I).unwrap(), 0.0);
}

#[test]
fn eq14_collision_step() {
    // Eq. 14, collision: r_ext = 0 → r = (1 − P_J)·C = 0.25 × 0.353553… = 0.088388347648…
    let s = paper().shape(input(0.0, 0.75)).unwrap();
    assert!((s.reward - 0.088_388_347_648_318_44).abs() < 1e-12, "{}", s.reward);
    assert_eq!((s.eta, s.xi), (0.75, 0.25));
    assert!((s.raw_curiosity - C).abs() < 1e-15);
}

#[test]
fn eq14_free_step() {
    // Eq. 14, no collision: r_ext = 1 → r = P_J + (1 − P_J)·C = 0.75 + 0.088388… = 0.838388347648…
    let s = paper().shape(input(1.0, 0.75)).unwrap();
    assert!((s.reward - 0.838_388_347_648_318_4).abs() < 1e-12, "{}", s.reward);
}

#[test]
fn eq16_terminal_minus_one() {
    // Eq. 16's first case: r_ext = −1 → r = −P_J + (1 − P_J)·C = −0.75 + 0.088388… = −0.661611652351…
    let s = paper().shape(input(-1.0, 0.75)).unwrap();
    assert!((s.reward + 0.661_611_652_351_681_6).abs() < 1e-12, "{}", s.reward);
    // Second case with a speed reward of 120: 0.75·120 + 0.25·C.
    let s = paper().shape(input(120.0, 0.75)).unwrap();
    assert!((s.reward - (90.0 + 0.088_388_347_648_318_44)).abs() < 1e-10);
}

#[test]
fn new_category_gives_external_reward() {
    // A freshly committed category has w_J = I and P_J = 1: C = 0 and r = r_ext.
    let mut sh = paper();
    let s = sh.shape(ShapeInput { external: 1.0, resonance: res(1.0), encoded: &I, prototype: &I }).unwrap();
    assert_eq!(s.reward, 1.0);
    assert_eq!(s.curiosity, 0.0);
}

#[test]
fn fixed_weights() {
    let p = CuriosityParams::default().weights(Weights::Fixed { eta: 1.0, xi: 0.5 }).check().unwrap();
    let s = PrototypeCuriosity::new(p).shape(input(1.0, 0.75)).unwrap();
    // 1·1 + 0.5·C, P_J ignored.
    assert!((s.reward - (1.0 + 0.5 * C)).abs() < 1e-15);
}

#[test]
fn normaliser_divides_by_running_rms() {
    let p = CuriosityParams::default().normalise(true).epsilon(1e-8).check().unwrap();
    let mut sh = PrototypeCuriosity::new(p);
    let a = [3.0f32, 0.0];
    let b = [4.0f32, 0.0];
    let z = [0.0f32, 0.0];
    let fixed = |e| ShapeInput { external: 0.0, resonance: res(0.0), encoded: e, prototype: &z };
    // C = 3: RMS = 3 → 3 / (3 + 1e-8).
    let s1 = sh.shape(fixed(&a)).unwrap();
    assert!((s1.curiosity - 3.0 / (3.0 + 1e-8)).abs() < 1e-15);
    // Save here, continue, and compare with a restored copy.
    let mut buf = Vec::new();
    sh.save_state(&mut buf).unwrap();
    // C = 4: RMS = √((9 + 16) / 2) = √12.5 = 3.5355339… → 4 / 3.5355339 = 1.1313708…
    let s2 = sh.shape(fixed(&b)).unwrap();
    assert!((s2.curiosity - 4.0 / (12.5f64.sqrt() + 1e-8)).abs() < 1e-12);
    assert!((s2.reward - s2.curiosity).abs() < 1e-15, "P_J = 0 → ξ = 1, η = 0");
    let mut restored = PrototypeCuriosity::new(CuriosityParams::default().normalise(true).check().unwrap());
    restored.load_state(&mut buf.as_slice()).unwrap();
    assert_eq!(restored.count(), 1);
    assert_eq!(restored.shape(fixed(&b)).unwrap(), s2);
}

#[test]
fn bad_inputs_are_errors() {
    let mut sh = paper();
    let short = [0.0f32; 3];
    assert_eq!(
        sh.shape(ShapeInput { external: 1.0, resonance: res(0.5), encoded: &I, prototype: &short }),
        Err(CuriosityError::Length(rl_core::LengthError { what: "prototype", got: 3, expected: 4 }))
    );
    assert_eq!(sh.shape(input(1.0, 1.5)), Err(CuriosityError::MatchOutOfRange { value: 1.5 }));
    assert_eq!(sh.shape(input(1.0, -0.25)), Err(CuriosityError::MatchOutOfRange { value: -0.25 }));
    assert!(matches!(
        sh.shape(input(1.0, f32::NAN)),
        Err(CuriosityError::MatchOutOfRange { value }) if value.is_nan()
    ));
    assert_eq!(
        sh.shape(input(1.0, f32::INFINITY)),
        Err(CuriosityError::MatchOutOfRange { value: f64::INFINITY })
    );
    let msg = sh.shape(input(1.0, 1.5)).unwrap_err().to_string();
    assert!(msg.contains("P_J = 1.5") && msg.contains("outside [0, 1]"), "{msg}");
    assert_eq!(sh.count(), 0, "refused steps are not counted");
    assert!(matches!(
        sh.shape(input(f64::NAN, 0.5)),
        Err(CuriosityError::NonFinite(rl_core::NonFiniteError { what: "external reward", .. }))
    ));
    let nan = [f32::NAN, 0.0, 0.0, 0.0];
    assert!(matches!(
        sh.shape(ShapeInput { external: 1.0, resonance: res(0.5), encoded: &I, prototype: &nan }),
        Err(CuriosityError::NonFinite(rl_core::NonFiniteError { what: "prototype", index: 0, .. }))
    ));
}

#[test]
fn params_error_non_finite_weight() {
    let e = CuriosityParams::default().weights(Weights::Fixed { eta: 1.0, xi: f64::INFINITY }).check();
    assert_eq!(e, Err(ParamsError::NonFiniteWeight { field: "xi", value: f64::INFINITY }));
}

#[test]
fn params_error_epsilon() {
    assert_eq!(CuriosityParams::default().epsilon(0.0).check(), Err(ParamsError::Epsilon { value: 0.0 }));
    assert!(CuriosityParams::default().epsilon(f64::NAN).check().is_err());
}

#[test]
fn toml_shape() {
    let p: CuriosityParams =
        toml::from_str("weights = { fixed = { eta = 1.0, xi = 0.2 } }\nnormalise = true").unwrap();
    assert_eq!(p.weights, Weights::Fixed { eta: 1.0, xi: 0.2 });
    assert!(p.normalise);
    let p: CuriosityParams = toml::from_str("weights = \"match\"").unwrap();
    assert_eq!(p, CuriosityParams::default());
    assert!(toml::from_str::<CuriosityParams>("wieghts = \"match\"").is_err());
}

#[test]
fn load_rejects_foreign_bytes() {
    let mut sh = paper();
    assert!(sh.load_state(&mut &b"NOTCURIOxxxx"[..]).is_err());
}

#[test]
fn send_sync() {
    fn is<T: Send + Sync>() {}
    is::<PrototypeCuriosity>();
    is::<CuriosityParams>();
    let _boxed: Box<dyn RewardShaper> = Box::new(paper());
}

#[test]
fn match_one_ulp_above_one_is_an_error_and_the_bounds_are_accepted() {
    // No tolerance: 1 + 1 ulp is outside [0, 1] (Fuzzy ART reports min(M, 1) itself, counted).
    let above = f32::from_bits(1.0f32.to_bits() + 1);
    assert_eq!(
        paper().shape(input(1.0, above)),
        Err(CuriosityError::MatchOutOfRange { value: f64::from(above) })
    );
    let below = f32::from_bits(0.0f32.to_bits() | 0x8000_0001); // the smallest negative f32
    assert!(matches!(paper().shape(input(1.0, below)), Err(CuriosityError::MatchOutOfRange { .. })));
    // P_J = 1: η = 1, ξ = 0, r = r_ext exactly; P_J = 0: η = 0, ξ = 1, r = C.
    let out = paper().shape(input(1.0, 1.0)).unwrap();
    assert_eq!((out.eta, out.xi, out.reward), (1.0, 0.0, 1.0));
    let out = paper().shape(input(1.0, 0.0)).unwrap();
    assert_eq!((out.eta, out.xi, out.reward), (0.0, 1.0, out.raw_curiosity));
    assert!((out.reward - C).abs() < 1e-15);
}

#[test]
fn prelude_brings_the_traits() {
    use crate::prelude::*;
    let mut sh = PrototypeCuriosity::new(CuriosityParams::default().check().unwrap());
    let r = Resonance { category: 0, match_value: 0.75, created: false, resonant: true };
    let i: [Real; 4] = I;
    sh.shape(ShapeInput { external: 0.0, resonance: r, encoded: &i, prototype: &W }).unwrap();
    let mut state = Vec::new();
    sh.save_state(&mut state).unwrap();
    let mut back = PrototypeCuriosity::new(CuriosityParams::default().check().unwrap());
    back.load_state(&mut state.as_slice()).unwrap();
    assert_eq!(back.count(), 1);
}
