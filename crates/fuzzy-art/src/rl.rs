//! The rl-core integration (feature `rl`): [`rl_core::Clusterer`] and [`rl_core::Persist`] for
//! `FuzzyArt<f32>`, and conversions into rl-core's types.

use std::io::{Read, Write};

use rl_core::persist::{read_f32s, read_u64, read_value, write_f32s, write_header, write_u64, write_value};
use rl_core::{ClusterError, Clusterer, PersistError, Real, Resonance};

use crate::art::{FuzzyArt, FuzzyResonance};
use crate::error::FuzzyArtError;
use crate::params::FuzzyArtParams;

/// Version of the [`rl_core::Persist`] state format: 2 adds the clamp count (version 1 still loads,
/// with a count of 0).
const STATE_VERSION: u32 = 2;
const STATE_TAG: &[u8; 8] = b"FUZZYART";
const WHAT: &str = "fuzzy-art";

impl From<FuzzyResonance<f32>> for Resonance {
    fn from(r: FuzzyResonance<f32>) -> Self {
        Resonance {
            category: r.category,
            match_value: r.match_value,
            created: r.created,
            resonant: r.resonant,
        }
    }
}

impl From<FuzzyArtError> for ClusterError {
    fn from(e: FuzzyArtError) -> Self {
        match e {
            FuzzyArtError::Length { what, got, expected } => {
                rl_core::LengthError { what, got, expected }.into()
            }
            FuzzyArtError::InputOutOfRange { index, value } => ClusterError::InputOutOfRange { index, value },
            FuzzyArtError::Empty => ClusterError::Empty,
            FuzzyArtError::UnknownCategory { category, count } => {
                ClusterError::UnknownCategory { category, count }
            }
            other => ClusterError::Backend(Box::new(other)),
        }
    }
}

impl Clusterer for FuzzyArt<f32> {
    fn input_dim(&self) -> usize {
        self.input_dim
    }

    fn state_dim(&self) -> usize {
        2 * self.input_dim
    }

    fn encode(&self, x: &[Real], out: &mut [Real]) -> Result<(), ClusterError> {
        FuzzyArt::encode(self, x, out).map_err(Into::into)
    }

    fn learn(&mut self, x: &[Real]) -> Result<Resonance, ClusterError> {
        FuzzyArt::learn(self, x).map(Into::into).map_err(Into::into)
    }

    fn classify(&self, x: &[Real]) -> Result<Resonance, ClusterError> {
        FuzzyArt::classify(self, x).map(Into::into).map_err(Into::into)
    }

    fn write_prototype(&self, category: usize, out: &mut [Real]) -> Result<(), ClusterError> {
        FuzzyArt::write_prototype(self, category, out).map_err(Into::into)
    }

    fn n_categories(&self) -> usize {
        FuzzyArt::n_categories(self)
    }
}

/// State: header (tag, version 2), params (postcard), input_dim, clamp count, category count, then
/// the weights category-major as raw `f32` bits; |w_j| is recomputed on load (in index order, so
/// bit-identical). A version-1 state (no clamp count) loads with a count of 0.
///
/// ```
/// use fuzzy_art::prelude::*; // the rl-core traits come with fuzzy-art: no rl-core dependency needed
///
/// let params = FuzzyArtParams::<f32>::default().vigilance(0.75).check().unwrap();
/// let mut art = FuzzyArt::new(params, 2).unwrap();
/// let r: Resonance = Clusterer::learn(&mut art, &[0.25, 0.5]).unwrap();
/// assert!(r.created);
/// let mut state = Vec::new();
/// art.save_state(&mut state).unwrap();
///
/// let mut boxed: Box<dyn Clusterer> = Box::new(FuzzyArt::new(params, 2).unwrap());
/// boxed.load_state(&mut state.as_slice()).unwrap();
/// assert_eq!((boxed.n_categories(), boxed.state_dim()), (1, 4));
/// let mut w = [0.0; 4];
/// boxed.write_prototype(0, &mut w).unwrap();
/// assert_eq!(w, [0.25, 0.5, 0.75, 0.5]);
/// ```
impl rl_core::Persist for FuzzyArt<f32> {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_header(w, STATE_TAG, STATE_VERSION)?;
        write_value(w, &self.params.params())?;
        write_u64(w, self.input_dim as u64)?;
        write_u64(w, self.match_clamped())?;
        write_u64(w, self.n_categories() as u64)?;
        let flat: Vec<f32> = self.prototypes().concat();
        write_f32s(w, &flat)
    }

    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        let bad = |detail: String| PersistError::Format { what: WHAT, detail };
        let version = read_versioned_header(r)?;
        let params: FuzzyArtParams<f32> = read_value(r, WHAT)?;
        if params != self.params.params() {
            return Err(bad(format!("saved with {params:?}, this network has {:?}", self.params.params())));
        }
        let input_dim = read_u64(r)?;
        if input_dim != self.input_dim as u64 {
            return Err(bad(format!(
                "saved with input_dim {input_dim}, this network has {}",
                self.input_dim
            )));
        }
        let match_clamped = if version >= 2 { read_u64(r)? } else { 0 };
        let n = read_u64(r)?;
        let two_d = 2 * self.input_dim;
        let max = usize::try_from(n)
            .ok()
            .and_then(|n| n.checked_mul(two_d))
            .ok_or_else(|| bad(format!("{n} categories")))?;
        let flat = read_f32s(r, max, WHAT)?;
        if flat.len() != max {
            return Err(bad(format!("{} weights for {n} categories of {two_d}", flat.len())));
        }
        let mut restored = FuzzyArt::from_prototypes(
            self.params,
            self.input_dim,
            flat.chunks_exact(two_d).map(<[f32]>::to_vec).collect::<Vec<_>>().into_iter(),
        )
        .map_err(|e| bad(e.to_string()))?;
        restored.set_match_clamped(match_clamped);
        *self = restored;
        Ok(())
    }
}

/// Reads the header [`write_header`] wrote and returns its version, 1 or [`STATE_VERSION`] (rl-core's
/// `read_header` accepts exactly one version).
fn read_versioned_header(r: &mut dyn Read) -> Result<u32, PersistError> {
    let mut head = [0u8; 12];
    r.read_exact(&mut head)?;
    if &head[..8] != STATE_TAG {
        return Err(PersistError::Format {
            what: WHAT,
            detail: format!(
                "tag {:?}, expected {:?}",
                String::from_utf8_lossy(&head[..8]),
                String::from_utf8_lossy(STATE_TAG)
            ),
        });
    }
    let version = u32::from_le_bytes([head[8], head[9], head[10], head[11]]);
    if version != 1 && version != STATE_VERSION {
        return Err(PersistError::Format {
            what: WHAT,
            detail: format!("format version {version}, expected 1 or {STATE_VERSION}"),
        });
    }
    Ok(version)
}
