//! An independent f64 reference MLP for the gradient checks.
#![allow(dead_code, unreachable_pub)]

use ddpg::{Activation, Mlp};

/// Forward pass in f64 with the parameters of `m` (same layout), one sample `x`.
pub fn forward64(m: &Mlp, params: &[f64], x: &[f64]) -> Vec<f64> {
    let mut a = x.to_vec();
    for l in 0..m.n_layers() {
        let (inp, out) = (m.sizes()[l], m.sizes()[l + 1]);
        let w = &params[m.weight_range(l)];
        let b = &params[m.bias_range(l)];
        let mut z = vec![0.0; out];
        for o in 0..out {
            let mut s = b[o];
            for i in 0..inp {
                s += w[o + i * out] * a[i];
            }
            z[o] = match m.activations()[l] {
                Activation::Relu => s.max(0.0),
                Activation::Tanh => s.tanh(),
                Activation::Linear => s,
            };
        }
        a = z;
    }
    a
}

/// Params of `m` widened to f64.
pub fn params64(m: &Mlp) -> Vec<f64> {
    m.params().iter().map(|&p| f64::from(p)).collect()
}

/// Central difference of `f` at `p` along coordinate `i`.
pub fn central(p: &mut [f64], i: usize, h: f64, f: &mut dyn FnMut(&[f64]) -> f64) -> f64 {
    let old = p[i];
    p[i] = old + h;
    let up = f(p);
    p[i] = old - h;
    let down = f(p);
    p[i] = old;
    (up - down) / (2.0 * h)
}

/// Asserts `got` (f32 analytic) ≈ `want` (f64 finite differences) relative to the largest |want|.
pub fn assert_close(what: &str, got: &[f32], want: &[f64], rel: f64) {
    let scale = want.iter().fold(1e-3f64, |m, w| m.max(w.abs()));
    for (i, (&g, &w)) in got.iter().zip(want).enumerate() {
        let err = (f64::from(g) - w).abs();
        assert!(err <= rel * scale, "{what}[{i}]: analytic {g}, finite differences {w} (scale {scale})");
    }
}

/// Deterministic pseudo-random values in [-1, 1).
pub fn values(n: usize, seed: u64) -> Vec<f32> {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            ((x >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        })
        .collect()
}
