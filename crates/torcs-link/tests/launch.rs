//! Real-TORCS launches: `${prefix}`, paths relative to the config, and what keeps one from running.
use std::path::{Path, PathBuf};

use torcs_link::LaunchConfig;
use torcs_link::launch::{PREFIX_VAR, resolve, runnable};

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
