//! The sealed float trait ([`Float`], implemented for `f32` and `f64`) and the SIMD choice kernel.

use std::fmt::{Debug, Display};
use std::marker::PhantomData;
use std::ops::{Add, AddAssign, Div, Mul, Sub};

use pulp::{Arch, Simd, WithSimd};

/// The model's float type: `f32` (the RL path, rl-core's `Real`) or `f64` (reference comparisons).
///
/// Sealed: it cannot be implemented outside this crate.
pub trait Float:
    private::Sealed
    + Copy
    + PartialOrd
    + Debug
    + Display
    + Default
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + AddAssign
    + serde::Serialize
{
}

impl Float for f32 {}
impl Float for f64 {}

#[allow(unreachable_pub)]
pub(crate) mod private {
    use pulp::Arch;

    /// Result of one choice pass over the categories.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub struct Scan {
        /// Category with the largest choice T_j (ties: lowest index).
        pub best: usize,
        /// Category with the largest T_j among those passing vigilance (ties: lowest index).
        pub resonant: Option<usize>,
    }

    /// The crate-internal part of [`super::Float`].
    pub trait Sealed: Sized {
        /// 0.
        const ZERO: Self;
        /// 1.
        const ONE: Self;
        /// Converts a count exactly (counts here are far below 2^24).
        fn from_usize(n: usize) -> Self;
        /// Widens exactly.
        fn to_f64(self) -> f64;
        /// Parses decimal text straight into this type (correctly rounded); used for constants.
        fn parse_decimal(s: &str) -> Self;
        /// Converts an `f64` that a text format parsed from a decimal literal, recovering the literal:
        /// f64's shortest round-trip digits are re-parsed into `Self`, so `0.9` gives the `f32`
        /// nearest 0.9 (not the `f64` nearest 0.9 rounded again). Exact for literals of at most 15
        /// significant digits.
        fn from_parsed_f64(v: f64) -> Self;
        /// Converts an `f32` that a binary format stored (exact).
        fn from_f32(v: f32) -> Self;
        /// Next representable value above a finite `self >= 0`.
        fn next_above(self) -> Self;
        /// Next representable value below a finite `self > 0`.
        fn next_below(self) -> Self;
        /// Deserialises through the right `deserialize_f32`/`deserialize_f64` entry point.
        fn deserialize_exact<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
        /// One pass over `n` categories: numerators |I ∧ w_j| (sums in index order), choice
        /// T_j = num / den_j (den_j = α + |w_j|), vigilance `num >= theta`; see [`crate::FuzzyArt`].
        #[allow(clippy::too_many_arguments)]
        fn scan(
            arch: Arch,
            x: &[Self],
            w: &[Self],
            stride: usize,
            dens: &[Self],
            n: usize,
            theta: Self,
        ) -> Scan;
        /// [`Scan::resonant`] of [`Sealed::scan`], by a pass that tracks only the resonant maximum and
        /// skips most of the weights of categories that provably cannot pass vigilance.
        fn scan_resonant(
            arch: Arch,
            x: &[Self],
            w: &[Self],
            stride: usize,
            dens: &[Self],
            n: usize,
            theta: Self,
        ) -> Option<usize>;
    }
}

use private::Scan;

/// Category capacity is always a multiple of this (covers every SIMD width, 512-bit f32 included).
pub(crate) const CAP_QUANTUM: usize = 16;

/// Padding between weight rows: the row stride is capacity + this, so rows whose capacity is a power
/// of two do not all map to the same cache sets.
pub(crate) const ROW_PAD: usize = CAP_QUANTUM;

/// Arguments of the SIMD choice pass.
struct ScanOp<'a, T> {
    x: &'a [T],
    w: &'a [T],
    stride: usize,
    dens: &'a [T],
    n: usize,
    theta: T,
}

/// Arguments of the resonant-only pass ([`private::Sealed::scan_resonant`]).
struct ResonantOp<'a, T> {
    x: &'a [T],
    w: &'a [T],
    stride: usize,
    dens: &'a [T],
    n: usize,
    theta: T,
}

