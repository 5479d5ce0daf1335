//! The Fuzzy ART network: storage, search, learning.

use std::sync::atomic::{AtomicU64, Ordering};

use pulp::Arch;

use crate::aligned::Aligned;
use crate::equations::{
    check_input_values, choice_denominator, fuzzy_min, in_unit, intersection_norm, learned, match_criterion,
    match_of,
};
use crate::error::FuzzyArtError;
use crate::float::{CAP_QUANTUM, Float, PRUNE_MIN_DIM, ROW_PAD, private::Scan};
use crate::params::FuzzyArtValidParams;

/// The outcome of presenting one input (the generic form of `rl_core::Resonance`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzyResonance<F> {
    /// Winning category J (0-based).
    pub category: usize,
    /// Match P_J = min(|I ∧ w_J| / d, 1) before learning (1 for a new category), always in [0, 1].
    ///
    /// The clamp only removes rounding above 1 (f32: 1 + 1 ulp when |I ∧ w_J| rounds above d) and is
    /// counted by [`FuzzyArt::match_clamped`]; it changes no vigilance decision, label or weight.
    pub match_value: F,
    /// The category was committed by this input.
    pub created: bool,
    /// `false` when no category passed vigilance and the best-choice category was used instead.
    pub resonant: bool,
}

/// Fuzzy ART (Carpenter, Grossberg & Rosen 1991) over inputs x ∈ [0, 1]^d, complement-coded as
/// I = (x, 1 − x).
///
/// - choice (eq. 1, [`crate::choice`]) T_j = |I ∧ w_j| / (α + |w_j|), categories searched in
///   decreasing T_j, equal T_j to the lower index;
/// - match (eq. 3, [`crate::match_value`]) M_j = |I ∧ w_j| / d, the first category with M_j ≥ ρ
///   ([`crate::match_criterion`]) resonates;
/// - learning (eq. 4, [`crate::learning_update`]) w_J ← β (I ∧ w_J) + (1 − β) w_J, evaluated as
///   written (no fused multiply-add);
/// - no resonance: a new category w = I (or, at `max_categories`, the best-choice category learns
///   and the result says `resonant = false`);
/// - the reported match value is min(M_J, 1), each clamp counted ([`FuzzyArt::match_clamped`]).
///
/// Every sum runs in index order i = 0..2d−1, so an `f64` model reproduces artlib 0.1.12's
/// compiled `FuzzyART` label for label and weight for weight.
///
/// Storage is dimension-major (for each i, the categories contiguous, capacity a multiple of 16
/// with doubling growth; rows 64-byte aligned and a line apart from a power-of-two stride) and the
/// choice pass is vectorised across categories with runtime SIMD dispatch (`pulp`); each category's
/// sum is still sequential, so results are bit-identical to a scalar implementation. A single pass
/// tracks both the overall best-choice category and the best category among those passing
/// vigilance, which is exactly what a search in sorted order finds; `learn` below `max_categories`
/// (and, from d = 12 on, every search) first runs a pass that tracks only the latter and skips the
/// remaining rows of any block of categories a bound shows cannot pass vigilance, so the full pass
/// runs only when its best-choice category is needed.
#[derive(Clone, Debug)]
pub struct FuzzyArt<F: Float> {
    pub(crate) params: FuzzyArtValidParams<F>,
    pub(crate) input_dim: usize,
    n: usize,
    cap: usize,
    /// Weight i of category j at `w[i * stride + j]`, i < 2d, with `stride = cap + ROW_PAD`.
    stride: usize,
    w: Aligned<F>,
    /// α + |w_j| (the choice denominator, |w_j| summed in index order), NaN for unused slots.
    dens: Vec<F>,
    /// Smallest numerator with fl(num / d) ≥ ρ: `num >= theta` is exactly the match test.
    theta: F,
    dim: F,
    one_minus_beta: F,
    /// Reported match values clamped from above 1 to 1.
    clamped: ClampCount,
    pub(crate) arch: Arch,
}

