//! serde save/load of a trained model (versioned, every part checked on load).

use serde::{Deserialize, Serialize};

use crate::art::FuzzyArt;
use crate::error::FuzzyArtError;
use crate::float::{Exact, Float};
use crate::params::FuzzyArtParams;

/// Version of the serde model format ([`FuzzyArt`]'s `Serialize`): 2 adds `match_clamped`.
///
/// Version 1 (the same fields without `match_clamped`) still loads, with a clamp count of 0.
pub const MODEL_FORMAT_VERSION: u32 = 2;

/// The serde shape of a trained model: `{ format_version, params, input_dim, match_clamped,
/// weights }`, weights one list of 2d values per category.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(serialize = "F: Float", deserialize = "F: Float"))]
struct Model<F> {
    format_version: u32,
    params: FuzzyArtParams<F>,
    input_dim: usize,
    /// Present from version 2 on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    match_clamped: Option<u64>,
    weights: Vec<Vec<Exact<F>>>,
}

impl<F: Float> Serialize for FuzzyArt<F> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Model {
            format_version: MODEL_FORMAT_VERSION,
            params: self.params.params(),
            input_dim: self.input_dim,
            match_clamped: Some(self.match_clamped()),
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
    let match_clamped = match (m.format_version, m.match_clamped) {
        (1, None) => 0,
        (MODEL_FORMAT_VERSION, Some(count)) => count,
        (1, Some(_)) => {
            return Err(FuzzyArtError::Model {
                detail: "format_version 1 has no match_clamped field".to_string(),
            });
        }
        (MODEL_FORMAT_VERSION, None) => {
            return Err(FuzzyArtError::Model {
                detail: format!("format_version {MODEL_FORMAT_VERSION} needs a match_clamped field"),
            });
        }
        (v, _) => {
            return Err(FuzzyArtError::Model {
                detail: format!("format_version {v}, expected 1 or {MODEL_FORMAT_VERSION}"),
            });
        }
    };
    let params = m.params.check()?;
    let mut art = FuzzyArt::from_prototypes(
        params,
        m.input_dim,
        m.weights
            .into_iter()
            .map(|p| p.into_iter().map(|e| e.0).collect::<Vec<F>>())
            .collect::<Vec<_>>()
            .into_iter(),
    )?;
    art.set_match_clamped(match_clamped);
    Ok(art)
}
