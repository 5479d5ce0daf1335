//! Memory: what a run takes at most, estimated from its checked configuration before anything is
//! built, and what this machine (and its cgroup) has, so that a run that cannot fit is refused with
//! an error naming the key that sizes it instead of dying of a signal hours later.
//!
//! Each component crate estimates its own part from its checked parameters ([`MemoryNeed`]: the key
//! of the setting that sizes it, what it is, and its bytes, or [`Bound::Unbounded`] for a part that
//! grows while it trains with nothing to stop it); a runner only collects them per run and calls
//! [`check`] with the number of runs at a time and the [`Available`] memory.
//!
//! ```
//! use rl_core::memory::{Available, Bound, Bytes, MemoryNeed, RunMemory, check};
//! let replay = MemoryNeed::new("replay_capacity", "the replay buffer", Bound::AtMost(Bytes(3 << 30)))
//!     .within("agent");
//! let runs = [RunMemory { needs: vec![replay], runs: 10 }];
//! let machine = Available { mem_available: Some(Bytes(8 << 30)), ..Available::default() };
//! // One run fits, four at a time do not: the error names the key.
//! assert!(check(&runs, 1, &machine).is_ok());
//! let e = check(&runs, 4, &machine).unwrap_err();
//! assert_eq!(e.key, "agent.replay_capacity");
//! assert!(e.to_string().starts_with("key `agent.replay_capacity`: the replay buffer takes 3.0 GiB"));
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

/// A number of bytes, shown in binary units (`1.5 GiB`). Arithmetic saturates: an estimate too
/// large for a `u64` stays too large instead of wrapping round to something that fits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Bytes(pub u64);

impl Bytes {
    /// `n` values of `size` bytes each.
    pub fn of(n: u64, size: usize) -> Self {
        Self(n.saturating_mul(size as u64))
    }

    /// `n` `f32` values.
    pub fn f32s(n: u64) -> Self {
        Self::of(n, 4)
    }

    /// Whole MiB, rounded up (Slurm's `--mem=<n>M`).
    pub fn mib_ceil(self) -> u64 {
        self.0.div_ceil(1 << 20)
    }
}

impl std::ops::Add for Bytes {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self(self.0.saturating_add(o.0))
    }
}

impl std::ops::Mul<u64> for Bytes {
    type Output = Self;
    fn mul(self, k: u64) -> Self {
        Self(self.0.saturating_mul(k))
    }
}

impl std::iter::Sum for Bytes {
    fn sum<I: Iterator<Item = Self>>(it: I) -> Self {
        it.fold(Self(0), |a, b| a + b)
    }
}

impl fmt::Display for Bytes {
    /// `512 B`, `1.5 KiB`, `2.3 TiB`; `u64::MAX` (a saturated estimate) as `≥ 16.0 EiB`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
        if self.0 < 1024 {
            return write!(f, "{} B", self.0);
        }
        let (mut v, mut u) = (self.0 as f64 / 1024.0, 0);
        while v >= 1024.0 && u + 1 < UNITS.len() {
            v /= 1024.0;
            u += 1;
        }
        let at_least = if self.0 == u64::MAX { "≥ " } else { "" };
        write!(f, "{at_least}{v:.1} {}", UNITS[u])
    }
}

/// How much one part of a run can take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// At most this many bytes, over the whole run (its peak, not only its steady size).
    AtMost(Bytes),
    /// No bound: the part grows while it trains (e.g. Fuzzy ART without `max_categories`), by
    /// `per` bytes for each `unit` it adds.
    Unbounded {
        /// Bytes per unit of growth.
        per: Bytes,
        /// What grows (`category`).
        unit: &'static str,
    },
}

/// One part of a run and the memory it takes, named by the key of the setting that sizes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryNeed {
    /// Dotted key (`replay_capacity` relative to its section, until placed by [`MemoryNeed::within`]).
    pub key: String,
    /// What it is (`the replay buffer`).
    pub what: String,
    /// Its size.
    pub bound: Bound,
}

impl MemoryNeed {
    /// `what`, sized by the setting at `key` (relative to its section).
    pub fn new(key: impl Into<String>, what: impl Into<String>, bound: Bound) -> Self {
        Self { key: key.into(), what: what.into(), bound }
    }