/// A count that `&self` methods (`classify`) can increment; relaxed atomics, only the total matters.
#[derive(Debug, Default)]
struct ClampCount(AtomicU64);

impl Clone for ClampCount {
    fn clone(&self) -> Self {
        Self(AtomicU64::new(self.0.load(Ordering::Relaxed)))
    }
}

impl<F: Float> FuzzyArt<F> {
    /// A network with no categories for inputs of length `input_dim`.
    ///
    /// # Errors
    /// [`FuzzyArtError::ZeroInputDim`] when `input_dim` is 0.
    pub fn new(params: FuzzyArtValidParams<F>, input_dim: usize) -> Result<Self, FuzzyArtError> {
        if input_dim == 0 {
            return Err(FuzzyArtError::ZeroInputDim);
        }
        let dim = F::from_usize(input_dim);
        Ok(Self {
            theta: match_threshold(params.vigilance(), dim),
            one_minus_beta: F::ONE - params.learning_rate(),
            params,
            input_dim,
            n: 0,
            cap: 0,
            stride: 0,
            w: Aligned::default(),
            dens: Vec::new(),
            dim,
            clamped: ClampCount::default(),
            arch: Arch::new(),
        })
    }

    /// How many reported match values were clamped from above 1 to exactly 1 (by `learn`,
    /// `classify` and `fit`; rounding only, see [`FuzzyResonance::match_value`]). Saved with the model.
    pub fn match_clamped(&self) -> u64 {
        self.clamped.0.load(Ordering::Relaxed)
    }

    /// Sets the clamp count (restoring a saved model).
    pub(crate) fn set_match_clamped(&mut self, count: u64) {
        *self.clamped.0.get_mut() = count;
    }

    /// The checked parameters.
    pub fn params(&self) -> &FuzzyArtValidParams<F> {
        &self.params
    }

    /// Length d of raw inputs.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// Length 2d of encoded inputs and prototypes.
    pub fn state_dim(&self) -> usize {
        2 * self.input_dim
    }

    /// Number of committed categories.
    pub fn n_categories(&self) -> usize {
        self.n
    }

    /// Checks that `x` has length d and every component is finite and in [0, 1].
    ///
    /// # Errors
    /// [`FuzzyArtError::Length`] (`what: "input"`) or [`FuzzyArtError::InputOutOfRange`] naming the
    /// index and value.
    pub fn check_input(&self, x: &[F]) -> Result<(), FuzzyArtError> {
        if x.len() != self.input_dim {
            return Err(FuzzyArtError::Length { what: "input", got: x.len(), expected: self.input_dim });
        }
        check_input_values(x)
    }

    /// Writes the complement coding I = (x, 1 − x) of `x` into `out` (length 2d).
    ///
    /// # Errors
    /// An invalid input, or `out` of the wrong length.
    pub fn encode(&self, x: &[F], out: &mut [F]) -> Result<(), FuzzyArtError> {
        self.check_input(x)?;
        if out.len() != self.state_dim() {
            return Err(FuzzyArtError::Length { what: "output", got: out.len(), expected: self.state_dim() });
        }
        let (a, b) = out.split_at_mut(self.input_dim);
        for ((o, c), &v) in a.iter_mut().zip(b.iter_mut()).zip(x) {
            *o = v;
            *c = F::ONE - v;
        }
        Ok(())
    }

    /// Copies the prototype w_j (length 2d) into `out`.
    ///
    /// # Errors
    /// An unknown category or `out` of the wrong length.
    pub fn write_prototype(&self, category: usize, out: &mut [F]) -> Result<(), FuzzyArtError> {
        if category >= self.n {
            return Err(FuzzyArtError::UnknownCategory { category, count: self.n });
        }
        if out.len() != self.state_dim() {
            return Err(FuzzyArtError::Length { what: "output", got: out.len(), expected: self.state_dim() });
        }
        let w = self.w.as_slice();
        for (i, o) in out.iter_mut().enumerate() {
            *o = w[i * self.stride + category];
        }
        Ok(())
    }

