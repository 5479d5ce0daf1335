//! `[env.torcs]`: the TORCS environments of an experiment (training, evaluation, test track), built
//! from `torcs_link::TorcsConfig`s.
//!
//! Generalization rows ("Index" 1..=`test_runs`) are repeated runs on the one test track: index `i`,
//! episode `k` resets with seed `eval.seed + (i − 1)·generalization_episodes + k`, which the loopback
//! simulator turns into its start jitter (real TORCS ignores it: the rows are then repeated races
//! from the same grid position, as in the paper's Table 4).
//!
//! Real servers (no `simulator`): one TORCS per UDP port. Job k of the `--jobs` pool has its own
//! server on port `port + k` (a copy of the race file with the scr_server car index k); every
//! environment of that job shares the job's server slot, and an environment that resets takes the
//! slot over (dropping, and so killing, the previous owner's TORCS process group). The training
//! episode in progress at a record is therefore cut by the evaluation episodes and restarted
//! afterwards (`Factory::shares_server`). Launch paths are resolved by [`super::launch`].

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use rl_core::{Env, EnvError, EnvSpec, Persist, PersistError, Real, Step};
use serde::{Deserialize, Serialize};
use torcs_link::{TorcsConfig, TorcsEnv, TrackShape, ValidTorcsConfig};

use crate::RunnerError;

/// `[env.torcs]`: the training environment, the test environment and the number of test rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorcsSection {
    /// `[env.torcs.train]`: the training (and evaluation) environment, a `torcs_link::TorcsConfig`.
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
    /// A [`super::launch::NotRunnable`] when `${prefix}` is used and no prefix is known.
    pub fn resolved(&self, base: &Path) -> Result<Self, super::launch::NotRunnable> {
        let prefix = super::launch::prefix(self.prefix.as_deref());
        let mut out = self.clone();
        for (name, cfg) in [("train", Some(&mut out.train)), ("test", out.test.as_mut())] {
            if let Some(cfg) = cfg
                && let Some(l) = &cfg.launch
            {
                let key = format!("env.torcs.{name}.launch");
                cfg.launch = Some(super::launch::resolve(l, prefix.as_deref(), base, &key)?);
            }
        }
        Ok(out)
    }

    /// Why the section cannot run on this machine, with launch paths resolved against `base`
    /// (empty: it can, as far as programs and files go).
    pub fn not_runnable(&self, base: &Path) -> Vec<super::launch::NotRunnable> {
        let resolved = match self.resolved(base) {
            Ok(r) => r,
            Err(e) => return vec![e],
        };
        let mut out = Vec::new();
        for (name, cfg) in [("train", Some(&resolved.train)), ("test", resolved.test.as_ref())] {
            if let Some(l) = cfg.and_then(|c| c.launch.as_ref()) {
                out.extend(super::launch::runnable(l, &format!("env.torcs.{name}.launch")));
            }
        }
        out
    }
}

fn default_test_runs() -> u32 {
    10
}

