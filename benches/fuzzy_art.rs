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
//!
//! At TORCS size (d = 29 features, 58 complement-coded; the `fuzzy_art_d29_*` groups, filter `d29`):
//!
//! - `fuzzy_art_d29_{f32,f64}/learn/N`, N ∈ {1,000, 10,000}: one `learn` at ρ = 0.97, β = 1,
//!   α = 0.001. The network holds N point categories (grown by `learn` at ρ = 0.97 from seeded
//!   uniform inputs, each of which commits: two uniform points match at M ≈ 2/3). Each input is the
//!   lower corner x = w_j[0..d] of a seeded random category plus independent N(0, 0.03²) noise per
//!   feature, clamped to [0, 1]: a known state seen again with sensor noise. Most calls resonate
//!   and update, a few percent commit (the share of timed calls that commit and the largest drift
//!   of N are printed to stderr). The calls run in batches of 64 on a fresh clone of the network
//!   (cloned outside the timed region), so N grows by at most the commits of one batch, and the
//!   weights stay wherever the previous call left them (L2 at 1,000, L3 at 10,000 on the 2-core VM).
//! - `fuzzy_art_d29_f32/learn_clustered/N`: the same `learn`, but the network is grown from 30
//!   seeded Gaussian blobs (centres uniform in [0.1, 0.9]^29, σ = 0.02) and the inputs are fresh
//!   samples of them: every block of 64 categories then holds some near the input, which is the case
//!   the resonant-only pass's skip cannot help (about 40 % of the calls commit).
//! - `fuzzy_art_d29_f32/plain_read/N`: one plain read (a sum, 64 independent f32 accumulators,
//!   AVX2 when available) of N × 58 contiguous, 64-byte aligned f32 (2.32 MB at N = 10,000), read
//!   over and over in the same way: the memory floor `learn` at 10,000 is compared with (target
//!   ≤ 1.3 × this).
//!
//! Besides criterion's estimate, each d = 29 case prints to stderr its fastest batch's mean time per
//! call (64 calls of `learn`, 16 plain reads), a figure that load from other processes can only
//! make slower.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::measurement::WallTime;
use criterion::{BatchSize, BenchmarkGroup, BenchmarkId, Criterion, criterion_group, criterion_main};
use fuzzy_art::{Float, FuzzyArt, FuzzyArtParams};
use rand::RngExt;
use rl_core::rng::stream;

const D: usize = 5;
const SIZES: [usize; 4] = [10, 100, 1_000, 10_000];