    /// All prototypes, one `Vec` of length 2d per category, in category order.
    pub fn prototypes(&self) -> Vec<Vec<F>> {
        let w = self.w.as_slice();
        (0..self.n).map(|j| (0..self.state_dim()).map(|i| w[i * self.stride + j]).collect()).collect()
    }

    /// Presents `x` and learns from it (one step of online training).
    ///
    /// # Errors
    /// An invalid input, or [`FuzzyArtError::OutOfMemory`] when a new category needs more storage
    /// than can be reserved (nothing changes then).
    pub fn learn(&mut self, x: &[F]) -> Result<FuzzyResonance<F>, FuzzyArtError> {
        self.check_input(x)?;
        self.learn_unchecked(x)
    }

    /// Finds the category of `x` without learning: the first category passing vigilance in choice
    /// order, or else the best-choice category with `resonant = false`.
    ///
    /// # Errors
    /// An invalid input, or [`FuzzyArtError::Empty`] with no categories.
    pub fn classify(&self, x: &[F]) -> Result<FuzzyResonance<F>, FuzzyArtError> {
        self.check_input(x)?;
        if self.n == 0 {
            return Err(FuzzyArtError::Empty);
        }
        let (category, resonant) = self.resonant_or_best(x);
        let match_value = self.report_match(self.match_value(x, category));
        Ok(FuzzyResonance { category, match_value, created: false, resonant })
    }

    /// Trains online on a row-major data set (`rows.len()` a multiple of d) for `epochs` passes in
    /// row order, and returns each row's category as presented in the last epoch.
    ///
    /// Every row is checked before anything is learnt.
    ///
    /// # Errors
    /// [`FuzzyArtError::ZeroEpochs`], [`FuzzyArtError::RowsLength`] or
    /// [`FuzzyArtError::RowOutOfRange`] naming the row, index and value; or, part-way,
    /// [`FuzzyArtError::OutOfMemory`] as [`FuzzyArt::learn`].
    pub fn fit(&mut self, rows: &[F], epochs: usize) -> Result<Vec<usize>, FuzzyArtError> {
        if epochs == 0 {
            return Err(FuzzyArtError::ZeroEpochs);
        }
        self.check_rows(rows)?;
        let mut labels = vec![0; rows.len() / self.input_dim];
        for _ in 0..epochs {
            for (label, x) in labels.iter_mut().zip(rows.chunks_exact(self.input_dim)) {
                *label = self.learn_unchecked(x)?.category;
            }
        }
        Ok(labels)
    }

    /// The category of every row of a row-major data set, by [`FuzzyArt::classify`] (no learning).
    ///
    /// # Errors
    /// As [`FuzzyArt::fit`], or [`FuzzyArtError::Empty`] with no categories.
    pub fn labels(&self, rows: &[F]) -> Result<Vec<usize>, FuzzyArtError> {
        self.check_rows(rows)?;
        if self.n == 0 {
            return Err(FuzzyArtError::Empty);
        }
        Ok(rows.chunks_exact(self.input_dim).map(|x| self.resonant_or_best(x).0).collect())
    }

    fn check_rows(&self, rows: &[F]) -> Result<(), FuzzyArtError> {
        if !rows.len().is_multiple_of(self.input_dim) {
            return Err(FuzzyArtError::RowsLength { len: rows.len(), input_dim: self.input_dim });
        }
        for (row, x) in rows.chunks_exact(self.input_dim).enumerate() {
            if let Err(FuzzyArtError::InputOutOfRange { index, value }) = self.check_input(x) {
                return Err(FuzzyArtError::RowOutOfRange { row, index, value });
            }
        }
        Ok(())
    }

