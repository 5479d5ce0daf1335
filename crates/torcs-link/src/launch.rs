//! Real-TORCS launches of an experiment: the TORCS prefix, paths relative to the config file, whether
//! a launch can run on this machine, and the per-job server (port 3001 + k, race file with car k).

use std::path::{Path, PathBuf};

pub use rl_core::experiment::NotRunnable;

use crate::{LaunchConfig, TorcsConfig};

/// Environment variable naming the TORCS installation prefix; it overrides `[env.torcs] prefix`.
pub const PREFIX_VAR: &str = "ARTPILOT_TORCS";

/// The placeholder replaced by the TORCS prefix in launch programs, arguments, `cwd` and `env`.
pub const PREFIX_TOKEN: &str = "${prefix}";

/// The placeholder replaced by the job's server port in launch arguments (a server, such as
/// `scr-sim`, that takes its port on the command line; TORCS takes it from the race file).
pub const PORT_TOKEN: &str = "${port}";

/// The effective TORCS prefix: `ARTPILOT_TORCS` if set and not empty, else the config's `prefix`.
pub fn prefix(configured: Option<&str>) -> Option<String> {
    std::env::var(PREFIX_VAR).ok().filter(|v| !v.is_empty()).or_else(|| configured.map(str::to_string))
}

fn expand(s: &str, prefix: Option<&str>) -> Result<String, String> {
    if !s.contains(PREFIX_TOKEN) {
        return Ok(s.to_string());
    }
    match prefix {
        Some(p) => Ok(s.replace(PREFIX_TOKEN, p.trim_end_matches('/'))),
        None => Err(format!(
            "uses {PREFIX_TOKEN} but no TORCS prefix is known: set {PREFIX_VAR}=PREFIX (the PREFIX given to \
             scripts/install-torcs.sh) or prefix = \"…\" in [env.torcs]"
        )),
    }
}

/// True when `l` uses [`PREFIX_TOKEN`] in its program, arguments, `cwd` or `env`.
pub fn uses_prefix(l: &LaunchConfig) -> bool {
    let has = |s: &str| s.contains(PREFIX_TOKEN);
    has(&l.program.to_string_lossy())
        || l.args.iter().any(|a| has(a))
        || l.cwd.as_ref().is_some_and(|c| has(&c.to_string_lossy()))
        || l.env.values().any(|v| has(v))
}

/// A path of the config made absolute: relative paths resolve against the config file's folder.
fn anchor(p: &str, base: &Path) -> String {
    let path = Path::new(p);
    if path.is_absolute() || base.as_os_str().is_empty() {
        p.to_string()
    } else {
        base.join(path).display().to_string()
    }
}

/// Index of the race-file argument: the one after `-r`.
pub fn race_arg(args: &[String]) -> Option<usize> {
    args.iter().position(|a| a == "-r").map(|i| i + 1).filter(|&i| i < args.len())
}

/// Expands `${prefix}` and resolves relative paths (a `program` with a `/`, `cwd`, the race file
/// after `-r`) against `base`, the folder of the config file. `key` is the launch's dotted key.
///
/// # Errors
/// A [`NotRunnable`] naming the key and value when `${prefix}` is used and no prefix is known.
pub fn resolve(
    l: &LaunchConfig,
    prefix: Option<&str>,
    base: &Path,
    key: &str,
) -> Result<LaunchConfig, NotRunnable> {
    let e = |k: &str, v: &str| {
        let (key, value) = (format!("{key}.{k}"), v.to_string());
        move |reason: String| NotRunnable { key, value, reason }
    };
    let p = l.program.display().to_string();
    let program = expand(&p, prefix).map_err(e("program", &p))?;
    let program = if program.contains('/') { anchor(&program, base) } else { program };
    let mut args = Vec::with_capacity(l.args.len());
    for (i, a) in l.args.iter().enumerate() {
        args.push(expand(a, prefix).map_err(e(&format!("args[{i}]"), a))?);
    }
    if let Some(i) = race_arg(&args) {
        args[i] = anchor(&args[i], base);
    }
    let cwd = match &l.cwd {
        Some(c) => {
            let c = c.display().to_string();
            Some(PathBuf::from(anchor(&expand(&c, prefix).map_err(e("cwd", &c))?, base)))
        }
        None => None,
    };
    let mut env = l.env.clone();
    for (k, v) in env.iter_mut() {
        *v = expand(v, prefix).map_err(e(&format!("env.{k}"), v))?;
    }
    Ok(LaunchConfig { program: PathBuf::from(program), args, env, cwd, ..l.clone() })
}

