//! Real-TORCS launches: `${prefix}`, paths relative to the config, and what keeps one from running.
use std::path::{Path, PathBuf};

use torcs_link::LaunchConfig;
use torcs_link::launch::{PREFIX_VAR, resolve, runnable, track_not_installed, uses_prefix};

fn launch(program: &str, args: &[&str]) -> LaunchConfig {
    let args: Vec<String> = args.iter().map(|a| format!("{a:?}")).collect();
    toml::from_str(&format!("program = {program:?}\nargs = [{}]\n", args.join(", "))).unwrap()
}

#[test]
fn prefix_and_relative_paths_resolve() {
    let l = launch("${prefix}/bin/torcs", &["-r", "torcs/race.xml", "-t", "1000"]);
    let r = resolve(&l, Some("/opt/t/"), Path::new("/cfg"), "env.torcs.train.launch").unwrap();
    assert_eq!(r.program, PathBuf::from("/opt/t/bin/torcs"));
    assert_eq!(r.args, ["-r", "/cfg/torcs/race.xml", "-t", "1000"]);
    // A bare program name is looked up on PATH, not anchored.
    let r = resolve(&launch("torcs", &[]), None, Path::new("/cfg"), "k").unwrap();
    assert_eq!(r.program, PathBuf::from("torcs"));
    let e = resolve(&l, None, Path::new("/cfg"), "env.torcs.train.launch").unwrap_err();
    assert_eq!((e.key.as_str(), e.value.as_str()), ("env.torcs.train.launch.program", "${prefix}/bin/torcs"));
    assert!(e.reason.contains(PREFIX_VAR), "{e}");
}

#[test]
fn runnable_names_each_problem() {
    let l = launch("/nonexistent/bin/torcs", &["-r", "/nonexistent/race.xml", "-t", "5"]);
    let p = runnable(&l, "env.torcs.test.launch");
    let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
    assert_eq!(keys, ["env.torcs.test.launch.program", "env.torcs.test.launch.args[1]"]);
    assert_eq!(
        p[1].to_string(),
        "not runnable here: env.torcs.test.launch.args[1] = \"/nonexistent/race.xml\": race file not found"
    );
    assert!(runnable(&launch("sh", &[]), "k").is_empty(), "sh is on PATH");
    assert_eq!(runnable(&launch("no-such-program-xyz", &[]), "k")[0].reason, "not found on PATH");
}

/// A TORCS prefix in a temporary folder holding only road/alpine-1, and the two shipped race files.
fn fake_prefix(name: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("torcs-link-launch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let track = dir.join("prefix/share/games/torcs/tracks/road/alpine-1");
    std::fs::create_dir_all(&track).unwrap();
    std::fs::write(track.join("alpine-1.xml"), "<params/>").unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for f in ["race-alpine-1.xml", "race-ruudskogen.xml"] {
        std::fs::copy(data.join(f), dir.join(f)).unwrap();
    }
    (dir.join("prefix"), dir)
}

#[test]
fn a_race_file_whose_track_is_not_installed_is_named_with_the_path_looked_for() {
    let (prefix, dir) = fake_prefix("track");
    let p = prefix.to_str().unwrap();
    let race = |f: &str| {
        let r = dir.join(f).display().to_string();
        launch("/bin/sh", &["-r", &r, "-t", "5"])
    };
    // alpine-1 is installed: nothing to say.
    assert_eq!(track_not_installed(&race("race-alpine-1.xml"), Some(p), "env.torcs.train.launch"), None);
    // ruudskogen is not: the key, the race file, the track and the file TORCS would load.
    let e = track_not_installed(&race("race-ruudskogen.xml"), Some(p), "env.torcs.test.launch").unwrap();
    let want = format!(
        "not runnable here: env.torcs.test.launch.args[1] = \"{}\": its track \"ruudskogen\" (category \
         \"road\") is not installed under the TORCS prefix {p}: no {p}/share/games/torcs/tracks/road/\
         ruudskogen/ruudskogen.xml",
        dir.join("race-ruudskogen.xml").display()
    );
    assert_eq!(e.to_string(), want);
    // No prefix known, no race argument, or a missing race file (runnable names it): no verdict.
    assert_eq!(track_not_installed(&race("race-ruudskogen.xml"), None, "k"), None);
    assert_eq!(track_not_installed(&launch("/bin/sh", &["-t", "5"]), Some(p), "k"), None);
    assert_eq!(track_not_installed(&race("missing.xml"), Some(p), "k"), None);
    // A file that is not a race file says so.
    std::fs::write(dir.join("broken.xml"), "<params><section name=\"Tracks\"></params>").unwrap();
    let e = track_not_installed(&race("broken.xml"), Some(p), "k").unwrap();
    assert_eq!(e.key, "k.args[1]");
    assert!(e.reason.starts_with("race file: "), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn uses_prefix_looks_at_program_arguments_cwd_and_env() {
    assert!(uses_prefix(&launch("${prefix}/bin/torcs", &[])));
    assert!(uses_prefix(&launch("torcs", &["-r", "${prefix}/race.xml"])));
    let mut l = launch("/usr/games/torcs", &["-r", "/abs/race.xml"]);
    assert!(!uses_prefix(&l));
    l.env.insert("LD_LIBRARY_PATH".into(), "${prefix}/lib".into());
    assert!(uses_prefix(&l));
    let l = LaunchConfig { cwd: Some("${prefix}/share".into()), ..launch("torcs", &[]) };
    assert!(uses_prefix(&l));
}