trait BenchFloat: Float {
    const NAME: &'static str;
    fn of(v: f64) -> Self;
    fn to(self) -> f64;
}
impl BenchFloat for f32 {
    const NAME: &'static str = "f32";
    fn of(v: f64) -> Self {
        v as f32
    }
    fn to(self) -> f64 {
        f64::from(self)
    }
}
impl BenchFloat for f64 {
    const NAME: &'static str = "f64";
    fn of(v: f64) -> Self {
        v
    }
    fn to(self) -> f64 {
        self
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

/// Input length of the TORCS-sized cases: TORCS's 29 features.
const D29: usize = 29;
/// Category counts of the TORCS-sized cases.
const SIZES29: [usize; 2] = [1_000, 10_000];
/// Vigilance of the TORCS-sized cases (the middle of the 0.9–0.99 range of interest).
const RHO29: f64 = 0.97;
/// Standard deviation of the per-feature noise around a category's corner.
const SIGMA29: f64 = 0.03;
/// `learn` calls per clone of the network.
const CALLS_PER_CLONE: u64 = 64;
/// Seeded inputs per network (cycled).
const POOL29: usize = 4096;

/// A ρ = 0.97, β = 1, d = 29 network with exactly `n` point categories, grown by `learn` on seeded
/// uniform inputs (every one of them commits).
fn network29<F: BenchFloat>(n: usize) -> FuzzyArt<F> {
    let mut art = FuzzyArt::new(params::<F>(RHO29), D29).expect("network");
    let mut rng = stream(n as u64, "bench.fuzzy-art.d29.grow");
    let mut x = [F::of(0.0); D29];
    while art.n_categories() < n {
        for v in &mut x {
            *v = F::of(rng.random::<f64>());
        }
        art.learn(&x).expect("valid input");
    }
    art
}

/// `count` seeded inputs, each the lower corner w_j[0..d] of a random category j of `art` plus
/// independent N(0, sigma²) noise per feature (Box-Muller), clamped to [0, 1]; row-major.
fn near_categories<F: BenchFloat>(art: &FuzzyArt<F>, count: usize, sigma: f64) -> Vec<F> {
    let corners = art.prototypes();
    let mut rng = stream(art.n_categories() as u64, "bench.fuzzy-art.d29.inputs");
    let mut out = Vec::with_capacity(count * D29);
    for _ in 0..count {
        let w = &corners[rng.random_range(0..corners.len())];
        for &c in &w[..D29] {
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let g = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            out.push(F::of((c.to() + sigma * g).clamp(0.0, 1.0)));
        }
    }
    out
}

/// Seeded clustered 29-d data: `k` centres uniform in [0.1, 0.9]^29, each sample a random centre
/// plus N(0, sigma²) noise per feature (Box-Muller), clamped to [0, 1]; row-major, `n` samples.
fn blobs29<F: BenchFloat>(rng: &mut impl rand::Rng, centres: &[f64], n: usize, sigma: f64) -> Vec<F> {
    let k = centres.len() / D29;
    let mut out = Vec::with_capacity(n * D29);
    for _ in 0..n {
        let c = rng.random_range(0..k);
        for &centre in &centres[c * D29..(c + 1) * D29] {
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let g = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            out.push(F::of((centre + sigma * g).clamp(0.0, 1.0)));
        }
    }
    out
}

/// A ρ = 0.97 network with exactly `n` categories grown by `learn` on 30 blobs of σ = 0.02
/// ([`blobs29`]), and [`POOL29`] fresh samples of the same blobs.
fn clustered29<F: BenchFloat>(n: usize) -> (FuzzyArt<F>, Vec<F>) {
    let mut rng = stream(n as u64, "bench.fuzzy-art.d29.blobs");
    let centres: Vec<f64> = (0..30 * D29).map(|_| 0.1 + 0.8 * rng.random::<f64>()).collect();
    let mut art = FuzzyArt::new(params::<F>(RHO29), D29).expect("network");
    while art.n_categories() < n {
        art.learn(&blobs29::<F>(&mut rng, &centres, 1, 0.02)).expect("valid input");
    }
    let pool = blobs29(&mut rng, &centres, POOL29, 0.02);
    (art, pool)
}

/// Times `learn` of the `pool` inputs on `art` in batches of [`CALLS_PER_CLONE`] calls, each batch
/// on a fresh clone (cloned outside the timed region), and prints the share of timed calls that
/// committed a category, the largest growth of N within a batch and the fastest batch's mean time
/// per call (which preemption by other processes can only make slower: close to a quiet core).
fn time_learn<F: BenchFloat>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    case: &str,
    inputs: &str,
    art: &FuzzyArt<F>,
    pool: &[F],
) {
    let n = art.n_categories();
    let (mut k, mut calls, mut commits, mut drift) = (0usize, 0u64, 0u64, 0usize);
    let mut fastest = f64::INFINITY;
    group.bench_with_input(BenchmarkId::new(case, n), &n, |b, _| {
        b.iter_custom(|iters| {
            let mut timed = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let batch = left.min(CALLS_PER_CLONE);
                let mut a = art.clone();
                let start = Instant::now();
                for _ in 0..batch {
                    k = (k + 1) % POOL29;
                    let r = a.learn(black_box(&pool[k * D29..(k + 1) * D29])).expect("valid input");
                    commits += u64::from(black_box(r).created);
                }
                let t = start.elapsed();
                fastest = fastest.min(t.as_secs_f64() / batch as f64);
                timed += t;
                drift = drift.max(a.n_categories() - n);
                calls += batch;
                left -= batch;
            }
            timed
        });
    });
    if calls == 0 {
        return; // filtered out
    }
    eprintln!(
        "fuzzy_art d29 {}: {case} at N = {n}, rho {RHO29}, beta 1, inputs = {inputs}: {commits} of {calls} \
         timed calls committed ({:.2} %), N grew by at most {drift} within a batch of {CALLS_PER_CLONE}; \
         fastest batch {:.0} ns per call",
        F::NAME,
        100.0 * commits as f64 / calls.max(1) as f64,
        fastest * 1e9,
    );
}