    /// The need with its key placed under `section` (as [`crate::experiment::FieldError::within`]).
    #[must_use]
    pub fn within(self, section: &str) -> Self {
        let key = match self.key.as_str() {
            "" => section.to_string(),
            k if k.starts_with('[') || section.is_empty() => format!("{section}{k}"),
            k => format!("{section}.{k}"),
        };
        Self { key, ..self }
    }

    /// Its bytes, 0 when unbounded.
    pub fn bytes(&self) -> Bytes {
        match self.bound {
            Bound::AtMost(b) => b,
            Bound::Unbounded { .. } => Bytes(0),
        }
    }
}

/// Runs alike (one arm of one experiment): what each takes, and how many of them there are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunMemory {
    /// The parts of one run.
    pub needs: Vec<MemoryNeed>,
    /// Runs of this kind.
    pub runs: usize,
}

impl RunMemory {
    /// One run's bytes (its bounded parts).
    pub fn bytes(&self) -> Bytes {
        self.needs.iter().map(MemoryNeed::bytes).sum()
    }
}

/// What a process takes besides the parts of its runs (program, allocator, environments, result
/// files, the report's figures): `artpilot run` of quick-2d peaks at 13 MiB resident in all, report
/// included (`--jobs 1`, GNU time); this leaves room for larger environments and figures.
pub const PROCESS_BYTES: Bytes = Bytes(64 << 20);

/// The memory this process may use: the smaller of `MemAvailable` and the cgroup's limit.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Available {
    /// `MemAvailable` of `/proc/meminfo` (`None`: unknown).
    pub mem_available: Option<Bytes>,
    /// The tightest memory limit of this process's cgroup and its ancestors (`None`: none set).
    pub cgroup_limit: Option<Bytes>,
    /// The cgroup file the limit was read from, or the file found without a limit (`None`: no
    /// cgroup memory controller found).
    pub cgroup_file: Option<PathBuf>,
}

/// Values at or above this in cgroup v1's `memory.limit_in_bytes` mean "no limit" (the kernel
/// writes 2⁶³ rounded down to a page).
const V1_UNLIMITED: u64 = 1 << 62;

impl Available {
    /// This machine's: `/proc/meminfo`, and the cgroup of this process (`/proc/self/cgroup`): v2
    /// `memory.max` (`max` = none) or v1 `memory.limit_in_bytes`, of its cgroup and every ancestor.
    pub fn read() -> Self {
        Self::read_at(Path::new("/"))
    }

    /// [`Available::read`] with `/proc` and `/sys/fs/cgroup` under `root` (tests use a fake tree).
    pub fn read_at(root: &Path) -> Self {
        let read = |p: &Path| std::fs::read_to_string(p).ok();
        let mem_available = read(&root.join("proc/meminfo")).and_then(|t| mem_available(&t));
        let mut out = Self { mem_available, ..Self::default() };
        let cgroups = read(&root.join("proc/self/cgroup")).unwrap_or_default();
        let base = root.join("sys/fs/cgroup");
        for line in cgroups.lines() {
            let mut f = line.splitn(3, ':');
            let (Some(id), Some(controllers), Some(path)) = (f.next(), f.next(), f.next()) else { continue };
            let (dir, file) = if id == "0" && controllers.is_empty() {
                (base.clone(), "memory.max")
            } else if controllers.split(',').any(|c| c == "memory") {
                (base.join("memory"), "memory.limit_in_bytes")
            } else {
                continue;
            };
            // The cgroup's own file first, then each ancestor's: the tightest limit applies.
            let mut at = Some(dir.join(path.trim_start_matches('/')));
            while let Some(d) = at {
                if let Some(t) = read(&d.join(file)) {
                    // `max` (v2) does not parse: no limit.
                    let limit = t.trim().parse::<u64>().ok().filter(|&v| v < V1_UNLIMITED).map(Bytes);
                    if let Some(l) = limit.filter(|&l| out.cgroup_limit.is_none_or(|o| l < o)) {
                        (out.cgroup_limit, out.cgroup_file) = (Some(l), Some(d.join(file)));
                    } else if out.cgroup_file.is_none() {
                        out.cgroup_file = Some(d.join(file));
                    }
                }
                at = d.parent().filter(|p| p.starts_with(&dir)).map(Path::to_path_buf);
            }
        }
        out
    }

