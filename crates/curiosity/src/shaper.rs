//! The prototype-distance curiosity of eq. 9–11, a [`RewardShaper`].

use std::io::{Read, Write};

use rl_core::persist::{read_header, read_value, write_header, write_value};
use rl_core::{Persist, PersistError, Real, RewardShaper, ShapeInput, Shaped};

use crate::{CuriosityError, CuriosityValidParams, Weights};

/// The shaped reward r = η·r_ext + ξ·C (Ye & Zhou eq. 10).
pub fn shaped_reward(external: f64, curiosity: f64, eta: f64, xi: f64) -> f64 {
    eta * external + xi * curiosity
}

/// The weights (η, ξ) = (P_J, 1 − P_J) that the match value P_J of the winning category gives the
/// external reward and the curiosity (Ye & Zhou eq. 11).
pub fn match_weights(match_value: f64) -> (f64, f64) {
    (match_value, 1.0 - match_value)
}

/// C = ‖I − w‖₂ (eq. 9), summed in index order in f64.
///
/// # Errors
/// Different lengths, or a non-finite component.
pub fn curiosity_distance(encoded: &[Real], prototype: &[Real]) -> Result<f64, CuriosityError> {
    rl_core::check_len("prototype", prototype.len(), encoded.len())?;
    let mut sum = 0.0f64;
    for (index, (&i, &w)) in encoded.iter().zip(prototype).enumerate() {
        for (what, v) in [("encoded input", i), ("prototype", w)] {
            if !v.is_finite() {
                return Err(rl_core::NonFiniteError { what, index, value: f64::from(v) }.into());
            }
        }
        let d = f64::from(i) - f64::from(w);
        sum += d * d;
    }
    Ok(sum.sqrt())
}

/// The paper's curiosity shaper: r = η·r_ext + ξ·C with C the prototype distance (eq. 9–11).
#[derive(Clone, Debug, PartialEq)]
pub struct PrototypeCuriosity {
    params: CuriosityValidParams,
    /// Number of C values seen (normaliser).
    count: u64,
    /// Running mean of C² (normaliser).
    mean_square: f64,
}

const TAG: &[u8; 8] = b"CURIOSTY";
const VERSION: u32 = 1;

impl PrototypeCuriosity {
    /// A shaper with checked parameters and an empty normaliser.
    pub fn new(params: CuriosityValidParams) -> Self {
        Self { params, count: 0, mean_square: 0.0 }
    }

    /// The parameters.
    pub fn params(&self) -> &CuriosityValidParams {
        &self.params
    }

    /// Number of steps shaped so far.
    pub fn count(&self) -> u64 {
        self.count
    }
}

impl RewardShaper for PrototypeCuriosity {
    fn shape(&mut self, input: ShapeInput<'_>) -> Result<Shaped, CuriosityError> {
        if !input.external.is_finite() {
            return Err(
                rl_core::NonFiniteError { what: "external reward", index: 0, value: input.external }.into()
            );
        }
        // P_J is a match value in [0, 1] (rl_core::Resonance guarantees it; Fuzzy ART clamps its
        // rounding to 1 and counts it): anything else, NaN included, is refused, never clamped.
        let p = f64::from(input.resonance.match_value);
        if !(0.0..=1.0).contains(&p) {
            return Err(CuriosityError::MatchOutOfRange { value: p });
        }
        let raw = curiosity_distance(input.encoded, input.prototype)?;
        let p_ = self.params.params();
        self.count += 1;
        let curiosity = if p_.normalise {
            self.mean_square += (raw * raw - self.mean_square) / self.count as f64;
            raw / (self.mean_square.sqrt() + p_.epsilon)
        } else {
            raw
        };
        let (eta, xi) = match p_.weights {
            Weights::Match => match_weights(p),
            Weights::Fixed { eta, xi } => (eta, xi),
        };
        let reward = shaped_reward(input.external, curiosity, eta, xi);
        Ok(Shaped { reward, curiosity, raw_curiosity: raw, eta, xi })
    }
}

impl Persist for PrototypeCuriosity {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_header(w, TAG, VERSION)?;
        write_value(w, &(self.count, self.mean_square.to_bits()))
    }

    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        read_header(r, TAG, VERSION, "curiosity")?;
        let (count, bits): (u64, u64) = read_value(r, "curiosity")?;
        self.count = count;
        self.mean_square = f64::from_bits(bits);
        Ok(())
    }
}
