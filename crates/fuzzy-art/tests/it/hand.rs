//! Hand-worked cases (all values dyadic, so every sum below is exact; α = 0.001 unless stated).

use std::num::NonZeroUsize;

use fuzzy_art::{FuzzyArt, FuzzyArtError, FuzzyArtParams};

fn art(rho: f64, beta: f64, d: usize) -> FuzzyArt<f64> {
    FuzzyArt::new(FuzzyArtParams::default().vigilance(rho).learning_rate(beta).check().unwrap(), d).unwrap()
}

/// A model with given prototypes, through the serde format.
fn with_weights(rho: f64, d: usize, w: &[&[f64]]) -> FuzzyArt<f64> {
    let json = serde_json::json!({
        "format_version": 1,
        "params": { "vigilance": rho, "choice": 0.001, "learning_rate": 1.0 },
        "input_dim": d,
        "weights": w,
    });
    serde_json::from_value(json).unwrap()
}

#[test]
fn tie_goes_to_the_lower_index() {
    // ρ = 0.6. x = 0.25 → w0 = (0.25, 0.75). x = 0.75: |I∧w0| = 0.25 + 0.25 = 0.5, M = 0.5 < 0.6 → w1.
    // x = 0.5: I = (0.5, 0.5); |I∧w0| = 0.25 + 0.5 = 0.75 = |I∧w1|, |w0| = |w1| = 1 → T0 = T1; M = 0.75.
    let mut a = art(0.6, 1.0, 1);
    assert_eq!(a.learn(&[0.25]).unwrap().category, 0);
    assert!(a.learn(&[0.75]).unwrap().created);
    let r = a.learn(&[0.5]).unwrap();
    assert_eq!((r.category, r.match_value, r.created, r.resonant), (0, 0.75, false, true));
    assert_eq!(a.prototypes()[0], vec![0.25, 0.5], "w0 ← I ∧ w0");
}

#[test]
fn match_exactly_equal_to_rho_resonates() {
    // d = 1, ρ = 0.5: after w0 = (0.25, 0.75), x = 0.75 gives M = 0.5 = ρ exactly.
    let mut a = art(0.5, 1.0, 1);
    a.learn(&[0.25]).unwrap();
    let r = a.learn(&[0.75]).unwrap();
    assert_eq!((r.category, r.match_value, r.created), (0, 0.5, false));
    // d = 5, ρ = 0.9 (the f32/f64 nearest 0.9): w0 = I of (0.5,…,0.5); x = (0.5,0.5,0.5,0.5,0) gives
    // |I∧w0| = 4 × 0.5 + 0 + 4 × 0.5 + 0.5 = 4.5 and 4.5 / 5 rounds to the float nearest 0.9 = ρ.
    let x0 = [0.5; 5];
    let x1 = [0.5, 0.5, 0.5, 0.5, 0.0];
    let mut a = FuzzyArt::<f64>::new(FuzzyArtParams::default().check().unwrap(), 5).unwrap();
    a.learn(&x0).unwrap();
    let r = a.learn(&x1).unwrap();
    assert_eq!((r.category, r.match_value, r.created), (0, 0.9, false));
    let params: FuzzyArtParams<f32> = toml::from_str("vigilance = 0.9").unwrap();
    let mut a = FuzzyArt::<f32>::new(params.check().unwrap(), 5).unwrap();
    a.learn(&x0.map(|v| v as f32)).unwrap();
    let r = a.learn(&x1.map(|v| v as f32)).unwrap();
    assert_eq!((r.category, r.match_value, r.created), (0, 0.9f32, false));
    // One ulp above: the same input no longer resonates.
    let rho = f64::from_bits(0.9f64.to_bits() + 1);
    let mut a = art(rho, 1.0, 5);
    a.learn(&x0).unwrap();
    assert!(a.learn(&x1).unwrap().created);
}

#[test]
fn vigilance_reset_falls_through_to_the_second_choice() {
    // d = 1, ρ = 0.6, w0 = (0.625, 0) (box [0.625, 1]), w1 = (0.8125, 0.1875) (point 0.8125).
    // x = 0.5: |I∧w0| = 0.5, T0 = 0.5 / 0.626 = 0.799, M0 = 0.5 < ρ: reset.
    //          |I∧w1| = 0.5 + 0.1875 = 0.6875, T1 = 0.6875 / 1.001 = 0.687, M1 = 0.6875 ≥ ρ.
    let mut a = with_weights(0.6, 1, &[&[0.625, 0.0], &[0.8125, 0.1875]]);
    let c = a.classify(&[0.5]).unwrap();
    assert_eq!((c.category, c.match_value, c.resonant), (1, 0.6875, true));
    let r = a.learn(&[0.5]).unwrap();
    assert_eq!((r.category, r.created), (1, false));
    assert_eq!(a.prototypes(), vec![vec![0.625, 0.0], vec![0.5, 0.1875]]);
}