    /// The smaller of the two (`None`: neither is known; nothing is refused then).
    pub fn limit(&self) -> Option<Bytes> {
        match (self.mem_available, self.cgroup_limit) {
            (Some(a), Some(c)) => Some(a.min(c)),
            (a, c) => a.or(c),
        }
    }
}

impl fmt::Display for Available {
    /// `MemAvailable 22.5 GiB; cgroup limit 4.0 GiB (/sys/fs/cgroup/…/memory.max)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.mem_available {
            Some(b) => write!(f, "MemAvailable {b}")?,
            None => write!(f, "MemAvailable unknown")?,
        }
        match (&self.cgroup_limit, &self.cgroup_file) {
            (Some(l), Some(p)) => write!(f, "; cgroup limit {l} ({})", p.display()),
            (_, Some(p)) => write!(f, "; no cgroup limit ({})", p.display()),
            (_, None) => write!(f, "; no cgroup memory limit found"),
        }
    }
}

fn mem_available(meminfo: &str) -> Option<Bytes> {
    let line = meminfo.lines().find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let kib = line.trim().strip_suffix("kB")?.trim().parse::<u64>().ok()?;
    Some(Bytes(kib.saturating_mul(1024)))
}

/// The memory of a study's runs, `jobs` at a time: what [`check`] found fits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryReport {
    /// The largest run.
    pub largest_run: Bytes,
    /// Runs at a time: `jobs`, or all of them if there are fewer.
    pub jobs: usize,
    /// The `jobs` largest runs together, plus [`PROCESS_BYTES`].
    pub total: Bytes,
    /// The parts without a bound, once per key.
    pub unbounded: Vec<MemoryNeed>,
    /// What was available.
    pub available: Available,
}

impl fmt::Display for MemoryReport {
    /// `memory ≤ 66.0 MiB (2 runs at a time, the largest 1.0 MiB, + 64.0 MiB for the process) of
    /// 22.5 GiB available (MemAvailable …); unbounded: KEY (WHAT grows by 1.2 KiB per category)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = if self.jobs == 1 { "" } else { "s" };
        write!(
            f,
            "memory ≤ {} ({} run{s} at a time, the largest {}, + {PROCESS_BYTES} for the process)",
            self.total, self.jobs, self.largest_run
        )?;
        match self.available.limit() {
            Some(l) => write!(f, " of {l} available ({})", self.available)?,
            None => write!(f, " ({})", self.available)?,
        }
        // Keys alike (the same part in several arms) share one note.
        let mut done: Vec<&MemoryNeed> = Vec::new();
        for n in &self.unbounded {
            if done.iter().any(|d| (&d.what, d.bound) == (&n.what, n.bound)) {
                continue;
            }
            done.push(n);
            let alike: Vec<&str> = self
                .unbounded
                .iter()
                .filter(|m| (&m.what, m.bound) == (&n.what, n.bound))
                .map(|m| m.key.as_str())
                .collect();
            if let Bound::Unbounded { per, unit } = n.bound {
                let head = if done.len() == 1 { "; unbounded: " } else { "; " };
                write!(f, "{head}{} not set ({} grows by {per} per {unit})", alike.join(", "), n.what)?;
            }
        }
        Ok(())
    }
}

/// A study whose runs cannot fit in the memory available: the part that takes the most, the total
/// and what there is.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "key `{key}`: {what} takes {bytes} ({} bytes) per run; {jobs} run(s) at a time with the rest of \
     the run and the process need {needed} ({} bytes), but {} ({} bytes) are available ({available}): \
     lower `{key}`, or run fewer at a time (--jobs)",
    bytes.0, needed.0, available.limit().unwrap_or_default(), available.limit().unwrap_or_default().0
)]
pub struct MemoryError {
    /// Dotted key of the largest part of the largest run (`agent.ddpg.replay_capacity`).
    pub key: String,
    /// What that part is.
    pub what: String,
    /// Its bytes per run.
    pub bytes: Bytes,
    /// Runs at a time.
    pub jobs: usize,
    /// What they need together (with [`PROCESS_BYTES`]).
    pub needed: Bytes,
    /// What is available.
    pub available: Box<Available>,
}

