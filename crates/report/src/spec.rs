//! [`ReportSpec`]: what the report needs to know about an experiment besides its result files
//! (written by the runner as `<experiment dir>/report-spec.json` when a run starts).

use std::collections::BTreeSet;
use std::path::Path;

use serde::{Deserialize, Serialize};

pub use rl_core::experiment::BaselineSpec;

/// Which environment an experiment ran on, as far as the report's wording goes (the paper's Table 3
/// and eq. 13 for the 2D world, Table 4 and eq. 15 for TORCS); `Other` for a user's environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvKind {
    /// The 2D obstacle world (Table 3, eq. 13, Figs. 4–6).
    Sim2d,
    /// torcs-link's loopback kinematic simulator speaking SCR (not TORCS).
    TorcsSimulator,
    /// A real TORCS (or vtorcs) server (Table 4, eq. 15, Figs. 7–9).
    Torcs,
    /// Any other environment: the report names no paper table for it.
    Other,
}

impl EnvKind {
    /// The kind an environment's facts label names (`sim2d`, `torcs`, `torcs_simulator`; anything
    /// else is [`EnvKind::Other`]).
    pub fn from_label(label: &str) -> Self {
        match label {
            "sim2d" => Self::Sim2d,
            "torcs" => Self::Torcs,
            "torcs_simulator" => Self::TorcsSimulator,
            _ => Self::Other,
        }
    }

    /// A TORCS-shaped experiment (Table 4 and Figs. 7–9), simulator or not.
    pub fn is_torcs(self) -> bool {
        matches!(self, Self::Torcs | Self::TorcsSimulator)
    }

    /// The paper's table the generalization test has the shape of, as the report names it.
    pub fn table(self) -> &'static str {
        match self {
            Self::Sim2d => "Table 3",
            Self::Torcs | Self::TorcsSimulator => "Table 4",
            Self::Other => "generalization table",
        }
    }
}

use crate::ReportError;

/// File name of the spec inside an experiment directory.
pub const SPEC_FILE: &str = "report-spec.json";
/// Current value of [`ReportSpec::format`].
pub const SPEC_FORMAT: u32 = 1;

/// The facts of an experiment the report uses: arms, seeds, layouts, the paper's table, the
/// scripted baseline's scores. Together with the runs' `metrics.csv` and `generalization.csv`
/// (in `<dir>/<arm>/seed-<k>/`) it is all a report is built from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSpec {
    /// [`SPEC_FORMAT`].
    pub format: u32,
    /// Experiment name (the directory's name).
    pub experiment: String,
    /// Which environment the runs used.
    pub env: EnvKind,
    /// Training steps per run.
    pub steps: u64,
    /// Evaluation cadence and generalization test.
    pub eval: EvalSpec,
    /// Seeds of every arm.
    pub seeds: Vec<u64>,
    /// The arms, in the experiment's order.
    pub arms: Vec<ArmSpec>,
    /// The generalization families and their layouts ("Index" 1.. within a family).
    pub families: Vec<FamilySpec>,
    /// The paper's table printed beside ours.
    pub paper_table: Option<PaperTable>,
    /// The scripted baseline policy's scores, if the experiment has one.
    pub baseline: Option<BaselineSpec>,
}

/// `[eval]` of the experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalSpec {
    /// Steps between records.
    pub every: u64,
    /// Greedy episodes per record.
    pub episodes: u32,
    /// Evaluation episode k uses seed `seed + k`.
    pub seed: u64,
    /// Episodes per generalization layout, model and seed.
    pub generalization_episodes: u32,
}

/// One arm.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Name (its directory's name).
    pub name: String,
    /// What the arm is.
    pub kind: ArmKind,
}

/// What an arm is, by its components.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ArmKind {
    /// No clusterer (DDPG): the reference arm of the comparisons.
    Plain,
    /// Clusterer, external reward (FARTDDPG).
    Clustered,
    /// Clusterer and curiosity (curiosity-FARTDDPG).
    Curious,
}

impl ArmKind {
    /// The kind of an arm with or without a clusterer and curiosity (curiosity needs a clusterer).
    pub fn of(clusterer: bool, curiosity: bool) -> Self {
        match (clusterer, curiosity) {
            (false, _) => Self::Plain,
            (true, false) => Self::Clustered,
            (true, true) => Self::Curious,
        }
    }

    /// The paper's name of the algorithm.
    pub fn paper_name(self) -> &'static str {
        match self {
            Self::Plain => "DDPG",
            Self::Clustered => "FARTDDPG",
            Self::Curious => "Curiosity-FARTDDPG",
        }
    }
}