/// The problems of a `[env.torcs]` section as (dotted key below `env.torcs`, message).
pub(crate) fn problems(c: &TorcsSection) -> Vec<(String, String)> {
    let mut p = Vec::new();
    if let Err(e) = c.train.clone().check() {
        p.push(("train".into(), e.to_string()));
    }
    if let Some(t) = &c.test
        && let Err(e) = t.clone().check()
    {
        p.push(("test".into(), e.to_string()));
    }
    match (&c.test_track, &c.test) {
        (Some(_), Some(_)) => p.push((
            "test_track".into(),
            "test_track and [env.torcs.test] exclude each other: keep one".into(),
        )),
        (None, None) => p.push((
            String::new(),
            "name the test environment: test_track = \"ruudskogen-like\" (with train.simulator) or an \
             [env.torcs.test] table"
                .into(),
        )),
        (Some(_), None) if c.train.simulator.is_none() => p.push((
            "test_track".into(),
            "test_track needs [env.torcs.train.simulator]; with a real server give [env.torcs.test]".into(),
        )),
        _ => {}
    }
    if !(1..=1000).contains(&c.test_runs) {
        p.push(("test_runs".into(), format!("test_runs must be in 1..=1000, got {}", c.test_runs)));
    }
    p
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
#[derive(Debug)]
pub(crate) struct TorcsBuilt {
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
}

fn build_err(what: &str, e: impl std::fmt::Display) -> RunnerError {
    RunnerError::Build(format!("{what}: {e}"))
}

impl TorcsBuilt {
    /// Checks the section; `generalization_episodes` shifts the seeds of successive test rows.
    /// `base` is the folder of the config file (relative launch paths resolve against it) and
    /// `exp_dir` the experiment's output directory.
    pub(crate) fn new(
        c: &TorcsSection,
        generalization_episodes: u32,
        base: &Path,
        exp_dir: &Path,
    ) -> Result<Self, RunnerError> {
        if let Some((k, m)) = problems(c).into_iter().next() {
            let key = if k.is_empty() { "env.torcs".to_string() } else { format!("env.torcs.{k}") };
            return Err(build_err(&key, m));
        }
        // An unresolvable `${prefix}` is a "not runnable here" problem, not a schema error: `check`
        // reports it and `run` refuses before building (`Experiment::not_runnable`).
        let resolved = c.resolved(base).unwrap_or_else(|_| c.clone());
        let c = &resolved;
        let train = c.train.clone().check().map_err(|e| build_err("env.torcs.train", e))?;
        let test_cfg = match (&c.test, c.test_track) {
            (Some(t), _) => t.clone(),
            (None, Some(track)) => {
                let mut t = c.train.clone();
                if let Some(s) = t.simulator.as_mut() {
                    s.track = track;
                }
                t
            }
            (None, None) => return Err(build_err("env.torcs", "no test environment")),
        };
        let test_name = track_name(&test_cfg);
        let test = test_cfg.check().map_err(|e| build_err("env.torcs.test", e))?;
        let real = train.get().simulator.is_none() || test.get().simulator.is_none();
        Ok(Self {
            train,
            test,
            test_name,
            runs: c.test_runs,
            episodes: generalization_episodes,
            slots: real.then(|| Mutex::new(BTreeMap::new())),
            races_dir: exp_dir.join("torcs-races"),
            next_id: AtomicU64::new(0),
        })
    }

    /// True with a real server: evaluation takes the server over, so the training episode restarts.
    pub(crate) fn shares_server(&self) -> bool {
        self.slots.is_some()
    }

    /// Names of the test rows: `<track>:1` … `<track>:<test_runs>`.
    pub(crate) fn layouts(&self) -> Vec<String> {
        (1..=self.runs).map(|i| format!("{}:{i}", self.test_name)).collect()
    }

    /// `role` names the server log (`server-<role>.log` in the run directory).
    fn env(&self, cfg: &ValidTorcsConfig, shift: u64, role: &str) -> Result<Box<dyn Env>, RunnerError> {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let probe =
            |cfg: &ValidTorcsConfig| TorcsEnv::new(cfg.clone()).map_err(|e| build_err("env.torcs", e));
        let (inner, spec, cfg) = match &self.slots {
            None => {
                let e = probe(cfg)?;
                let spec = e.spec().clone();
                (Inner::Own(Box::new(e)), spec, cfg.clone())
            }
            // Building a TorcsEnv without a simulator contacts nothing: only its spec is kept.
            Some(slots) => {
                let job = crate::job::job();
                let log = crate::job::run_dir().map(|d| d.join(format!("server-{role}.log")));
                let cfg = super::launch::for_job(cfg.get(), job, &self.races_dir, log)
                    .and_then(|c| c.check().map_err(|e| e.to_string()))
                    .map_err(|e| build_err("env.torcs", e))?;
                let slot = {
                    let mut g = slots.lock().map_err(|_| build_err("env.torcs", "server slots poisoned"))?;
                    Arc::clone(g.entry(job).or_default())
                };
                (Inner::Shared(slot), probe(&cfg)?.spec().clone(), cfg)
            }
        };
        Ok(Box::new(Torcs { cfg, id, shift, spec, inner }))
    }

    /// The training environment.
    pub(crate) fn train_env(&self) -> Result<Box<dyn Env>, RunnerError> {
        self.env(&self.train, 0, "train")
    }

    /// The evaluation environment (training track).
    pub(crate) fn eval_env(&self) -> Result<Box<dyn Env>, RunnerError> {
        self.env(&self.train, 0, "eval")
    }

    /// The environment of test row `layout` (`<track>:i`).
    pub(crate) fn layout_env(&self, layout: &str) -> Result<Box<dyn Env>, RunnerError> {
        let i = layout
            .strip_prefix(&self.test_name)
            .and_then(|r| r.strip_prefix(':'))
            .and_then(|i| i.parse::<u32>().ok())
            .filter(|i| (1..=self.runs).contains(i))
            .ok_or_else(|| {
                build_err(
                    "layout",
                    format!("unknown layout {layout:?}: this experiment has {}", self.layouts().join(", ")),
                )
            })?;
        self.env(&self.test, u64::from(i - 1) * u64::from(self.episodes), "test")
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
                    *g = None; // kill the previous owner's server before launching ours
                    let e = TorcsEnv::new(self.cfg.clone()).map_err(|e| backend(e.to_string()))?;
                    *g = Some((self.id, e));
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
