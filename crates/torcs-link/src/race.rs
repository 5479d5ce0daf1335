//! Race files for parallel servers: the `scr_server` robot of index k listens on UDP 3001 + k, so
//! job k of a run gets its own server by rewriting the driver index of the race file; and the track
//! a race file names, which must be installed under the TORCS prefix (TORCS segfaults otherwise).

use std::path::{Path, PathBuf};

/// UDP port of `scr_server` robot 0; robot k listens on `SCR_BASE_PORT + k`.
pub const SCR_BASE_PORT: u16 = 3001;
/// `scr_server` robot indices run from 0 to this (the module registers 10 robots).
pub const SCR_MAX_INDEX: u32 = 9;

/// A race file that cannot be rewritten.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RaceFileError {
    /// The index is not one of the `scr_server` robots.
    #[error("scr_server index {index} is outside 0..={SCR_MAX_INDEX}")]
    Index {
        /// The index asked for.
        index: u32,
    },
    /// The XML is not what a TORCS race file looks like.
    #[error("race file: {detail} (at byte {offset})")]
    Malformed {
        /// What is wrong.
        detail: &'static str,
        /// Byte offset.
        offset: usize,
    },
    /// The `Drivers` section has no `scr_server` driver, or more than one.
    #[error("race file: the Drivers section has {found} scr_server drivers, expected exactly 1")]
    Drivers {
        /// `scr_server` drivers found.
        found: usize,
    },
    /// Section `Tracks/1` lacks the track's `name` or `category` attribute.
    #[error("race file: section Tracks/1 has no <attstr name=\"{missing}\" val=\"…\"/>")]
    NoTrack {
        /// The attribute missing (`name` or `category`).
        missing: &'static str,
    },
    /// The race file's track is not installed under the TORCS prefix.
    #[error("race file {race}: track {name:?} (category {category:?}) is not installed: no {path}")]
    TrackNotFound {
        /// The race file.
        race: String,
        /// The track's name (`alpine-1`).
        name: String,
        /// The track's category (`road`).
        category: String,
        /// The file looked for ([`RaceTrack::file_under`]).
        path: String,
    },
    /// Reading or writing a file failed.
    #[error("race file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
}

/// The UDP port of `scr_server` robot `index`.
pub fn scr_port(index: u32) -> u16 {
    SCR_BASE_PORT + index.min(SCR_MAX_INDEX) as u16
}

/// One XML tag: byte range, name, and attribute name/value ranges.
struct Tag<'a> {
    start: usize,
    name: &'a str,
    closing: bool,
    self_closing: bool,
    attrs: Vec<(&'a str, std::ops::Range<usize>)>,
}

/// Splits `xml` into its tags (comments, declarations and processing instructions are skipped).
fn tags(xml: &str) -> Result<Vec<Tag<'_>>, RaceFileError> {
    let b = xml.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(off) = xml[i..].find('<') {
        let start = i + off;
        if xml[start..].starts_with("<!--") {
            let end = xml[start..]
                .find("-->")
                .ok_or(RaceFileError::Malformed { detail: "unterminated comment", offset: start })?;
            i = start + end + 3;
            continue;
        }
        let end = start
            + xml[start..]
                .find('>')
                .ok_or(RaceFileError::Malformed { detail: "unterminated tag", offset: start })?;
        i = end + 1;
        if matches!(b.get(start + 1), Some(b'!' | b'?')) {
            continue;
        }
        let mut body_end = end;
        let self_closing = b[end - 1] == b'/';
        if self_closing {
            body_end -= 1;
        }
        let closing = b.get(start + 1) == Some(&b'/');
        let mut j = start + 1 + usize::from(closing);
        let name_start = j;
        while j < body_end && !b[j].is_ascii_whitespace() {
            j += 1;
        }
        let name = &xml[name_start..j];
        let mut attrs = Vec::new();
        loop {
            while j < body_end && b[j].is_ascii_whitespace() {
                j += 1;
            }
            if j >= body_end {
                break;
            }
            let an = j;
            while j < body_end && b[j] != b'=' && !b[j].is_ascii_whitespace() {
                j += 1;
            }
            let aname = &xml[an..j];
            while j < body_end && b[j].is_ascii_whitespace() {
                j += 1;
            }
            if j >= body_end || b[j] != b'=' {
                return Err(RaceFileError::Malformed { detail: "attribute without a value", offset: an });
            }
            j += 1;
            while j < body_end && b[j].is_ascii_whitespace() {
                j += 1;
            }
            let q = *b
                .get(j)
                .ok_or(RaceFileError::Malformed { detail: "attribute without a value", offset: an })?;
            if q != b'"' && q != b'\'' {
                return Err(RaceFileError::Malformed { detail: "unquoted attribute value", offset: j });
            }
            let vs = j + 1;
            let ve = vs
                + xml[vs..body_end]
                    .find(q as char)
                    .ok_or(RaceFileError::Malformed { detail: "unterminated attribute value", offset: j })?;
            attrs.push((aname, vs..ve));
            j = ve + 1;
        }
        out.push(Tag { start, name, closing, self_closing, attrs });
    }
    Ok(out)
}

