//! serde save/load of a trained model, and the rl-core traits for `FuzzyArt<f32>`.

use std::io::{Read, Write};

use rl_core::persist::{
    read_f32s, read_header, read_u64, read_value, write_f32s, write_header, write_u64, write_value,
};
use rl_core::{ClusterError, Clusterer, PersistError, Real, Resonance};
use serde::{Deserialize, Serialize};

use crate::art::{FuzzyArt, FuzzyResonance};
use crate::error::FuzzyArtError;
use crate::float::{Exact, Float};
use crate::params::FuzzyArtParams;

/// Version of the serde model format ([`FuzzyArt`]'s `Serialize`).
pub const MODEL_FORMAT_VERSION: u32 = 1;
/// Version of the [`rl_core::Persist`] state format.
const STATE_VERSION: u32 = 1;
const STATE_TAG: &[u8; 8] = b"FUZZYART";

/// The serde shape of a trained model: `{ format_version, params, input_dim, weights }`, weights one
/// list of 2d values per category.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(serialize = "F: Float", deserialize = "F: Float"))]
struct Model<F> {
    format_version: u32,
    params: FuzzyArtParams<F>,
    input_dim: usize,
    weights: Vec<Vec<Exact<F>>>,
}

impl<F: Float> Serialize for FuzzyArt<F> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Model {
            format_version: MODEL_FORMAT_VERSION,
            params: self.params.params(),
            input_dim: self.input_dim,
            weights: self.prototypes().into_iter().map(|p| p.into_iter().map(Exact).collect()).collect(),
        }
        .serialize(s)
    }
}

impl<'de, F: Float> Deserialize<'de> for FuzzyArt<F> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let m = Model::<F>::deserialize(d)?;
        model_into_art(m).map_err(serde::de::Error::custom)
    }
}

fn model_into_art<F: Float>(m: Model<F>) -> Result<FuzzyArt<F>, FuzzyArtError> {
    if m.format_version != MODEL_FORMAT_VERSION {
        return Err(FuzzyArtError::Model {
            detail: format!("format_version {}, expected {MODEL_FORMAT_VERSION}", m.format_version),
        });
    }
    let params = m.params.check()?;
    let n = m.weights.len();
    FuzzyArt::from_prototypes(
        params,
        m.input_dim,
        m.weights
            .into_iter()
            .map(|p| p.into_iter().map(|e| e.0).collect::<Vec<F>>())
            .collect::<Vec<_>>()
            .into_iter(),
    )
    .inspect(|a| debug_assert_eq!(a.n_categories(), n))
}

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
            FuzzyArtError::InputLength { got, expected } => {
                ClusterError::Length { what: "input", got, expected }
            }
            FuzzyArtError::OutputLength { got, expected } => {
                ClusterError::Length { what: "output", got, expected }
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

/// State: header, params (postcard), input_dim, category count, then the weights category-major as
/// raw `f32` bits; |w_j| is recomputed on load (in index order, so bit-identical).
impl rl_core::Persist for FuzzyArt<f32> {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_header(w, STATE_TAG, STATE_VERSION)?;
        write_value(w, &self.params.params())?;
        write_u64(w, self.input_dim as u64)?;
        write_u64(w, self.n_categories() as u64)?;
        let flat: Vec<f32> = self.prototypes().concat();
        write_f32s(w, &flat)
    }

    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        const WHAT: &str = "fuzzy-art";
        let bad = |detail: String| PersistError::Format { what: WHAT, detail };
        read_header(r, STATE_TAG, STATE_VERSION, WHAT)?;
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
        let restored = FuzzyArt::from_prototypes(
            self.params,
            self.input_dim,
            flat.chunks_exact(two_d).map(<[f32]>::to_vec).collect::<Vec<_>>().into_iter(),
        )
        .map_err(|e| bad(e.to_string()))?;
        *self = restored;
        Ok(())
    }
}
