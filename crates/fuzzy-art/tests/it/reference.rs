//! The fast path against a plain sorted-search Fuzzy ART written here, on seeded random inputs.

use std::num::NonZeroUsize;

use fuzzy_art::{Float, FuzzyArt, FuzzyArtParams};
use rand::RngExt;
use rl_core::rng::stream;

/// What the reference needs from a float beyond the crate's `Float`.
pub(crate) trait Num: Float {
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

/// Plain Fuzzy ART: category-major weights, every T_j and M_j computed from scratch, candidates
/// sorted by (T descending, index ascending), the first with M ≥ ρ resonates.
pub(crate) struct Plain<F> {
    pub(crate) w: Vec<Vec<F>>,
    rho: F,
    alpha: F,
    beta: F,
    max: Option<usize>,
}

impl<F: Num> Plain<F> {
    pub(crate) fn new(rho: F, alpha: F, beta: F, max: Option<usize>) -> Self {
        Self { w: Vec::new(), rho, alpha, beta, max }
    }

    fn min(a: F, b: F) -> F {
        if b < a { b } else { a }
    }

    /// Returns (category, resonant, created).
    pub(crate) fn learn(&mut self, x: &[F]) -> (usize, bool, bool) {
        let one = F::of(1.0);
        let d = F::of(x.len() as f64);
        let input: Vec<F> = x.iter().copied().chain(x.iter().map(|&v| one - v)).collect();
        let mut cand: Vec<(F, F, usize)> = Vec::new();
        for (j, w) in self.w.iter().enumerate() {
            let mut num = F::of(0.0);
            let mut norm = F::of(0.0);
            for (&i, &wi) in input.iter().zip(w) {
                num += Self::min(i, wi);
                norm += wi;
            }
            cand.push((num / (self.alpha + norm), num / d, j));
        }
        cand.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap().then(a.2.cmp(&b.2)));
        let chosen = cand.iter().find(|c| c.1 >= self.rho).map(|c| (c.2, true));
        let chosen = chosen.or_else(|| match self.max {
            Some(m) if self.w.len() >= m => Some((cand[0].2, false)),
            _ => None,
        });
        match chosen {
            Some((j, resonant)) => {
                let w = &mut self.w[j];
                for (wi, &i) in w.iter_mut().zip(&input) {
                    *wi = self.beta * Self::min(i, *wi) + (one - self.beta) * *wi;
                }
                (j, resonant, false)
            }
            None => {
                self.w.push(input);
                (self.w.len() - 1, true, true)
            }
        }
    }
}

/// Seeded inputs in [0,1]^d: a mix of continuous values and values on a 1/8 grid (exact ties,
/// matches exactly at ρ, duplicates), and some clustered points.
pub(crate) fn inputs(seed: u64, n: usize, d: usize) -> Vec<f64> {
    let mut rng = stream(seed, "fuzzy-art.test");
    let mut out = Vec::with_capacity(n * d);
    for _ in 0..n {
        let kind: u32 = rng.random_range(0..3);
        for _ in 0..d {
            let v = match kind {
                0 => rng.random::<f64>(),
                1 => f64::from(rng.random_range(0..=8u32)) / 8.0,
                _ => (0.3 + 0.1 * rng.random::<f64>()).min(1.0),
            };
            out.push(v);
        }
    }
    out
}

fn compare<F: Num>(seed: u64, d: usize, n: usize, rho: f64, beta: f64, max: Option<usize>) {
    let data: Vec<F> = inputs(seed, n, d).into_iter().map(F::of).collect();
    let (rho, alpha, beta) = (F::of(rho), F::of(0.001), F::of(beta));
    let params = FuzzyArtParams::<F>::default()
        .vigilance(rho)
        .choice(alpha)
        .learning_rate(beta)
        .max_categories(max.and_then(NonZeroUsize::new));
    let mut fast = FuzzyArt::new(params.check().unwrap(), d).unwrap();
    let mut plain = Plain::new(rho, alpha, beta, max);
    for (t, x) in data.chunks_exact(d).enumerate() {
        let r = fast.learn(x).unwrap();
        let (j, resonant, created) = plain.learn(x);
        assert_eq!(
            (r.category, r.resonant, r.created),
            (j, resonant, created),
            "sample {t}, rho {rho}, beta {beta}, d {d}, seed {seed}"
        );
        if t % 97 == 0 {
            let c = fast.classify(x).unwrap();
            assert!(c.category < fast.n_categories());
        }
    }
    assert_eq!(fast.n_categories(), plain.w.len());
    for (j, (a, b)) in fast.prototypes().iter().zip(&plain.w).enumerate() {
        let ab: Vec<u64> = a.iter().map(|v| v.bits()).collect();
        let bb: Vec<u64> = b.iter().map(|v| v.bits()).collect();
        assert_eq!(ab, bb, "weights of category {j}");
    }
}

