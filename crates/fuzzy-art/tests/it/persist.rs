//! serde save/load and `Persist` round trips.

#[cfg(feature = "rl")]
use fuzzy_art::prelude::{Clusterer, Persist};
use fuzzy_art::{FuzzyArt, FuzzyArtParams};

use crate::reference::inputs;

fn trained_f32(seed: u64, n: usize) -> (FuzzyArt<f32>, Vec<f32>) {
    let d = 5;
    let data: Vec<f32> = inputs(seed, 2 * n, d).into_iter().map(|v| v as f32).collect();
    let p = FuzzyArtParams::<f32>::default().vigilance(0.85).learning_rate(0.5);
    let mut art = FuzzyArt::new(p.check().unwrap(), d).unwrap();
    art.fit(&data[..n * d], 1).unwrap();
    (art, data[n * d..].to_vec())
}

fn bits(a: &FuzzyArt<f32>) -> Vec<Vec<u32>> {
    a.prototypes().iter().map(|p| p.iter().map(|v| v.to_bits()).collect()).collect()
}

#[test]
fn serde_round_trip_gives_identical_labels() {
    let (art, rest) = trained_f32(31, 800);
    for text in [serde_json::to_string(&art).unwrap(), toml::to_string(&art).unwrap()] {
        let back: FuzzyArt<f32> = if text.starts_with('{') {
            serde_json::from_str(&text).unwrap()
        } else {
            toml::from_str(&text).unwrap()
        };
        assert_eq!(bits(&back), bits(&art));
        assert_eq!(back.params(), art.params());
        assert_eq!(back.labels(&rest).unwrap(), art.labels(&rest).unwrap());
        let (mut a, mut b) = (art.clone(), back);
        assert_eq!(a.fit(&rest, 1).unwrap(), b.fit(&rest, 1).unwrap());
        assert_eq!(bits(&a), bits(&b));
    }
    // f64 through JSON.
    let data = inputs(32, 500, 3);
    let mut a = FuzzyArt::<f64>::new(FuzzyArtParams::default().check().unwrap(), 3).unwrap();
    a.fit(&data, 1).unwrap();
    let b: FuzzyArt<f64> = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
    assert_eq!(a.prototypes(), b.prototypes());
}

/// A model whose clamp count is 3: x = (0, 0, 0.07) in f32 matches its own category at 1 + 1 ulp
/// (see `hand.rs`), once per presentation after the first.
fn clamped_f32() -> FuzzyArt<f32> {
    let mut a = FuzzyArt::new(FuzzyArtParams::<f32>::default().check().unwrap(), 3).unwrap();
    a.fit(&[0.0, 0.0, 0.07].repeat(4), 1).unwrap();
    assert_eq!(a.match_clamped(), 3);
    a
}

#[test]
fn serde_format_2_keeps_the_clamp_count_and_format_1_still_loads() {
    let a = clamped_f32();
    let json = serde_json::to_value(&a).unwrap();
    assert_eq!(json["format_version"], 2);
    assert_eq!(json["match_clamped"], 3);
    let back: FuzzyArt<f32> = serde_json::from_value(json).unwrap();
    assert_eq!((back.match_clamped(), bits(&back)), (3, bits(&a)));
    let back: FuzzyArt<f32> = toml::from_str(&toml::to_string(&a).unwrap()).unwrap();
    assert_eq!(back.match_clamped(), 3);
    // Version 1: no match_clamped field, count 0.
    let v1 = r#"{"format_version":1,"params":{},"input_dim":1,"weights":[[0.25,0.75]]}"#;
    let old: FuzzyArt<f32> = serde_json::from_str(v1).unwrap();
    assert_eq!((old.match_clamped(), old.prototypes()), (0, vec![vec![0.25, 0.75]]));
}

#[test]
fn serde_rejects_bad_models() {
    let bad = [
        r#"{"format_version":3,"params":{},"input_dim":1,"match_clamped":0,"weights":[]}"#,
        r#"{"format_version":2,"params":{},"input_dim":1,"weights":[]}"#,
        r#"{"format_version":1,"params":{},"input_dim":1,"match_clamped":0,"weights":[]}"#,
        r#"{"format_version":1,"params":{"vigilance":2.0},"input_dim":1,"weights":[]}"#,
        r#"{"format_version":1,"params":{},"input_dim":1,"weights":[[0.5]]}"#,
        r#"{"format_version":1,"params":{},"input_dim":1,"weights":[[0.5,1.5]]}"#,
        r#"{"format_version":1,"params":{},"input_dim":0,"weights":[]}"#,
        r#"{"format_version":1,"params":{},"input_dim":1,"weights":[],"extra":1}"#,
    ];
    for text in bad {
        assert!(serde_json::from_str::<FuzzyArt<f32>>(text).is_err(), "{text}");
    }
}