#[test]
fn input_with_choice_zero() {
    // d = 2, w0 = w1 = I of (0, 0) = (0, 0, 1, 1). x = (1, 1): I = (1, 1, 0, 0), |I∧w| = 0 → T = 0, M = 0.
    let w: &[&[f64]] = &[&[0.0, 0.0, 1.0, 1.0], &[0.0, 0.0, 1.0, 1.0]];
    let mut a = with_weights(0.0, 2, w);
    let r = a.learn(&[1.0, 1.0]).unwrap();
    assert_eq!((r.category, r.match_value, r.resonant, r.created), (0, 0.0, true, false), "ρ = 0: M = 0 ≥ ρ");
    assert_eq!(a.prototypes()[0], vec![0.0, 0.0, 0.0, 0.0]);
    let mut a = with_weights(0.5, 2, w);
    let c = a.classify(&[1.0, 1.0]).unwrap();
    assert_eq!((c.category, c.match_value, c.resonant), (0, 0.0, false), "best choice, lower index");
    let r = a.learn(&[1.0, 1.0]).unwrap();
    assert_eq!((r.category, r.match_value, r.created), (2, 1.0, true));
}

#[test]
fn duplicates_resonate_with_their_category_and_leave_it_unchanged() {
    for beta in [1.0, 0.5] {
        let mut a = art(0.99, beta, 3);
        let x = [0.25, 0.5, 0.875];
        assert!(a.learn(&x).unwrap().created);
        for _ in 0..3 {
            let r = a.learn(&x).unwrap();
            assert_eq!((r.category, r.match_value, r.created), (0, 1.0, false));
        }
        assert_eq!(a.n_categories(), 1);
        assert_eq!(a.prototypes()[0], vec![0.25, 0.5, 0.875, 0.75, 0.5, 0.125]);
    }
}

#[test]
fn new_category_when_all_fail_and_max_categories() {
    // d = 1, ρ = 0.9: 0 → w0 = (0, 1); 1 → M0 = 0 → w1 = (1, 0); 0.5 → M0 = M1 = 0.5 → w2.
    let mut a = art(0.9, 1.0, 1);
    let labels: Vec<_> = [0.0, 1.0, 0.5].iter().map(|&x| a.learn(&[x]).unwrap()).collect();
    assert_eq!(
        labels.iter().map(|r| (r.category, r.created)).collect::<Vec<_>>(),
        [(0, true), (1, true), (2, true)]
    );
    assert_eq!(labels[2].match_value, 1.0);
    // With max_categories = 2, 0.5 goes to the best choice: T0 = T1 = 0.5 / 1.001 → category 0, which
    // learns (w0 ← I ∧ w0 = (0, 0.5)) and is reported not resonant.
    let p = FuzzyArtParams::default().vigilance(0.9).max_categories(NonZeroUsize::new(2)).check().unwrap();
    let mut a = FuzzyArt::<f64>::new(p, 1).unwrap();
    a.learn(&[0.0]).unwrap();
    a.learn(&[1.0]).unwrap();
    let r = a.learn(&[0.5]).unwrap();
    assert_eq!((r.category, r.match_value, r.created, r.resonant), (0, 0.5, false, false));
    assert_eq!(a.prototypes(), vec![vec![0.0, 0.5], vec![1.0, 0.0]]);
}

/// The rows of `examples/data/tiny.csv` and the labels and weights worked out in the crate README.
pub(crate) const TINY: [[f64; 2]; 10] = [
    [0.25, 0.25],
    [0.75, 0.75],
    [0.25, 0.5],
    [0.5, 0.5],
    [1.0, 0.0],
    [0.75, 0.75],
    [0.5, 0.25],
    [0.875, 0.375],
    [0.875, 0.25],
    [0.5, 0.875],
];

#[test]
fn tiny_data_set_as_worked_in_the_readme() {
    let mut a = art(0.75, 1.0, 2);
    let labels = a.fit(TINY.as_flattened(), 1).unwrap();
    assert_eq!(labels, [0, 1, 0, 0, 2, 1, 0, 1, 2, 3]);
    assert_eq!(
        a.prototypes(),
        vec![
            vec![0.25, 0.25, 0.5, 0.5],
            vec![0.75, 0.375, 0.125, 0.25],
            vec![0.875, 0.0, 0.0, 0.75],
            vec![0.5, 0.875, 0.5, 0.125],
        ]
    );
    assert_eq!(a.labels(TINY.as_flattened()).unwrap()[..4], [0, 1, 0, 0]);
}