fn executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// Why `l` (already resolved) cannot run here: a program that is neither executable nor on `PATH`,
/// a missing `cwd`, or a missing race file (the argument after `-r`) or other absolute path argument.
pub fn runnable(l: &LaunchConfig, key: &str) -> Vec<NotRunnable> {
    let mut out = Vec::new();
    let program = l.program.display().to_string();
    let found = if program.contains('/') {
        executable(&l.program)
    } else {
        std::env::var_os("PATH")
            .is_some_and(|path| std::env::split_paths(&path).any(|d| executable(&d.join(&l.program))))
    };
    if !found {
        let reason = if program.contains('/') {
            if l.program.exists() { "not an executable file" } else { "no such file" }
        } else {
            "not found on PATH"
        };
        out.push(NotRunnable { key: format!("{key}.program"), value: program, reason: reason.into() });
    }
    if let Some(c) = &l.cwd
        && !c.is_dir()
    {
        out.push(NotRunnable {
            key: format!("{key}.cwd"),
            value: c.display().to_string(),
            reason: "no such directory".into(),
        });
    }
    let race = race_arg(&l.args);
    for (i, a) in l.args.iter().enumerate() {
        let is_path = Some(i) == race || Path::new(a).is_absolute();
        if is_path && !Path::new(a).exists() {
            let what = if Some(i) == race { "race file not found" } else { "no such file or directory" };
            out.push(NotRunnable { key: format!("{key}.args[{i}]"), value: a.clone(), reason: what.into() });
        }
    }
    out
}

/// Why the race file of `l` (already resolved; the argument after `-r`) cannot run here: its track
/// (section `Tracks/1`) is not installed under `prefix`, or the file is not a race file. `None`
/// without a race argument, when the race file is missing ([`runnable`] names that), or when no
/// prefix is known (the track could be anywhere).
pub fn track_not_installed(l: &LaunchConfig, prefix: Option<&str>, key: &str) -> Option<NotRunnable> {
    let i = race_arg(&l.args)?;
    let race = Path::new(&l.args[i]);
    let prefix = prefix?;
    if !race.is_file() {
        return None;
    }
    let reason = match crate::check_track(race, Path::new(prefix)) {
        Ok(_) => return None,
        Err(crate::RaceFileError::TrackNotFound { name, category, path, .. }) => format!(
            "its track {name:?} (category {category:?}) is not installed under the TORCS prefix {prefix}: \
             no {path}"
        ),
        Err(e) => e.to_string(),
    };
    Some(NotRunnable { key: format!("{key}.args[{i}]"), value: l.args[i].clone(), reason })
}

/// scr_server car k listens on this port + k (k = 0–9).
pub const SCR_BASE_PORT: u16 = 3001;

/// The configuration of job `job`'s own server: port `cfg.port + job` (also substituted for
/// `${port}` in the launch arguments), and (with a launch naming a race file) a copy of the race
/// file whose scr_server car has the index of that port (port − 3001), written to `races_dir`;
/// the server's output goes to `log` when given.
///
/// # Errors
/// The race file cannot be read, rewritten or written (message names the file).
pub fn for_job(
    cfg: &TorcsConfig,
    job: usize,
    races_dir: &Path,
    log: Option<PathBuf>,
) -> Result<TorcsConfig, String> {
    let mut c = cfg.clone();
    if c.simulator.is_some() {
        return Ok(c);
    }
    let job16 = u16::try_from(job).map_err(|_| format!("job {job}: too many jobs"))?;
    c.port = cfg.port.checked_add(job16).ok_or_else(|| format!("port {} + job {job} overflows", cfg.port))?;
    if let Some(l) = c.launch.as_mut() {
        l.log = log;
        let port = c.port.to_string();
        for a in &mut l.args {
            *a = a.replace(PORT_TOKEN, &port);
        }
        if let Some(i) = race_arg(&l.args) {
            let k = c.port.checked_sub(SCR_BASE_PORT).filter(|k| *k < 10).ok_or_else(|| {
                format!(
                    "job {job} would use port {}: scr_server cars 0–9 listen on ports 3001–3010 (port = {} \
                     with --jobs {} is too many)",
                    c.port,
                    cfg.port,
                    job + 1
                )
            })?;
            let src = PathBuf::from(&l.args[i]);
            let xml =
                std::fs::read_to_string(&src).map_err(|e| format!("race file {}: {e}", src.display()))?;
            let xml = crate::race_file_for_index(&xml, u32::from(k))
                .map_err(|e| format!("race file {}: {e}", src.display()))?;
            let stem = src.file_stem().and_then(|s| s.to_str()).unwrap_or("race");
            let dst = races_dir.join(format!("{stem}.car{k}.xml"));
            std::fs::create_dir_all(races_dir).map_err(|e| format!("{}: {e}", races_dir.display()))?;
            rl_core::io::write_atomic(&dst, xml.as_bytes()).map_err(|e| format!("{}: {e}", dst.display()))?;
            l.args[i] = dst.display().to_string();
        }
    }
    Ok(c)
}
