//! Atomic file writes, and files verified when read: nothing a run has written is left
//! half-written, and a damaged file is reported, never used.
//!
//! A file carries a CRC-32 (the zlib/PNG polynomial, `crc32fast`) one of two ways:
//!
//! - **inside**, for this project's own binary files (run checkpoints, `clusterer.bin`):
//!   [`write_verified_with`] puts a 24-byte header in front of the bytes — the tag `ARTPCRC\0`, the
//!   length of the bytes (u64), their CRC-32 and the header's own CRC-32 (u32 each, little-endian) —
//!   and [`open_verified`] checks the whole file before a byte of it is handed out;
//! - **beside**, for files whose format others read (`model.safetensors`, `model.json`):
//!   [`write_atomic_checked`] writes `NAME.crc32` (one line: the CRC-32 in hex, the length in
//!   bytes, the name) next to `NAME`, and [`read_checked`] checks it.
//!
//! Files written before checksums existed (no header, no `.crc32`) are still read, unverified.
//! Damage is a [`DamagedFile`]: the path, what is wrong ([`Damage`]) and what to do.

use std::fs;
use std::io::{self, BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Writes `path` atomically: `fill` writes into a temporary file in the same directory, which is
/// flushed, synced and renamed over `path` only if `fill` succeeds.
///
/// # Errors
/// Any I/O failure, or the error of `fill` (converted); the old file is then left untouched.
pub fn write_atomic_with<E: From<io::Error>>(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), E>,
) -> Result<(), E> {
    write_atomic_file(path, None, |file| {
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        Ok(())
    })
}

/// Writes `bytes` to `path` atomically.
///
/// # Errors
/// Any I/O failure; the old file is then left untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// The temporary file, fill, sync and rename of every atomic write; when `keep` is given, an
/// existing `path` is first renamed to `keep` (replacing it), just before the new file takes its
/// place.
fn write_atomic_file<E: From<io::Error>>(
    path: &Path,
    keep: Option<&Path>,
    fill: impl FnOnce(&mut fs::File) -> Result<(), E>,
) -> Result<(), E> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let name =
        path.file_name().ok_or_else(|| io::Error::other(format!("{} has no file name", path.display())))?;
    // Unique per process and per call, so that two threads writing the same path never share it.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{}.{}.{n}.tmp", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut file = fs::File::create(&tmp)?;
        fill(&mut file)?;
        file.sync_all()?;
        if let Some(keep) = keep
            && path.exists()
        {
            fs::rename(path, keep)?;
        }
        fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The tag that starts a file written by [`write_verified_with`].
pub const VERIFIED_TAG: &[u8; 8] = b"ARTPCRC\0";
/// Length of the header of a file written by [`write_verified_with`].
pub const VERIFIED_HEADER_LEN: u64 = 24;
/// What a [`DamagedFile`] says to do unless its reader says better ([`DamagedFile::advice`]).
pub const DEFAULT_ADVICE: &str = "it cannot be used: restore it from a copy, or write it again";

/// What is wrong with a damaged file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Damage {
    /// The file has no bytes at all.
    #[error("the file is empty")]
    Empty,
    /// Shorter than its header or checksum says.
    #[error("truncated: {len} bytes, of {expected}")]
    Truncated {
        /// Bytes in the file.
        len: u64,
        /// Bytes it should have.
        expected: u64,
    },
    /// Longer than its header or checksum says.
    #[error("{len} bytes, {} more than the {expected} it should have", len.saturating_sub(*expected))]
    TooLong {
        /// Bytes in the file.
        len: u64,
        /// Bytes it should have.
        expected: u64,
    },
    /// The bytes do not give the stored checksum.
    #[error("checksum mismatch: CRC-32 {stored:08x} stored, {computed:08x} computed from its bytes")]
    Checksum {
        /// The CRC-32 written with the file.
        stored: u32,
        /// The CRC-32 of the bytes now.
        computed: u32,
    },
    /// The header is not one this project writes, or is itself damaged.
    #[error("bad header: {0}")]
    Header(String),
    /// The checksum file beside it (`NAME.crc32`) is damaged.
    #[error("its checksum file {0} is unreadable")]
    ChecksumFile(String),
    /// A file without a checksum (written before checksums) that cannot be read.
    #[error("unreadable ({0}); it was written before checksums, so the damage cannot be located")]
    Unverified(String),
}

/// A file that is damaged: its path, what is wrong and what to do. Such a file is never used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}: damaged: {damage}; {advice}", path.display())]
pub struct DamagedFile {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub damage: Damage,
    /// What to do ([`DEFAULT_ADVICE`] unless the reader knows better).
    pub advice: String,
}

impl DamagedFile {
    /// `path` has `damage`; the advice is [`DEFAULT_ADVICE`].
    pub fn new(path: impl Into<PathBuf>, damage: Damage) -> Self {
        Self { path: path.into(), damage, advice: DEFAULT_ADVICE.into() }
    }