fn attr<'a>(xml: &'a str, t: &Tag<'_>, name: &str) -> Option<(&'a str, std::ops::Range<usize>)> {
    t.attrs.iter().find(|(n, _)| *n == name).map(|(_, r)| (&xml[r.clone()], r.clone()))
}

/// Rewrites a TORCS race file so that its one `scr_server` driver is robot `index` (UDP port
/// `3001 + index`): the driver's `<attnum name="idx" …/>` and, when the focused module is
/// `scr_server`, the Drivers section's `<attnum name="focused idx" …/>`. Everything else is kept
/// byte for byte.
///
/// # Errors
/// [`RaceFileError::Index`] for an index above 9, [`RaceFileError::Malformed`] for broken XML,
/// [`RaceFileError::Drivers`] unless exactly one `scr_server` driver with an `idx` is listed.
pub fn race_file_for_index(xml: &str, index: u32) -> Result<String, RaceFileError> {
    if index > SCR_MAX_INDEX {
        return Err(RaceFileError::Index { index });
    }
    let tags = tags(xml)?;
    // Walk the section tree; remember the path of section names.
    let mut path: Vec<&str> = Vec::new();
    let mut focused_idx: Option<std::ops::Range<usize>> = None;
    let mut focused_scr = false;
    // Per driver subsection of Drivers: (module is scr_server, idx value range).
    let mut drivers: Vec<(bool, Option<std::ops::Range<usize>>)> = Vec::new();
    for t in &tags {
        match (t.name, t.closing) {
            ("section", false) if !t.self_closing => {
                let name = attr(xml, t, "name").map_or("", |(v, _)| v);
                path.push(name);
                if path.len() >= 2 && path[path.len() - 2] == "Drivers" {
                    drivers.push((false, None));
                }
            }
            // The guard pops the section being closed; only an unbalanced close enters the arm.
            ("section", true) if path.pop().is_none() => {
                return Err(RaceFileError::Malformed { detail: "unbalanced </section>", offset: t.start });
            }
            ("attnum" | "attstr", false) => {
                let in_drivers = path.last() == Some(&"Drivers");
                let in_driver = path.iter().rev().nth(1) == Some(&"Drivers");
                let name = attr(xml, t, "name").map_or("", |(v, _)| v);
                let val = attr(xml, t, "val");
                match (in_drivers, in_driver, t.name, name) {
                    (true, _, "attnum", "focused idx") => focused_idx = val.map(|(_, r)| r),
                    (true, _, "attstr", "focused module") => {
                        focused_scr = val.is_some_and(|(v, _)| v == "scr_server")
                    }
                    (_, true, "attstr", "module") => {
                        if let Some(d) = drivers.last_mut() {
                            d.0 = val.is_some_and(|(v, _)| v == "scr_server");
                        }
                    }
                    (_, true, "attnum", "idx") => {
                        if let Some(d) = drivers.last_mut() {
                            d.1 = val.map(|(_, r)| r);
                        }
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    if !path.is_empty() {
        return Err(RaceFileError::Malformed { detail: "unclosed <section>", offset: xml.len() });
    }
    let scr: Vec<_> = drivers.iter().filter(|d| d.0).collect();
    let idx = match scr.as_slice() {
        [(_, Some(r))] => r.clone(),
        other => return Err(RaceFileError::Drivers { found: other.len() }),
    };
    let mut edits = vec![idx];
    if focused_scr && let Some(r) = focused_idx {
        edits.push(r);
    }
    edits.sort_by_key(|r| r.start);
    let value = index.to_string();
    let mut out = String::with_capacity(xml.len() + 4);
    let mut at = 0;
    for r in edits {
        out.push_str(&xml[at..r.start]);
        out.push_str(&value);
        at = r.end;
    }
    out.push_str(&xml[at..]);
    Ok(out)
}

/// Reads the race file `src`, rewrites it for robot `index` ([`race_file_for_index`]) and writes it
/// atomically to `dst` (TORCS wants an absolute path ending in `.xml`).
///
/// # Errors
/// [`RaceFileError`] for unreadable, unwritable or unsuitable files.
pub fn write_race_file_for_index(src: &Path, index: u32, dst: &Path) -> Result<(), RaceFileError> {
    let io = |path: &Path, e: std::io::Error| RaceFileError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let xml = std::fs::read_to_string(src).map_err(|e| io(src, e))?;
    let out = race_file_for_index(&xml, index)?;
    rl_core::io::write_atomic(dst, out.as_bytes()).map_err(|e| io(dst, e))
}

/// The track a race file races on: section `Tracks/1`'s `name` and `category` attributes
/// (`<attstr name="name" val="alpine-1"/>`, `<attstr name="category" val="road"/>`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RaceTrack {
    /// The track's name, e.g. `alpine-1`.
    pub name: String,
    /// Its category, e.g. `road`.
    pub category: String,
}

impl RaceTrack {
    /// Where an install under `prefix` keeps the track:
    /// `PREFIX/share/games/torcs/tracks/<category>/<name>/<name>.xml`.
    pub fn file_under(&self, prefix: &Path) -> PathBuf {
        let file = format!("{}.xml", self.name);
        prefix.join("share/games/torcs/tracks").join(&self.category).join(&self.name).join(file)
    }
}

/// The track of a race file ([`RaceTrack`], from section `Tracks/1`).
///
/// # Errors
/// [`RaceFileError::Malformed`] for broken XML, [`RaceFileError::NoTrack`] when `Tracks/1` has no
/// non-empty `name` or `category`.
pub fn race_track(xml: &str) -> Result<RaceTrack, RaceFileError> {
    let mut path: Vec<&str> = Vec::new();
    let (mut name, mut category) = (None, None);
    for t in &tags(xml)? {
        match (t.name, t.closing) {
            ("section", false) if !t.self_closing => path.push(attr(xml, t, "name").map_or("", |(v, _)| v)),
            ("section", true) if path.pop().is_none() => {
                return Err(RaceFileError::Malformed { detail: "unbalanced </section>", offset: t.start });
            }
            ("attstr", false) if path == ["Tracks", "1"] => {
                let val = attr(xml, t, "val").map(|(v, _)| v.to_string()).filter(|v| !v.is_empty());
                match attr(xml, t, "name").map(|(v, _)| v) {
                    Some("name") => name = val,
                    Some("category") => category = val,
                    _ => {}
                }
            }
            _ => {}
        }
    }
    let name = name.ok_or(RaceFileError::NoTrack { missing: "name" })?;
    let category = category.ok_or(RaceFileError::NoTrack { missing: "category" })?;
    Ok(RaceTrack { name, category })
}

/// Checks that the track of the race file `race` is installed under `prefix` (a TORCS given a
/// race on a track it does not have crashes); returns the track's file.
///
/// # Errors
/// [`RaceFileError::TrackNotFound`] naming the race file, the track and the path looked for;
/// [`RaceFileError::Io`] for an unreadable race file; the errors of [`race_track`].
pub fn check_track(race: &Path, prefix: &Path) -> Result<PathBuf, RaceFileError> {
    let xml = std::fs::read_to_string(race)
        .map_err(|e| RaceFileError::Io { path: race.display().to_string(), message: e.to_string() })?;
    let track = race_track(&xml)?;
    let file = track.file_under(prefix);
    if file.is_file() {
        return Ok(file);
    }
    Err(RaceFileError::TrackNotFound {
        race: race.display().to_string(),
        name: track.name,
        category: track.category,
        path: file.display().to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALPINE: &str = include_str!("../tests/data/race-alpine-1.xml");
    const RUUDSKOGEN: &str = include_str!("../tests/data/race-ruudskogen.xml");

    #[test]
    fn shipped_race_files_get_index_k_and_nothing_else_changes() {
        for xml in [ALPINE, RUUDSKOGEN] {
            assert!(xml.contains(r#"<attnum name="idx" val="0"/>"#));
            for k in [0, 3, 9] {
                let out = race_file_for_index(xml, k).unwrap();
                // Exactly the two values change, by hand: "0" becomes "k" in both lines.
                let expected = xml
                    .replace(r#"<attnum name="idx" val="0"/>"#, &format!(r#"<attnum name="idx" val="{k}"/>"#))
                    .replace(
                        r#"<attnum name="focused idx" val="0"/>"#,
                        &format!(r#"<attnum name="focused idx" val="{k}"/>"#),
                    );
                assert_eq!(out, expected);
                // Idempotent and reversible.
                assert_eq!(race_file_for_index(&out, 0).unwrap(), xml);
            }
        }
        assert_eq!((scr_port(0), scr_port(7)), (3001, 3008));
    }

    #[test]
    fn bad_files_and_indices_are_typed_errors() {
        assert_eq!(race_file_for_index(ALPINE, 10), Err(RaceFileError::Index { index: 10 }));
        let no_scr = ALPINE.replace(r#"val="scr_server"/>"#, r#"val="berniw"/>"#);
        assert_eq!(race_file_for_index(&no_scr, 1), Err(RaceFileError::Drivers { found: 0 }));
        let two = ALPINE.replace(
            "  </section>\n</params>",
            "    <section name=\"2\">\n      <attnum name=\"idx\" val=\"1\"/>\n      \
             <attstr name=\"module\" val=\"scr_server\"/>\n    </section>\n  </section>\n</params>",
        );
        assert_ne!(two, ALPINE);
        assert_eq!(race_file_for_index(&two, 1), Err(RaceFileError::Drivers { found: 2 }));
        let cut = &ALPINE[..ALPINE.len() - 30];
        assert!(matches!(race_file_for_index(cut, 1), Err(RaceFileError::Malformed { .. })));
        let open_tag = ALPINE.replace("<attnum name=\"idx\" val=\"0\"/>", "<attnum name=\"idx\" val=\"0");
        assert!(matches!(race_file_for_index(&open_tag, 1), Err(RaceFileError::Malformed { .. })));
    }

    #[test]
    fn a_focused_other_module_keeps_its_focused_idx() {
        let other = ALPINE.replace(
            r#"<attstr name="focused module" val="scr_server"/>"#,
            r#"<attstr name="focused module" val="berniw"/>"#,
        );
        let out = race_file_for_index(&other, 4).unwrap();
        assert!(out.contains(r#"<attnum name="focused idx" val="0"/>"#));
        assert!(out.contains(r#"<attnum name="idx" val="4"/>"#));
    }

    #[test]
    fn write_race_file_writes_atomically_and_names_missing_files() {
        let dir = std::env::temp_dir().join(format!("torcs-link-race-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let src = dir.join("race.xml");
        std::fs::write(&src, ALPINE).unwrap();
        let dst = dir.join("race-5.xml");
        write_race_file_for_index(&src, 5, &dst).unwrap();
        assert_eq!(std::fs::read_to_string(&dst).unwrap(), race_file_for_index(ALPINE, 5).unwrap());
        let e = write_race_file_for_index(&dir.join("missing.xml"), 5, &dst).unwrap_err();
        assert!(matches!(&e, RaceFileError::Io { path, .. } if path.ends_with("missing.xml")), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_shipped_race_files_name_their_tracks() {
        // By hand from the files: Tracks/1 holds name alpine-1 / ruudskogen, category road.
        let track = |name: &str| RaceTrack { name: name.into(), category: "road".into() };
        assert_eq!(race_track(ALPINE), Ok(track("alpine-1")));
        assert_eq!(race_track(RUUDSKOGEN), Ok(track("ruudskogen")));
        // scripts/install-torcs.sh's check_install looks for exactly this file.
        assert_eq!(
            track("alpine-1").file_under(Path::new("/opt/torcs")),
            Path::new("/opt/torcs/share/games/torcs/tracks/road/alpine-1/alpine-1.xml")
        );
        // Only section Tracks/1 counts: a "name" elsewhere (Header, Races/1) is not the track.
        let no_name = ALPINE.replace(r#"<attstr name="name" val="alpine-1"/>"#, "");
        assert_eq!(race_track(&no_name), Err(RaceFileError::NoTrack { missing: "name" }));
        let empty = ALPINE.replace(r#"val="road""#, r#"val="""#);
        assert_eq!(race_track(&empty), Err(RaceFileError::NoTrack { missing: "category" }));
        assert!(matches!(race_track(&ALPINE[..ALPINE.len() - 30]), Err(RaceFileError::Malformed { .. })));
    }

    #[test]
    fn check_track_finds_an_installed_track_and_names_a_missing_one() {
        let dir = std::env::temp_dir().join(format!("torcs-link-track-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let prefix = dir.join("prefix");
        let track_dir = prefix.join("share/games/torcs/tracks/road/alpine-1");
        std::fs::create_dir_all(&track_dir).unwrap();
        std::fs::write(track_dir.join("alpine-1.xml"), "<params/>").unwrap();
        let (alpine, ruudskogen) = (dir.join("race-alpine-1.xml"), dir.join("race-ruudskogen.xml"));
        std::fs::write(&alpine, ALPINE).unwrap();
        std::fs::write(&ruudskogen, RUUDSKOGEN).unwrap();
        assert_eq!(check_track(&alpine, &prefix), Ok(track_dir.join("alpine-1.xml")));
        let want = prefix.join("share/games/torcs/tracks/road/ruudskogen/ruudskogen.xml");
        let e = check_track(&ruudskogen, &prefix).unwrap_err();
        assert_eq!(
            e,
            RaceFileError::TrackNotFound {
                race: ruudskogen.display().to_string(),
                name: "ruudskogen".into(),
                category: "road".into(),
                path: want.display().to_string(),
            }
        );
        let text = e.to_string();
        assert!(text.contains("race-ruudskogen.xml") && text.contains("\"ruudskogen\""), "{text}");
        assert!(text.ends_with(&format!("no {}", want.display())), "{text}");
        // A directory of the track's name is not its file.
        std::fs::create_dir_all(want).unwrap();
        assert!(matches!(check_track(&ruudskogen, &prefix), Err(RaceFileError::TrackNotFound { .. })));
        let e = check_track(&dir.join("missing.xml"), &prefix).unwrap_err();
        assert!(matches!(&e, RaceFileError::Io { path, .. } if path.ends_with("missing.xml")), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