/// A generalization family: layouts `<name>:<k>` (or a TORCS test track's repeated runs).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilySpec {
    /// Family name (`generalization`, `generalization-dense`, `ruudskogen-like`).
    pub name: String,
    /// Its layouts as named in generalization.csv, in "Index" order.
    pub layouts: Vec<String>,
}

/// An experiment's `[report]` section.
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

/// The family of a layout name: the text before its last `:` (the whole name without one).
pub fn family_of(layout: &str) -> &str {
    layout.rsplit_once(':').map_or(layout, |(f, _)| f)
}

/// Groups layout names into families, in order of first appearance.
pub fn families_of(layouts: &[String]) -> Vec<FamilySpec> {
    let mut out: Vec<FamilySpec> = Vec::new();
    for l in layouts {
        let f = family_of(l);
        match out.iter_mut().find(|x| x.name == f) {
            Some(x) => x.layouts.push(l.clone()),
            None => out.push(FamilySpec { name: f.to_string(), layouts: vec![l.clone()] }),
        }
    }
    out
}

/// A directory name the runner allows (letters, digits, `-`, `_`, `.`; not `.` or `..`).
fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s != "."
        && s != ".."
        && s.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

impl ReportSpec {
    /// Every layout of every family, in order.
    pub fn layouts(&self) -> Vec<String> {
        self.families.iter().flat_map(|f| f.layouts.iter().cloned()).collect()
    }

    /// The reference arm of the comparisons: the first arm without a clusterer (DDPG), if any.
    pub fn reference(&self) -> Option<usize> {
        self.arms.iter().position(|a| a.kind == ArmKind::Plain)
    }

    /// Checks the spec; each problem as (dotted field, message).
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut p = Vec::new();
        if self.format != SPEC_FORMAT {
            p.push((
                "format".into(),
                format!("format {} is not supported (this build reads {SPEC_FORMAT})", self.format),
            ));
        }
        if self.seeds.is_empty() {
            p.push(("seeds".into(), "must list at least one seed".into()));
        }
        if self.arms.is_empty() {
            p.push(("arms".into(), "must list at least one arm".into()));
        }
        let mut names = BTreeSet::new();
        for (i, a) in self.arms.iter().enumerate() {
            if !valid_name(&a.name) {
                p.push((format!("arms[{i}].name"), format!("{:?} is not a run directory name", a.name)));
            }
            if !names.insert(&a.name) {
                p.push((format!("arms[{i}].name"), format!("{:?} is listed twice", a.name)));
            }
        }
        if self.families.iter().all(|f| f.layouts.is_empty()) {
            p.push(("families".into(), "must list at least one layout".into()));
        }
        let mut seen = BTreeSet::new();
        for (i, f) in self.families.iter().enumerate() {
            for (j, l) in f.layouts.iter().enumerate() {
                if !seen.insert(l) {
                    p.push((format!("families[{i}].layouts[{j}]"), format!("layout {l:?} is listed twice")));
                }
            }
        }
        if let Some(b) = &self.baseline {
            for l in seen {
                if !b.per_layout.contains_key(l) {
                    p.push(("baseline.per_layout".into(), format!("has no score for layout {l:?}")));
                }
            }
        }
        if self.eval.generalization_episodes == 0 {
            p.push(("eval.generalization_episodes".into(), "must be at least 1".into()));
        }
        p
    }

    /// Reads `<dir>/report-spec.json` and checks it.
    ///
    /// # Errors
    /// [`ReportError::NotExperiment`] when the file is missing; [`ReportError::Json`] naming the
    /// line, column and field of a malformed or inconsistent file.
    pub fn read(dir: &Path) -> Result<Self, ReportError> {
        let path = dir.join(SPEC_FILE);
        if !path.is_file() {
            return Err(ReportError::NotExperiment {
                dir: dir.to_path_buf(),
                missing: SPEC_FILE.into(),
                hint: if dir.join("experiment.toml").is_file() {
                    "; it has an experiment.toml: write the spec from it with `artpilot report DIR --config \
                     DIR/experiment.toml`"
                        .into()
                } else {
                    "; DIR must be <output>/<experiment name> of an `artpilot run`".into()
                },
            });
        }
        let spec: Self = crate::json::read_json(&path)?;
        if let Some((field, message)) = spec.problems().into_iter().next() {
            return Err(ReportError::Json { path, line: 0, column: 0, field, message });
        }
        Ok(spec)
    }

    /// Writes `<dir>/report-spec.json` atomically.
    ///
    /// # Errors
    /// I/O failures.
    pub fn write(&self, dir: &Path) -> Result<std::path::PathBuf, ReportError> {
        let path = dir.join(SPEC_FILE);
        crate::json::write_json(&path, self)?;
        Ok(path)
    }
}
