//! Small hand-written kernels (element-wise passes, thin layers, reductions), compiled for AVX-512,
//! AVX2+FMA and baseline x86-64, chosen at run time.
//!
//! Every kernel does plain `a * b + c` arithmetic in a fixed order (Rust never contracts it into a
//! fused multiply-add), so all three versions give the same bits.

/// Defines a function whose body is compiled three times (AVX-512, AVX2+FMA, baseline) and
/// dispatched on the CPU features found at run time.
macro_rules! simd_fn {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn imp($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn v4($($arg: $ty),*) $(-> $ret)? { imp($($arg),*) }
                #[target_feature(enable = "avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn v3($($arg: $ty),*) $(-> $ret)? { imp($($arg),*) }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports every feature `v4` was compiled for.
                    return unsafe { v4($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                    // SAFETY: the CPU supports every feature `v3` was compiled for.
                    return unsafe { v3($($arg),*) };
                }
            }
            imp($($arg),*)
        }
    };
}

/// Lanes of the partial sums of a dot product (two AVX-512 registers).
const LANES: usize = 32;

/// Dot product with [`LANES`] partial sums, added up in a fixed order.
#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let full = n / LANES * LANES;
    let mut acc = [0.0f32; LANES];
    for (ca, cb) in a[..full].chunks_exact(LANES).zip(b[..full].chunks_exact(LANES)) {
        for k in 0..LANES {
            acc[k] += ca[k] * cb[k];
        }
    }
    let mut half = LANES / 2;
    while half > 0 {
        for k in 0..half {
            acc[k] += acc[k + half];
        }
        half /= 2;
    }
    let mut s = acc[0];
    for i in full..n {
        s += a[i] * b[i];
    }
    s
}

/// `y += alpha * x`.
#[inline(always)]
fn axpy_inline(y: &mut [f32], alpha: f32, x: &[f32]) {
    for (y, &x) in y.iter_mut().zip(x) {
        *y += alpha * x;
    }
}

simd_fn! {
    /// `out[j + b r] (+)= Σ_i a[i + j n] · d[i + b n]` for j < r, b < batch: `out = Aᵀ D` with the
    /// columns of A (n × r) and D (n × batch) contiguous. `accumulate` adds to `out` instead of
    /// replacing it.
    pub(crate) fn dots(a: &[f32], n: usize, r: usize, d: &[f32], batch: usize, out: &mut [f32], accumulate: bool) {
        for b in 0..batch {
            let col = &d[b * n..(b + 1) * n];
            for j in 0..r {
                let v = dot(&a[j * n..(j + 1) * n], col);
                let o = &mut out[j + b * r];
                *o = if accumulate { *o + v } else { v };
            }
        }
    }
}

simd_fn! {
    /// Weight gradient of a thin layer: `gw (out × inp, column-major) = dz (out × batch) · xᵀ`,
    /// with `tmp` (≥ inp·out) as scratch. Sums over the batch run in order b = 0, 1, ….
    pub(crate) fn thin_weight_grad(dz: &[f32], x: &[f32], out: usize, inp: usize, batch: usize, tmp: &mut [f32], gw: &mut [f32]) {
        let tmp = &mut tmp[..inp * out];
        tmp.fill(0.0);
        for o in 0..out {
            let row = &mut tmp[o * inp..(o + 1) * inp];
            for b in 0..batch {
                axpy_inline(row, dz[o + b * out], &x[b * inp..(b + 1) * inp]);
            }
        }
        for h in 0..inp {
            for o in 0..out {
                gw[o + h * out] = tmp[h + o * inp];
            }
        }
    }
}

simd_fn! {
    /// Input gradient of a thin layer: `dx (inp × batch) = Wᵀ dz`, given `wt` = Wᵀ (inp × out,
    /// column-major, i.e. the rows of W contiguous).
    pub(crate) fn thin_input_grad(wt: &[f32], dz: &[f32], out: usize, inp: usize, batch: usize, dx: &mut [f32]) {
        for b in 0..batch {
            let col = &mut dx[b * inp..(b + 1) * inp];
            col.fill(0.0);
            for o in 0..out {
                axpy_inline(col, dz[o + b * out], &wt[o * inp..(o + 1) * inp]);
            }
        }
    }
}

/// Writes the transpose of `src` (rows × cols, column-major) into `dst` (cols × rows).
pub(crate) fn transpose(src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    for c in 0..cols {
        for r in 0..rows {
            dst[c + r * cols] = src[r + c * rows];
        }
    }
}

