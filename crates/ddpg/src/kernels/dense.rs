//! Dot products, thin layers (≤ 4 outputs), transposes and the finiteness check.

use super::{KernelLevel, kernel_level};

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
pub(super) fn dot(a: &[f32], b: &[f32]) -> f32 {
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

/// [`dot`] through AVX2 at [`KernelLevel::Avx2`] and above (same bits either way).
#[inline]
pub(super) fn dot_dispatch(a: &[f32], b: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    {
        if kernel_level() >= KernelLevel::Avx2 {
            // SAFETY: these levels were detected with AVX2 present.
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
        if kernel_level() >= KernelLevel::Avx2 {
            while b + 2 <= batch {
                let (x0, x1) = (&d[b * n..(b + 1) * n], &d[(b + 1) * n..(b + 2) * n]);
                for j in 0..r {
                    // SAFETY: this level was detected with AVX2 present.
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

/// True when every value is finite (a NaN or ±inf makes `Σ x·0` NaN).
pub(super) fn all_finite_portable(x: &[f32]) -> bool {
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

/// True when every value is finite (through AVX2 at [`KernelLevel::Avx2`] and above).
pub(crate) fn all_finite(x: &[f32]) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if kernel_level() >= KernelLevel::Avx2 {
            // SAFETY: these levels were detected with AVX2 present.
            return unsafe { all_finite_avx2(x) };
        }
    }
    all_finite_portable(x)
}
