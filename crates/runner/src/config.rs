//! The experiment schema (one TOML file = one experiment), its loading and validation.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::build::{self, AgentParams, ArtParams, Sim2dConfig, TorcsSection};
use crate::locate::{self, Seg};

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
    /// The environment (externally tagged: `[env.sim2d]` or `[env.torcs]`).
    pub env: EnvConfig,
    /// DDPG hyper-parameters shared by every arm (`[agent]`).
    #[serde(default)]
    pub agent: AgentParams,
    /// The arms compared (`[[arms]]`).
    pub arms: Vec<ArmConfig>,
    /// What the report compares with.
    #[serde(default)]
    pub report: ReportConfig,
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
    /// Jittered episodes per generalization layout and model (default 5); the layouts are the
    /// environment's (sim2d: `generalization` in `[env.sim2d]`).
    pub generalization_episodes: u32,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self { every: 10_000, episodes: 10, seed: 1_000_000, generalization_episodes: 5 }
    }
}

/// `[env.*]`: which environment, with its own configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EnvConfig {
    /// The 2D obstacle world (`[env.sim2d]`).
    Sim2d(Sim2dConfig),
    /// TORCS over SCR, or its loopback simulator (`[env.torcs]` with `[env.torcs.train]`).
    Torcs(Box<TorcsSection>),
}

/// `[[arms]]`: one algorithm compared.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Name (a directory name), e.g. `DDPG`, `FARTDDPG`, `curiosity-FARTDDPG`.
    pub name: String,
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
    /// Fuzzy ART.
    FuzzyArt(ArtParams),
}

/// `[report]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReportConfig {
    /// Print the paper's own table beside ours.
    pub paper_table: Option<PaperTable>,
    /// A scripted baseline policy of the environment shown as a reference row (sim2d: `reactive`).
    pub baseline: Option<String>,
}

/// A table of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PaperTable {
    /// Table 3, 2D generalization.
    Table3,
    /// Table 4, TORCS generalization.
    Table4,
}

/// What an arm is, by its components.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ArmKind {
    /// No clusterer (DDPG).
    Plain,
    /// Clusterer, external reward (FARTDDPG).
    Clustered,
    /// Clusterer and curiosity (curiosity-FARTDDPG).
    Curious,
}

