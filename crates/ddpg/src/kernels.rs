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

/// Lanes of one partial-sum vector (one AVX-512 register).
const LANES: usize = 16;

/// Adds `a[k] * b[k]` into `acc[k]` for one block of LANES values.
#[inline(always)]
fn mul_acc(acc: &mut [f32; LANES], a: &[f32], b: &[f32]) {
    for ((s, &x), &y) in acc.iter_mut().zip(&a[..LANES]).zip(&b[..LANES]) {
        *s += x * y;
    }
}

/// Sums the lanes of `acc` pairwise in a fixed order: lane k + 8 into lane k, then [`reduce8`].
#[inline(always)]
fn reduce(acc: [f32; LANES]) -> f32 {
    let mut h = [0.0f32; 8];
    for k in 0..8 {
        h[k] = acc[k] + acc[k + 8];
    }
    reduce8(h)
}

/// Lanes k + 4 into k, then k + 2 into k, then lane 0 + lane 1.
#[inline(always)]
fn reduce8(mut h: [f32; 8]) -> f32 {
    for k in 0..4 {
        h[k] += h[k + 4];
    }
    for k in 0..2 {
        h[k] += h[k + 2];
    }
    h[0] + h[1]
}

/// Dot product with two vectors of partial sums (blocks of 2·LANES alternate between them), added
/// up in a fixed order.
#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let (mut acc0, mut acc1) = ([0.0f32; LANES], [0.0f32; LANES]);
    let full = n / (2 * LANES) * (2 * LANES);
    let mut i = 0;
    while i < full {
        mul_acc(&mut acc0, &a[i..i + LANES], &b[i..i + LANES]);
        mul_acc(&mut acc1, &a[i + LANES..i + 2 * LANES], &b[i + LANES..i + 2 * LANES]);
        i += 2 * LANES;
    }
    if i + LANES <= n {
        mul_acc(&mut acc0, &a[i..i + LANES], &b[i..i + LANES]);
        i += LANES;
    }
    for k in 0..LANES {
        acc0[k] += acc1[k];
    }
    let mut s = reduce(acc0);
    for j in i..n {
        s += a[j] * b[j];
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

/// AVX2 version of [`dot`] with the same operations in the same order (two 16-lane partial sums,
/// each as two 8-lane registers; multiply then add; the same pairwise reduction), hence the same bits.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn dot_avx2(a: &[f32], b: &[f32]) -> f32 {
    use std::arch::x86_64::*;
    let n = a.len().min(b.len());
    let (pa, pb) = (a.as_ptr(), b.as_ptr());
    let full = n / (2 * LANES) * (2 * LANES);
    let mut i = 0;
    let mut h = [0.0f32; 8];
    // SAFETY: every load reads 8 floats starting below n − 7 (loop bounds); `h` holds 8 floats.
    unsafe {
        let mul = |k: usize| _mm256_mul_ps(_mm256_loadu_ps(pa.add(k)), _mm256_loadu_ps(pb.add(k)));
        let (mut a0l, mut a0h) = (_mm256_setzero_ps(), _mm256_setzero_ps());
        let (mut a1l, mut a1h) = (_mm256_setzero_ps(), _mm256_setzero_ps());
        while i < full {
            a0l = _mm256_add_ps(a0l, mul(i));
            a0h = _mm256_add_ps(a0h, mul(i + 8));
            a1l = _mm256_add_ps(a1l, mul(i + 16));
            a1h = _mm256_add_ps(a1h, mul(i + 24));
            i += 2 * LANES;
        }
        if i + LANES <= n {
            a0l = _mm256_add_ps(a0l, mul(i));
            a0h = _mm256_add_ps(a0h, mul(i + 8));
            i += LANES;
        }
        // acc0 + acc1 lane-wise, then lane k + 8 into lane k.
        let lo = _mm256_add_ps(a0l, a1l);
        let hi = _mm256_add_ps(a0h, a1h);
        _mm256_storeu_ps(h.as_mut_ptr(), _mm256_add_ps(lo, hi));
    }
    let mut s = reduce8(h);
    for j in i..n {
        s += a[j] * b[j];
    }
    s
}