/// The resonant-only pass bounds a block's numerators after this many input dimensions first …
const PRUNE_FIRST: usize = 8;
/// … then after every this many more.
const PRUNE_STEP: usize = 4;
/// Smallest input dimension d the resonant-only pass prunes at (below it the bound stages cost
/// more than the rows they can skip).
pub(crate) const PRUNE_MIN_DIM: usize = 12;
/// Largest d·u (u the unit roundoff) the pruning bound is proved for (f32: d ≤ 16,384).
const PRUNE_MAX_DU: f64 = 1.0 / 1024.0;

/// Lane indices 0..16.
const IOTA32: [u32; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];
const IOTA64: [u64; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];

macro_rules! impl_float {
    (
        $t:ty, $u:ty, $iota:ident, $vec:ident, $uvec:ident, $deser:ident,
        $splat:ident, $min:ident, $add:ident, $div:ident, $mul:ident, $ge:ident, $gt:ident,
        $select:ident, $max:ident, $or_m:ident, $reduce_max:ident, $as_simd:ident, $as_mut_simd:ident,
        $splat_u:ident, $add_u:ident, $select_u:ident, $as_simd_u:ident, $as_mut_simd_u:ident
    ) => {
        impl WithSimd for ScanOp<'_, $t> {
            type Output = Scan;

            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) -> Scan {
                let lanes = core::mem::size_of::<S::$vec>() / core::mem::size_of::<$t>();
                debug_assert!(CAP_QUANTUM % lanes == 0 && self.stride % CAP_QUANTUM == 0);
                let x = self.x;
                let d = x.len();
                let two_d = 2 * d;
                let stride = self.stride;
                let w = &self.w[..two_d * stride];
                let n_chunks = self.n.div_ceil(lanes);
                let zero = simd.$splat(0.0);
                let one = simd.$splat(1.0);
                let none = simd.$splat(-1.0);
                let theta = simd.$splat(self.theta);
                let iota = S::$as_simd_u(&$iota[..lanes]).0[0];
                // Per-lane trackers (T and index of the best, and of the best passing vigilance;
                // strict `>` keeps the earlier, lower index) and their maxima over lanes, which
                // drive a division-free filter so that most blocks never divide.
                let mut best_tv = none;
                let mut best_iv = simd.$splat_u(0);
                let mut res_tv = none;
                let mut res_iv = simd.$splat_u(0);
                let mut best_v = none;
                let mut res_v = none;

                macro_rules! block {
                    ($k:expr, $nb:literal) => {{
                        let k = $k;
                        let mut acc = [zero; $nb];
                        for i in 0..two_d {
                            let xi = if i < d { x[i] } else { 1.0 - x[i - d] };
                            let xv = simd.$splat(xi);
                            let base = i * stride + k * lanes;
                            let row = S::$as_simd(&w[base..base + $nb * lanes]).0;
                            for b in 0..$nb {
                                acc[b] = simd.$add(acc[b], simd.$min(xv, row[b]));
                            }
                        }
                        let den = S::$as_simd(&self.dens[k * lanes..(k + $nb) * lanes]).0;
                        // Exact filter: T = fl(num / den) > b needs num > b·den (real), and then
                        // fl(b·den) <= num (rounding is monotonic and num is a float). So a lane
                        // with num < fl(b·den) cannot beat the current maximum b.
                        // For the resonant maximum num >= theta is needed too: num >= max(theta,
                        // fl(r·den)). An unused (NaN) slot may pass; that only costs an exact look.
                        let mut any = simd.$gt(zero, one);
                        for b in 0..$nb {
                            let beats_best = simd.$ge(acc[b], simd.$mul(best_v, den[b]));
                            let beats_res = simd.$ge(acc[b], simd.$max(theta, simd.$mul(res_v, den[b])));
                            any = simd.$or_m(any, simd.$or_m(beats_best, beats_res));
                        }
                        if simd.$reduce_max(simd.$select(any, one, zero)) > 0.0 {
                            for b in 0..$nb {
                                let idx = simd.$add_u(simd.$splat_u(((k + b) * lanes) as $u), iota);
                                let t = simd.$div(acc[b], den[b]);
                                let m = simd.$gt(t, best_tv);
                                best_tv = simd.$select(m, t, best_tv);
                                best_iv = simd.$select_u(m, idx, best_iv);
                                let tr = simd.$select(simd.$ge(acc[b], theta), t, none);
                                let m = simd.$gt(tr, res_tv);
                                res_tv = simd.$select(m, tr, res_tv);
                                res_iv = simd.$select_u(m, idx, res_iv);
                            }
                            best_v = simd.$splat(simd.$reduce_max(best_tv));
                            res_v = simd.$splat(simd.$reduce_max(res_tv));
                        }
                    }};
                }

                let mut k = 0;
                while k + 8 <= n_chunks {
                    block!(k, 8);
                    k += 8;
                }
                while k + 2 <= n_chunks {
                    block!(k, 2);
                    k += 2;
                }
                while k < n_chunks {
                    block!(k, 1);
                    k += 1;
                }

                let mut bt = [0.0 as $t; 16];
                let mut bi = [0 as $u; 16];
                let mut rt = [0.0 as $t; 16];
                let mut ri = [0 as $u; 16];
                S::$as_mut_simd(&mut bt[..lanes]).0[0] = best_tv;
                S::$as_mut_simd_u(&mut bi[..lanes]).0[0] = best_iv;
                S::$as_mut_simd(&mut rt[..lanes]).0[0] = res_tv;
                S::$as_mut_simd_u(&mut ri[..lanes]).0[0] = res_iv;
                // The maxima are already splatted in best_v / res_v; the winner is the lowest
                // index among the lanes holding the maximum (branch-free).
                let (bm, rm) = (simd.$reduce_max(best_tv), simd.$reduce_max(res_tv));
                let (mut best, mut res) = (usize::MAX, usize::MAX);
                for l in 0..lanes {
                    best = best.min(if bt[l] == bm { bi[l] as usize } else { usize::MAX });
                    res = res.min(if rt[l] == rm { ri[l] as usize } else { usize::MAX });
                }
                Scan { best: if best == usize::MAX { 0 } else { best }, resonant: (rm >= 0.0).then_some(res) }
            }
        }

        impl WithSimd for ResonantOp<'_, $t> {
            type Output = Option<usize>;

            /// The resonant maximum of [`ScanOp`] (same trackers, same filter, same divisions), with
            /// the best-choice tracking left out and a bound that skips blocks early.
            ///
            /// The bound: with t_i = min(I_i, w_ji) ≥ 0, a dimension's pair t_i + t_(d+i) is at most
            /// x_i + fl(1 − x_i) ≤ 1 + u. After the pairs of the first m dimensions (any order),
            /// summed in `bound`, the numerator (the sequential sum over all 2d terms) satisfies
            /// num ≤ bound + (d − m) + 5.1·d²·u when d·u ≤ 2⁻¹⁰, and fl(bound + rest) with
            /// rest = fl((d − m) + 16·d²·u) exceeds that. So a lane with fl(bound + rest) below
            /// max(θ, fl(r·den)) has num below it too: the exact filter would reject it, and a
            /// block of such lanes is skipped without reading its remaining rows. Any other block
            /// gets the exact pass of [`ScanOp`]; the result is bit for bit that of [`ScanOp`].
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) -> Option<usize> {
                let lanes = core::mem::size_of::<S::$vec>() / core::mem::size_of::<$t>();
                debug_assert!(CAP_QUANTUM % lanes == 0 && self.stride % CAP_QUANTUM == 0);
                let x = self.x;
                let d = x.len();
                let two_d = 2 * d;
                let stride = self.stride;
                let w = &self.w[..two_d * stride];
                let n_chunks = self.n.div_ceil(lanes);
                let zero = simd.$splat(0.0);
                let one = simd.$splat(1.0);
                let none = simd.$splat(-1.0);
                let theta = simd.$splat(self.theta);
                let iota = S::$as_simd_u(&$iota[..lanes]).0[0];
                let unit = f64::from(<$t>::EPSILON) / 2.0;
                let prune = d >= PRUNE_MIN_DIM && d as f64 * unit <= PRUNE_MAX_DU;
                let margin = 16.0 * (d * d) as f64 * unit;
                let mut res_tv = none;
                let mut res_iv = simd.$splat_u(0);
                let mut res_v = none;

                macro_rules! block {
                    ($k:expr, $nb:literal) => {{
                        let k = $k;
                        let den = S::$as_simd(&self.dens[k * lanes..(k + $nb) * lanes]).0;
                        // The exact filter's threshold (as in ScanOp): num >= max(θ, fl(r·den)).
                        let mut thr = [theta; $nb];
                        for b in 0..$nb {
                            thr[b] = simd.$max(theta, simd.$mul(res_v, den[b]));
                        }
                        let mut live = true;
                        if prune {
                            let mut bound = [zero; $nb];
                            let (mut i, mut end) = (0, PRUNE_FIRST.min(d));
                            loop {
                                while i < end {
                                    let xv = simd.$splat(x[i]);
                                    let cv = simd.$splat(1.0 - x[i]);
                                    let lo = i * stride + k * lanes;
                                    let hi = (d + i) * stride + k * lanes;
                                    let row = S::$as_simd(&w[lo..lo + $nb * lanes]).0;
                                    let crow = S::$as_simd(&w[hi..hi + $nb * lanes]).0;
                                    for b in 0..$nb {
                                        bound[b] = simd.$add(bound[b], simd.$min(xv, row[b]));
                                        bound[b] = simd.$add(bound[b], simd.$min(cv, crow[b]));
                                    }
                                    i += 1;
                                }
                                let rest = simd.$splat(((d - i) as f64 + margin) as $t);
                                let mut may_pass = simd.$gt(zero, one);
                                for b in 0..$nb {
                                    let up = simd.$add(bound[b], rest);
                                    may_pass = simd.$or_m(may_pass, simd.$ge(up, thr[b]));
                                }
                                if simd.$reduce_max(simd.$select(may_pass, one, zero)) == 0.0 {
                                    live = false;
                                    break;
                                }
                                if i == d {
                                    break;
                                }
                                end = (end + PRUNE_STEP).min(d);
                            }
                        }
                        if live {
                            let mut acc = [zero; $nb];
                            for i in 0..two_d {
                                let xi = if i < d { x[i] } else { 1.0 - x[i - d] };
                                let xv = simd.$splat(xi);
                                let base = i * stride + k * lanes;
                                let row = S::$as_simd(&w[base..base + $nb * lanes]).0;
                                for b in 0..$nb {
                                    acc[b] = simd.$add(acc[b], simd.$min(xv, row[b]));
                                }
                            }
                            let mut any = simd.$gt(zero, one);
                            for b in 0..$nb {
                                any = simd.$or_m(any, simd.$ge(acc[b], thr[b]));
                            }
                            if simd.$reduce_max(simd.$select(any, one, zero)) > 0.0 {
                                for b in 0..$nb {
                                    let idx = simd.$add_u(simd.$splat_u(((k + b) * lanes) as $u), iota);
                                    let t = simd.$div(acc[b], den[b]);
                                    let tr = simd.$select(simd.$ge(acc[b], theta), t, none);
                                    let m = simd.$gt(tr, res_tv);
                                    res_tv = simd.$select(m, tr, res_tv);
                                    res_iv = simd.$select_u(m, idx, res_iv);
                                }
                                res_v = simd.$splat(simd.$reduce_max(res_tv));
                            }
                        }
                    }};
                }

                let mut k = 0;
                while k + 8 <= n_chunks {
                    block!(k, 8);
                    k += 8;
                }
                while k + 2 <= n_chunks {
                    block!(k, 2);
                    k += 2;
                }
                while k < n_chunks {
                    block!(k, 1);
                    k += 1;
                }

                let mut rt = [0.0 as $t; 16];
                let mut ri = [0 as $u; 16];
                S::$as_mut_simd(&mut rt[..lanes]).0[0] = res_tv;
                S::$as_mut_simd_u(&mut ri[..lanes]).0[0] = res_iv;
                let rm = simd.$reduce_max(res_tv);
                let mut res = usize::MAX;
                for l in 0..lanes {
                    res = res.min(if rt[l] == rm { ri[l] as usize } else { usize::MAX });
                }
                (rm >= 0.0).then_some(res)
            }
        }

        impl private::Sealed for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;

            fn from_usize(n: usize) -> Self {
                n as $t
            }

            fn to_f64(self) -> f64 {
                f64::from(self)
            }

            fn parse_decimal(s: &str) -> Self {
                s.parse().unwrap_or(<$t>::NAN)
            }

            fn from_parsed_f64(v: f64) -> Self {
                if v.is_finite() { format!("{v:e}").parse().unwrap_or(v as $t) } else { v as $t }
            }

            fn from_f32(v: f32) -> Self {
                <$t>::from(v)
            }

            fn next_above(self) -> Self {
                <$t>::from_bits(self.to_bits() + 1)
            }

            fn next_below(self) -> Self {
                <$t>::from_bits(self.to_bits() - 1)
            }

            fn deserialize_exact<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                d.$deser(ExactVisitor::<$t>(PhantomData))
            }

            fn scan(
                arch: Arch,
                x: &[Self],
                w: &[Self],
                stride: usize,
                dens: &[Self],
                n: usize,
                theta: Self,
            ) -> Scan {
                arch.dispatch(ScanOp { x, w, stride, dens, n, theta })
            }

            fn scan_resonant(
                arch: Arch,
                x: &[Self],
                w: &[Self],
                stride: usize,
                dens: &[Self],
                n: usize,
                theta: Self,
            ) -> Option<usize> {
                arch.dispatch(ResonantOp { x, w, stride, dens, n, theta })
            }
        }
    };
}

