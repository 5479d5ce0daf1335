//! The equation functions (eq. 1–4): hand-worked values, typed errors, and bit-for-bit equality
//! with the network's SIMD choice pass, its learning step and its reported match values on seeded
//! random inputs.

use rand::RngExt;

use crate::{
    Float, FuzzyArt, FuzzyArtError, FuzzyArtParams, ParamsError, choice, choose_category, learning_update,
    match_criterion, match_value,
};

// x = (0.25, 0.5), I = (0.25, 0.5, 0.75, 0.5), w = (0.25, 0.25, 0.75, 0.75) (row 3 of the README's
// tiny data set): I ∧ w = (0.25, 0.25, 0.75, 0.5), |I ∧ w| = 1.75, |w| = 2. All dyadic, so exact.
const X: [f64; 2] = [0.25, 0.5];
const W: [f64; 4] = [0.25, 0.25, 0.75, 0.75];

#[test]
fn choice_by_hand() {
    // T = 1.75 / (0.001 + 2) = 1.75 / 2.001 = 0.874562718640679…
    let t = choice(&X, &W, 0.001).unwrap();
    assert!((t - 0.874_562_718_640_68).abs() < 1e-14, "{t}");
    // α = 0.25 (dyadic): T = 1.75 / 2.25 = 7 / 9, the f64 nearest 7/9.
    assert_eq!(choice(&X, &W, 0.25).unwrap(), 7.0 / 9.0);
    // f32: 1.75 / 2.25 = 7/9 in f32.
    let (x, w) = (X.map(|v| v as f32), W.map(|v| v as f32));
    assert_eq!(choice(&x, &w, 0.25f32).unwrap(), 7.0f32 / 9.0);
    // A weight equal to I: T = d / (α + d) = 2 / 2.25 = 8/9.
    assert_eq!(choice(&X, &[0.25, 0.5, 0.75, 0.5], 0.25).unwrap(), 8.0 / 9.0);
}

#[test]
fn match_by_hand() {
    // M = 1.75 / 2 = 0.875 (exact).
    assert_eq!(match_value(&X, &W).unwrap(), 0.875);
    assert_eq!(match_value(&X.map(|v| v as f32), &W.map(|v| v as f32)).unwrap(), 0.875f32);
    // d = 1, x = 0.75, w = (0.25, 0.75): I = (0.75, 0.25), I ∧ w = (0.25, 0.25), M = 0.5.
    assert_eq!(match_value(&[0.75], &[0.25, 0.75]).unwrap(), 0.5);
    // Disjoint: x = (1, 1) against w = (0, 0, 1, 1): I = (1, 1, 0, 0), I ∧ w = 0, M = 0.
    assert_eq!(match_value(&[1.0, 1.0], &[0.0, 0.0, 1.0, 1.0]).unwrap(), 0.0);
}

#[test]
fn match_criterion_by_hand() {
    assert!(match_criterion(0.875, 0.75));
    assert!(match_criterion(0.75, 0.75), "M = ρ resonates");
    assert!(!match_criterion(0.75f64.next_down(), 0.75));
    assert!(match_criterion(0.0, 0.0), "ρ = 0 passes everything");
    assert!(!match_criterion(f64::NAN, 0.0), "NaN never passes");
    assert!(match_criterion(1.0f32, 1.0f32));
}

#[test]
fn learning_update_by_hand() {
    // β = 1 (fast learning): w ← I ∧ w = (0.25, 0.25, 0.75, 0.5).
    assert_eq!(learning_update(&X, &W, 1.0).unwrap(), [0.25, 0.25, 0.75, 0.5]);
    // β = 0.5: 0.5 (I ∧ w) + 0.5 w = (0.25, 0.25, 0.75, 0.5·0.5 + 0.5·0.75 = 0.625).
    assert_eq!(learning_update(&X, &W, 0.5).unwrap(), [0.25, 0.25, 0.75, 0.625]);
    // β = 0.25, f32: 0.25 · 0.5 + 0.75 · 0.75 = 0.125 + 0.5625 = 0.6875.
    let new = learning_update(&X.map(|v| v as f32), &W.map(|v| v as f32), 0.25f32).unwrap();
    assert_eq!(new, [0.25f32, 0.25, 0.75, 0.6875]);
    // Evaluated as written, not fused: β = 0.1, x = 0.3, w = (0.4, 0.9); component 0 is
    // fl(fl(0.1 · 0.3) + fl(fl(1 − 0.1) · 0.4)) = 0.39 (the f64 printed so), where a fused
    // multiply-add gives 0.39000000000000007 (found with exact rational arithmetic).
    let (b, keep) = (0.1f64, 1.0 - 0.1f64);
    let want0 = b * 0.3 + keep * 0.4;
    let want1 = b * 0.7 + keep * 0.9; // I_1 = 1 − 0.3 = 0.7 < 0.9
    assert_eq!(want0, 0.39);
    assert_eq!(learning_update(&[0.3], &[0.4, 0.9], 0.1).unwrap(), [want0, want1]);
    assert_eq!(0.1f64.mul_add(0.3, keep * 0.4), 0.39000000000000007, "fused would differ here");
}

