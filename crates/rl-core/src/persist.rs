//! Whole-training-state checkpoints: the [`Persist`] trait and small binary helpers.
//!
//! The format is little-endian and length-prefixed; bulk floats are raw bytes (exact), small
//! structured values are postcard-encoded serde values.

use std::io::{Read, Write};

use crate::PersistError;

/// Saves and restores everything needed to continue bit-identically.
///
/// Both methods have a default for a component that cannot save its state (an environment whose
/// running episode cannot be captured, say): `impl Persist for MyEnv {}` makes `save_state` and
/// `load_state` return [`PersistError::NotResumable`], so a runner checkpoints between episodes
/// only and starts a new episode on resume. Agents and clusterers must implement both.
pub trait Persist {
    /// Writes the state. The default says [`PersistError::NotResumable`].
    ///
    /// # Errors
    /// I/O failures, or [`PersistError::NotResumable`] when the state cannot be captured now.
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        let _ = w;
        Err(PersistError::NotResumable { what: std::any::type_name::<Self>() })
    }
    /// Restores a state written by [`Persist::save_state`] of an identically configured value.
    /// The default says [`PersistError::NotResumable`].
    ///
    /// # Errors
    /// I/O failures, or bytes that are not such a state.
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        let _ = r;
        Err(PersistError::NotResumable { what: std::any::type_name::<Self>() })
    }
}

/// Writes an 8-byte tag and a format version that [`read_header`] checks.
///
/// # Errors
/// I/O failures.
pub fn write_header(w: &mut dyn Write, tag: &[u8; 8], version: u32) -> Result<(), PersistError> {
    w.write_all(tag)?;
    w.write_all(&version.to_le_bytes())?;
    Ok(())
}

/// Reads and checks a header written by [`write_header`].
///
/// # Errors
/// I/O failures, a different tag or version.
pub fn read_header(
    r: &mut dyn Read,
    tag: &[u8; 8],
    version: u32,
    what: &'static str,
) -> Result<(), PersistError> {
    let mut t = [0u8; 8];
    r.read_exact(&mut t)?;
    if &t != tag {
        return Err(PersistError::Format {
            what,
            detail: format!(
                "tag {:?}, expected {:?}",
                String::from_utf8_lossy(&t),
                String::from_utf8_lossy(tag)
            ),
        });
    }
    let v = read_u64_raw::<4>(r)? as u32;
    if v != version {
        return Err(PersistError::Format { what, detail: format!("format version {v}, expected {version}") });
    }
    Ok(())
}

fn read_u64_raw<const N: usize>(r: &mut dyn Read) -> Result<u64, PersistError> {
    let mut b = [0u8; 8];
    r.read_exact(&mut b[..N])?;
    Ok(u64::from_le_bytes(b))
}

/// Writes a `u64`.
///
/// # Errors
/// I/O failures.
pub fn write_u64(w: &mut dyn Write, v: u64) -> Result<(), PersistError> {
    w.write_all(&v.to_le_bytes())?;
    Ok(())
}

/// Reads a `u64`.
///
/// # Errors
/// I/O failures.
pub fn read_u64(r: &mut dyn Read) -> Result<u64, PersistError> {
    read_u64_raw::<8>(r)
}

/// Writes a length-prefixed slice of `f32` as raw little-endian bytes.
///
/// # Errors
/// I/O failures.
pub fn write_f32s(w: &mut dyn Write, v: &[f32]) -> Result<(), PersistError> {
    write_u64(w, v.len() as u64)?;
    let mut buf = Vec::with_capacity(4 * v.len().min(1 << 16));
    for chunk in v.chunks(1 << 16) {
        buf.clear();
        for x in chunk {
            buf.extend_from_slice(&x.to_le_bytes());
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// Reads a slice written by [`write_f32s`] into `out`, whose length must match.
///
/// # Errors
/// I/O failures or a different length.
pub fn read_f32s_into(r: &mut dyn Read, out: &mut [f32], what: &'static str) -> Result<(), PersistError> {
    let n = read_u64(r)?;
    if n != out.len() as u64 {
        return Err(PersistError::Format { what, detail: format!("{n} values, expected {}", out.len()) });
    }
    let mut buf = vec![0u8; 4 * out.len().min(1 << 16)];
    for chunk in out.chunks_mut(1 << 16) {
        let bytes = &mut buf[..4 * chunk.len()];
        r.read_exact(bytes)?;
        for (x, b) in chunk.iter_mut().zip(bytes.chunks_exact(4)) {
            *x = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
    }
    Ok(())
}

/// Reads a slice written by [`write_f32s`] of any length, refusing more than `max` values.
///
/// # Errors
/// I/O failures or a length above `max`.
pub fn read_f32s(r: &mut dyn Read, max: usize, what: &'static str) -> Result<Vec<f32>, PersistError> {
    let n = read_u64(r)?;
    if n > max as u64 {
        return Err(PersistError::Format { what, detail: format!("{n} values, at most {max} allowed") });
    }
    let mut out = vec![0.0; n as usize];
    let mut buf = vec![0u8; 4 * out.len()];
    r.read_exact(&mut buf)?;
    for (x, b) in out.iter_mut().zip(buf.chunks_exact(4)) {
        *x = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    }
    Ok(out)
}

/// Writes a serde value (postcard, length-prefixed). Floats round-trip exactly.
///
/// # Errors
/// I/O or encoding failures.
pub fn write_value<T: serde::Serialize>(w: &mut dyn Write, v: &T) -> Result<(), PersistError> {
    let bytes =
        postcard::to_stdvec(v).map_err(|e| PersistError::Format { what: "value", detail: e.to_string() })?;
    write_u64(w, bytes.len() as u64)?;
    w.write_all(&bytes)?;
    Ok(())
}

/// Reads a value written by [`write_value`] (at most 64 MiB).
///
/// # Errors
/// I/O failures or bytes that do not decode as `T`.
pub fn read_value<T: serde::de::DeserializeOwned>(
    r: &mut dyn Read,
    what: &'static str,
) -> Result<T, PersistError> {
    let n = read_u64(r)?;
    if n > 64 << 20 {
        return Err(PersistError::Format { what, detail: format!("value of {n} bytes is too large") });
    }
    let mut bytes = vec![0u8; n as usize];
    r.read_exact(&mut bytes)?;
    postcard::from_bytes(&bytes).map_err(|e| PersistError::Format { what, detail: e.to_string() })
}
