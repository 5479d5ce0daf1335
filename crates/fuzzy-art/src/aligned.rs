//! A buffer of floats whose data starts on a cache-line boundary.

use crate::float::Float;

/// Bytes of a cache line: the alignment of [`Aligned`]'s data.
const LINE: usize = 64;

/// A fixed-length buffer of `F` whose first element is 64-byte aligned (when the allocator allows
/// it), so that SIMD loads of whole rows never straddle two cache lines. A `Vec<F>` is only
/// aligned to 16 bytes by the allocator, which splits half of the 32-byte AVX2 loads; this one
/// over-allocates by one line and starts at the first aligned element. `Clone` realigns.
#[derive(Debug, Default)]
pub(crate) struct Aligned<F> {
    buf: Vec<F>,
    off: usize,
    len: usize,
}

impl<F: Float> Aligned<F> {
    /// `len` zeros.
    pub(crate) fn zeros(len: usize) -> Self {
        let slack = LINE / std::mem::size_of::<F>();
        let buf = vec![F::ZERO; len + slack];
        // `align_offset` may decline (usize::MAX); then the data is merely unaligned, never wrong.
        let off = match buf.as_ptr().align_offset(LINE) {
            off if off <= slack => off,
            _ => 0,
        };
        Self { buf, off, len }
    }

    /// `len` zeros, or the allocator's refusal (never an abort).
    pub(crate) fn try_zeros(len: usize) -> Result<Self, std::collections::TryReserveError> {
        let slack = LINE / std::mem::size_of::<F>();
        let mut buf = Vec::new();
        buf.try_reserve_exact(len.saturating_add(slack))?;
        buf.resize(len + slack, F::ZERO);
        let off = match buf.as_ptr().align_offset(LINE) {
            off if off <= slack => off,
            _ => 0,
        };
        Ok(Self { buf, off, len })
    }

    /// The `len` elements.
    pub(crate) fn as_slice(&self) -> &[F] {
        &self.buf[self.off..self.off + self.len]
    }

    /// The `len` elements, mutably.
    pub(crate) fn as_mut_slice(&mut self) -> &mut [F] {
        &mut self.buf[self.off..self.off + self.len]
    }
}

impl<F: Float> Clone for Aligned<F> {
    fn clone(&self) -> Self {
        let mut c = Self::zeros(self.len);
        c.as_mut_slice().copy_from_slice(self.as_slice());
        c
    }
}

#[cfg(test)]
mod tests {
    use super::Aligned;

    #[test]
    fn data_is_line_aligned_and_clone_realigns() {
        for len in [0, 1, 17, 1000, 100_000] {
            let mut a = Aligned::<f32>::zeros(len);
            assert_eq!(a.as_slice().len(), len);
            assert!(a.as_slice().iter().all(|&v| v == 0.0));
            for (i, v) in a.as_mut_slice().iter_mut().enumerate() {
                *v = i as f32;
            }
            let b = a.clone();
            assert_eq!(a.as_slice(), b.as_slice());
            for s in [a.as_slice(), b.as_slice()] {
                assert_eq!(s.as_ptr() as usize % 64, 0, "len {len}");
            }
            let c = Aligned::<f64>::zeros(len);
            assert_eq!(c.as_slice().as_ptr() as usize % 64, 0, "len {len}");
            let t = Aligned::<f32>::try_zeros(len).unwrap();
            assert!(t.as_slice().len() == len && t.as_slice().iter().all(|&v| v == 0.0));
            assert_eq!(t.as_slice().as_ptr() as usize % 64, 0, "len {len}");
        }
        // More than any allocator grants: refused, not an abort.
        assert!(Aligned::<f32>::try_zeros(usize::MAX / 8).is_err());
        assert!(Aligned::<f64>::try_zeros(usize::MAX).is_err());
    }
}