impl ArmConfig {
    /// The arm's kind.
    pub fn kind(&self) -> ArmKind {
        match (&self.clusterer, &self.curiosity) {
            (None, _) => ArmKind::Plain,
            (Some(_), None) => ArmKind::Clustered,
            (Some(_), Some(_)) => ArmKind::Curious,
        }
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

    /// Checks every section (calling each crate's `check`); each problem as (dotted key, message).
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut p = Vec::new();
        if !valid_name(&self.name) {
            p.push((
                "name".into(),
                format!("{:?} is not allowed: use 1–64 letters, digits, '-', '_' or '.'", self.name),
            ));
        }
        if self.seeds.is_empty() {
            p.push(("seeds".into(), "must list at least one seed".into()));
        }
        let mut seen = BTreeSet::new();
        for (i, s) in self.seeds.iter().enumerate() {
            if !seen.insert(s) {
                p.push((format!("seeds[{i}]"), format!("seed {s} is listed twice")));
            }
        }
        if self.train.steps == 0 {
            p.push(("train.steps".into(), "must be at least 1, got 0".into()));
        }
        if self.eval.every == 0 {
            p.push(("eval.every".into(), "must be at least 1, got 0".into()));
        }
        if self.eval.episodes == 0 {
            p.push(("eval.episodes".into(), "must be at least 1, got 0".into()));
        }
        if self.eval.generalization_episodes == 0 {
            p.push(("eval.generalization_episodes".into(), "must be at least 1, got 0".into()));
        }
        if let Err(m) = build::check_agent(&self.agent) {
            p.push(("agent".into(), m));
        }
        match &self.env {
            EnvConfig::Sim2d(c) => {
                if let Err(m) = build::check_sim2d(c) {
                    p.push(("env.sim2d".into(), m));
                }
                if let Some(b) = &self.report.baseline
                    && let Err(m) = build::check_baseline(b)
                {
                    p.push(("report.baseline".into(), m));
                }
            }
            EnvConfig::Torcs(c) => {
                for (k, m) in build::torcs::problems(c) {
                    p.push((if k.is_empty() { "env.torcs".into() } else { format!("env.torcs.{k}") }, m));
                }
                if self.report.baseline.is_some() {
                    p.push(("report.baseline".into(), "torcs has no baseline policy: remove it".into()));
                }
            }
        }
        if self.arms.is_empty() {
            p.push(("arms".into(), "must list at least one [[arms]] table".into()));
        }
        let mut names = BTreeSet::new();
        for (i, arm) in self.arms.iter().enumerate() {
            if !valid_name(&arm.name) {
                p.push((
                    format!("arms[{i}].name"),
                    format!("{:?} is not allowed: use 1–64 letters, digits, '-', '_' or '.'", arm.name),
                ));
            }
            if !names.insert(arm.name.as_str()) {
                p.push((format!("arms[{i}].name"), format!("arm name {:?} is used twice", arm.name)));
            }
            if let Some(ClustererConfig::FuzzyArt(a)) = &arm.clusterer
                && let Err(m) = build::check_art(a)
            {
                p.push((format!("arms[{i}].clusterer.fuzzy_art"), m));
            }
            if let Some(c) = &arm.curiosity {
                if arm.clusterer.is_none() {
                    p.push((
                        format!("arms[{i}].curiosity"),
                        "curiosity needs a clusterer: add clusterer = { fuzzy_art = { … } } to this arm"
                            .into(),
                    ));
                }
                if let Err(e) = c.clone().check() {
                    p.push((format!("arms[{i}].curiosity"), e.to_string()));
                }
            }
        }
        p
    }
}

impl Experiment {
    /// Why this (valid) experiment cannot run on this machine: `not runnable here: KEY = VALUE:
    /// reason` problems of real-TORCS launches (a missing program, race file or prefix).
    pub fn not_runnable(&self) -> Vec<crate::build::launch::NotRunnable> {
        match &self.env {
            EnvConfig::Torcs(t) => t.not_runnable(&self.base_dir),
            EnvConfig::Sim2d(_) => Vec::new(),
        }
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s != "."
        && s != ".."
        && s.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// Reads, parses, overrides and validates an experiment file.
///
/// # Errors
/// [`ConfigError`] naming the file, line, key and what is allowed.
pub fn load(path: &Path, overrides: &Overrides) -> Result<Experiment, ConfigError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ConfigError::Read { path: path.to_path_buf(), source })?;
    parse(&text, path, overrides)
}

/// Parses, overrides and validates experiment text (`path` is only used in messages).
///
/// # Errors
/// [`ConfigError`] naming the file, line, key and what is allowed.
pub fn parse(text: &str, path: &Path, overrides: &Overrides) -> Result<Experiment, ConfigError> {
    let mut exp: Experiment = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let (line, column) = locate::line_col(text, span.start);
        let key = locate::dotted(&locate::path_at(text, span.start));
        ConfigError::Parse {
            path: path.to_path_buf(),
            line,
            column,
            key,
            message: e.message().to_string(),
            snippet: locate::snippet(text, span),
        }
    })?;
    exp.apply(overrides);
    // Absolute, so that resolved paths stay valid in a server that changes its directory (TORCS).
    let parent = path.parent().unwrap_or(Path::new(""));
    let parent = if parent.as_os_str().is_empty() { Path::new(".") } else { parent };
    exp.base_dir = std::path::absolute(parent).unwrap_or_else(|_| parent.to_path_buf());
    if let Some((key, message)) = exp.problems().into_iter().next() {
        let mut segs = locate::parse_path(&key);
        // Point at the field the message names, if it is a key of the section.
        if let Some(field) = named_field(text, &segs, &message) {
            segs.push(Seg::Key(field));
        }
        let (line, column, key) = match locate::span_of(text, &segs) {
            Some(s) => {
                let (l, c) = locate::line_col(text, s.start);
                (l, c, locate::dotted(&segs))
            }
            None => (0, 0, locate::dotted(&segs)),
        };
        return Err(ConfigError::Invalid { path: path.to_path_buf(), line, column, key, message });
    }
    Ok(exp)
}

