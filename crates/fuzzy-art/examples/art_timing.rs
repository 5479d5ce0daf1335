//! Load-robust timing of `learn`/`classify` at d = 5: the minimum over many short batches of the
//! mean time per call (a batch preempted by another process is slower, never faster), so the figure
//! is close to what a quiet core gives even on a shared machine. Complements `benches/fuzzy_art.rs`.
//!
//! `cargo run --release -p fuzzy-art --example art_timing`
#![allow(clippy::print_stdout)]

use std::hint::black_box;
use std::time::Instant;

use fuzzy_art::{Float, FuzzyArt, FuzzyArtParams};
use rand::RngExt;
use rl_core::rng::stream;

const D: usize = 5;

trait F: Float {
    const NAME: &'static str;
    fn of(v: f64) -> Self;
}
impl F for f32 {
    const NAME: &'static str = "f32";
    fn of(v: f64) -> Self {
        v as f32
    }
}
impl F for f64 {
    const NAME: &'static str = "f64";
    fn of(v: f64) -> Self {
        v
    }
}

fn network<T: F>(n: usize) -> FuzzyArt<T> {
    let p = |rho: f64| FuzzyArtParams::<T>::default().vigilance(T::of(rho)).check().unwrap();
    let mut grow = FuzzyArt::new(p(0.97), D).unwrap();
    let mut rng = stream(n as u64, "bench.fuzzy-art.grow");
    let mut x = [T::of(0.0); D];
    while grow.n_categories() < n {
        for v in &mut x {
            *v = T::of(rng.random::<f64>());
        }
        grow.learn(&x).unwrap();
    }
    let mut model = serde_json::to_value(&grow).unwrap();
    model["params"] = serde_json::to_value(p(0.9).params()).unwrap();
    serde_json::from_value(model).unwrap()
}

/// Minimum over `batches` of the mean ns per call of `f` over `per` calls.
fn min_ns(batches: usize, per: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut best = f64::INFINITY;
    let mut k = 0;
    for _ in 0..batches {
        let t = Instant::now();
        for _ in 0..per {
            f(k);
            k += 1;
        }
        best = best.min(t.elapsed().as_nanos() as f64 / per as f64);
    }
    best
}

fn run<T: F>() {
    let mut rng = stream(7, "bench.fuzzy-art.inputs");
    let pool: Vec<T> = (0..4096 * D).map(|_| T::of(rng.random::<f64>())).collect();
    for n in [10usize, 100, 1_000, 10_000] {
        let art = network::<T>(n);
        let inside: Vec<Vec<T>> = art.prototypes().iter().map(|w| w[..D].to_vec()).collect();
        let mut steady = art.clone();
        let per = (200_000 / n).clamp(20, 2000);
        let resonant = min_ns(300, per, |k| {
            black_box(steady.learn(black_box(&inside[k % inside.len()])).unwrap());
        });
        let classify = min_ns(300, per, |k| {
            let k = k % 4096;
            black_box(art.classify(black_box(&pool[k * D..(k + 1) * D])).unwrap());
        });
        // learn on fresh random inputs, on a clone per batch (the clone is outside the timed loop;
        // a batch grows N by at most `per` categories, small against N for N >= 1000).
        let mut best = f64::INFINITY;
        for b in 0..100 {
            let mut a = art.clone();
            let t = Instant::now();
            for k in 0..per.min(64) {
                let k = (b * 64 + k) % 4096;
                black_box(a.learn(black_box(&pool[k * D..(k + 1) * D])).unwrap());
            }
            best = best.min(t.elapsed().as_nanos() as f64 / per.min(64) as f64);
        }
        println!(
            "{} N={n:>6}: learn_resonant {resonant:>9.1} ns  learn(random) {best:>9.1} ns  classify {classify:>9.1} ns",
            T::NAME
        );
    }
    let mut rng = stream(2024, "bench.fuzzy-art.online");
    let samples: Vec<T> = (0..100_000 * D).map(|_| T::of(rng.random::<f64>())).collect();
    let mut art = FuzzyArt::new(FuzzyArtParams::<T>::default().check().unwrap(), D).unwrap();
    let t = Instant::now();
    for x in samples.chunks_exact(D) {
        black_box(art.learn(x).unwrap());
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "{} online pass, 100k uniform samples, rho 0.9: {:.3} s, {:.0} samples/s, {} categories",
        T::NAME,
        s,
        1e5 / s,
        art.n_categories()
    );
}

/// Seeded clustered 5-d data: `k` centres uniform in [0.1, 0.9]^5, each sample a centre plus
/// Gaussian noise of standard deviation `sigma`, clamped to [0, 1].
fn blobs(seed: u64, n: usize, k: usize, sigma: f64) -> Vec<f64> {
    let mut rng = stream(seed, "bench.fuzzy-art.blobs");
    let centres: Vec<f64> = (0..k * D).map(|_| 0.1 + 0.8 * rng.random::<f64>()).collect();
    let mut out = Vec::with_capacity(n * D);
    for _ in 0..n {
        let c = rng.random_range(0..k);
        for i in 0..D {
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let g = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            out.push((centres[c * D + i] + sigma * g).clamp(0.0, 1.0));
        }
    }
    out
}

fn main() {
    if let Ok(spec) = std::env::var("BLOBS") {
        let v: Vec<f64> = spec.split(',').map(|s| s.parse().unwrap()).collect();
        let data = blobs(2024, 100_000, v[0] as usize, v[1]);
        let mut art = FuzzyArt::new(FuzzyArtParams::<f64>::default().check().unwrap(), D).unwrap();
        let t = Instant::now();
        art.fit(&data, 1).unwrap();
        let s = t.elapsed().as_secs_f64();
        println!(
            "blobs k={} sigma={}: {} categories, {:.0} samples/s (f64)",
            v[0],
            v[1],
            art.n_categories(),
            1e5 / s
        );
        if let Ok(path) = std::env::var("BLOBS_OUT") {
            let text: String = data
                .chunks_exact(D)
                .map(|r| r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",") + "\n")
                .collect();
            std::fs::write(path, text).unwrap();
        }
        return;
    }
    run::<f32>();
    run::<f64>();
}