    /// `learn` on a checked input.
    pub(crate) fn learn_unchecked(&mut self, x: &[F]) -> Result<FuzzyResonance<F>, FuzzyArtError> {
        if self.n == 0 {
            return self.commit(x);
        }
        // Below `max_categories` the best-choice category is never needed: the resonant-only pass.
        let at_max = matches!(self.params.max_categories(), Some(max) if self.n >= max.get());
        let chosen =
            if at_max { Some(self.resonant_or_best(x)) } else { self.scan_resonant(x).map(|j| (j, true)) };
        match chosen {
            Some((j, resonant)) => {
                let raw = self.update(x, j);
                let match_value = self.report_match(raw);
                Ok(FuzzyResonance { category: j, match_value, created: false, resonant })
            }
            None => self.commit(x),
        }
    }

    /// The SIMD choice pass over all categories (best choice, and best passing vigilance).
    pub(crate) fn scan(&self, x: &[F]) -> Scan {
        F::scan(self.arch, x, self.w.as_slice(), self.stride, &self.dens, self.n, self.theta)
    }

    /// The first category in choice order passing vigilance (`true`), else the best-choice one
    /// (`false`). From [`PRUNE_MIN_DIM`] on, the resonant-only pass first and the full pass only when
    /// nothing resonates; below it (where nothing is skipped), one full pass.
    fn resonant_or_best(&self, x: &[F]) -> (usize, bool) {
        if self.input_dim >= PRUNE_MIN_DIM {
            match self.scan_resonant(x) {
                Some(j) => (j, true),
                None => (self.scan(x).best, false),
            }
        } else {
            let scan = self.scan(x);
            scan.resonant.map_or((scan.best, false), |j| (j, true))
        }
    }

    /// `self.scan(x).resonant` by the resonant-only pass, which skips the rest of a block as soon as
    /// a bound shows that none of its categories can pass vigilance (bit-identical, faster).
    pub(crate) fn scan_resonant(&self, x: &[F]) -> Option<usize> {
        F::scan_resonant(self.arch, x, self.w.as_slice(), self.stride, &self.dens, self.n, self.theta)
    }

    /// The cached choice denominator α + |w_j| of category j.
    #[cfg(test)]
    pub(crate) fn choice_den(&self, j: usize) -> F {
        self.dens[j]
    }

    /// M_j = |I ∧ w_j| / d, the sum in index order (as [`crate::match_value`]).
    fn match_value(&self, x: &[F], j: usize) -> F {
        let stride = self.stride;
        let w = self.w.as_slice();
        match_of(intersection_norm(x, |i| w[i * stride + j]), self.dim)
    }

    /// The reported match value: min(m, 1), a clamp counted (m ≥ 0 always: a sum of minima of
    /// values in [0, 1]).
    fn report_match(&self, m: F) -> F {
        if m > F::ONE {
            self.clamped.0.fetch_add(1, Ordering::Relaxed);
            F::ONE
        } else {
            m
        }
    }

    /// w_j ← β (I ∧ w_j) + (1 − β) w_j (as [`crate::learning_update`]), |w_j| recomputed in index
    /// order; returns the raw match M_j = |I ∧ w_j| / d of the weights before the update (the same
    /// sum as [`Self::match_value`]).
    fn update(&mut self, x: &[F], j: usize) -> F {
        let (d, stride) = (self.input_dim, self.stride);
        let (beta, keep) = (self.params.learning_rate(), self.one_minus_beta);
        let mut num = F::ZERO;
        let mut norm = F::ZERO;
        let mut step = |slot: &mut F, input: F| {
            let old = *slot;
            let m = fuzzy_min(input, old);
            num += m;
            let new = learned(m, old, beta, keep);
            *slot = new;
            norm += new;
        };
        let w = self.w.as_mut_slice();
        for (i, &v) in x.iter().enumerate() {
            step(&mut w[i * stride + j], v);
        }
        for (i, &v) in x.iter().enumerate() {
            step(&mut w[(d + i) * stride + j], F::ONE - v);
        }
        self.dens[j] = choice_denominator(self.params.choice(), norm);
        match_of(num, self.dim)
    }

