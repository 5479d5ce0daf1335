//! `[env.torcs]` as a runner's environment section: the TORCS environments of an experiment
//! (training, evaluation, test track), built from [`TorcsConfig`]s.
//!
//! Generalization rows ("Index" 1..=`test_runs`) are repeated runs on the one test track: index `i`,
//! episode `k` resets with seed `eval.seed + (i − 1)·generalization_episodes + k`, which the loopback
//! simulator turns into its start jitter and, with `perturb_steps` set, torcs-link into a seeded steer
//! perturbation of the first steps (real TORCS cannot be seeded; without it the rows are repeated
//! races from the same grid position).
//!
//! Real servers (no `simulator`): one TORCS per UDP port. Job k of the `--jobs` pool has its own
//! server on port `port + k` (a copy of the race file with the scr_server car index k); every
//! environment of that job shares the job's server slot, and an environment that resets takes the
//! slot over (dropping, and so killing, the previous owner's TORCS process group). The training
//! episode in progress at a record is therefore cut by the evaluation episodes and restarted
//! afterwards (`EnvFactory::shares_server`). Launch paths are resolved by [`crate::launch`].

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use rl_core::experiment::{
    BuildError, EnvContext, EnvFactory, EnvFacts, FieldError, NotRunnable, RunContext,
};
use rl_core::{Env, EnvError, EnvSpec, Persist, PersistError, Real, Step};
use serde::{Deserialize, Serialize};

use crate::launch;
use crate::{TorcsConfig, TorcsEnv, TrackShape, ValidTorcsConfig};

/// `[env.torcs]`: the training environment, the test environment and the number of test rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorcsSection {
    /// `[env.torcs.train]`: the training (and evaluation) environment, a [`TorcsConfig`].
    pub train: TorcsConfig,
    /// With `train.simulator`: the test track (the test environment is `train` with this track).
    #[serde(default)]
    pub test_track: Option<TrackShape>,
    /// `[env.torcs.test]`: a whole test environment (real TORCS: the launch of race-ruudskogen.xml).
    #[serde(default)]
    pub test: Option<TorcsConfig>,
    /// Generalization rows "Index" 1..=test_runs on the test track (default 10, as in Table 4).
    #[serde(default = "default_test_runs")]
    pub test_runs: u32,
    /// The TORCS installation prefix that `${prefix}` in launch programs, arguments, `cwd` and `env`
    /// stands for; the environment variable `ARTPILOT_TORCS` overrides it.
    #[serde(default)]
    pub prefix: Option<String>,
}

impl TorcsSection {
    /// The section with `${prefix}` expanded and relative launch paths resolved against `base` (the
    /// folder of the config file).
    ///
    /// # Errors
    /// A [`NotRunnable`] when `${prefix}` is used and no prefix is known.
    pub fn resolved(&self, base: &Path) -> Result<Self, NotRunnable> {
        let prefix = launch::prefix(self.prefix.as_deref());
        let mut out = self.clone();
        for (name, cfg) in [("train", Some(&mut out.train)), ("test", out.test.as_mut())] {
            if let Some(cfg) = cfg
                && let Some(l) = &cfg.launch
            {
                let key = format!("env.torcs.{name}.launch");
                cfg.launch = Some(launch::resolve(l, prefix.as_deref(), base, &key)?);
            }
        }
        Ok(out)
    }

    /// Why the section cannot run on this machine, with launch paths resolved against `base`
    /// (empty: it can, as far as programs, files and the race files' tracks go).
    pub fn not_runnable(&self, base: &Path) -> Vec<NotRunnable> {
        let resolved = match self.resolved(base) {
            Ok(r) => r,
            Err(e) => return vec![e],
        };
        let prefix = launch::prefix(self.prefix.as_deref());
        let mut out = Vec::new();
        for (name, cfg) in [("train", Some(&resolved.train)), ("test", resolved.test.as_ref())] {
            if let Some(l) = cfg.and_then(|c| c.launch.as_ref()) {
                let key = format!("env.torcs.{name}.launch");
                out.extend(launch::runnable(l, &key));
                out.extend(launch::track_not_installed(l, prefix.as_deref(), &key));
            }
        }
        out.extend(self.install_not_current(prefix.as_deref()));
        out
    }

