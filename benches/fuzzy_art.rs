//! Fuzzy ART choice/vigilance loop at d = 5 (docs/DESIGN.md §3, §9), f32 and f64.
//!
//! - `learn_*/N`: one `learn` on a network with N committed categories at ρ = 0.9. The networks are
//!   grown at ρ = 0.97 on seeded uniform inputs until exactly N categories exist, then their
//!   prototypes are loaded into a ρ = 0.9 network. Each timed call gets its own clone of the network
//!   (`iter_batched`, setup untimed), so N does not drift; the input is a fresh seeded uniform point
//!   (it usually resonates and updates, sometimes it commits).
//! - `learn_resonant_*/N`: `learn` on inputs that lie inside a category's box (β = 1 leaves every
//!   weight unchanged), no cloning: the steady-state fast path.
//! - `classify_*/N`: `classify` of seeded uniform inputs.
//! - `online_pass_100k_{uniform,blobs}`: one online pass over 100,000 seeded 5-d samples at ρ = 0.9
//!   from an empty network: uniform in [0,1]^5 (~29,000 categories) and clustered (30 Gaussian blobs,
//!   σ = 0.03: ~1,200 categories, the scale of the artlib comparison); samples/s and the final
//!   category count are printed to stderr.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use fuzzy_art::{Float, FuzzyArt, FuzzyArtParams};
use rand::RngExt;
use rl_core::rng::stream;

const D: usize = 5;
const SIZES: [usize; 4] = [10, 100, 1_000, 10_000];

trait BenchFloat: Float {
    const NAME: &'static str;
    fn of(v: f64) -> Self;
}
impl BenchFloat for f32 {
    const NAME: &'static str = "f32";
    fn of(v: f64) -> Self {
        v as f32
    }
}
impl BenchFloat for f64 {
    const NAME: &'static str = "f64";
    fn of(v: f64) -> Self {
        v
    }
}

fn uniform<F: BenchFloat>(seed: u64, name: &str, n: usize) -> Vec<F> {
    let mut rng = stream(seed, name);
    (0..n * D).map(|_| F::of(rng.random::<f64>())).collect()
}

fn params<F: BenchFloat>(rho: f64) -> fuzzy_art::FuzzyArtValidParams<F> {
    FuzzyArtParams::<F>::default().vigilance(F::of(rho)).check().expect("valid params")
}

/// A ρ = 0.9 network with exactly `n` categories (grown at ρ = 0.97).
fn network<F: BenchFloat>(n: usize) -> FuzzyArt<F> {
    let mut grow = FuzzyArt::new(params::<F>(0.97), D).expect("network");
    let mut rng = stream(n as u64, "bench.fuzzy-art.grow");
    let mut x = [F::of(0.0); D];
    while grow.n_categories() < n {
        for v in &mut x {
            *v = F::of(rng.random::<f64>());
        }
        grow.learn(&x).expect("valid input");
    }
    let mut art = FuzzyArt::new(params::<F>(0.9), D).expect("network");
    let json = serde_json::to_value(&grow).expect("serialise");
    let mut model = json;
    model["params"] = serde_json::to_value(art.params().params()).expect("params");
    art = serde_json::from_value(model).expect("deserialise");
    assert_eq!(art.n_categories(), n);
    art
}

fn bench_float<F: BenchFloat>(c: &mut Criterion) {
    let name = F::NAME;
    let pool = uniform::<F>(7, "bench.fuzzy-art.inputs", 4096);
    let mut group = c.benchmark_group(format!("fuzzy_art_{name}"));
    for &n in &SIZES {
        let art = network::<F>(n);
        // Inputs inside a box: the lower corner of each category (w_j[0..d]).
        let inside: Vec<Vec<F>> = art.prototypes().iter().map(|w| w[..D].to_vec()).collect();

        let mut k = 0usize;
        group.bench_with_input(BenchmarkId::new("learn", n), &n, |b, _| {
            b.iter_batched(
                || {
                    k = (k + 1) % 4096;
                    (art.clone(), &pool[k * D..(k + 1) * D])
                },
                |(mut a, x)| {
                    let r = a.learn(black_box(x)).expect("valid input");
                    (a, r)
                },
                BatchSize::NumIterations(64),
            );
        });

        let mut steady = art.clone();
        let mut k = 0usize;
        group.bench_with_input(BenchmarkId::new("learn_resonant", n), &n, |b, _| {
            b.iter(|| {
                k = (k + 1) % inside.len();
                let r = steady.learn(black_box(&inside[k])).expect("valid input");
                debug_assert!(r.resonant && !r.created);
                r
            });
        });
        assert_eq!(steady.n_categories(), n, "resonant inputs commit nothing");

        let mut k = 0usize;
        group.bench_with_input(BenchmarkId::new("classify", n), &n, |b, _| {
            b.iter(|| {
                k = (k + 1) % 4096;
                art.classify(black_box(&pool[k * D..(k + 1) * D])).expect("valid input")
            });
        });
    }

    let sets: [(&str, Vec<F>); 2] = [
        ("uniform", uniform::<F>(2024, "bench.fuzzy-art.online", 100_000)),
        ("blobs", blobs::<F>(2024, 100_000, 30, 0.03)),
    ];
    group.sample_size(10);
    for (set, samples) in &sets {
        group.bench_function(BenchmarkId::new(format!("online_pass_100k_{set}"), name), |b| {
            b.iter(|| {
                let mut art = FuzzyArt::new(params::<F>(0.9), D).expect("network");
                for x in samples.chunks_exact(D) {
                    black_box(art.learn(x).expect("valid input"));
                }
                art
            });
        });
    }
    group.finish();

    // One more timed pass per data set for the summary line.
    for (set, samples) in &sets {
        let start = Instant::now();
        let mut art = FuzzyArt::new(params::<F>(0.9), D).expect("network");
        for x in samples.chunks_exact(D) {
            black_box(art.learn(x).expect("valid input"));
        }
        let secs = start.elapsed().as_secs_f64();
        eprintln!(
            "fuzzy_art {name}: online pass over 100,000 {set} samples at rho 0.9: {secs:.3} s, {:.0} samples/s, \
             {} categories",
            100_000.0 / secs,
            art.n_categories(),
        );
    }
}

/// Seeded clustered 5-d data: `k` centres uniform in [0.1, 0.9]^5, each sample a random centre plus
/// Gaussian noise (Box-Muller) of standard deviation `sigma`, clamped to [0, 1]. With k = 30 and
/// sigma = 0.03, 100,000 samples give ~1,200 categories at rho 0.9.
fn blobs<F: BenchFloat>(seed: u64, n: usize, k: usize, sigma: f64) -> Vec<F> {
    let mut rng = stream(seed, "bench.fuzzy-art.blobs");
    let centres: Vec<f64> = (0..k * D).map(|_| 0.1 + 0.8 * rng.random::<f64>()).collect();
    let mut out = Vec::with_capacity(n * D);
    for _ in 0..n {
        let c = rng.random_range(0..k);
        for i in 0..D {
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let g = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            out.push(F::of((centres[c * D + i] + sigma * g).clamp(0.0, 1.0)));
        }
    }
    out
}

fn benches(c: &mut Criterion) {
    bench_float::<f32>(c);
    bench_float::<f64>(c);
}

criterion_group! {
    name = group;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(group);