/// A key of the table at `section` whose name appears as a word in `message`.
fn named_field(text: &str, section: &[Seg], message: &str) -> Option<String> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut v: &toml::de::DeValue<'_> = &toml::de::DeValue::Table(doc.get_ref().clone());
    let owned;
    {
        let mut cur = v;
        for seg in section {
            cur = match (seg, cur) {
                (Seg::Key(k), toml::de::DeValue::Table(t)) => {
                    t.iter().find(|(key, _)| key.get_ref() == k)?.1.get_ref()
                }
                (Seg::Index(i), toml::de::DeValue::Array(a)) => a.get(*i)?.get_ref(),
                _ => return None,
            };
        }
        owned = cur.clone();
        v = &owned;
    }
    let toml::de::DeValue::Table(t) = v else { return None };
    let words: BTreeSet<&str> =
        message.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).filter(|w| !w.is_empty()).collect();
    t.iter().map(|(k, _)| k.get_ref().to_string()).find(|k| words.contains(k.as_str()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "name = \"t\"\nseeds = [0, 1]\n[train]\nsteps = 100\n[eval]\nevery = 50\n\
                        [env.sim2d]\n[[arms]]\nname = \"DDPG\"\n[[arms]]\nname = \"FART\"\n\
                        clusterer = { fuzzy_art = { vigilance = 0.9 } }\n";

    fn err(text: &str, o: &Overrides) -> (String, usize, String) {
        match parse(text, Path::new("x.toml"), o).unwrap_err() {
            ConfigError::Invalid { key, line, message, .. }
            | ConfigError::Parse { key, line, message, .. } => (key, line, message),
            e => panic!("{e}"),
        }
    }

    #[test]
    fn base_parses_with_defaults() {
        let e = parse(BASE, Path::new("x.toml"), &Overrides::default()).unwrap();
        assert_eq!(e.eval.episodes, 10);
        assert_eq!(e.eval.generalization_episodes, 5);
        assert_eq!(e.output, PathBuf::from("runs"));
        assert_eq!(e.arms[1].kind(), ArmKind::Clustered);
        assert_eq!(e.dir(), PathBuf::from("runs/t"));
    }

    #[test]
    fn every_problem_names_its_key_and_line() {
        let none = Overrides::default();
        let cases: [(&str, &str, &str, usize, &str); 9] = [
            ("name = \"t\"", "name = \"a/b\"", "name", 1, "not allowed"),
            ("seeds = [0, 1]", "seeds = [0, 0]", "seeds[1]", 2, "twice"),
            ("seeds = [0, 1]", "seeds = []", "seeds", 2, "at least one"),
            ("steps = 100", "steps = 0", "train.steps", 4, "at least 1"),
            ("every = 50", "every = 0", "eval.every", 6, "at least 1"),
            ("every = 50", "every = 50\nepisodes = 0", "eval.episodes", 7, "at least 1"),
            ("name = \"FART\"", "name = \"DDPG\"", "arms[1].name", 11, "twice"),
            ("[env.sim2d]", "[env.sim2d]\nmax_steps = 0", "env.sim2d.max_steps", 8, "max_steps"),
            ("[env.sim2d]", "[report]\nbaseline = \"fancy\"\n[env.sim2d]", "report.baseline", 8, "fancy"),
        ];
        for (from, to, key, line, words) in cases {
            let text = BASE.replacen(from, to, 1);
            let (k, l, m) = err(&text, &none);
            assert_eq!((k.as_str(), l), (key, line), "{to}: {m}");
            assert!(m.contains(words), "{to}: {m}");
        }
    }

    #[test]
    fn overrides_are_validated_too() {
        let (k, _, m) = err(BASE, &Overrides { seeds: Some(0), ..Overrides::default() });
        assert_eq!(k, "seeds");
        assert!(m.contains("at least one"));
        let e = parse(
            BASE,
            Path::new("x.toml"),
            &Overrides { seeds: Some(1), steps: Some(7), out: Some("o".into()) },
        )
        .unwrap();
        assert_eq!((e.seeds.len(), e.train.steps, e.dir()), (1, 7, PathBuf::from("o/t")));
    }

    const TORCS: &str = "name = \"t\"\nseeds = [0]\n[train]\nsteps = 100\n[env.torcs]\n\
                         test_track = \"ruudskogen-like\"\n[env.torcs.train]\nmax_steps = 50\n\
                         [env.torcs.train.simulator]\ntrack = \"alpine-like\"\n[[arms]]\nname = \"DDPG\"\n";

    #[test]
    fn torcs_section_parses_with_defaults() {
        let e = parse(TORCS, Path::new("x.toml"), &Overrides::default()).unwrap();
        let EnvConfig::Torcs(t) = &e.env else { panic!("{e:?}") };
        assert_eq!((t.train.max_steps, t.test_runs, t.train.port), (50, 10, 3001));
        assert_eq!(t.test_track.map(|t| t.name()), Some("ruudskogen-like"));
        assert!(t.test.is_none());
    }

    #[test]
    fn torcs_problems_name_key_and_line() {
        let none = Overrides::default();
        let cases: [(&str, &str, &str, usize, &str); 6] = [
            ("max_steps = 50", "max_steps = 0", "env.torcs.train.max_steps", 8, "max_steps"),
            ("max_steps = 50", "max_stps = 5", "env.torcs.train.max_stps", 8, "unknown field"),
            (
                "test_track = \"ruudskogen-like\"",
                "test_track = \"ruudskogen-like\"\ntest_runs = 0",
                "env.torcs.test_runs",
                7,
                "1..=1000",
            ),
            (
                "test_track = \"ruudskogen-like\"",
                "test_track = \"monza\"",
                "env.torcs.test_track",
                6,
                "alpine-like",
            ),
            (
                "[env.torcs.train.simulator]\ntrack = \"alpine-like\"\n",
                "",
                "env.torcs.test_track",
                6,
                "needs",
            ),
            (
                "[[arms]]",
                "[env.torcs.test]\nmax_steps = 9\n[[arms]]",
                "env.torcs.test_track",
                6,
                "exclude each other",
            ),
        ];
        for (from, to, key, line, words) in cases {
            let text = TORCS.replacen(from, to, 1);
            let (k, l, m) = err(&text, &none);
            assert_eq!((k.as_str(), l), (key, line), "{to}: {m}");
            assert!(m.contains(words), "{to}: {m}");
        }
        // Neither a test track nor a test table.
        let (k, _, m) = err(&TORCS.replacen("test_track = \"ruudskogen-like\"\n", "", 1), &none);
        assert!(k.starts_with("env.torcs"), "{k}");
        assert!(m.contains("name the test environment"), "{m}");
        // No baseline policy for torcs.
        let (k, _, m) = err(&format!("{TORCS}[report]\nbaseline = \"reactive\"\n"), &none);
        assert_eq!(k, "report.baseline", "{m}");
    }

    #[test]
    fn env_tag_must_be_known() {
        let (k, l, m) = err(&BASE.replace("[env.sim2d]", "[env.carla]"), &Overrides::default());
        assert_eq!((k.as_str(), l), ("env.carla", 7), "{m}");
        assert!(m.contains("sim2d") && m.contains("torcs"), "{m}");
    }
}
