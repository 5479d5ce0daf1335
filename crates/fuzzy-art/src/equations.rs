//! Fuzzy ART's equations as plain scalar functions (Carpenter, Grossberg & Rosen 1991; Ye & Zhou
//! eq. 1, 3, 4), and the arithmetic pieces of them that the network itself is built from.
//!
//! In every function `input` is a raw input x ∈ [0, 1]^d and `weight` a prototype w_j ∈ [0, 1]^2d.
//! The complement-coded input I = (x, 1 − x) is formed on the fly: I_i = x_i for i < d and
//! I_i = 1 − x_(i−d) for i ≥ d, exactly as [`crate::FuzzyArt::encode`] writes it. Every sum runs in
//! index order i = 0..2d−1, the same operations in the same order as the network's SIMD choice pass
//! and its learning step, so these functions give the network's values bit for bit.

use crate::error::FuzzyArtError;
use crate::float::Float;
use crate::params::{check_choice, check_learning_rate};

/// Choice function (eq. 1): T_j = |I ∧ w_j| / (α + |w_j|).
///
/// ```
/// // x = (0.25, 0.5): I = (0.25, 0.5, 0.75, 0.5); I ∧ w = (0.25, 0.25, 0.75, 0.5), |I ∧ w| = 1.75.
/// let w = [0.25, 0.25, 0.75, 0.75];
/// let t = fuzzy_art::choice(&[0.25, 0.5], &w, 0.001).unwrap();
/// assert_eq!(t, 1.75 / (0.001 + 2.0));
/// ```
///
/// # Errors
/// An invalid input or weight (see [`match_value`]), or α not finite and > 0
/// ([`crate::ParamsError::Choice`] / [`crate::ParamsError::NotANumber`]).
pub fn choice<F: Float>(input: &[F], weight: &[F], alpha: F) -> Result<F, FuzzyArtError> {
    check_pair(input, weight)?;
    check_choice(alpha)?;
    let num = intersection_norm(input, |i| weight[i]);
    Ok(choice_of(num, choice_denominator(alpha, norm(weight.iter().copied()))))
}

/// Match function (eq. 3): M_j = |I ∧ w_j| / |I|, with |I| = d.
///
/// Complement coding makes |I| = d exactly, and the denominator is the integer d itself (as in
/// artlib): a floating-point sum of I's components can differ from d by rounding. The quotient is
/// returned as computed, so it can exceed 1 by rounding (in `f32`, |I ∧ w| summed in `f32` can round
/// above d, giving 1 + 1 ulp); the network reports min(M, 1) and counts those clamps
/// ([`crate::FuzzyArt::match_clamped`]).
///
/// ```
/// let w = [0.25, 0.25, 0.75, 0.75];
/// assert_eq!(fuzzy_art::match_value(&[0.25, 0.5], &w).unwrap(), 0.875); // 1.75 / 2
/// ```
///
/// # Errors
/// An empty input ([`FuzzyArtError::ZeroInputDim`]), an input component that is not a finite value
/// in [0, 1] ([`FuzzyArtError::InputOutOfRange`]), a weight whose length is not 2d
/// ([`FuzzyArtError::Length`]) or a weight component that is not a finite value in [0, 1]
/// ([`FuzzyArtError::WeightOutOfRange`]).
pub fn match_value<F: Float>(input: &[F], weight: &[F]) -> Result<F, FuzzyArtError> {
    check_pair(input, weight)?;
    Ok(match_of(intersection_norm(input, |i| weight[i]), F::from_usize(input.len())))
}

/// Match criterion c_1 (eq. 3): a category with match value M_j resonates when M_j ≥ ρ.
///
/// The crate's only statement of the test: the network's SIMD pass compares |I ∧ w_j| with a
/// threshold θ computed from this function (the smallest θ with `match_criterion(θ / d, ρ)`), which is
/// the same test exactly. NaN never passes.
///
/// ```
/// assert!(fuzzy_art::match_criterion(0.75, 0.75)); // M = ρ resonates
/// assert!(!fuzzy_art::match_criterion(0.74, 0.75));
/// ```
#[inline]
pub fn match_criterion<F: Float>(match_value: F, vigilance: F) -> bool {
    match_value >= vigilance
}

/// Category choice (Ye & Zhou eq. 2, with the vigilance test of eq. 3): the categories are searched
/// in decreasing order of their choice T_j (eq. 1), and the first one whose match value passes
/// vigilance (`match_criterion(M_j, ρ)`) wins; equal choices are searched in increasing index, so
/// the winner is the lowest-indexed category of largest T_j among those passing. `None` when none
/// passes (Fuzzy ART then commits a new category). The portable reference of the network's SIMD
/// choice pass, which picks the same winner bit for bit.
///
/// ```
/// // x = (0.25, 0.5): I = (0.25, 0.5, 0.75, 0.5), d = 2.
/// let a = [0.25, 0.25, 0.75, 0.75]; // T = 1.75 / 2.001, M = 0.875
/// let b = [0.25, 0.5, 0.5, 0.5]; //   T = 1.75 / 1.751, M = 0.875: chosen first
/// let c = [0.0, 0.0, 0.5, 0.5]; //    T = 1.0 / 1.001, M = 0.5: fails ρ = 0.8
/// let w: [&[f64]; 3] = [&a, &b, &c];
/// assert_eq!(fuzzy_art::choose_category(&[0.25, 0.5], w, 0.001, 0.8).unwrap(), Some(1));
/// assert_eq!(fuzzy_art::choose_category(&[0.25, 0.5], w, 0.001, 0.9).unwrap(), None);
/// ```
///
/// # Errors
/// As [`choice`] and [`match_value`], for the first category that is invalid.
pub fn choose_category<'w, F: Float + 'w>(
    input: &[F],
    weights: impl IntoIterator<Item = &'w [F]>,
    alpha: F,
    vigilance: F,
) -> Result<Option<usize>, FuzzyArtError> {
    let mut winner: Option<(usize, F)> = None;
    for (j, w) in weights.into_iter().enumerate() {
        let t = choice(input, w, alpha)?;
        // Strictly greater: an equal choice keeps the lower index, searched first.
        if match_criterion(match_value(input, w)?, vigilance) && winner.is_none_or(|(_, best)| t > best) {
            winner = Some((j, t));
        }
    }
    Ok(winner.map(|(j, _)| j))
}

