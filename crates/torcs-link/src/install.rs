//! A TORCS installation made by `scripts/install-torcs.sh`: the edits it has (read from its stamp)
//! and launch commands for it.

use std::path::{Path, PathBuf};

use crate::LaunchConfig;

/// The stamp `install-torcs.sh` leaves in a finished install, relative to its prefix.
pub const STAMP: &str = ".torcs-scr-installed";

/// The edits of `scripts/torcs-patches/` that this crate relies on, by name: in-process restarts
/// on `meta 1` (10, 20), no start countdown in console mode (30), a wrapper that execs torcs-bin
/// (40). An edit whose meaning changes gets a new name, so that an old install is recognised.
pub const REQUIRED_PATCHES: [&str; 4] =
    ["10-console-restart", "20-scr-server-restart", "30-console-no-countdown", "40-wrapper-exec"];

/// What is wrong with an install, for `check --runnable` and errors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum InstallProblem {
    /// No stamp: not an install of `install-torcs.sh`, or an unfinished one.
    NoStamp {
        /// The stamp looked for.
        stamp: PathBuf,
    },
    /// The stamp lacks some of [`REQUIRED_PATCHES`] (an install made before they existed).
    MissingPatches {
        /// The names missing.
        missing: Vec<String>,
    },
}

/// A TORCS installation prefix (e.g. `/opt/torcs`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Install {
    prefix: PathBuf,
}

impl Install {
    /// The installation at `prefix`; nothing is read yet.
    pub fn new(prefix: impl Into<PathBuf>) -> Self {
        Self { prefix: prefix.into() }
    }

    /// The prefix.
    pub fn prefix(&self) -> &Path {
        &self.prefix
    }

    /// The edits the stamp records (`patch NAME HASH` lines), by name; `None` without a stamp.
    pub fn patches(&self) -> Option<Vec<String>> {
        let text = std::fs::read_to_string(self.prefix.join(STAMP)).ok()?;
        Some(
            text.lines()
                .filter_map(|l| l.strip_prefix("patch "))
                .filter_map(|l| l.split_whitespace().next())
                .map(str::to_string)
                .collect(),
        )
    }

    /// The SOURCE_DIR the install was made from, if the stamp records one (not the clone URL).
    pub fn source_dir(&self) -> Option<String> {
        let text = std::fs::read_to_string(self.prefix.join(STAMP)).ok()?;
        let s = text.lines().find_map(|l| l.strip_prefix("source: "))?.trim();
        (!s.is_empty() && !s.contains("://")).then(|| s.to_string())
    }

    /// `Ok` when the stamp records every one of [`REQUIRED_PATCHES`].
    ///
    /// # Errors
    /// What is missing.
    pub fn check(&self) -> Result<(), InstallProblem> {
        let Some(have) = self.patches() else {
            return Err(InstallProblem::NoStamp { stamp: self.prefix.join(STAMP) });
        };
        let missing: Vec<String> = REQUIRED_PATCHES
            .iter()
            .filter(|p| !have.iter().any(|h| h == *p))
            .map(|p| p.to_string())
            .collect();
        if missing.is_empty() { Ok(()) } else { Err(InstallProblem::MissingPatches { missing }) }
    }

    /// The command that brings this install up to date (run from the repository's root).
    pub fn upgrade_command(&self) -> String {
        let mut c = format!("scripts/install-torcs.sh {}", shell_word(&self.prefix.display().to_string()));
        if let Some(src) = self.source_dir() {
            c.push(' ');
            c.push_str(&shell_word(&src));
        }
        c
    }

    /// One sentence for `check --runnable`: what is wrong and the exact command that fixes it.
    pub fn explain(&self, problem: &InstallProblem) -> String {
        let fix = self.upgrade_command();
        match problem {
            InstallProblem::NoStamp { stamp } => format!(
                "{} is not a TORCS install made by scripts/install-torcs.sh (no {}); install it with: {fix}",
                self.prefix.display(),
                stamp.display()
            ),
            InstallProblem::MissingPatches { missing } => format!(
                "the TORCS install in {} predates the edits {} (in-process restarts and the console start); \
                 rebuild it (incrementally, nothing is cloned when its build tree is there) with: {fix}",
                self.prefix.display(),
                missing.join(", ")
            ),
        }
    }

    /// The launch of `bin/torcs -r RACE [-t MICROS]` (the wrapper script, which execs torcs-bin).
    pub fn wrapper_launch(&self, race: &Path, timeout_us: Option<&str>) -> LaunchConfig {
        let mut args = vec!["-r".to_string(), race.display().to_string()];
        if let Some(t) = timeout_us {
            args.extend(["-t".to_string(), t.to_string()]);
        }
        LaunchConfig::new(self.prefix.join("bin/torcs"), args)
    }