/// Sums what `jobs` runs at a time take at most (the largest ones, plus [`PROCESS_BYTES`]) and
/// compares it with `available`.
///
/// # Errors
/// [`MemoryError`] when the total exceeds [`Available::limit`], naming the key of the largest part
/// of the largest run, the bytes needed and the bytes available.
pub fn check(runs: &[RunMemory], jobs: usize, available: &Available) -> Result<MemoryReport, MemoryError> {
    let mut kinds: Vec<&RunMemory> = runs.iter().filter(|r| r.runs > 0).collect();
    kinds.sort_by_key(|r| std::cmp::Reverse(r.bytes()));
    let (mut left, mut total) = (jobs, PROCESS_BYTES);
    for r in &kinds {
        let k = left.min(r.runs);
        total = total + r.bytes() * k as u64;
        left -= k;
    }
    let mut unbounded: Vec<MemoryNeed> = Vec::new();
    for n in runs.iter().flat_map(|r| &r.needs) {
        if matches!(n.bound, Bound::Unbounded { .. }) && !unbounded.iter().any(|u| u.key == n.key) {
            unbounded.push(n.clone());
        }
    }
    let jobs = jobs - left;
    let largest_run = kinds.first().map_or(Bytes(0), |r| r.bytes());
    if let Some(limit) = available.limit()
        && total > limit
    {
        let part = kinds.first().and_then(|r| r.needs.iter().max_by_key(|n| n.bytes()));
        let (key, what, bytes) = part.map_or_else(
            || (String::new(), "the process".to_string(), PROCESS_BYTES),
            |n| (n.key.clone(), n.what.clone(), n.bytes()),
        );
        return Err(MemoryError {
            key,
            what,
            bytes,
            jobs,
            needed: total,
            available: Box::new(available.clone()),
        });
    }
    Ok(MemoryReport { largest_run, jobs, total, unbounded, available: available.clone() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn need(key: &str, mib: u64) -> MemoryNeed {
        MemoryNeed::new(key, key.replace('_', " "), Bound::AtMost(Bytes(mib << 20)))
    }

    fn machine(mib: u64) -> Available {
        Available { mem_available: Some(Bytes(mib << 20)), ..Available::default() }
    }

    #[test]
    fn bytes_show_in_binary_units_and_saturate() {
        assert_eq!(Bytes(0).to_string(), "0 B");
        assert_eq!(Bytes(1023).to_string(), "1023 B");
        assert_eq!(Bytes(1536).to_string(), "1.5 KiB");
        assert_eq!(Bytes(3 << 30).to_string(), "3.0 GiB");
        assert_eq!(Bytes(5 << 40).to_string(), "5.0 TiB");
        assert_eq!((Bytes(u64::MAX / 2) * 3).to_string(), "≥ 16.0 EiB");
        assert_eq!(Bytes(u64::MAX) + Bytes(1), Bytes(u64::MAX));
        assert_eq!(Bytes::f32s(u64::MAX / 2), Bytes(u64::MAX));
        assert_eq!((Bytes(1), Bytes((1 << 20) + 1).mib_ceil()), (Bytes(1), 2));
    }

    #[test]
    fn keys_are_placed_like_field_errors() {
        assert_eq!(need("hidden", 1).within("arms[1].agent.td3").key, "arms[1].agent.td3.hidden");
        assert_eq!(need("", 1).within("agent").key, "agent");
        assert_eq!(need("[0]", 1).within("hidden").key, "hidden[0]");
    }

    #[test]
    fn the_largest_runs_fill_the_jobs_and_the_process_is_added() {
        let runs = [
            RunMemory { needs: vec![need("a", 10), need("b", 1)], runs: 1 },
            RunMemory { needs: vec![need("c", 5)], runs: 3 },
        ];
        let r = check(&runs, 3, &machine(1 << 20)).unwrap();
        assert_eq!((r.jobs, r.largest_run), (3, Bytes(11 << 20)));
        assert_eq!(r.total, Bytes((11 + 5 + 5) << 20) + PROCESS_BYTES);
        // More jobs than runs: all four.
        let r = check(&runs, 8, &machine(1 << 20)).unwrap();
        assert_eq!((r.jobs, r.total), (4, Bytes((11 + 15) << 20) + PROCESS_BYTES));
        assert!(
            r.to_string().starts_with("memory ≤ 90.0 MiB (4 runs at a time, the largest 11.0 MiB"),
            "{r}"
        );
    }

    #[test]
    fn a_study_that_cannot_fit_is_refused_naming_the_key() {
        let runs =
            [RunMemory { needs: vec![need("agent.hidden", 3), need("agent.replay_capacity", 100)], runs: 5 }];
        // 2 × 103 MiB + 64 MiB = 270 MiB: fits in 270, not in 269.
        assert!(check(&runs, 2, &machine(270)).is_ok());
        let e = check(&runs, 2, &machine(269)).unwrap_err();
        assert_eq!((e.key.as_str(), e.bytes, e.jobs), ("agent.replay_capacity", Bytes(100 << 20), 2));
        assert_eq!(e.needed, Bytes(270 << 20));
        let text = e.to_string();
        for part in [
            "key `agent.replay_capacity`: agent.replay capacity takes 100.0 MiB (104857600 bytes)",
            "need 270.0 MiB (283115520 bytes), but 269.0 MiB (282066944 bytes) are available (MemAvailable 269.0 MiB; no cgroup memory limit found)",
        ] {
            assert!(text.contains(part), "{text}");
        }
        // The cgroup limit wins when smaller; nothing known: nothing refused.
        let limited = Available { cgroup_limit: Some(Bytes(100 << 20)), ..machine(1 << 20) };
        assert_eq!(limited.limit(), Some(Bytes(100 << 20)));
        assert!(check(&runs, 1, &limited).is_err());
        assert!(check(&runs, 1000, &Available::default()).is_ok());
    }

    #[test]
    fn unbounded_parts_are_listed_once() {
        let art = |arm: usize, per: u64| {
            let key = format!("arms[{arm}].clusterer.fuzzy_art.max_categories");
            MemoryNeed::new(key, "Fuzzy ART", Bound::Unbounded { per: Bytes(per), unit: "category" })
        };
        let runs = [
            RunMemory { needs: vec![need("agent.replay_capacity", 1), art(1, 76)], runs: 3 },
            RunMemory { needs: vec![need("agent.replay_capacity", 1), art(1, 76)], runs: 3 },
            RunMemory { needs: vec![need("agent.replay_capacity", 1), art(2, 76)], runs: 3 },
            RunMemory { needs: vec![art(3, 236)], runs: 3 },
        ];
        let r = check(&runs, 1, &machine(1 << 10)).unwrap();
        assert_eq!(r.unbounded, [art(1, 76), art(2, 76), art(3, 236)]);
        let want = "; unbounded: arms[1].clusterer.fuzzy_art.max_categories, \
                    arms[2].clusterer.fuzzy_art.max_categories not set (Fuzzy ART grows by 76 B per \
                    category); arms[3].clusterer.fuzzy_art.max_categories not set (Fuzzy ART grows by \
                    236 B per category)";
        assert!(r.to_string().ends_with(want), "{r}");
    }

    #[test]
    fn reads_meminfo_and_the_tightest_cgroup_limit() {
        let root = std::env::temp_dir().join(format!("rl-core-memory-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let write = |p: &str, t: &str| {
            let p = root.join(p);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, t).unwrap();
        };
        write("proc/meminfo", "MemTotal:       16000000 kB\nMemAvailable:    8000000 kB\n");
        // v2: the process's cgroup has no limit, its parent 2 GiB.
        write("proc/self/cgroup", "0::/job/step\n");
        write("sys/fs/cgroup/job/step/memory.max", "max\n");
        write("sys/fs/cgroup/job/memory.max", "2147483648\n");
        let a = Available::read_at(&root);
        assert_eq!(a.mem_available, Some(Bytes(8_000_000 * 1024)));
        assert_eq!(a.cgroup_limit, Some(Bytes(2 << 30)));
        assert_eq!(a.cgroup_file, Some(root.join("sys/fs/cgroup/job/memory.max")));
        assert_eq!(a.limit(), Some(Bytes(2 << 30)));
        // v1, unlimited (the kernel's 2^63 rounded to a page): the file is named, no limit.
        write("proc/self/cgroup", "4:memory:/api/x\n1:cpu:/\n0::/\n");
        write("sys/fs/cgroup/memory/api/x/memory.limit_in_bytes", "9223372036854771712\n");
        let a = Available::read_at(&root);
        assert_eq!(a.cgroup_limit, None);
        assert_eq!(a.cgroup_file, Some(root.join("sys/fs/cgroup/memory/api/x/memory.limit_in_bytes")));
        assert!(a.to_string().starts_with("MemAvailable 7.6 GiB; no cgroup limit ("), "{a}");
        assert_eq!(a.limit(), a.mem_available);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