/// Learning rule (eq. 4, printed with a typo in the paper; the standard rule):
/// w_j ← β (I ∧ w_j) + (1 − β) w_j, evaluated as written (two products and a sum, no fused
/// multiply-add; 1 − β rounded once).
///
/// ```
/// // I ∧ w = (0.25, 0.25, 0.75, 0.5); β = 0.5: 0.5 · (I ∧ w) + 0.5 · w.
/// let w = [0.25, 0.25, 0.75, 0.75];
/// let new = fuzzy_art::learning_update(&[0.25, 0.5], &w, 0.5).unwrap();
/// assert_eq!(new, [0.25, 0.25, 0.75, 0.625]);
/// ```
///
/// # Errors
/// An invalid input or weight (see [`match_value`]), or β outside (0, 1]
/// ([`crate::ParamsError::LearningRate`] / [`crate::ParamsError::NotANumber`]).
pub fn learning_update<F: Float>(input: &[F], weight: &[F], beta: F) -> Result<Vec<F>, FuzzyArtError> {
    check_pair(input, weight)?;
    check_learning_rate(beta)?;
    let keep = F::ONE - beta;
    Ok(weight
        .iter()
        .enumerate()
        .map(|(i, &old)| learned(fuzzy_min(component(input, i), old), old, beta, keep))
        .collect())
}

/// Checks that `x` is a non-empty input in [0, 1] and `w` a weight vector of 2 · len(x) values in [0, 1].
fn check_pair<F: Float>(x: &[F], w: &[F]) -> Result<(), FuzzyArtError> {
    if x.is_empty() {
        return Err(FuzzyArtError::ZeroInputDim);
    }
    check_input_values(x)?;
    if w.len() != 2 * x.len() {
        return Err(FuzzyArtError::Length { what: "weight", got: w.len(), expected: 2 * x.len() });
    }
    for (index, &v) in w.iter().enumerate() {
        if !in_unit(v) {
            return Err(FuzzyArtError::WeightOutOfRange { index, value: v.to_f64() });
        }
    }
    Ok(())
}

/// Checks every component of an input is finite and in [0, 1] (NaN fails).
#[inline]
pub(crate) fn check_input_values<F: Float>(x: &[F]) -> Result<(), FuzzyArtError> {
    for (index, &v) in x.iter().enumerate() {
        if !in_unit(v) {
            return Err(FuzzyArtError::InputOutOfRange { index, value: v.to_f64() });
        }
    }
    Ok(())
}

/// `v` is in [0, 1] (so finite; NaN is not).
#[inline]
pub(crate) fn in_unit<F: Float>(v: F) -> bool {
    v >= F::ZERO && v <= F::ONE
}

/// `std::min(a, b)` of C++: `b` if `b < a`, else `a` (the same value whenever they compare equal);
/// the fuzzy AND ∧ of one component.
#[inline]
pub(crate) fn fuzzy_min<F: Float>(a: F, b: F) -> F {
    if b < a { b } else { a }
}

/// Component i of the complement coding I = (x, 1 − x).
#[inline]
fn component<F: Float>(x: &[F], i: usize) -> F {
    let d = x.len();
    if i < d { x[i] } else { F::ONE - x[i - d] }
}

/// |I ∧ w| with I = (x, 1 − x), summed in index order i = 0..2d−1; `w(i)` is weight component i.
#[inline]
pub(crate) fn intersection_norm<F: Float>(x: &[F], w: impl Fn(usize) -> F) -> F {
    let d = x.len();
    let mut s = F::ZERO;
    for (i, &v) in x.iter().enumerate() {
        s += fuzzy_min(v, w(i));
    }
    for (i, &v) in x.iter().enumerate() {
        s += fuzzy_min(F::ONE - v, w(d + i));
    }
    s
}

/// |w| = Σ w_i in index order.
#[inline]
pub(crate) fn norm<F: Float>(w: impl Iterator<Item = F>) -> F {
    let mut s = F::ZERO;
    for v in w {
        s += v;
    }
    s
}

/// The denominator α + |w_j| of eq. 1 (the network caches it per category).
#[inline]
pub(crate) fn choice_denominator<F: Float>(alpha: F, norm: F) -> F {
    alpha + norm
}

/// T_j = |I ∧ w_j| / (α + |w_j|) from its two parts (the SIMD pass divides the same way).
#[inline]
pub(crate) fn choice_of<F: Float>(num: F, den: F) -> F {
    num / den
}

/// M_j = |I ∧ w_j| / d from the sum.
#[inline]
pub(crate) fn match_of<F: Float>(num: F, dim: F) -> F {
    num / dim
}

/// One component of eq. 4: β · m + keep · old with m = I_i ∧ old and keep = 1 − β.
#[inline]
pub(crate) fn learned<F: Float>(m: F, old: F, beta: F, keep: F) -> F {
    beta * m + keep * old
}