#[cfg(feature = "rl")]
#[test]
fn persist_round_trip_continues_bit_identically() {
    let (mut art, rest) = trained_f32(41, 1000);
    let mut state = Vec::new();
    art.save_state(&mut state).unwrap();
    let p = FuzzyArtParams::<f32>::default().vigilance(0.85).learning_rate(0.5);
    let mut restored = FuzzyArt::new(p.check().unwrap(), 5).unwrap();
    restored.load_state(&mut state.as_slice()).unwrap();
    assert_eq!(bits(&restored), bits(&art));
    let mut boxed: Box<dyn Clusterer> = Box::new(restored);
    for x in rest.chunks_exact(5) {
        let a = Clusterer::learn(&mut art, x).unwrap();
        let b = boxed.learn(x).unwrap();
        assert_eq!(a, b);
    }
    let mut w1 = vec![0.0; 10];
    let mut w2 = vec![0.0; 10];
    for j in 0..art.n_categories() {
        Clusterer::write_prototype(&art, j, &mut w1).unwrap();
        boxed.write_prototype(j, &mut w2).unwrap();
        assert_eq!(
            w1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            w2.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
    // A network configured differently refuses the state.
    let other = FuzzyArtParams::<f32>::default().vigilance(0.8).check().unwrap();
    let mut wrong = FuzzyArt::new(other, 5).unwrap();
    assert!(wrong.load_state(&mut state.as_slice()).is_err());
    let mut wrong_dim = FuzzyArt::new(p.check().unwrap(), 4).unwrap();
    assert!(wrong_dim.load_state(&mut state.as_slice()).is_err());
    assert!(wrong_dim.load_state(&mut &state[..state.len() - 3]).is_err(), "truncated state");
}

#[cfg(feature = "rl")]
#[test]
fn clusterer_errors_map_to_rl_core() {
    let mut art: Box<dyn Clusterer> =
        Box::new(FuzzyArt::<f32>::new(FuzzyArtParams::default().check().unwrap(), 2).unwrap());
    assert!(matches!(art.classify(&[0.5, 0.5]), Err(fuzzy_art::rl_core::ClusterError::Empty)));
    assert!(matches!(
        art.learn(&[0.5, 2.0]),
        Err(fuzzy_art::rl_core::ClusterError::InputOutOfRange { index: 1, value }) if value == 2.0
    ));
    assert!(matches!(
        art.learn(&[0.5]),
        Err(fuzzy_art::rl_core::ClusterError::Length(fuzzy_art::rl_core::LengthError {
            got: 1,
            expected: 2,
            ..
        }))
    ));
    let r = art.learn(&[0.25, 0.5]).unwrap();
    assert_eq!((r.category, r.created, r.resonant, r.match_value), (0, true, true, 1.0));
    assert_eq!((art.input_dim(), art.state_dim(), art.n_categories()), (2, 4, 1));
    let mut out = [0.0; 4];
    art.encode(&[0.25, 0.5], &mut out).unwrap();
    assert_eq!(out, [0.25, 0.5, 0.75, 0.5]);
    assert!(matches!(
        art.write_prototype(1, &mut out),
        Err(fuzzy_art::rl_core::ClusterError::UnknownCategory { .. })
    ));
}

#[cfg(feature = "rl")]
#[test]
fn persist_keeps_the_clamp_count_and_reads_version_1() {
    use fuzzy_art::rl_core::persist::{write_f32s, write_header, write_u64, write_value};
    let a = clamped_f32();
    let mut state = Vec::new();
    a.save_state(&mut state).unwrap();
    assert_eq!(&state[..12], b"FUZZYART\x02\0\0\0", "tag and version 2");
    let p = FuzzyArtParams::<f32>::default();
    let mut b = FuzzyArt::new(p.check().unwrap(), 3).unwrap();
    b.load_state(&mut state.as_slice()).unwrap();
    assert_eq!((b.match_clamped(), bits(&b)), (3, bits(&a)));
    // A version-1 state, written field by field as version 1 did (no clamp count): loads, count 0.
    let mut v1 = Vec::new();
    write_header(&mut v1, b"FUZZYART", 1).unwrap();
    write_value(&mut v1, &p).unwrap();
    write_u64(&mut v1, 3).unwrap();
    write_u64(&mut v1, 1).unwrap();
    write_f32s(&mut v1, &[0.0, 0.0, 0.5, 1.0, 1.0, 0.5]).unwrap();
    b.load_state(&mut v1.as_slice()).unwrap();
    assert_eq!((b.match_clamped(), b.prototypes()), (0, vec![vec![0.0, 0.0, 0.5, 1.0, 1.0, 0.5]]));
    let mut v3 = state.clone();
    v3[8] = 3;
    let e = b.load_state(&mut v3.as_slice()).unwrap_err().to_string();
    assert!(e.contains("format version 3"), "{e}");
}
