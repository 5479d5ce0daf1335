//! Element-wise passes: bias, activations and their derivatives, row sums, Adam and the soft
//! target update.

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

/// Adam's moments below the smallest normal f32 are stored as 0 (see [`adam_step_and_soft_update`]).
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

/// Soft target update θ' ← τ θ + (1 − τ) θ' (Lillicrap et al. 2015, Algorithm 1 step 15) over
/// two slices of equal length: the one formula every soft update runs (inlined into the calling
/// kernel).
#[inline(always)]
pub(crate) fn soft_update(target: &mut [f32], online: &[f32], tau: f32) {
    let keep = 1.0 - tau;
    for (t, &o) in target.iter_mut().zip(online) {
        *t = tau * o + keep * *t;
    }
}

simd_fn! {
    /// [`soft_update`] of a whole parameter vector on its own (exported as `ops::soft_update`).
    pub(crate) fn soft_update_params(target: &mut [f32], online: &[f32], tau: f32) {
        soft_update(target, online, tau);
    }
}

simd_fn! {
    /// One Adam step over flat arrays (PyTorch's formulation):
    /// m ← β1 m + (1−β1) g; v ← β2 v + (1−β2) g²; p ← p − step_size · m / (√v · inv_bc2_sqrt + ε),
    /// with step_size = lr / (1 − β1ᵗ) and inv_bc2_sqrt = 1/√(1 − β2ᵗ). Moments that fall below the
    /// smallest normal f32 (1.2e-38) are stored as 0: gradients that are exactly 0 (dead ReLUs) would
    /// otherwise decay m and v into subnormals, which x86 computes ~100× slower. Then, if `target`
    /// is not empty, the [`soft_update`] target ← τ p + (1 − τ) target in the same pass, block by
    /// block of 16 freshly stepped parameters. Returns whether every new parameter is finite.
    pub(crate) fn adam_step_and_soft_update(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], target: &mut [f32], beta1: f32, beta2: f32, step_size: f32, inv_bc2_sqrt: f32, eps: f32, tau: f32) -> bool {
        const C: usize = 16;
        let n = p.len();
        let full = n / C * C;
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
                soft_update(&mut target[i..i + C], pc, tau);
            }
            i += C;
        }
        for j in full..n {
            let np = adam_one(p[j], g[j], &mut m[j], &mut v[j], beta1, beta2, step_size, inv_bc2_sqrt, eps);
            p[j] = np;
            acc[0] += np * 0.0;
            if soft {
                soft_update(&mut target[j..=j], &p[j..=j], tau);
            }
        }
        let mut s = 0.0f32;
        for a in acc {
            s += a;
        }
        s == 0.0
    }
}