simd_fn! {
    /// Adds `bias` to every column of `z` (rows × batch).
    pub(crate) fn add_bias(z: &mut [f32], bias: &[f32]) {
        for col in z.chunks_exact_mut(bias.len()) {
            for (v, &b) in col.iter_mut().zip(bias) {
                *v += b;
            }
        }
    }
}

simd_fn! {
    /// Adds `bias` to every column of `z`, then ReLU in place; NaN passes through (so it is caught
    /// downstream, not hidden).
    pub(crate) fn add_bias_relu(z: &mut [f32], bias: &[f32]) {
        for col in z.chunks_exact_mut(bias.len()) {
            for (v, &b) in col.iter_mut().zip(bias) {
                let x = *v + b;
                *v = if x < 0.0 { 0.0 } else { x };
            }
        }
    }
}

simd_fn! {
    /// `dx ← dx ⊙ [a > 0]`, the ReLU derivative from the layer's output `a`.
    pub(crate) fn relu_backward(dx: &mut [f32], a: &[f32]) {
        for (d, &a) in dx.iter_mut().zip(a) {
            *d = if a > 0.0 { *d } else { 0.0 };
        }
    }
}

simd_fn! {
    /// `dz ← dz ⊙ (1 − a²)`, the tanh derivative from the layer's output `a`.
    pub(crate) fn tanh_backward(dz: &mut [f32], a: &[f32]) {
        for (d, &a) in dz.iter_mut().zip(a) {
            *d *= 1.0 - a * a;
        }
    }
}

simd_fn! {
    /// `out[o] = Σ_b dz[o + b rows]`, summed in order b = 0, 1, ….
    pub(crate) fn row_sums(dz: &[f32], rows: usize, out: &mut [f32]) {
        out[..rows].fill(0.0);
        for col in dz.chunks_exact(rows) {
            for (o, &v) in out[..rows].iter_mut().zip(col) {
                *o += v;
            }
        }
    }
}

simd_fn! {
    /// True when every value is finite (a NaN or ±inf makes `Σ x·0` NaN).
    pub(crate) fn all_finite(x: &[f32]) -> bool {
        let mut acc = [0.0f32; LANES];
        let full = x.len() / LANES * LANES;
        for c in x[..full].chunks_exact(LANES) {
            for k in 0..LANES {
                acc[k] += c[k] * 0.0;
            }
        }
        let mut s = 0.0f32;
        for a in acc {
            s += a;
        }
        for &v in &x[full..] {
            s += v * 0.0;
        }
        s == 0.0
    }
}

/// Adam's moments below the smallest normal f32 are stored as 0 (see [`adam_step`]).
#[inline(always)]
fn flush(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE { 0.0 } else { x }
}

/// The per-element Adam update; returns the new parameter.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn adam_one(
    p: f32,
    g: f32,
    m: &mut f32,
    v: &mut f32,
    beta1: f32,
    beta2: f32,
    step_size: f32,
    inv_bc2_sqrt: f32,
    eps: f32,
) -> f32 {
    *m = flush(beta1 * *m + (1.0 - beta1) * g);
    *v = flush(beta2 * *v + (1.0 - beta2) * (g * g));
    let denom = v.sqrt() * inv_bc2_sqrt + eps;
    p - step_size * (*m / denom)
}

simd_fn! {
    /// One Adam step over flat arrays (PyTorch's formulation):
    /// m ← β1 m + (1−β1) g; v ← β2 v + (1−β2) g²; p ← p − step_size · m / (√v · inv_bc2_sqrt + ε),
    /// with step_size = lr / (1 − β1ᵗ) and inv_bc2_sqrt = 1/√(1 − β2ᵗ). Moments that fall below the
    /// smallest normal f32 (1.2e-38) are stored as 0: gradients that are exactly 0 (dead ReLUs) would
    /// otherwise decay m and v into subnormals, which x86 computes ~100× slower. Then, if `target`
    /// is not empty, the soft update target ← τ p + (1 − τ) target in the same pass. Returns whether
    /// every new parameter is finite.
    pub(crate) fn adam_step(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], target: &mut [f32], beta1: f32, beta2: f32, step_size: f32, inv_bc2_sqrt: f32, eps: f32, tau: f32) -> bool {
        const C: usize = 16;
        let n = p.len();
        let full = n / C * C;
        let keep = 1.0 - tau;
        let soft = !target.is_empty();
        let mut acc = [0.0f32; C];
        let mut i = 0;
        while i < full {
            let (pc, gc) = (&mut p[i..i + C], &g[i..i + C]);
            let (mc, vc) = (&mut m[i..i + C], &mut v[i..i + C]);
            for k in 0..C {
                let np = adam_one(pc[k], gc[k], &mut mc[k], &mut vc[k], beta1, beta2, step_size, inv_bc2_sqrt, eps);
                pc[k] = np;
                acc[k] += np * 0.0;
            }
            if soft {
                let tc = &mut target[i..i + C];
                for k in 0..C {
                    tc[k] = tau * pc[k] + keep * tc[k];
                }
            }
            i += C;
        }
        for j in full..n {
            let np = adam_one(p[j], g[j], &mut m[j], &mut v[j], beta1, beta2, step_size, inv_bc2_sqrt, eps);
            p[j] = np;
            acc[0] += np * 0.0;
            if soft {
                target[j] = tau * np + keep * target[j];
            }
        }
        let mut s = 0.0f32;
        for a in acc {
            s += a;
        }
        s == 0.0
    }
}

