//! The experiment schema (one TOML file = one experiment) and its loading: parse, overrides, then
//! [`Experiment::check`], with every error placed at its key's line and column.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{ConfigError, FieldError, Registry, ValidExperiment};

/// One experiment: an environment, a training budget, an evaluation cadence, the agent and the arms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name; results go to `<output>/<name>/`. Letters, digits, `-`, `_`, `.`.
    pub name: String,
    /// Seeds of the independent runs of every arm.
    pub seeds: Vec<u64>,
    /// Base output directory (default `runs`, relative to the working directory).
    #[serde(default = "default_output")]
    pub output: PathBuf,
    /// Training budget.
    pub train: TrainConfig,
    /// Evaluation cadence and generalization test.
    #[serde(default)]
    pub eval: EvalConfig,
    /// `[env.<tag>]`: one environment of the [`Registry`] and its own section (`sim2d`, `torcs`).
    pub env: toml::Table,
    /// `[agent.<tag>]` (`ddpg`, `td3`, …) or a flat table of DDPG parameters: every arm's agent
    /// unless the arm names its own (default DDPG with its defaults).
    #[serde(default)]
    pub agent: toml::Table,
    /// The arms compared (`[[arms]]`).
    pub arms: Vec<ArmConfig>,
    /// What the report compares with.
    #[serde(default)]
    pub report: ReportConfig,
    /// `[slurm]`: resources of each task when the experiment is submitted to Slurm
    /// (`artpilot submit`; its flags take precedence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm: Option<slurm_array::SlurmConfig>,
    /// `[sweep]`, as written: [`crate::study::load`] expands it into one experiment per point and
    /// removes it; a single experiment with a sweep left in it does not pass its check.
    #[serde(default, skip_serializing)]
    pub sweep: Option<toml::Value>,
    /// The folder of the config file: relative paths in the config resolve against it (not
    /// serialised; empty for a config that did not come from a file).
    #[serde(skip)]
    pub base_dir: PathBuf,
}

fn default_output() -> PathBuf {
    PathBuf::from("runs")
}

/// `[train]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Environment steps per run (the paper: 200,000).
    pub steps: u64,
}

/// `[eval]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Steps between records (default 10,000; a record is also made at the last step).
    pub every: u64,
    /// Greedy episodes per record on the training layout (default 10).
    pub episodes: u32,
    /// Evaluation episode k uses seed `seed + k` at every record (default 1,000,000).
    pub seed: u64,
    /// Episodes per generalization layout and model (default 5); the layouts are the environment's.
    pub generalization_episodes: u32,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self { every: 10_000, episodes: 10, seed: 1_000_000, generalization_episodes: 5 }
    }
}

/// `[[arms]]`: one algorithm compared.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Name (a directory name), e.g. `DDPG`, `FARTDDPG`, `curiosity-FARTDDPG`.
    pub name: String,
    /// The arm's own agent, in the form of `[agent]` (`agent = { td3 = { … } }`); absent: `[agent]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent: Option<toml::Table>,
    /// The clusterer whose prototype is the state (absent: the state is the normalised observation).
    #[serde(default)]
    pub clusterer: Option<ClustererConfig>,
    /// Curiosity reward shaping (needs a clusterer).
    #[serde(default)]
    pub curiosity: Option<curiosity::CuriosityParams>,
}

/// `clusterer = { fuzzy_art = { … } }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ClustererConfig {
    /// Fuzzy ART in f32 (the RL path's `Real`).
    FuzzyArt(fuzzy_art::FuzzyArtParams<f32>),
}

pub use report::{ArmKind, ReportConfig};

impl ArmConfig {
    /// The arm's kind (whatever its agent: a TD3 arm without clusterer is `Plain`).
    pub fn kind(&self) -> ArmKind {
        ArmKind::of(self.clusterer.is_some(), self.curiosity.is_some())
    }
}

/// Command-line overrides applied after parsing and before validation.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Overrides {
    /// Keep the first N seeds.
    pub seeds: Option<usize>,
    /// Steps per run.
    pub steps: Option<u64>,
    /// Base output directory.
    pub out: Option<PathBuf>,
}

impl Experiment {
    /// The directory of the experiment's results: `<output>/<name>`.
    pub fn dir(&self) -> PathBuf {
        self.output.join(&self.name)
    }

    /// Applies overrides.
    pub fn apply(&mut self, o: &Overrides) {
        if let Some(n) = o.seeds {
            self.seeds.truncate(n);
        }
        if let Some(s) = o.steps {
            self.train.steps = s;
        }
        if let Some(out) = &o.out {
            self.output.clone_from(out);
        }
    }

    /// The environment's tag (the one key of `[env]`).
    pub fn env_tag(&self) -> Option<&str> {
        self.env.keys().next().map(String::as_str)
    }

    /// The section `[env.<tag>]` as `C` (e.g. `torcs_link::experiment::TorcsSection`), if it is there.
    ///
    /// # Errors
    /// The section does not deserialise as `C`.
    pub fn env_section<C: serde::de::DeserializeOwned>(
        &self,
        tag: &str,
    ) -> Result<Option<C>, toml::de::Error> {
        self.env.get(tag).map(|v| v.clone().try_into()).transpose()
    }

    /// Makes `[env.<tag>]` = `c`, the only environment.
    ///
    /// # Errors
    /// `c` does not serialise as a TOML table.
    pub fn set_env<C: Serialize>(&mut self, tag: &str, c: &C) -> Result<(), toml::ser::Error> {
        self.env = toml::Table::from_iter([(tag.to_string(), toml::Value::try_from(c)?)]);
        Ok(())
    }
}

/// Reads, parses, overrides and checks an experiment file against `registry`.
///
/// # Errors
/// [`ConfigError`] naming the file, line, key and what is allowed.
pub fn load(path: &Path, overrides: &Overrides, registry: &Registry) -> Result<ValidExperiment, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::read(path, source))?;
    parse(&text, path, overrides, registry)
}

/// Parses, overrides and checks experiment text (`path` names it in messages, and relative paths
/// of the config resolve against its folder).
///
/// # Errors
/// [`ConfigError`] naming the file, line, key and what is allowed.
pub fn parse(
    text: &str,
    path: &Path,
    overrides: &Overrides,
    registry: &Registry,
) -> Result<ValidExperiment, ConfigError> {
    parse_with(text, path, overrides, registry, |_| {})
}

/// [`parse`], with `edit` applied to the experiment before its check (the study loader drops the
/// `[sweep]` there).
pub(crate) fn parse_with(
    text: &str,
    path: &Path,
    overrides: &Overrides,
    registry: &Registry,
    edit: impl FnOnce(&mut Experiment),
) -> Result<ValidExperiment, ConfigError> {
    let mut exp: Experiment = toml::from_str(text).map_err(|e| ConfigError::parse(text, path, &e))?;
    exp.apply(overrides);
    // Absolute, so that resolved paths stay valid in a server that changes its directory (TORCS).
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    exp.base_dir = std::path::absolute(parent).unwrap_or_else(|_| parent.to_path_buf());
    edit(&mut exp);
    exp.check(registry).map_err(|e| located(text, path, e))
}

/// A check's error placed at its key in `text` (line 0 when the key is absent and a default applies).
pub(crate) fn located(text: &str, path: &Path, e: FieldError) -> ConfigError {
    ConfigError::invalid(text, path, e.key, e.message)
}