    /// A TORCS install (a launch program under `${prefix}`) that lacks the edits this crate needs
    /// (in-process restarts, the console start: [`crate::install::REQUIRED_PATCHES`]), with the
    /// command that brings it up to date; reported once, for the first such launch.
    fn install_not_current(&self, prefix: Option<&str>) -> Option<NotRunnable> {
        let prefix = prefix?;
        let (name, l) = [("train", Some(&self.train)), ("test", self.test.as_ref())]
            .into_iter()
            .filter_map(|(n, c)| c.and_then(|c| c.launch.as_ref()).map(|l| (n, l)))
            .find(|(_, l)| l.program.to_string_lossy().contains(launch::PREFIX_TOKEN))?;
        let install = crate::Install::new(prefix);
        // A prefix without TORCS at all is reported by the program check already.
        if !install.prefix().join("lib/torcs/torcs-bin").exists() {
            return None;
        }
        let problem = install.check().err()?;
        Some(NotRunnable {
            key: format!("env.torcs.{name}.launch.program"),
            value: l.program.display().to_string(),
            reason: install.explain(&problem),
        })
    }

    /// `ARTPILOT_TORCS` and its value when it is set and a launch uses `${prefix}` (the variable
    /// then decides which TORCS runs), else nothing.
    pub fn env_vars(&self) -> Vec<(String, String)> {
        let mut launches =
            [Some(&self.train), self.test.as_ref()].into_iter().flatten().filter_map(|c| c.launch.as_ref());
        match std::env::var(launch::PREFIX_VAR) {
            Ok(v) if !v.is_empty() && launches.any(launch::uses_prefix) => {
                vec![(launch::PREFIX_VAR.into(), v)]
            }
            _ => Vec::new(),
        }
    }
}

fn default_test_runs() -> u32 {
    10
}

fn field_of(e: &crate::ParamsError) -> &'static str {
    match e {
        crate::ParamsError::OutOfRange { field, .. }
        | crate::ParamsError::BadText { field, .. }
        | crate::ParamsError::Inconsistent { field, .. } => field,
    }
}

/// Checks a `[env.torcs]` section: the checked training and test configurations, the test's name.
fn check(c: &TorcsSection) -> Result<(ValidTorcsConfig, ValidTorcsConfig, String), FieldError> {
    let train = c.train.clone().check().map_err(|e| FieldError::new(field_of(&e), &e).within("train"))?;
    let test = match (&c.test, c.test_track) {
        (Some(_), Some(_)) => {
            return Err(FieldError::new(
                "test_track",
                "test_track and [env.torcs.test] exclude each other: keep one",
            ));
        }
        (None, None) => {
            let m = "name the test environment: test_track = \"ruudskogen-like\" (with train.simulator) or an \
                     [env.torcs.test] table";
            return Err(FieldError::new("", m));
        }
        (Some(t), None) => t.clone(),
        (None, Some(_)) if c.train.simulator.is_none() => {
            let m = "test_track needs [env.torcs.train.simulator]; with a real server give [env.torcs.test]";
            return Err(FieldError::new("test_track", m));
        }
        (None, Some(track)) => {
            let mut t = c.train.clone();
            if let Some(s) = t.simulator.as_mut() {
                s.track = track;
            }
            t
        }
    };
    let name = track_name(&test);
    let test = test.check().map_err(|e| FieldError::new(field_of(&e), &e).within("test"))?;
    if !(1..=1000).contains(&c.test_runs) {
        return Err(FieldError::new(
            "test_runs",
            format!("test_runs must be in 1..=1000, got {}", c.test_runs),
        ));
    }
    Ok((train, test, name))
}

/// Checks `[env.torcs]` (and that `report.baseline` is absent) and returns the experiment's environments.
///
/// # Errors
/// The key at fault and what is wrong.
pub fn build(c: TorcsSection, ctx: &EnvContext<'_>) -> Result<Box<dyn EnvFactory>, FieldError> {
    // An unresolvable `${prefix}` is a "not runnable here" problem, not a schema error: `check`
    // reports it and `run` refuses before building (`EnvFactory::not_runnable`).
    let (train, test, test_name) = check(&c.resolved(ctx.base_dir).unwrap_or_else(|_| c.clone()))?;
    if ctx.baseline.is_some() {
        return Err(FieldError::root("report.baseline", "torcs has no baseline policy: remove it"));
    }
    let real = train.get().simulator.is_none() || test.get().simulator.is_none();
    Ok(Box::new(TorcsEnvs {
        not_runnable: c.not_runnable(ctx.base_dir),
        env_vars: c.env_vars(),
        train,
        test,
        test_name,
        runs: c.test_runs,
        episodes: ctx.generalization_episodes,
        slots: real.then(|| Mutex::new(BTreeMap::new())),
        races_dir: ctx.exp_dir.join("torcs-races"),
        next_id: AtomicU64::new(0),
    }))
}

/// What the test environment is called in generalization.csv: the simulator's track, or the stem
/// of the race file (`*.xml`) among the launch arguments, or `test`.
fn track_name(c: &TorcsConfig) -> String {
    if let Some(s) = &c.simulator {
        return s.track.name().to_string();
    }
    let xml =
        c.launch.as_ref().and_then(|l| {
            l.args.iter().rev().find(|a| a.ends_with(".xml")).and_then(|a| {
                std::path::Path::new(a).file_stem().and_then(|s| s.to_str()).map(str::to_string)
            })
        });
    xml.unwrap_or_else(|| "test".into())
}