#[test]
fn bad_inputs_are_errors_naming_index_and_value() {
    let mut a = art(0.9, 1.0, 3);
    assert_eq!(a.classify(&[0.1, 0.2, 0.3]).unwrap_err(), FuzzyArtError::Empty);
    assert_eq!(
        a.learn(&[0.1, 0.2]).unwrap_err(),
        FuzzyArtError::Length { what: "input", got: 2, expected: 3 }
    );
    assert_eq!(
        a.learn(&[0.1, 1.5, 0.3]).unwrap_err(),
        FuzzyArtError::InputOutOfRange { index: 1, value: 1.5 }
    );
    assert!(matches!(
        a.learn(&[0.1, 0.2, f64::NAN]).unwrap_err(),
        FuzzyArtError::InputOutOfRange { index: 2, value } if value.is_nan()
    ));
    assert_eq!(
        a.learn(&[-0.25, 0.2, 0.3]).unwrap_err(),
        FuzzyArtError::InputOutOfRange { index: 0, value: -0.25 }
    );
    assert_eq!(a.n_categories(), 0, "nothing learnt from bad inputs");
    let rows = [0.1, 0.2, 0.3, 0.4, f64::INFINITY, 0.6];
    assert!(matches!(
        a.fit(&rows, 2).unwrap_err(),
        FuzzyArtError::RowOutOfRange { row: 1, index: 1, value } if value == f64::INFINITY
    ));
    assert_eq!(a.n_categories(), 0, "fit checks every row first");
    assert_eq!(a.fit(&rows[..5], 1).unwrap_err(), FuzzyArtError::RowsLength { len: 5, input_dim: 3 });
    assert_eq!(a.fit(&rows[..3], 0).unwrap_err(), FuzzyArtError::ZeroEpochs);
    let mut out = [0.0; 5];
    assert_eq!(
        a.encode(&[0.1, 0.2, 0.3], &mut out).unwrap_err(),
        FuzzyArtError::Length { what: "output", got: 5, expected: 6 }
    );
    let mut out = [0.0; 6];
    a.encode(&[0.25, 0.5, 1.0], &mut out).unwrap();
    assert_eq!(out, [0.25, 0.5, 1.0, 0.75, 0.5, 0.0]);
    assert_eq!(
        a.write_prototype(0, &mut out).unwrap_err(),
        FuzzyArtError::UnknownCategory { category: 0, count: 0 }
    );
}

#[test]
fn fit_epochs_return_last_epoch_labels() {
    let mut a = art(0.75, 1.0, 2);
    let once = a.fit(TINY.as_flattened(), 1).unwrap();
    let second = a.fit(TINY.as_flattened(), 1).unwrap();
    let mut b = art(0.75, 1.0, 2);
    assert_eq!(b.fit(TINY.as_flattened(), 2).unwrap(), second);
    assert_eq!(once, [0, 1, 0, 0, 2, 1, 0, 1, 2, 3]);
    assert_eq!(a.prototypes(), b.prototypes());
}

/// The f32 input x = (0, 0, 0.07) (0.07 the f32 nearest, 0.0700000002980232): committed as w = I, then
/// presented again, so M = |I ∧ I| / 3 = |I| / 3 with |I| summed in f32 in index order:
/// 0 + 0 + 0.07 = 0.0700000003; + 1 = 1.07000005245 (rounded); + 1 = 2.07000017166 (rounded, a tie to
/// even); + fl(1 − 0.07) = 0.930000007153 gives 3.00000017881 exactly, which rounds to 3.00000023842.
/// So |I| = 3 + 1 ulp and M = fl(3.00000023842 / 3) = 1.00000011921 = 1 + 1 ulp.
#[test]
fn f32_match_above_one_is_clamped_to_exactly_one_and_counted() {
    let x = [0.0f32, 0.0, 0.07];
    let one_up = f32::from_bits(1.0f32.to_bits() + 1);
    let mut enc = [0.0f32; 6];
    let p = FuzzyArtParams::<f32>::default().check().unwrap();
    let mut a = FuzzyArt::new(p, 3).unwrap();
    a.encode(&x, &mut enc).unwrap();
    assert_eq!(fuzzy_art::match_value(&x, &enc).unwrap(), one_up, "eq. 3 evaluated in f32: 1 + 1 ulp");
    let r = a.learn(&x).unwrap();
    assert_eq!((r.created, r.match_value, a.match_clamped()), (true, 1.0, 0), "a commit reports 1 itself");
    let r = a.learn(&x).unwrap();
    assert_eq!((r.category, r.created, r.resonant), (0, false, true));
    assert_eq!(r.match_value.to_bits(), 1.0f32.to_bits(), "reported exactly 1.0");
    assert_eq!(a.match_clamped(), 1);
    assert_eq!(a.prototypes()[0], enc.to_vec(), "w ← I ∧ w = I: unchanged");
    let c = a.classify(&x).unwrap();
    assert_eq!((c.category, c.match_value.to_bits(), a.match_clamped()), (0, 1.0f32.to_bits(), 2));
    // The clamp decides nothing: ρ = 1 still resonates (M = 1 + ε ≥ 1 ⇔ 1 ≥ 1).
    let p1 = FuzzyArtParams::<f32>::default().vigilance(1.0).check().unwrap();
    let mut a1 = FuzzyArt::new(p1, 3).unwrap();
    a1.learn(&x).unwrap();
    let r = a1.learn(&x).unwrap();
    assert_eq!((r.category, r.created, r.match_value, a1.match_clamped()), (0, false, 1.0, 1));
    // fit counts too; a clone carries the count.
    let mut b = FuzzyArt::new(p, 3).unwrap();
    b.fit(&[x, x, x].concat(), 2).unwrap();
    assert_eq!((b.n_categories(), b.match_clamped()), (1, 5));
    assert_eq!(b.clone().match_clamped(), 5);
}