#[test]
fn equation_functions_reject_bad_input_with_typed_errors() {
    let e = |r: Result<f64, FuzzyArtError>| r.unwrap_err();
    assert_eq!(e(match_value(&[], &[])), FuzzyArtError::ZeroInputDim);
    assert_eq!(e(match_value(&X, &W[..3])), FuzzyArtError::Length { what: "weight", got: 3, expected: 4 });
    assert_eq!(e(choice(&[0.5, 1.5], &W, 0.001)), FuzzyArtError::InputOutOfRange { index: 1, value: 1.5 });
    assert_eq!(
        e(match_value(&X, &[0.25, 0.25, -0.5, 0.75])),
        FuzzyArtError::WeightOutOfRange { index: 2, value: -0.5 }
    );
    assert!(matches!(
        e(match_value(&X, &[0.25, 0.25, 0.75, f64::NAN])),
        FuzzyArtError::WeightOutOfRange { index: 3, value } if value.is_nan()
    ));
    assert_eq!(e(choice(&X, &W, 0.0)), FuzzyArtError::Params(ParamsError::Choice { value: 0.0 }));
    assert_eq!(
        e(choice(&X, &W, f64::NAN)),
        FuzzyArtError::Params(ParamsError::NotANumber { field: "choice" })
    );
    assert_eq!(
        learning_update(&X, &W, 1.5).unwrap_err(),
        FuzzyArtError::Params(ParamsError::LearningRate { value: 1.5 })
    );
    assert_eq!(
        learning_update(&X, &W, 0.0).unwrap_err(),
        FuzzyArtError::Params(ParamsError::LearningRate { value: 0.0 })
    );
    let msg = e(match_value(&X, &[0.25, 0.25, 2.0, 0.75])).to_string();
    assert!(msg.contains("weight[2]") && msg.contains('2'), "{msg}");
}