simd_fn! {
    /// Soft target update (Lillicrap et al. 2015): θ' ← τ θ + (1 − τ) θ'.
    pub fn soft_update(target: &mut [f32], online: &[f32], tau: f32) {
        let keep = 1.0 - tau;
        for (t, &o) in target.iter_mut().zip(online) {
            *t = tau * o + keep * *t;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dots_match_naive_sums() {
        let n = 70;
        let a: Vec<f32> = (0..n * 3).map(|i| ((i * 7) % 11) as f32 - 5.0).collect();
        let d: Vec<f32> = (0..n * 2).map(|i| ((i * 5) % 13) as f32 - 6.0).collect();
        let mut out = vec![1.0; 6];
        dots(&a, n, 3, &d, 2, &mut out, true);
        for b in 0..2 {
            for j in 0..3 {
                // Small integers: every order of summation is exact.
                let s: f32 = (0..n).map(|i| a[i + j * n] * d[i + b * n]).sum();
                assert_eq!(out[j + b * 3], 1.0 + s);
            }
        }
    }

    #[test]
    fn all_finite_finds_nan_and_inf_anywhere() {
        let mut x = vec![1.0f32; 100];
        assert!(all_finite(&x));
        for i in [0, 31, 32, 99] {
            x[i] = f32::NAN;
            assert!(!all_finite(&x));
            x[i] = f32::NEG_INFINITY;
            assert!(!all_finite(&x));
            x[i] = 1.0;
        }
    }

    #[test]
    fn soft_update_on_known_values() {
        // τ = 0.5: halfway; τ = 1: copy; τ = 0.25: 0.25·4 + 0.75·8 = 7.
        let mut t = [2.0f32, 8.0];
        soft_update(&mut t, &[4.0, 4.0], 0.5);
        assert_eq!(t, [3.0, 6.0]);
        soft_update(&mut t, &[4.0, 0.0], 0.25);
        assert_eq!(t, [3.25, 4.5]);
        soft_update(&mut t, &[-1.0, 9.0], 1.0);
        assert_eq!(t, [-1.0, 9.0]);
    }

    #[test]
    fn thin_kernels_match_naive_products() {
        let (out, inp, batch) = (3, 5, 4);
        let w: Vec<f32> = (0..out * inp).map(|i| i as f32 - 7.0).collect();
        let dz: Vec<f32> = (0..out * batch).map(|i| (i % 5) as f32 - 2.0).collect();
        let x: Vec<f32> = (0..inp * batch).map(|i| (i % 7) as f32 - 3.0).collect();
        let mut gw = vec![0.0; out * inp];
        let mut tmp = vec![0.0; out * inp];
        thin_weight_grad(&dz, &x, out, inp, batch, &mut tmp, &mut gw);
        let mut wt = vec![0.0; out * inp];
        transpose(&w, out, inp, &mut wt);
        let mut dx = vec![0.0; inp * batch];
        thin_input_grad(&wt, &dz, out, inp, batch, &mut dx);
        for o in 0..out {
            for h in 0..inp {
                let s: f32 = (0..batch).map(|b| dz[o + b * out] * x[h + b * inp]).sum();
                assert_eq!(gw[o + h * out], s);
            }
        }
        for b in 0..batch {
            for h in 0..inp {
                let s: f32 = (0..out).map(|o| w[o + h * out] * dz[o + b * out]).sum();
                assert_eq!(dx[h + b * inp], s);
            }
        }
    }
}