/// Two dot products `(dot(w, x0), dot(w, x1))` sharing the loads of `w`; each is summed exactly as
/// [`dot`] sums it, so the bits are the same.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn dot2_avx2(w: &[f32], x0: &[f32], x1: &[f32]) -> (f32, f32) {
    use std::arch::x86_64::*;
    let n = w.len().min(x0.len()).min(x1.len());
    let (pw, p0, p1) = (w.as_ptr(), x0.as_ptr(), x1.as_ptr());
    let full = n / (2 * LANES) * (2 * LANES);
    let mut i = 0;
    let (mut h0, mut h1) = ([0.0f32; 8], [0.0f32; 8]);
    // SAFETY: every load reads 8 floats starting below n − 7 (loop bounds); `h0`, `h1` hold 8 floats.
    unsafe {
        let z = _mm256_setzero_ps();
        // Column c's two 16-lane accumulators as (low, high) 8-lane halves: [acc0l, acc0h, acc1l, acc1h].
        let mut c0 = [z; 4];
        let mut c1 = [z; 4];
        while i < full {
            for (q, off) in [0usize, 8, 16, 24].into_iter().enumerate() {
                let wv = _mm256_loadu_ps(pw.add(i + off));
                c0[q] = _mm256_add_ps(c0[q], _mm256_mul_ps(wv, _mm256_loadu_ps(p0.add(i + off))));
                c1[q] = _mm256_add_ps(c1[q], _mm256_mul_ps(wv, _mm256_loadu_ps(p1.add(i + off))));
            }
            i += 2 * LANES;
        }
        if i + LANES <= n {
            for (q, off) in [0usize, 8].into_iter().enumerate() {
                let wv = _mm256_loadu_ps(pw.add(i + off));
                c0[q] = _mm256_add_ps(c0[q], _mm256_mul_ps(wv, _mm256_loadu_ps(p0.add(i + off))));
                c1[q] = _mm256_add_ps(c1[q], _mm256_mul_ps(wv, _mm256_loadu_ps(p1.add(i + off))));
            }
            i += LANES;
        }
        let fold = |c: [__m256; 4]| _mm256_add_ps(_mm256_add_ps(c[0], c[2]), _mm256_add_ps(c[1], c[3]));
        _mm256_storeu_ps(h0.as_mut_ptr(), fold(c0));
        _mm256_storeu_ps(h1.as_mut_ptr(), fold(c1));
    }
    let (mut s0, mut s1) = (reduce8(h0), reduce8(h1));
    for j in i..n {
        s0 += w[j] * x0[j];
        s1 += w[j] * x1[j];
    }
    (s0, s1)
}

/// [`dot`] through AVX2 where the CPU has it (same bits either way).
#[inline]
fn dot_dispatch(a: &[f32], b: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present.
            return unsafe { dot_avx2(a, b) };
        }
    }
    dot(a, b)
}