/// The one server of a job with a real TORCS: (owner id, environment).
type Slot = Arc<Mutex<Option<(u64, TorcsEnv)>>>;

/// Checked `[env.torcs]`.
struct TorcsEnvs {
    train: ValidTorcsConfig,
    test: ValidTorcsConfig,
    test_name: String,
    runs: u32,
    episodes: u32,
    /// Real servers: one slot per job of the pool (`None`: every environment has its own simulator).
    slots: Option<Mutex<BTreeMap<usize, Slot>>>,
    /// Where per-job race files go (`<experiment>/torcs-races`).
    races_dir: PathBuf,
    next_id: AtomicU64,
    not_runnable: Vec<NotRunnable>,
    env_vars: Vec<(String, String)>,
}

fn torcs_err(e: impl Into<rl_core::BoxError>) -> BuildError {
    BuildError::component("env.torcs", e)
}

impl TorcsEnvs {
    /// `role` names the server log (`server-<role>.log` in the run directory); `run.job` picks the
    /// server of a real TORCS (port 3001 + k).
    fn env(
        &self,
        cfg: &ValidTorcsConfig,
        shift: u64,
        role: &str,
        run: &RunContext<'_>,
    ) -> Result<Box<dyn Env>, BuildError> {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let probe = |cfg: &ValidTorcsConfig| TorcsEnv::new(cfg.clone()).map_err(torcs_err);
        let (inner, spec, cfg) = match &self.slots {
            None => {
                let e = probe(cfg)?;
                let spec = e.spec().clone();
                (Inner::Own(Box::new(e)), spec, cfg.clone())
            }
            // Building a TorcsEnv without a simulator contacts nothing: only its spec is kept.
            Some(slots) => {
                let job = run.job;
                let log = run.run_dir.map(|d| d.join(format!("server-{role}.log")));
                let cfg = launch::for_job(cfg.get(), job, &self.races_dir, log)
                    .and_then(|c| c.check().map_err(|e| e.to_string()))
                    .map_err(torcs_err)?;
                let slot = Arc::clone(
                    slots.lock().map_err(|_| torcs_err("server slots poisoned"))?.entry(job).or_default(),
                );
                (Inner::Shared(slot), probe(&cfg)?.spec().clone(), cfg)
            }
        };
        Ok(Box::new(Torcs { cfg, id, shift, spec, inner }))
    }
}