impl_float!(
    f32,
    u32,
    IOTA32,
    f32s,
    u32s,
    deserialize_f32,
    splat_f32s,
    min_f32s,
    add_f32s,
    div_f32s,
    mul_f32s,
    greater_than_or_equal_f32s,
    greater_than_f32s,
    select_f32s,
    max_f32s,
    or_m32s,
    reduce_max_f32s,
    as_simd_f32s,
    as_mut_simd_f32s,
    splat_u32s,
    add_u32s,
    select_u32s,
    as_simd_u32s,
    as_mut_simd_u32s
);
impl_float!(
    f64,
    u64,
    IOTA64,
    f64s,
    u64s,
    deserialize_f64,
    splat_f64s,
    min_f64s,
    add_f64s,
    div_f64s,
    mul_f64s,
    greater_than_or_equal_f64s,
    greater_than_f64s,
    select_f64s,
    max_f64s,
    or_m64s,
    reduce_max_f64s,
    as_simd_f64s,
    as_mut_simd_f64s,
    splat_u64s,
    add_u64s,
    select_u64s,
    as_simd_u64s,
    as_mut_simd_u64s
);

/// Visitor behind [`private::Sealed::deserialize_exact`].
struct ExactVisitor<F>(PhantomData<F>);

impl<F: Float> serde::de::Visitor<'_> for ExactVisitor<F> {
    type Value = F;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a number")
    }

    fn visit_f32<E: serde::de::Error>(self, v: f32) -> Result<F, E> {
        Ok(F::from_f32(v))
    }

    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<F, E> {
        Ok(F::from_parsed_f64(v))
    }

    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<F, E> {
        Ok(F::parse_decimal(&v.to_string()))
    }

    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<F, E> {
        Ok(F::parse_decimal(&v.to_string()))
    }
}

/// serde `deserialize_with` helper for a float field of the model's type.
pub(crate) fn deserialize_float<'de, F: Float, D: serde::Deserializer<'de>>(d: D) -> Result<F, D::Error> {
    F::deserialize_exact(d)
}

/// A float that (de)serialises through [`deserialize_float`] (used inside vectors).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Exact<F>(pub(crate) F);

impl<F: Float> serde::Serialize for Exact<F> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, F: Float> serde::Deserialize<'de> for Exact<F> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        F::deserialize_exact(d).map(Exact)
    }
}