    /// The launch of `lib/torcs/torcs-bin` itself, with what the wrapper would set (`home` holds
    /// `.torcs`, which the wrapper must have created once).
    pub fn direct_launch(&self, race: &Path, timeout_us: Option<&str>, home: &Path) -> LaunchConfig {
        let lib = self.prefix.join("lib/torcs");
        let data = self.prefix.join("share/games/torcs");
        let mut args = vec![
            "-l".to_string(),
            home.join(".torcs").display().to_string(),
            "-L".into(),
            lib.display().to_string(),
            "-D".into(),
            data.display().to_string(),
            "-r".into(),
            race.display().to_string(),
        ];
        if let Some(t) = timeout_us {
            args.extend(["-t".to_string(), t.to_string()]);
        }
        let mut l = LaunchConfig::new(lib.join("torcs-bin"), args);
        l.env.insert("LD_LIBRARY_PATH".into(), lib.join("lib").display().to_string());
        l.cwd = Some(data);
        l
    }
}

/// `s` quoted for a POSIX shell when it needs it.
fn shell_word(s: &str) -> String {
    if !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b"/._-+:=@%".contains(&b)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prefix_with(stamp: Option<&str>) -> (PathBuf, Install) {
        let dir = std::env::temp_dir().join(format!(
            "torcs-link-install-{}-{}",
            std::process::id(),
            stamp.map_or(0, str::len)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        if let Some(s) = stamp {
            std::fs::write(dir.join(STAMP), s).unwrap();
        }
        (dir.clone(), Install::new(dir))
    }

    #[test]
    fn an_install_without_the_edits_is_named_with_the_command_that_fixes_it() {
        // A stamp written by the install script before the edits existed: one line, no patches.
        let (dir, old) =
            prefix_with(Some("installed 2026-11-30T10:00:00Z from /tmp/torcs-build/torcs-1.3.7 in 214 s\n"));
        let Err(InstallProblem::MissingPatches { missing }) = old.check() else { panic!("not recognised") };
        assert_eq!(missing, REQUIRED_PATCHES.map(String::from));
        let msg = old.explain(&InstallProblem::MissingPatches { missing });
        assert!(msg.ends_with(&format!("with: scripts/install-torcs.sh {}", dir.display())), "{msg}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_current_install_passes_and_its_source_dir_is_part_of_the_command() {
        let stamp = "installed 2026-12-21T11:00:00Z from /tmp/b in 200 s\nsource: /srv/torcs src.git\n\
                     patch 10-console-restart 0123456789ab\npatch 20-scr-server-restart 0123456789ab\n\
                     patch 30-console-no-countdown 0123456789ab\npatch 40-wrapper-exec 0123456789ab\n";
        let (dir, inst) = prefix_with(Some(stamp));
        assert_eq!(inst.check(), Ok(()));
        assert_eq!(
            inst.upgrade_command(),
            format!("scripts/install-torcs.sh {} '/srv/torcs src.git'", dir.display())
        );
        // One edit short: only that one is named.
        std::fs::write(dir.join(STAMP), stamp.replace("patch 30-console-no-countdown 0123456789ab\n", ""))
            .unwrap();
        assert_eq!(
            inst.check(),
            Err(InstallProblem::MissingPatches { missing: vec!["30-console-no-countdown".into()] })
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn no_stamp_is_not_an_install() {
        let (dir, none) = prefix_with(None);
        assert_eq!(none.check(), Err(InstallProblem::NoStamp { stamp: dir.join(STAMP) }));
        assert_eq!(none.source_dir(), None);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn launches_name_the_race_file_and_the_wait() {
        let inst = Install::new("/opt/torcs");
        let w = inst.wrapper_launch(Path::new("/r/a.xml"), Some("100000000"));
        assert_eq!(w.program, PathBuf::from("/opt/torcs/bin/torcs"));
        assert_eq!(w.args, ["-r", "/r/a.xml", "-t", "100000000"]);
        let d = inst.direct_launch(Path::new("/r/a.xml"), None, Path::new("/home/u"));
        assert_eq!(d.program, PathBuf::from("/opt/torcs/lib/torcs/torcs-bin"));
        assert_eq!(d.args[..2], ["-l".to_string(), "/home/u/.torcs".to_string()]);
        assert_eq!(d.env["LD_LIBRARY_PATH"], "/opt/torcs/lib/torcs/lib");
        assert_eq!(d.cwd, Some(PathBuf::from("/opt/torcs/share/games/torcs")));
    }
}
