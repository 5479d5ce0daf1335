//! A TOML section deserialised as a typed value, with an error that names the key at fault.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::locate::{dotted, path_at};

/// A section that does not deserialise: the dotted key at fault, relative to the section (empty for
/// the section itself), and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct SectionError {
    /// Dotted key within the section (`noise.gaussian.sigma`); empty for the section as a whole.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// Deserialises the section `v` as `C` through its TOML text, so that an error names the key it
/// is at; returns it and its resolved form (every default filled in).
///
/// # Errors
/// `v` is not a table, or does not deserialise as `C` (a missing field names the section itself).
pub fn parse_section<C: DeserializeOwned + Serialize>(
    v: &toml::Value,
) -> Result<(C, toml::Value), SectionError> {
    let whole = |message: String| SectionError { key: String::new(), message };
    let toml::Value::Table(t) = v else {
        return Err(whole(format!("must be a table, got a {}", v.type_str())));
    };
    let text = toml::to_string(t).map_err(|e| whole(e.to_string()))?;
    let c: C = toml::from_str(&text).map_err(|e| {
        // A span over the whole text, or an empty one at its start (a missing field of the
        // section), names the section itself.
        let key = match e.span() {
            Some(s) if s.start > 0 || (s.end > 0 && s.end < text.len()) => dotted(&path_at(&text, s.start)),
            _ => String::new(),
        };
        SectionError { key, message: e.message().to_string() }
    })?;
    let resolved = toml::Value::try_from(&c).map_err(|e| whole(e.to_string()))?;
    Ok((c, resolved))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Noise {
        sigma: f64,
        #[serde(default)]
        theta: f64,
    }

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Agent {
        gamma: f64,
        noise: Noise,
    }

    fn parse(text: &str) -> Result<(Agent, toml::Value), SectionError> {
        parse_section(&toml::Value::Table(text.parse().unwrap()))
    }

    #[test]
    fn the_error_names_the_key_inside_the_section() {
        let (a, resolved) = parse("gamma = 0.9\nnoise = { sigma = 0.1 }").unwrap();
        assert_eq!(a, Agent { gamma: 0.9, noise: Noise { sigma: 0.1, theta: 0.0 } });
        assert_eq!(resolved["noise"]["theta"].as_float(), Some(0.0), "defaults are filled in");
        let e = parse("gamma = 0.9\nnoise = { sigma = \"x\" }").unwrap_err();
        assert_eq!(e.key, "noise.sigma", "{e}");
        let e = parse("noise = { sigma = 0.1 }").unwrap_err();
        assert_eq!(e.key, "", "a missing field is the section's: {e}");
        assert!(e.message.contains("gamma"), "{e}");
        let e = parse_section::<Agent>(&toml::Value::Integer(3)).unwrap_err();
        assert_eq!((e.key.as_str(), e.message.as_str()), ("", "must be a table, got a integer"));
    }
}