    /// Commits a new category w = I.
    fn commit(&mut self, x: &[F]) -> Result<FuzzyResonance<F>, FuzzyArtError> {
        if self.n == self.cap {
            self.grow()?;
        }
        let j = self.n;
        let (d, stride) = (self.input_dim, self.stride);
        let mut norm = F::ZERO;
        let w = self.w.as_mut_slice();
        for (i, &v) in x.iter().enumerate() {
            w[i * stride + j] = v;
            norm += v;
        }
        for (i, &v) in x.iter().enumerate() {
            let c = F::ONE - v;
            w[(d + i) * stride + j] = c;
            norm += c;
        }
        self.dens[j] = choice_denominator(self.params.choice(), norm);
        self.n += 1;
        Ok(FuzzyResonance { category: j, match_value: F::ONE, created: true, resonant: true })
    }

    /// Doubles the capacity (at least [`CAP_QUANTUM`]), keeping the dimension-major layout. Both
    /// buffers are reserved fallibly first, so that a refusal changes nothing.
    fn grow(&mut self) -> Result<(), FuzzyArtError> {
        let new_cap = (self.cap * 2).max(CAP_QUANTUM);
        let new_stride = new_cap + ROW_PAD;
        let two_d = self.state_dim();
        let oom = |source| FuzzyArtError::OutOfMemory { categories: new_cap, source };
        self.dens.try_reserve_exact(new_cap - self.dens.len()).map_err(oom)?;
        let mut w = Aligned::try_zeros(two_d.saturating_mul(new_stride)).map_err(oom)?;
        let (old, new) = (self.w.as_slice(), w.as_mut_slice());
        for i in 0..two_d {
            new[i * new_stride..i * new_stride + self.n]
                .copy_from_slice(&old[i * self.stride..i * self.stride + self.n]);
        }
        self.w = w;
        self.dens.resize(new_cap, F::parse_decimal("NaN"));
        self.cap = new_cap;
        self.stride = new_stride;
        Ok(())
    }

    /// Rebuilds a network from category-major prototypes (each checked to be 2d values in [0, 1]).
    pub(crate) fn from_prototypes(
        params: FuzzyArtValidParams<F>,
        input_dim: usize,
        prototypes: impl ExactSizeIterator<Item = Vec<F>>,
    ) -> Result<Self, FuzzyArtError> {
        let mut art = Self::new(params, input_dim)?;
        let two_d = art.state_dim();
        let n = prototypes.len();
        let mut cap = CAP_QUANTUM;
        while cap < n {
            cap *= 2;
        }
        let stride = cap + ROW_PAD;
        art.cap = cap;
        art.stride = stride;
        art.w = Aligned::zeros(two_d * stride);
        art.dens = vec![F::parse_decimal("NaN"); cap];
        for (j, p) in prototypes.enumerate() {
            if p.len() != two_d {
                return Err(FuzzyArtError::Model {
                    detail: format!("category {j} has {} weights, expected 2 * input_dim = {two_d}", p.len()),
                });
            }
            let mut norm = F::ZERO;
            for (i, &v) in p.iter().enumerate() {
                if !in_unit(v) {
                    return Err(FuzzyArtError::Model {
                        detail: format!("category {j} weight {i} = {v} is not a finite value in [0, 1]"),
                    });
                }
                art.w.as_mut_slice()[i * stride + j] = v;
                norm += v;
            }
            art.dens[j] = choice_denominator(art.params.choice(), norm);
        }
        art.n = n;
        Ok(art)
    }
}

/// The smallest `num >= 0` with `match_criterion(fl(num / d), ρ)` (fl(num / d) is monotonic in num,
/// so the match test on M = num / d is exactly `num >= theta`).
pub(crate) fn match_threshold<F: Float>(rho: F, dim: F) -> F {
    let passes = |num: F| match_criterion(match_of(num, dim), rho);
    let mut t = rho * dim;
    while !passes(t) {
        t = t.next_above();
    }
    while t > F::ZERO && passes(t.next_below()) {
        t = t.next_below();
    }
    t
}
