//! Unit tests: parameters, text parsing into the model's float type, the match threshold.

use std::num::NonZeroUsize;

use crate::art::match_threshold;
use crate::float::private::Sealed;
use crate::{FuzzyArt, FuzzyArtParams, ParamsError};

#[test]
fn defaults_are_the_paper_values() {
    let p = FuzzyArtParams::<f64>::default();
    assert_eq!((p.vigilance, p.choice, p.learning_rate, p.max_categories), (0.9, 0.001, 1.0, None));
    let p = FuzzyArtParams::<f32>::default();
    assert_eq!((p.vigilance, p.choice, p.learning_rate), (0.9f32, 0.001f32, 1.0f32));
    assert!(p.check().is_ok());
}

#[test]
fn vigilance_out_of_range_is_its_own_error() {
    for v in [-0.1, 1.5, f64::INFINITY] {
        assert_eq!(
            FuzzyArtParams::<f64>::default().vigilance(v).check().unwrap_err(),
            ParamsError::Vigilance { value: v }
        );
    }
    assert!(FuzzyArtParams::<f64>::default().vigilance(0.0).check().is_ok());
    assert!(FuzzyArtParams::<f64>::default().vigilance(1.0).check().is_ok());
}

#[test]
fn choice_not_positive_is_its_own_error() {
    for v in [0.0, -0.001, f64::INFINITY] {
        assert_eq!(
            FuzzyArtParams::<f64>::default().choice(v).check().unwrap_err(),
            ParamsError::Choice { value: v }
        );
    }
}

#[test]
fn learning_rate_out_of_range_is_its_own_error() {
    for v in [0.0, -0.5, 1.0000001, f64::NEG_INFINITY] {
        assert_eq!(
            FuzzyArtParams::<f64>::default().learning_rate(v).check().unwrap_err(),
            ParamsError::LearningRate { value: v }
        );
    }
    assert!(FuzzyArtParams::<f64>::default().learning_rate(1.0).check().is_ok());
}

#[test]
fn nan_in_any_field_is_its_own_error() {
    let p = FuzzyArtParams::<f32>::default();
    assert_eq!(p.vigilance(f32::NAN).check().unwrap_err(), ParamsError::NotANumber { field: "vigilance" });
    assert_eq!(p.choice(f32::NAN).check().unwrap_err(), ParamsError::NotANumber { field: "choice" });
    assert_eq!(
        p.learning_rate(f32::NAN).check().unwrap_err(),
        ParamsError::NotANumber { field: "learning_rate" }
    );
    let msg = p.vigilance(2.0).check().unwrap_err().to_string();
    assert!(msg.contains("vigilance") && msg.contains("[0, 1]") && msg.contains('2'), "{msg}");
}

#[test]
fn toml_parses_straight_into_f32() {
    let p: FuzzyArtParams<f32> =
        toml::from_str("vigilance = 0.9\nchoice = 0.01\nlearning_rate = 0.5").unwrap();
    assert_eq!(p.vigilance.to_bits(), "0.9".parse::<f32>().unwrap().to_bits());
    assert_eq!(p.choice.to_bits(), "0.01".parse::<f32>().unwrap().to_bits());
    assert_eq!(p.learning_rate, 0.5);
    // A literal where parsing to f64 and then rounding to f32 (serde's default) is off by one ulp:
    // f64("0.66043820977211") is exactly an f32 midpoint, and ties-to-even goes the wrong way.
    let text = "0.66043820977211";
    let direct: f32 = text.parse().unwrap();
    let via_f64 = text.parse::<f64>().unwrap() as f32;
    assert_ne!(direct, via_f64, "the test literal must be a double-rounding case");
    let p: FuzzyArtParams<f32> = toml::from_str(&format!("vigilance = {text}")).unwrap();
    assert_eq!(p.vigilance.to_bits(), direct.to_bits());
    // f64 fields take the f64 nearest the text; integers are accepted.
    let p: FuzzyArtParams<f64> = toml::from_str(&format!("vigilance = 1\nchoice = {text}")).unwrap();
    assert_eq!((p.vigilance, p.choice), (1.0, text.parse::<f64>().unwrap()));
}

#[test]
fn toml_rejects_unknown_keys_and_fills_defaults() {
    assert!(toml::from_str::<FuzzyArtParams<f32>>("vigilence = 0.9").is_err());
    let p: FuzzyArtParams<f32> = toml::from_str("max_categories = 7").unwrap();
    assert_eq!(p.max_categories, NonZeroUsize::new(7));
    assert_eq!(p.vigilance, 0.9);
    assert!(toml::from_str::<FuzzyArtParams<f32>>("max_categories = 0").is_err());
}

