//! Observation and action spaces.

use crate::Real;

/// Shape and finite bounds of an environment's observations; actions are always in [-1, 1].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvSpec {
    /// Length of an observation.
    pub obs_dim: usize,
    /// Length of an action.
    pub act_dim: usize,
    /// Lower bound of each observation feature.
    pub obs_low: Vec<Real>,
    /// Upper bound of each observation feature.
    pub obs_high: Vec<Real>,
}

/// An `EnvSpec` or an input checked against it is malformed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpecError {
    /// `obs_low`/`obs_high` do not have `obs_dim` entries.
    #[error("{field} has {got} entries, expected obs_dim = {expected}")]
    BoundsLength {
        /// `obs_low` or `obs_high`.
        field: &'static str,
        /// Entries found.
        got: usize,
        /// `obs_dim`.
        expected: usize,
    },
    /// A bound is not finite or `low >= high`.
    #[error("bounds of feature {index} are [{low}, {high}]: both must be finite with low < high")]
    BadBounds {
        /// Feature index.
        index: usize,
        /// Lower bound.
        low: Real,
        /// Upper bound.
        high: Real,
    },
    /// `act_dim` or `obs_dim` is zero.
    #[error("{field} must be at least 1")]
    ZeroDim {
        /// `obs_dim` or `act_dim`.
        field: &'static str,
    },
    /// A slice has the wrong length.
    #[error(transparent)]
    Length(#[from] crate::LengthError),
    /// A value is NaN or infinite.
    #[error(transparent)]
    NonFinite(#[from] crate::NonFiniteError),
}

impl EnvSpec {
    /// Builds a spec, checking that the bounds are finite, ordered and of length `obs_dim`.
    ///
    /// # Errors
    /// A [`SpecError`] naming the first bad field or feature.
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        obs_low: Vec<Real>,
        obs_high: Vec<Real>,
    ) -> Result<Self, SpecError> {
        let spec = Self { obs_dim, act_dim, obs_low, obs_high };
        spec.validate()?;
        Ok(spec)
    }

    /// Checks the invariants that [`EnvSpec::new`] establishes (for specs built by hand or deserialised).
    ///
    /// # Errors
    /// A [`SpecError`] naming the first bad field or feature.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.obs_dim == 0 {
            return Err(SpecError::ZeroDim { field: "obs_dim" });
        }
        if self.act_dim == 0 {
            return Err(SpecError::ZeroDim { field: "act_dim" });
        }
        for (field, v) in [("obs_low", &self.obs_low), ("obs_high", &self.obs_high)] {
            if v.len() != self.obs_dim {
                return Err(SpecError::BoundsLength { field, got: v.len(), expected: self.obs_dim });
            }
        }
        for (index, (&low, &high)) in self.obs_low.iter().zip(&self.obs_high).enumerate() {
            if !(low.is_finite() && high.is_finite() && low < high) {
                return Err(SpecError::BadBounds { index, low, high });
            }
        }
        Ok(())
    }

    /// Maps `obs` into [0,1]^d by the bounds, writing `out`; features outside their bounds are
    /// clipped to them, and the number of clipped features is returned (the caller counts it).
    ///
    /// # Errors
    /// Wrong lengths, or a NaN/infinite observation (named by index).
    pub fn normalise_into(&self, obs: &[Real], out: &mut [Real]) -> Result<usize, SpecError> {
        crate::check_len("observation", obs.len(), self.obs_dim)?;
        crate::check_len("output", out.len(), self.obs_dim)?;
        let mut clipped = 0;
        for (index, ((o, &x), (&lo, &hi))) in
            out.iter_mut().zip(obs).zip(self.obs_low.iter().zip(&self.obs_high)).enumerate()
        {
            if !x.is_finite() {
                return Err(crate::NonFiniteError { what: "observation", index, value: f64::from(x) }.into());
            }
            let u = (x - lo) / (hi - lo);
            *o = if u < 0.0 {
                clipped += 1;
                0.0
            } else if u > 1.0 {
                clipped += 1;
                1.0
            } else {
                u
            };
        }
        Ok(clipped)
    }
}