/// What the comparison needs from a float beyond the crate's `Float`.
trait Num: Float {
    fn of(v: f64) -> Self;
    fn bits(self) -> u64;
}
impl Num for f32 {
    fn of(v: f64) -> Self {
        v as f32
    }
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
}
impl Num for f64 {
    fn of(v: f64) -> Self {
        v
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
}

fn bits<F: Num>(v: &[F]) -> Vec<u64> {
    v.iter().map(|&x| x.bits()).collect()
}

/// The search done with the scalar functions only: every T_j by [`choice`], every M_j by
/// [`match_value`], candidates sorted by (T descending, index ascending); returns the best-choice
/// category, the first passing [`match_criterion`], and all M_j.
fn scalar_search<F: Num>(art: &FuzzyArt<F>, x: &[F]) -> (usize, Option<usize>, Vec<F>) {
    let protos = art.prototypes();
    let (alpha, rho) = (art.params().choice(), art.params().vigilance());
    let t: Vec<F> = protos.iter().map(|w| choice(x, w, alpha).unwrap()).collect();
    let m: Vec<F> = protos.iter().map(|w| match_value(x, w).unwrap()).collect();
    let mut order: Vec<usize> = (0..protos.len()).collect();
    order.sort_by(|&a, &b| t[b].partial_cmp(&t[a]).unwrap().then(a.cmp(&b)));
    let resonant = order.iter().copied().find(|&j| match_criterion(m[j], rho));
    (order[0], resonant, m)
}

/// Runs `steps` seeded inputs through a network and checks, before every `learn`, that the SIMD pass
/// and the resonant-only pass (dispatched and pulp's scalar fallback) pick the categories the scalar
/// functions pick, and after it that the weights, cached denominators and reported match value are
/// the scalar functions' bit for bit; the clamp counter counts exactly the raw matches above 1.
/// Returns (categories, number of resonant `learn` steps).
fn scan_equals_scalar_functions<F: Num>(
    seed: u64,
    d: usize,
    steps: usize,
    rho: f64,
    beta: f64,
) -> (usize, usize) {
    scan_equals_scalar_functions_on::<F>(seed, d, steps, rho, beta, false)
}

/// [`scan_equals_scalar_functions`]; with `near`, three inputs in four are an earlier input, a
/// quarter of them as it was and the rest with about a third of its components moved by a few
/// 1/64 steps or a little noise (clamped to [0, 1]), so that at large d and high ρ inputs resonate, tie and match exactly at ρ.
fn scan_equals_scalar_functions_on<F: Num>(
    seed: u64,
    d: usize,
    steps: usize,
    rho: f64,
    beta: f64,
    near: bool,
) -> (usize, usize) {
    let p = FuzzyArtParams::<F>::default().vigilance(F::of(rho)).learning_rate(F::of(beta)).check().unwrap();
    let mut art = FuzzyArt::new(p, d).unwrap();
    let mut rng = rl_core::rng::stream(seed, "fuzzy-art.equations");
    let (alpha, beta) = (p.choice(), p.learning_rate());
    let mut clamps = 0u64;
    let mut resonances = 0;
    let mut seen: Vec<Vec<f64>> = Vec::new();
    for step in 0..steps {
        let raw: Vec<f64> = if near && !seen.is_empty() && rng.random_range(0..4u32) > 0 {
            let mut x = seen[rng.random_range(0..seen.len())].clone();
            let exact_copy = rng.random_range(0..4u32) == 0; // resonates even at ρ = 1
            for v in x.iter_mut().filter(|_| !exact_copy) {
                match rng.random_range(0..6u32) {
                    0 => *v += f64::from(rng.random_range(-3..=3i32)) / 64.0,
                    1 => *v += 0.02 * (rng.random::<f64>() - 0.5),
                    _ => {}
                }
                *v = v.clamp(0.0, 1.0);
            }
            x
        } else {
            (0..d)
                .map(|_| {
                    if rng.random::<bool>() {
                        rng.random::<f64>()
                    } else {
                        f64::from(rng.random_range(0..=8u32)) / 8.0 // exact ties and M = ρ cases
                    }
                })
                .collect()
        };
        let x: Vec<F> = raw.iter().map(|&v| F::of(v)).collect();
        seen.push(raw);
        let (raw_match, expected_weight) = if art.n_categories() == 0 {
            (None, None)
        } else {
            let (best, resonant, m) = scalar_search(&art, &x);
            // Eq. 2's named reference (choose_category) agrees with the sorted search, ties included.
            let protos = art.prototypes();
            let eq2 = choose_category(&x, protos.iter().map(Vec::as_slice), alpha, p.vigilance()).unwrap();
            assert_eq!(eq2, resonant, "step {step}: choose_category (eq. 2) vs the sorted search");
            let scan = art.scan(&x);
            assert_eq!((scan.best, scan.resonant), (best, resonant), "step {step}: SIMD pass vs scalar");
            assert_eq!(art.scan_resonant(&x), resonant, "step {step}: resonant-only pass vs scalar");
            let arch = art.arch;
            art.arch = pulp::Arch::Scalar;
            let scan = art.scan(&x);
            let scalar_resonant = art.scan_resonant(&x);
            art.arch = arch;
            assert_eq!((scan.best, scan.resonant), (best, resonant), "step {step}: scalar fallback");
            assert_eq!(scalar_resonant, resonant, "step {step}: resonant-only scalar fallback");
            let c = art.classify(&x).unwrap();
            let j = resonant.unwrap_or(best);
            clamps += u64::from(m[j] > F::ONE);
            let reported = if m[j] > F::ONE { F::ONE } else { m[j] };
            assert_eq!(
                (c.category, c.resonant, c.match_value.bits()),
                (j, resonant.is_some(), reported.bits())
            );
            match resonant {
                Some(j) => (Some(m[j]), Some((j, learning_update(&x, &art.prototypes()[j], beta).unwrap()))),
                None => (None, None),
            }
        };
        let r = art.learn(&x).unwrap();
        match (raw_match, expected_weight) {
            (Some(m), Some((j, w))) => {
                clamps += u64::from(m > F::ONE);
                resonances += 1;
                let reported = if m > F::ONE { F::ONE } else { m };
                assert_eq!((r.category, r.created, r.match_value.bits()), (j, false, reported.bits()));
                assert_eq!(bits(&art.prototypes()[j]), bits(&w), "step {step}: eq. 4");
            }
            _ => {
                assert!(r.created, "no resonance and no max_categories: a new category");
                let mut enc = vec![F::ZERO; 2 * d];
                art.encode(&x, &mut enc).unwrap();
                assert_eq!(bits(&art.prototypes()[r.category]), bits(&enc), "w = I");
                assert_eq!(r.match_value.bits(), F::ONE.bits());
            }
        }
        // The cached choice denominator is eq. 1's α + |w_J|, |w_J| summed in index order.
        let w = &art.prototypes()[r.category];
        let mut norm = F::ZERO;
        for &v in w {
            norm += v;
        }
        assert_eq!(art.choice_den(r.category).bits(), (alpha + norm).bits());
        assert!(r.match_value >= F::ZERO && r.match_value <= F::ONE, "P_J in [0, 1]");
    }
    assert_eq!(art.match_clamped(), clamps, "every clamp counted, nothing else");
    (art.n_categories(), resonances)
}

#[test]
fn simd_scan_equals_scalar_equations_f64() {
    let (n, r) = scan_equals_scalar_functions::<f64>(1, 5, 3000, 0.9, 1.0);
    assert!(n > 500 && r > 300, "many categories (full SIMD blocks, several growths): {n}, {r} resonant");
    for (seed, d, rho, beta) in [(2, 3, 0.9, 0.5), (3, 1, 0.75, 0.25), (4, 4, 0.0, 1.0), (5, 2, 1.0, 0.7)] {
        let (_, r) = scan_equals_scalar_functions::<f64>(seed, d, 1500, rho, beta);
        assert!(r > 100, "seed {seed}: {r} resonant steps");
    }
}

#[test]
fn simd_scan_equals_scalar_equations_f32() {
    let (n, r) = scan_equals_scalar_functions::<f32>(11, 5, 3000, 0.9, 0.5);
    assert!(n > 500 && r > 300, "many categories: {n}, {r} resonant");
    for (seed, d, rho, beta) in [(12, 3, 0.9, 1.0), (13, 2, 0.625, 0.1), (14, 4, 0.0, 1.0), (15, 1, 1.0, 0.7)]
    {
        let (_, r) = scan_equals_scalar_functions::<f32>(seed, d, 1500, rho, beta);
        assert!(r > 100, "seed {seed}: {r} resonant steps");
    }
}

/// At d ≥ 12 the resonant-only pass skips blocks by a bound (TORCS: d = 29); it must pick exactly
/// the scalar functions' category there too, in both precisions, from ρ = 0 to 1, with near-duplicate
/// inputs (ties, M = ρ exactly, resonance in most steps) and fresh ones (commits).
#[test]
fn resonant_pass_equals_scalar_equations_at_large_d() {
    let mut seed = 40;
    for &(d, rho, beta) in &[
        (29, 0.97, 1.0),
        (29, 0.9, 0.5),
        (29, 0.75, 1.0),
        (12, 0.95, 1.0),
        (12, 0.8, 0.25),
        (64, 0.97, 1.0),
        (29, 1.0, 1.0),
        (29, 0.0, 1.0),
    ] {
        seed += 1;
        let (n, r) = scan_equals_scalar_functions_on::<f32>(seed, d, 1500, rho, beta, true);
        assert!(n > 64 || rho < 0.5, "seed {seed}: full blocks need more than 64 categories: {n}");
        assert!(r > 150, "seed {seed}: {r} resonant steps");
        seed += 1;
        let (n, r) = scan_equals_scalar_functions_on::<f64>(seed, d, 1500, rho, beta, true);
        assert!(n > 64 || rho < 0.5, "seed {seed}: full blocks need more than 64 categories: {n}");
        assert!(r > 150, "seed {seed}: {r} resonant steps");
    }
}