    /// The same damage with another advice (what the reader of this file should do).
    pub fn advice(self, advice: impl Into<String>) -> Self {
        Self { advice: advice.into(), ..self }
    }
}

/// Failure to read a file that is verified when read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// The file could not be opened or read (missing, no permission, …).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The file is damaged.
    #[error(transparent)]
    Damaged(#[from] DamagedFile),
}

impl VerifyError {
    /// The damage, if that is what failed.
    pub fn damaged(&self) -> Option<&DamagedFile> {
        match self {
            Self::Damaged(d) => Some(d),
            Self::Io { .. } => None,
        }
    }

    /// The same error, with `advice` for a damaged file.
    pub fn advice(self, advice: impl Into<String>) -> Self {
        match self {
            Self::Damaged(d) => Self::Damaged(d.advice(advice)),
            e => e,
        }
    }
}

/// A writer that counts and checksums what passes through it.
struct Summing<W> {
    inner: W,
    crc: crc32fast::Hasher,
    len: u64,
}

impl<W: Write> Write for Summing<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.crc.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

fn header(len: u64, crc: u32) -> [u8; VERIFIED_HEADER_LEN as usize] {
    let mut h = [0u8; VERIFIED_HEADER_LEN as usize];
    h[..8].copy_from_slice(VERIFIED_TAG);
    h[8..16].copy_from_slice(&len.to_le_bytes());
    h[16..20].copy_from_slice(&crc.to_le_bytes());
    let own = crc32fast::hash(&h[..20]);
    h[20..].copy_from_slice(&own.to_le_bytes());
    h
}

/// Writes `path` atomically (as [`write_atomic_with`]) with a checksum inside: the header of
/// [`VERIFIED_TAG`], the length and CRC-32 of what `fill` writes, then those bytes, streamed (the
/// header is filled in once they are written). When `keep` is given, the file `path` held before
/// is kept there (renamed, replacing it) just before the new one takes its place, so a crash
/// leaves at least one of the two whole.
///
/// # Errors
/// Any I/O failure, or the error of `fill` (converted); the old files are then left untouched.
pub fn write_verified_with<E: From<io::Error>>(
    path: &Path,
    keep: Option<&Path>,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), E>,
) -> Result<(), E> {
    write_atomic_file(path, keep, |file| {
        file.write_all(&[0u8; VERIFIED_HEADER_LEN as usize])?;
        let (len, crc) = {
            let mut w = Summing { inner: BufWriter::new(&mut *file), crc: crc32fast::Hasher::new(), len: 0 };
            fill(&mut w)?;
            w.flush()?;
            (w.len, w.crc.finalize())
        };
        file.seek(SeekFrom::Start(0))?;
        file.write_all(&header(len, crc))?;
        Ok(())
    })
}

/// A file opened by [`open_verified`]: its bytes after the header, already checked (or, for a
/// file written before checksums, the whole file, unchecked: see [`VerifiedFile::checksummed`]).
#[derive(Debug)]
pub struct VerifiedFile {
    reader: io::Take<BufReader<fs::File>>,
    checksummed: bool,
    path: PathBuf,
}

impl VerifiedFile {
    /// Whether the file had a checksum (and so was checked); `false` for a file written before
    /// checksums, whose reader should report a failure to parse it as
    /// [`VerifiedFile::unverified_damage`].
    pub fn checksummed(&self) -> bool {
        self.checksummed
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The damage of a file without a checksum that failed to parse with `detail`.
    pub fn unverified_damage(&self, detail: impl std::fmt::Display) -> DamagedFile {
        DamagedFile::new(&self.path, Damage::Unverified(detail.to_string()))
    }
}

impl Read for VerifiedFile {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.reader.read(buf)
    }
}