#[test]
fn fast_path_equals_sorted_search_f64() {
    let mut seed = 0;
    for &(rho, beta) in
        &[(0.9, 1.0), (0.75, 1.0), (0.5, 0.5), (0.95, 0.1), (0.0, 1.0), (1.0, 0.7), (0.625, 0.25)]
    {
        for d in [1, 2, 5] {
            seed += 1;
            compare::<f64>(seed, d, 1500, rho, beta, None);
        }
    }
}

#[test]
fn fast_path_equals_sorted_search_f32() {
    let mut seed = 100;
    for &(rho, beta) in
        &[(0.9, 1.0), (0.75, 1.0), (0.5, 0.5), (0.95, 0.1), (0.0, 1.0), (1.0, 0.7), (0.625, 0.25)]
    {
        for d in [1, 3, 5] {
            seed += 1;
            compare::<f32>(seed, d, 1500, rho, beta, None);
        }
    }
}

#[test]
fn fast_path_equals_sorted_search_with_many_categories() {
    // Enough categories for the 4-chunk blocks, growth past several capacities and ragged tails.
    compare::<f64>(7, 5, 6000, 0.97, 1.0, None);
    compare::<f32>(8, 5, 6000, 0.97, 0.5, None);
}

#[test]
fn fast_path_equals_sorted_search_at_torcs_size() {
    // d = 29 (TORCS's features): the resonant-only pass prunes blocks by a bound from d = 12 on.
    compare::<f32>(31, 29, 3000, 0.97, 1.0, None);
    compare::<f64>(32, 29, 3000, 0.9, 0.5, None);
    compare::<f32>(33, 16, 3000, 0.75, 1.0, None);
    compare::<f64>(34, 29, 2000, 0.95, 1.0, Some(200));
    compare::<f32>(35, 29, 2000, 0.97, 0.25, Some(150));
}

#[test]
fn fast_path_equals_sorted_search_at_max_categories() {
    compare::<f64>(11, 5, 2000, 0.9, 1.0, Some(37));
    compare::<f32>(12, 2, 2000, 0.95, 0.5, Some(5));
    compare::<f64>(13, 3, 500, 0.9, 1.0, Some(1));
}

#[test]
fn invariants_hold_on_random_runs() {
    for (seed, beta) in [(21u64, 1.0f64), (22, 0.3)] {
        let d = 4;
        let data = inputs(seed, 3000, d);
        let params = FuzzyArtParams::<f64>::default().vigilance(0.85).learning_rate(beta).check().unwrap();
        let mut art = FuzzyArt::new(params, d).unwrap();
        let mut prev = Vec::new();
        let mut enc = vec![0.0; 2 * d];
        for x in data.chunks_exact(d) {
            art.encode(x, &mut enc).unwrap();
            let total: f64 = enc.iter().sum();
            assert!((total - d as f64).abs() < 1e-12, "|I| = d");
            art.learn(x).unwrap();
            let now = art.prototypes();
            for (j, w) in now.iter().enumerate() {
                assert!(w.iter().all(|&v| (0.0..=1.0).contains(&v)), "prototype {j} in [0,1]");
                if beta == 1.0
                    && let Some(old) = prev.get(j)
                {
                    let old: &Vec<f64> = old;
                    assert!(w.iter().zip(old).all(|(a, b)| a <= b), "β = 1: weights never grow");
                }
            }
            prev = now;
        }
    }
}