fn bench_d29<F: BenchFloat>(c: &mut Criterion) {
    let mut group = c.benchmark_group(format!("fuzzy_art_d29_{}", F::NAME));
    let corners = format!("category corner + N(0, {SIGMA29}^2) noise");
    for &n in &SIZES29 {
        let art = network29::<F>(n);
        time_learn(&mut group, "learn", &corners, &art, &near_categories(&art, POOL29, SIGMA29));
    }
    group.finish();
}

/// The case the skip cannot help (f32 only): every block of categories holds some near the input.
fn bench_d29_clustered(c: &mut Criterion) {
    let mut group = c.benchmark_group("fuzzy_art_d29_f32");
    for &n in &SIZES29 {
        let (art, pool) = clustered29::<f32>(n);
        time_learn(&mut group, "learn_clustered", "30 blobs of sigma 0.02, fresh samples", &art, &pool);
    }
    group.finish();
}

/// One plain read of the f32 buffer a d = 29 network with N categories scans (N × 58 values).
fn bench_plain_read(c: &mut Criterion) {
    let mut group = c.benchmark_group("fuzzy_art_d29_f32");
    for &n in &SIZES29 {
        let mut rng = stream(n as u64, "bench.fuzzy-art.d29.plain");
        // 64-byte aligned, as the network's rows: no read straddles two cache lines.
        let raw: Vec<f32> = (0..n * 2 * D29 + 16).map(|_| rng.random::<f32>()).collect();
        let start = raw.as_ptr().align_offset(64).min(16);
        let buf = &raw[start..start + n * 2 * D29];
        let mut fastest = f64::INFINITY;
        group.bench_with_input(BenchmarkId::new("plain_read", n), &n, |b, _| {
            b.iter_custom(|iters| {
                let mut timed = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    let batch = left.min(16);
                    let start = Instant::now();
                    for _ in 0..batch {
                        black_box(plain_read(black_box(buf)));
                    }
                    let t = start.elapsed();
                    fastest = fastest.min(t.as_secs_f64() / batch as f64);
                    timed += t;
                    left -= batch;
                }
                timed
            });
        });
        if fastest.is_finite() {
            eprintln!(
                "fuzzy_art d29 f32: plain_read of {n} x {} f32 ({:.0} KB): fastest batch of 16 reads {:.0} ns per read",
                2 * D29,
                (n * 2 * D29 * 4) as f64 / 1000.0,
                fastest * 1e9,
            );
        }
    }
    group.finish();
}

/// The sum of `buf` in 64 independent lanes (eight 256-bit vectors), so the loop is bound by loads,
/// not by the latency of one add chain; AVX2 when the CPU has it (as the network's `pulp` dispatch).
fn plain_read(buf: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is available (checked just above).
        return unsafe { plain_read_avx2(buf) };
    }
    plain_read_lanes(buf)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn plain_read_avx2(buf: &[f32]) -> f32 {
    plain_read_lanes(buf)
}

#[inline(always)]
fn plain_read_lanes(buf: &[f32]) -> f32 {
    let mut acc = [0.0f32; 64];
    let mut chunks = buf.chunks_exact(64);
    for chunk in &mut chunks {
        for (a, &v) in acc.iter_mut().zip(chunk) {
            *a += v;
        }
    }
    acc.iter().sum::<f32>() + chunks.remainder().iter().sum::<f32>()
}

fn benches(c: &mut Criterion) {
    bench_float::<f32>(c);
    bench_float::<f64>(c);
    bench_d29::<f32>(c);
    bench_d29::<f64>(c);
    bench_d29_clustered(c);
    bench_plain_read(c);
}

criterion_group! {
    name = group;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(group);