#[test]
fn json_round_trips_params_exactly() {
    let p = FuzzyArtParams::<f32>::default().vigilance(0.66043823).choice(1e-7);
    let back: FuzzyArtParams<f32> = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);
}

/// The threshold θ must make `num >= θ` identical to `num / d >= ρ` for every float `num`.
fn threshold_is_exact<F: crate::Float>(rho: F, d: usize, probes: impl Iterator<Item = F>) {
    let dim = F::from_usize(d);
    let theta = match_threshold(rho, dim);
    assert!(theta / dim >= rho);
    if theta > F::ZERO {
        assert!(theta.next_below() / dim < rho, "θ is the smallest passing value");
    }
    for num in probes {
        assert_eq!(num >= theta, num / dim >= rho, "num {num} rho {rho} d {d}");
    }
}

#[test]
fn match_threshold_is_exact_near_the_boundary() {
    for d in [1usize, 2, 3, 5, 7, 10, 29] {
        for rho in ["0", "0.1", "0.3", "0.5", "0.7", "0.75", "0.9", "0.95", "0.99", "1"] {
            let r64 = f64::parse_decimal(rho);
            let c64 = r64 * d as f64;
            let mut probes = vec![c64];
            let (mut lo, mut hi) = (c64, c64);
            for _ in 0..64 {
                if lo > 0.0 {
                    lo = lo.next_below();
                }
                hi = hi.next_above();
                probes.extend([lo, hi]);
            }
            threshold_is_exact(r64, d, probes.into_iter());
            let r32 = f32::parse_decimal(rho);
            let c32 = r32 * d as f32;
            let mut probes = vec![c32];
            let (mut lo, mut hi) = (c32, c32);
            for _ in 0..64 {
                if lo > 0.0 {
                    lo = lo.next_below();
                }
                hi = hi.next_above();
                probes.extend([lo, hi]);
            }
            threshold_is_exact(r32, d, probes.into_iter());
        }
    }
}

#[test]
fn zero_input_dim_is_an_error() {
    let p = FuzzyArtParams::<f32>::default().check().unwrap();
    assert_eq!(FuzzyArt::new(p, 0).unwrap_err(), crate::FuzzyArtError::ZeroInputDim);
}

#[test]
fn types_are_send_and_sync() {
    fn is<T: Send + Sync>() {}
    is::<FuzzyArt<f32>>();
    is::<FuzzyArt<f64>>();
    is::<FuzzyArtParams<f32>>();
    is::<crate::FuzzyArtError>();
}

/// The SIMD path and pulp's scalar fallback give bit-identical labels and weights.
fn simd_equals_scalar<F: crate::Float>(of: impl Fn(f64) -> F, bits: impl Fn(F) -> u64) {
    use rand::RngExt;
    let d = 5;
    let p = FuzzyArtParams::<F>::default().vigilance(of(0.93)).learning_rate(of(0.5)).check().unwrap();
    let mut simd = FuzzyArt::new(p, d).unwrap();
    let mut scalar = FuzzyArt::new(p, d).unwrap();
    scalar.arch = pulp::Arch::Scalar;
    let mut rng = rl_core::rng::stream(3, "fuzzy-art.simd-vs-scalar");
    for _ in 0..4000 {
        let x: Vec<F> = (0..d)
            .map(|_| {
                if rng.random::<bool>() {
                    of(rng.random::<f64>())
                } else {
                    of(f64::from(rng.random_range(0..=4u32)) / 4.0)
                }
            })
            .collect();
        assert_eq!(simd.learn(&x).unwrap(), scalar.learn(&x).unwrap());
        assert_eq!(simd.classify(&x).unwrap(), scalar.classify(&x).unwrap());
    }
    assert!(simd.n_categories() > 100, "enough categories for full blocks");
    let a: Vec<u64> = simd.prototypes().concat().into_iter().map(&bits).collect();
    let b: Vec<u64> = scalar.prototypes().concat().into_iter().map(&bits).collect();
    assert_eq!(a, b);
}

#[test]
fn simd_path_equals_scalar_fallback() {
    simd_equals_scalar::<f32>(|v| v as f32, |v| u64::from(v.to_bits()));
    simd_equals_scalar::<f64>(|v| v, f64::to_bits);
}

mod equations;