/// `out[j + b r] (+)= Σ_i a[i + j n] · d[i + b n]` for j < r, b < batch: `out = Aᵀ D` with the
/// columns of A (n × r) and D (n × batch) contiguous. `accumulate` adds to `out` instead of
/// replacing it. Columns of D go two at a time through one pass over A's column (same bits as one
/// at a time).
pub(crate) fn dots(
    a: &[f32],
    n: usize,
    r: usize,
    d: &[f32],
    batch: usize,
    out: &mut [f32],
    accumulate: bool,
) {
    let put = |o: &mut f32, v: f32| *o = if accumulate { *o + v } else { v };
    let mut b = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            while b + 2 <= batch {
                let (x0, x1) = (&d[b * n..(b + 1) * n], &d[(b + 1) * n..(b + 2) * n]);
                for j in 0..r {
                    // SAFETY: AVX2 is present.
                    let (v0, v1) = unsafe { dot2_avx2(&a[j * n..(j + 1) * n], x0, x1) };
                    put(&mut out[j + b * r], v0);
                    put(&mut out[j + (b + 1) * r], v1);
                }
                b += 2;
            }
        }
    }
    while b < batch {
        let col = &d[b * n..(b + 1) * n];
        for j in 0..r {
            put(&mut out[j + b * r], dot_dispatch(&a[j * n..(j + 1) * n], col));
        }
        b += 1;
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

/// True when every value is finite (a NaN or ±inf makes `Σ x·0` NaN).
fn all_finite_portable(x: &[f32]) -> bool {
    let mut s = 0.0f32;
    for c in x.chunks(LANES) {
        let mut acc = [0.0f32; LANES];
        for (a, &v) in acc.iter_mut().zip(c) {
            *a = v * 0.0;
        }
        s += reduce(acc);
    }
    s == 0.0
}

/// AVX2 version of [`all_finite_portable`].
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn all_finite_avx2(x: &[f32]) -> bool {
    use std::arch::x86_64::*;
    let full = x.len() / 32 * 32;
    let p = x.as_ptr();
    let mut h = [0.0f32; 8];
    // SAFETY: every load reads 8 floats below `full` ≤ len; `h` holds 8 floats.
    unsafe {
        let zero = _mm256_setzero_ps();
        let z = |k: usize| _mm256_mul_ps(_mm256_loadu_ps(p.add(k)), zero);
        let (mut a0, mut a1, mut a2, mut a3) = (zero, zero, zero, zero);
        let mut i = 0;
        while i < full {
            a0 = _mm256_add_ps(a0, z(i));
            a1 = _mm256_add_ps(a1, z(i + 8));
            a2 = _mm256_add_ps(a2, z(i + 16));
            a3 = _mm256_add_ps(a3, z(i + 24));
            i += 32;
        }
        _mm256_storeu_ps(h.as_mut_ptr(), _mm256_add_ps(_mm256_add_ps(a0, a1), _mm256_add_ps(a2, a3)));
    }
    reduce8(h) == 0.0 && all_finite_portable(&x[full..])
}

/// True when every value is finite.
pub(crate) fn all_finite(x: &[f32]) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present.
            return unsafe { all_finite_avx2(x) };
        }
    }
    all_finite_portable(x)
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
    fn avx2_dot_gives_the_bits_of_the_portable_one() {
        for n in [0, 1, 15, 16, 17, 31, 32, 33, 64, 300, 601] {
            let a: Vec<f32> = (0..n).map(|i| ((i as f32) * 0.7313).sin() * 1.37).collect();
            let b: Vec<f32> = (0..n).map(|i| ((i as f32) * 1.913).cos() / 3.1).collect();
            assert_eq!(dot_dispatch(&a, &b).to_bits(), dot(&a, &b).to_bits(), "n = {n}");
        }
    }

    #[test]
    fn two_column_dots_give_the_bits_of_single_dots() {
        for n in [5, 16, 40, 64, 600] {
            let (r, batch) = (3, 5);
            let a: Vec<f32> = (0..n * r).map(|i| ((i as f32) * 0.37).sin()).collect();
            let d: Vec<f32> = (0..n * batch).map(|i| ((i as f32) * 0.91).cos() * 0.7).collect();
            let mut out = vec![0.0; r * batch];
            dots(&a, n, r, &d, batch, &mut out, false);
            for b in 0..batch {
                for j in 0..r {
                    let want = dot(&a[j * n..(j + 1) * n], &d[b * n..(b + 1) * n]);
                    assert_eq!(out[j + b * r].to_bits(), want.to_bits(), "n {n} b {b} j {j}");
                }
            }
        }
    }

    #[test]
    fn all_finite_finds_nan_and_inf_anywhere() {
        let mut x = vec![1.0f32; 200];
        assert!(all_finite(&x) && all_finite_portable(&x));
        for i in [0, 31, 32, 63, 64, 127, 128, 199] {
            x[i] = f32::INFINITY;
            assert!(!all_finite_portable(&x));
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
