//! The most memory a [`crate::FuzzyArt`] takes, from its checked parameters: its weights grow with
//! the categories it commits (capacity doubling from 16, each of the 2d rows padded and the buffer
//! line-aligned), so only `max_categories` bounds them. `tests/memory.rs` checks the bound against
//! the bytes really allocated, under a counting allocator.

use crate::float::{CAP_QUANTUM, Float};
use crate::params::FuzzyArtValidParams;

/// Bytes of the weight buffer at capacity `cap` (2d rows of `cap` plus one quantum of padding,
/// plus one cache line of alignment slack) and of the choice denominators (`cap`).
fn storage<F>(two_d: u64, cap: u64) -> u64 {
    let size = std::mem::size_of::<F>() as u64;
    let weights = two_d.saturating_mul(cap.saturating_add(CAP_QUANTUM as u64)).saturating_mul(size) + 64;
    weights.saturating_add(cap.saturating_mul(size))
}

impl<F: Float> FuzzyArtValidParams<F> {
    /// The most bytes a network of these parameters on inputs of `input_dim` values takes over its
    /// life, at `max_categories` categories: its storage at the capacity that holds them, plus the
    /// larger of what growing to it keeps alive (the storage at half that capacity, copied from)
    /// and what saving or loading its state does (two copies of the weights, category by category,
    /// and their vectors). `None` without `max_categories`: the network grows without bound.
    pub fn max_bytes(&self, input_dim: usize) -> Option<u64> {
        let max = self.max_categories()?.get() as u64;
        let two_d = 2 * input_dim as u64;
        let mut cap = CAP_QUANTUM as u64;
        while cap < max {
            cap = cap.saturating_mul(2);
        }
        let size = std::mem::size_of::<F>() as u64;
        let grow = if cap > CAP_QUANTUM as u64 { storage::<F>(two_d, cap / 2) } else { 0 };
        let copies = max.saturating_mul(two_d.saturating_mul(size).saturating_mul(2).saturating_add(24));
        Some(storage::<F>(two_d, cap).saturating_add(grow.max(copies)))
    }

    /// The bytes one more category takes once stored: its 2d weights and its choice denominator.
    pub fn bytes_per_category(input_dim: usize) -> u64 {
        (2 * input_dim as u64 + 1) * std::mem::size_of::<F>() as u64
    }
}

#[cfg(feature = "rl")]
impl FuzzyArtValidParams<f32> {
    /// [`FuzzyArtValidParams::max_bytes`] as a memory need keyed `max_categories` (relative to the
    /// clusterer's section), unbounded without it.
    pub fn memory(&self, input_dim: usize) -> rl_core::memory::MemoryNeed {
        use rl_core::memory::{Bound, Bytes, MemoryNeed};
        let bound = match self.max_bytes(input_dim) {
            Some(b) => Bound::AtMost(Bytes(b)),
            None => Bound::Unbounded { per: Bytes(Self::bytes_per_category(input_dim)), unit: "category" },
        };
        MemoryNeed::new("max_categories", "Fuzzy ART", bound)
    }
}

#[cfg(test)]
mod tests {
    use std::num::NonZeroUsize;

    use crate::FuzzyArtParams;

    #[test]
    fn bytes_by_hand() {
        let p = |max: Option<usize>| {
            FuzzyArtParams::<f32>::default().max_categories(max.and_then(NonZeroUsize::new)).check().unwrap()
        };
        // d = 9 (2d = 18), at most 100 categories: capacity 128. Storage 18 × (128 + 16) × 4 + 64
        // + 128 × 4 = 10,944; growing from 64 keeps 18 × 80 × 4 + 64 + 64 × 4 = 6,080 alive; a
        // checkpoint's two copies 100 × (18 × 4 × 2 + 24) = 16,800, the larger.
        assert_eq!(p(Some(100)).max_bytes(9), Some(10_944 + 16_800));
        // 1,000 categories of d = 2 (capacity 1,024): storage 4 × 1,040 × 4 + 64 + 1,024 × 4; the
        // copies (1,000 × (4 × 4 × 2 + 24) = 56,000) again outweigh the grow (10,560).
        let storage = 4 * (1024 + 16) * 4 + 64 + 1024 * 4;
        assert_eq!(p(Some(1000)).max_bytes(2), Some(storage + 56_000));
        // At most 16: one allocation, no grow.
        assert_eq!(p(Some(3)).max_bytes(1), Some(2 * 32 * 4 + 64 + 16 * 4 + 3 * (2 * 4 * 2 + 24)));
        assert_eq!(p(None).max_bytes(9), None);
        assert_eq!(crate::FuzzyArtValidParams::<f32>::bytes_per_category(9), 76);
        assert_eq!(crate::FuzzyArtValidParams::<f64>::bytes_per_category(9), 152);
    }

    #[cfg(feature = "rl")]
    #[test]
    fn the_memory_need_is_unbounded_without_max_categories() {
        use rl_core::memory::{Bound, Bytes};
        let p = FuzzyArtParams::<f32>::default().check().unwrap();
        let n = p.memory(9).within("arms[1].clusterer.fuzzy_art");
        assert_eq!(n.key, "arms[1].clusterer.fuzzy_art.max_categories");
        assert_eq!(n.bound, Bound::Unbounded { per: Bytes(76), unit: "category" });
        let capped = FuzzyArtParams::<f32>::default().max_categories(NonZeroUsize::new(100)).check().unwrap();
        assert_eq!(capped.memory(9).bound, Bound::AtMost(Bytes(10_944 + 16_800)));
    }
}