/// Opens a file written by [`write_verified_with`] and checks its header, length and CRC-32 (one
/// streaming pass) before returning a reader of its bytes. A file that does not start with
/// [`VERIFIED_TAG`] (nor a part of it) is taken to be written before checksums: it is returned
/// whole and unchecked, for its reader to parse as before.
///
/// # Errors
/// [`VerifyError::Io`] if the file cannot be opened or read; [`VerifyError::Damaged`] if it is
/// empty, truncated, too long, its header is damaged or its bytes do not give its checksum.
pub fn open_verified(path: &Path) -> Result<VerifiedFile, VerifyError> {
    let io_err = |source| VerifyError::Io { path: path.to_path_buf(), source };
    let damaged = |damage| VerifyError::Damaged(DamagedFile::new(path, damage));
    let mut file = fs::File::open(path).map_err(io_err)?;
    let len = file.metadata().map_err(io_err)?.len();
    if len == 0 {
        return Err(damaged(Damage::Empty));
    }
    let mut h = [0u8; VERIFIED_HEADER_LEN as usize];
    let n = read_up_to(&mut file, &mut h).map_err(io_err)?;
    let tagged = n >= 8 && &h[..8] == VERIFIED_TAG;
    if !tagged {
        if VERIFIED_TAG.starts_with(&h[..n]) {
            return Err(damaged(Damage::Truncated { len, expected: VERIFIED_HEADER_LEN }));
        }
        file.seek(SeekFrom::Start(0)).map_err(io_err)?;
        let reader = BufReader::new(file).take(u64::MAX);
        return Ok(VerifiedFile { reader, checksummed: false, path: path.to_path_buf() });
    }
    if (n as u64) < VERIFIED_HEADER_LEN {
        return Err(damaged(Damage::Truncated { len, expected: VERIFIED_HEADER_LEN }));
    }
    let own = u32::from_le_bytes([h[20], h[21], h[22], h[23]]);
    if crc32fast::hash(&h[..20]) != own {
        return Err(damaged(Damage::Header("the header's own checksum does not match".into())));
    }
    let body = u64::from_le_bytes(h[8..16].try_into().expect("8 bytes"));
    let stored = u32::from_le_bytes([h[16], h[17], h[18], h[19]]);
    let expected = VERIFIED_HEADER_LEN.saturating_add(body);
    if len < expected {
        return Err(damaged(Damage::Truncated { len, expected }));
    }
    if len > expected {
        return Err(damaged(Damage::TooLong { len, expected }));
    }
    let mut r = BufReader::with_capacity(1 << 16, file);
    let computed = crc_of(&mut r).map_err(io_err)?;
    if computed != stored {
        return Err(damaged(Damage::Checksum { stored, computed }));
    }
    r.seek(SeekFrom::Start(VERIFIED_HEADER_LEN)).map_err(io_err)?;
    Ok(VerifiedFile { reader: r.take(body), checksummed: true, path: path.to_path_buf() })
}

/// Reads into `buf` until it is full or the file ends; the bytes read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// The CRC-32 of the rest of `r`.
fn crc_of(r: &mut impl io::BufRead) -> io::Result<u32> {
    let mut crc = crc32fast::Hasher::new();
    loop {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            return Ok(crc.finalize());
        }
        crc.update(buf);
        let n = buf.len();
        r.consume(n);
    }
}

/// The checksum file beside `path`: `path` with `.crc32` appended to its name.
pub fn checksum_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".crc32");
    path.with_file_name(name)
}

/// Writes `bytes` to `path` atomically, then their checksum beside it ([`checksum_path`]: one
/// line `CRC32HEX LENGTH NAME`), also atomically.
///
/// # Errors
/// Any I/O failure.
pub fn write_atomic_checked(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(path, bytes)?;
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let line = format!("{:08x} {} {name}\n", crc32fast::hash(bytes), bytes.len());
    write_atomic(&checksum_path(path), line.as_bytes())
}

/// Reads a file written by [`write_atomic_checked`] and checks it against its checksum file; a
/// file without one (written before checksums) is read unchecked.
///
/// # Errors
/// [`VerifyError::Io`] if either file cannot be read; [`VerifyError::Damaged`] if the checksum
/// file is unreadable, or the file is truncated, too long or does not give the checksum.
pub fn read_checked(path: &Path) -> Result<Vec<u8>, VerifyError> {
    let io_err = |p: &Path, source| VerifyError::Io { path: p.to_path_buf(), source };
    let bytes = fs::read(path).map_err(|e| io_err(path, e))?;
    let sum_path = checksum_path(path);
    let line = match fs::read(&sum_path) {
        Ok(line) => line,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(bytes),
        Err(e) => return Err(io_err(&sum_path, e)),
    };
    let name = sum_path.file_name().unwrap_or_default().to_string_lossy().into_owned();
    let bad_sum = || VerifyError::Damaged(DamagedFile::new(path, Damage::ChecksumFile(name.clone())));
    let text = std::str::from_utf8(&line).map_err(|_| bad_sum())?;
    let mut words = text.split_whitespace();
    let stored = words.next().filter(|w| w.len() == 8).and_then(|w| u32::from_str_radix(w, 16).ok());
    let expected = words.next().and_then(|w| w.parse::<u64>().ok());
    let (Some(stored), Some(expected)) = (stored, expected) else { return Err(bad_sum()) };
    let damaged = |damage| VerifyError::Damaged(DamagedFile::new(path, damage));
    let len = bytes.len() as u64;
    if len == 0 && expected > 0 {
        return Err(damaged(Damage::Empty));
    }
    if len < expected {
        return Err(damaged(Damage::Truncated { len, expected }));
    }
    if len > expected {
        return Err(damaged(Damage::TooLong { len, expected }));
    }
    let computed = crc32fast::hash(&bytes);
    if computed != stored {
        return Err(damaged(Damage::Checksum { stored, computed }));
    }
    Ok(bytes)
}