impl EnvFactory for TorcsEnvs {
    fn train_env(&self, run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError> {
        self.env(&self.train, 0, "train", run)
    }

    fn eval_env(&self, run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError> {
        self.env(&self.train, 0, "eval", run)
    }

    /// Names of the test rows: `<track>:1` … `<track>:<test_runs>`.
    fn layouts(&self) -> Vec<String> {
        (1..=self.runs).map(|i| format!("{}:{i}", self.test_name)).collect()
    }

    /// The environment of test row `layout` (`<track>:i`).
    fn layout_env(&self, layout: &str, run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError> {
        let i = layout
            .strip_prefix(&self.test_name)
            .and_then(|r| r.strip_prefix(':'))
            .and_then(|i| i.parse::<u32>().ok())
            .filter(|i| (1..=self.runs).contains(i))
            .ok_or_else(|| BuildError::UnknownLayout { layout: layout.into(), known: self.layouts() })?;
        self.env(&self.test, u64::from(i - 1) * u64::from(self.episodes), "test", run)
    }

    /// True with a real server: evaluation takes the server over, so the training episode restarts.
    fn shares_server(&self) -> bool {
        self.slots.is_some()
    }

    fn facts(&self, _episodes: u32, _seed: u64) -> Result<EnvFacts, BuildError> {
        let sim = self.train.get().simulator.is_some();
        let label = if sim { "torcs_simulator" } else { "torcs" };
        Ok(EnvFacts { label: label.into(), baseline: None })
    }

    /// The SCR observation and action, without building an environment (which would start the
    /// loopback simulator, or copy a race file for a real server).
    fn spec(&self) -> Result<EnvSpec, BuildError> {
        let (low, high) = crate::episode::obs_bounds();
        EnvSpec::new(crate::episode::OBS_DIM, crate::episode::ACT_DIM, low, high)
            .map_err(|e| BuildError::component("env.torcs", e))
    }

    fn not_runnable(&self) -> Vec<NotRunnable> {
        self.not_runnable.clone()
    }

    fn env_vars(&self) -> Vec<(String, String)> {
        self.env_vars.clone()
    }
}

enum Inner {
    Own(Box<TorcsEnv>),
    Shared(Slot),
}

/// A `TorcsEnv` whose reset seeds are shifted by `shift`, owned or in the experiment's server slot.
struct Torcs {
    cfg: ValidTorcsConfig,
    id: u64,
    shift: u64,
    spec: EnvSpec,
    inner: Inner,
}

fn backend(m: String) -> EnvError {
    EnvError::Backend(m.into())
}

impl Torcs {
    /// Runs `f` on the environment if this wrapper owns it (`take`: become the owner first, which
    /// drops the previous owner's environment and so kills its TORCS child).
    fn with<R>(&mut self, take: bool, f: impl FnOnce(&mut TorcsEnv) -> R) -> Result<Option<R>, EnvError> {
        match &mut self.inner {
            Inner::Own(e) => Ok(Some(f(e))),
            Inner::Shared(slot) => {
                let mut g = slot.lock().map_err(|_| backend("the TORCS server slot is poisoned".into()))?;
                if take && g.as_ref().is_none_or(|(id, _)| *id != self.id) {
                    match g.take() {
                        // The same race file and settings (the evaluation of the training track,
                        // the test rows): keep the running server; the next reset restarts its race.
                        Some((_, e)) if e.serves(&self.cfg) => *g = Some((self.id, e)),
                        previous => {
                            drop(previous); // kill the previous owner's server before launching ours
                            let e = TorcsEnv::new(self.cfg.clone()).map_err(|e| backend(e.to_string()))?;
                            *g = Some((self.id, e));
                        }
                    }
                }
                Ok(match g.as_mut() {
                    Some((id, e)) if *id == self.id => Some(f(e)),
                    _ => None,
                })
            }
        }
    }
}

impl Env for Torcs {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        let seed = seed.map(|s| s.wrapping_add(self.shift));
        self.with(true, |e| e.reset(seed))?.unwrap_or(Err(EnvError::NotRunning))
    }

    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        // Not the owner any more: another environment took the server (its race is not ours).
        self.with(false, |e| e.step(action))?.unwrap_or(Err(EnvError::NotRunning))
    }
}

impl Persist for Torcs {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        match &self.inner {
            Inner::Own(e) => e.save_state(w),
            // A shared real server: never resumable; the runner restarts the episode on resume.
            Inner::Shared(_) => Err(PersistError::NotResumable { what: "TorcsEnv (real server)" }),
        }
    }

    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        match &mut self.inner {
            Inner::Own(e) => e.load_state(r),
            Inner::Shared(_) => Err(PersistError::NotResumable { what: "TorcsEnv (real server)" }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_install_without_the_restart_edits_is_not_runnable_with_the_upgrade_command() {
        let dir = std::env::temp_dir().join(format!("torcs-link-section-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("lib/torcs")).unwrap();
        std::fs::write(dir.join("lib/torcs/torcs-bin"), "").unwrap();
        let mut section: TorcsSection = toml::from_str(
            "[train.launch]\nprogram = \"${prefix}/bin/torcs\"\nargs = [\"-r\", \"race.xml\"]\n",
        )
        .unwrap();
        let prefix = dir.display().to_string();
        // No stamp at all: named as not an install of the script.
        let e = section.install_not_current(Some(&prefix)).unwrap();
        assert_eq!(e.key, "env.torcs.train.launch.program");
        assert!(e.reason.contains("not a TORCS install made by scripts/install-torcs.sh"), "{}", e.reason);
        // A stamp of an install made before the edits (one line, no `patch` lines).
        std::fs::write(
            dir.join(crate::install::STAMP),
            "installed 2026-11-30T10:00:00Z from /tmp/b in 214 s\n",
        )
        .unwrap();
        let e = section.install_not_current(Some(&prefix)).unwrap();
        assert!(
            e.reason.contains("predates the edits 10-console-restart, 20-scr-server-restart"),
            "{}",
            e.reason
        );
        assert!(e.reason.ends_with(&format!("with: scripts/install-torcs.sh {prefix}")), "{}", e.reason);
        // Every edit recorded: nothing to say; a launch not under ${prefix} is not checked either.
        let patches: String =
            crate::install::REQUIRED_PATCHES.iter().map(|p| format!("patch {p} 0123456789ab\n")).collect();
        std::fs::write(dir.join(crate::install::STAMP), format!("installed now\n{patches}")).unwrap();
        assert_eq!(section.install_not_current(Some(&prefix)), None);
        std::fs::write(dir.join(crate::install::STAMP), "installed now\n").unwrap();
        section.train.launch.as_mut().unwrap().program = "/usr/games/torcs".into();
        assert_eq!(section.install_not_current(Some(&prefix)), None);
        let _ = std::fs::remove_dir_all(dir);
    }
}
