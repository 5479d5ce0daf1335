//! Files verified when read (`rl_core::io`): every way of damaging one is reported with the path,
//! what is wrong and what to do, and a damaged file is never handed out.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use rl_core::io::{
    DEFAULT_ADVICE, Damage, DamagedFile, VERIFIED_HEADER_LEN, VerifyError, checksum_path, open_verified,
    read_checked, write_atomic_checked, write_verified_with,
};

/// A case: its name, how the file is damaged, and what the error must say.
type Case = (&'static str, fn(&mut Vec<u8>), &'static str);

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rl-core-io-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 100 kB of varied bytes.
fn payload() -> Vec<u8> {
    (0..100_000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect()
}

fn write(path: &Path, keep: Option<&Path>, bytes: &[u8]) {
    write_verified_with(path, keep, |w: &mut dyn Write| w.write_all(bytes)).unwrap();
}

fn read_all(path: &Path) -> Result<Vec<u8>, VerifyError> {
    let mut f = open_verified(path)?;
    assert!(f.checksummed());
    let mut v = Vec::new();
    f.read_to_end(&mut v).unwrap();
    Ok(v)
}

fn damage_of(r: Result<Vec<u8>, VerifyError>) -> DamagedFile {
    match r {
        Err(VerifyError::Damaged(d)) => d,
        Err(e) => panic!("expected damage, got {e}"),
        Ok(_) => panic!("a damaged file was read"),
    }
}

fn edit(path: &Path, f: impl FnOnce(&mut Vec<u8>)) {
    let mut b = std::fs::read(path).unwrap();
    f(&mut b);
    std::fs::write(path, b).unwrap();
}

#[test]
fn verified_round_trip_streams_the_bytes_behind_a_header() {
    let d = tmp("round");
    let p = d.join("state.bin");
    write(&p, None, &payload());
    assert_eq!(std::fs::metadata(&p).unwrap().len(), VERIFIED_HEADER_LEN + 100_000);
    assert_eq!(&std::fs::read(&p).unwrap()[..8], b"ARTPCRC\0");
    assert_eq!(read_all(&p).unwrap(), payload());
    // Nothing written: an empty body is still a whole file.
    write(&p, None, &[]);
    assert_eq!(read_all(&p).unwrap(), Vec::<u8>::new());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn every_damage_of_a_verified_file_is_reported_with_path_what_and_advice() {
    let d = tmp("damage");
    let p = d.join("state.bin");
    let cases: [Case; 7] = [
        ("truncated", |b| b.truncate(60_000), "truncated: 60000 bytes, of 100024"),
        ("truncated in the header", |b| b.truncate(12), "truncated: 12 bytes, of 24"),
        ("truncated in the tag", |b| b.truncate(5), "truncated: 5 bytes, of 24"),
        ("appended to", |b| b.extend_from_slice(b"xyz"), "100027 bytes, 3 more than the 100024"),
        ("a byte flipped in the middle", |b| b[50_000] ^= 0x10, "checksum mismatch: CRC-32 "),
        ("checksum zeroed", |b| b[16..20].fill(0), "bad header: the header's own checksum does not match"),
        ("emptied", |b| b.clear(), "the file is empty"),
    ];
    for (what, damage, expected) in cases {
        write(&p, None, &payload());
        edit(&p, damage);
        let e = damage_of(read_all(&p));
        let text = e.to_string();
        assert!(text.starts_with(&format!("{}: damaged: ", p.display())), "{what}: {text}");
        assert!(text.contains(expected), "{what}: {text}");
        assert!(text.ends_with(DEFAULT_ADVICE), "{what}: {text}");
        assert_eq!(e.path, p);
    }
    // A checksum that is zeroed together with the header's own: the bytes do not give it.
    write(&p, None, &payload());
    edit(&p, |b| {
        b[16..20].fill(0);
        let own = crc32fast::hash(&b[..20]);
        b[20..24].copy_from_slice(&own.to_le_bytes());
    });
    let e = damage_of(read_all(&p));
    assert!(matches!(e.damage, Damage::Checksum { stored: 0, .. }), "{e}");
    // The reader's advice replaces the default one.
    let text = e.advice("delete the run").to_string();
    assert!(text.ends_with("; delete the run"), "{text}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_file_without_the_tag_is_read_whole_and_unchecked() {
    let d = tmp("legacy");
    let p = d.join("old.bin");
    std::fs::write(&p, b"ARTPRUN\0 old bytes").unwrap();
    let mut f = open_verified(&p).unwrap();
    assert!(!f.checksummed());
    let mut v = Vec::new();
    f.read_to_end(&mut v).unwrap();
    assert_eq!(v, b"ARTPRUN\0 old bytes");
    let text = f.unverified_damage("failed to fill whole buffer").to_string();
    assert!(
        text.contains("old.bin: damaged: unreadable (failed to fill whole buffer); it was written"),
        "{text}"
    );
    // A missing file is an I/O error, not damage.
    let e = open_verified(&d.join("missing.bin")).unwrap_err();
    assert!(e.damaged().is_none() && e.to_string().contains("missing.bin"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn keep_rotates_the_previous_file() {
    let d = tmp("keep");
    let (p, prev) = (d.join("ck.bin"), d.join("ck.prev.bin"));
    write(&p, Some(&prev), b"one");
    assert!(!prev.exists());
    write(&p, Some(&prev), b"two");
    write(&p, Some(&prev), b"three");
    assert_eq!(read_all(&p).unwrap(), b"three");
    assert_eq!(read_all(&prev).unwrap(), b"two");
    // A failing fill leaves both as they were.
    let r = write_verified_with(&p, Some(&prev), |w: &mut dyn Write| {
        w.write_all(b"partial")?;
        Err(std::io::Error::other("boom"))
    });
    assert!(r.is_err());
    assert_eq!(read_all(&p).unwrap(), b"three");
    assert_eq!(read_all(&prev).unwrap(), b"two");
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2, "no temporary file is left");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn checksum_beside_a_file_catches_every_damage() {
    let d = tmp("beside");
    let p = d.join("model.safetensors");
    write_atomic_checked(&p, &payload()).unwrap();
    // The file itself is untouched: exactly the bytes given.
    assert_eq!(std::fs::read(&p).unwrap(), payload());
    let sum = checksum_path(&p);
    assert_eq!(sum, d.join("model.safetensors.crc32"));
    let line = std::fs::read_to_string(&sum).unwrap();
    assert_eq!(line, format!("{:08x} 100000 model.safetensors\n", crc32fast::hash(&payload())));
    assert_eq!(read_checked(&p).unwrap(), payload());
    let cases: [Case; 4] = [
        ("truncated", |b| b.truncate(99_999), "truncated: 99999 bytes, of 100000"),
        ("a byte flipped", |b| b[40_000] ^= 1, "checksum mismatch"),
        ("appended to", |b| b.push(0), "100001 bytes, 1 more than the 100000"),
        ("emptied", |b| b.clear(), "the file is empty"),
    ];
    for (what, damage, expected) in cases {
        write_atomic_checked(&p, &payload()).unwrap();
        edit(&p, damage);
        let text = damage_of(read_checked(&p)).to_string();
        assert!(text.starts_with(&format!("{}: damaged: ", p.display())), "{what}: {text}");
        assert!(text.contains(expected), "{what}: {text}");
    }
    // A damaged checksum file.
    write_atomic_checked(&p, &payload()).unwrap();
    std::fs::write(&sum, "00000000\n").unwrap();
    let text = damage_of(read_checked(&p)).to_string();
    assert!(text.contains("its checksum file model.safetensors.crc32 is unreadable"), "{text}");
    std::fs::write(&sum, "00000000 100000 model.safetensors\n").unwrap();
    let e = damage_of(read_checked(&p));
    assert!(matches!(e.damage, Damage::Checksum { stored: 0, .. }), "{e}");
    // Without a checksum file (written before checksums) the file is read as it is.
    std::fs::remove_file(&sum).unwrap();
    assert_eq!(read_checked(&p).unwrap(), payload());
    std::fs::remove_dir_all(&d).unwrap();
}
