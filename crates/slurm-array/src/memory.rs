//! `--mem` against a memory estimate: `artpilot submit` asks for at least what one task needs.

use rl_core::memory::Bytes;

use crate::{SlurmConfig, SlurmError};

impl SlurmConfig {
    /// `mem` in bytes, as Slurm reads it: a whole number of `K`, `M` (the default), `G` or `T`,
    /// each 1024 times the one before. `None` when unset or malformed (see [`SlurmConfig::check`]).
    pub fn mem_bytes(&self) -> Option<Bytes> {
        let m = self.mem.as_deref()?;
        let (digits, shift) = match m.as_bytes().last()? {
            b'K' => (&m[..m.len() - 1], 10),
            b'M' => (&m[..m.len() - 1], 20),
            b'G' => (&m[..m.len() - 1], 30),
            b'T' => (&m[..m.len() - 1], 40),
            _ => (m, 20),
        };
        let n: u64 = digits.parse().ok()?;
        n.checked_mul(1 << shift).map(Bytes)
    }

    /// `self` asking for at least `floor` per task: `mem` set to it (whole MiB, rounded up) when
    /// unset; kept when it is at least as large.
    ///
    /// # Errors
    /// [`SlurmError::MemBelowEstimate`] when `mem` is set below `floor`.
    pub fn with_mem_floor(self, floor: Bytes) -> Result<Self, SlurmError> {
        match (&self.mem, self.mem_bytes()) {
            (None, _) => Ok(Self { mem: Some(format!("{}M", floor.mib_ceil())), ..self }),
            (Some(mem), Some(given)) if given < floor => {
                Err(SlurmError::MemBelowEstimate { mem: mem.clone(), given, needed: floor })
            }
            _ => Ok(self),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mem(m: &str) -> SlurmConfig {
        SlurmConfig { mem: Some(m.into()), ..SlurmConfig::default() }
    }

    #[test]
    fn mem_reads_as_slurm_does() {
        assert_eq!(mem("2G").mem_bytes(), Some(Bytes(2 << 30)));
        assert_eq!(mem("512").mem_bytes(), Some(Bytes(512 << 20)));
        assert_eq!(mem("100K").mem_bytes(), Some(Bytes(100 << 10)));
        assert_eq!(mem("1T").mem_bytes(), Some(Bytes(1 << 40)));
        assert_eq!(mem("2X").mem_bytes(), None);
        assert_eq!(SlurmConfig::default().mem_bytes(), None);
    }

    #[test]
    fn the_estimate_is_a_floor_for_mem() {
        // Unset: the estimate, rounded up to whole MiB.
        let c = SlurmConfig::default().with_mem_floor(Bytes((70 << 20) + 1)).unwrap();
        assert_eq!(c.mem.as_deref(), Some("71M"));
        // Enough: kept as written.
        assert_eq!(mem("1G").with_mem_floor(Bytes(70 << 20)).unwrap().mem.as_deref(), Some("1G"));
        assert_eq!(mem("70M").with_mem_floor(Bytes(70 << 20)).unwrap().mem.as_deref(), Some("70M"));
        // Too little: refused, naming what was asked and what is needed.
        let e = mem("64M").with_mem_floor(Bytes((70 << 20) + 1)).unwrap_err();
        assert!(matches!(e, SlurmError::MemBelowEstimate { given: Bytes(0x400_0000), .. }), "{e}");
        assert_eq!(
            e.to_string(),
            "mem = \"64M\" (64.0 MiB) is below the memory one task needs, 70.0 MiB (73400321 bytes): \
             ask for at least 71M (--mem or [slurm] mem), or leave it unset to ask for that"
        );
    }
}
