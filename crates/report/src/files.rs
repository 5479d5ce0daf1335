//! The per-run result files: `metrics.csv` and `generalization.csv` (read and write).
//!
//! Both are plain comma-separated text without quoting (no cell contains a comma); a blank cell is
//! a missing value. Errors name the file, the 1-based line and column, and the column's name.

use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::ReportError;

/// Header of `metrics.csv`.
pub const METRICS_HEADER: &str = "step,avg_episode_reward,q_loss,policy_loss,categories,episodes,obs_clipped,\
                                  server_restarts,wall_seconds";
/// Header of `metrics.csv` files written before the `server_restarts` column (still read; the
/// count is then 0).
pub const METRICS_HEADER_V1: &str =
    "step,avg_episode_reward,q_loss,policy_loss,categories,episodes,obs_clipped,wall_seconds";
/// Header of `generalization.csv`.
pub const GENERALIZATION_HEADER: &str = "model,layout,episode,reward,steps,collided";
/// Header of `generalization.csv` when the episodes carry the optional trajectory measures.
pub const GENERALIZATION_HEADER_EXTRA: &str =
    "model,layout,episode,reward,steps,collided,path_length,max_distance,cells_visited";

/// One record of a run (a row of `metrics.csv`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricsRow {
    /// Training steps done.
    pub step: u64,
    /// Mean external return of the greedy evaluation episodes on the training layout.
    pub avg_episode_reward: f64,
    /// Mean q_loss over the updates since the previous record; `None` (a blank cell) when there were
    /// none (warm-up).
    pub q_loss: Option<f64>,
    /// Mean policy_loss over the same updates; `None` (blank) when there were none.
    pub policy_loss: Option<f64>,
    /// Categories of the clusterer (0 for an arm without one).
    pub categories: u64,
    /// Training episodes finished.
    pub episodes: u64,
    /// Observation features clipped to their EnvSpec bounds during training, cumulative.
    pub obs_clipped: u64,
    /// Backend (server) failures so far, each of which cut a training episode short (0 in files
    /// from before the column).
    pub server_restarts: u64,
    /// Wall-clock seconds of training so far (summed over resumed sessions).
    pub wall_seconds: f64,
}

fn opt<T: ToString>(x: Option<T>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

impl MetricsRow {
    /// The CSV line (no newline).
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{:.3}",
            self.step,
            self.avg_episode_reward,
            opt(self.q_loss),
            opt(self.policy_loss),
            self.categories,
            self.episodes,
            self.obs_clipped,
            self.server_restarts,
            self.wall_seconds
        )
    }
}

/// Writes `metrics.csv` (atomically, whole file).
///
/// # Errors
/// I/O failures.
pub fn write_metrics(path: &Path, rows: &[MetricsRow]) -> Result<(), ReportError> {
    let mut s = String::from(METRICS_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv());
        s.push('\n');
    }
    rl_core::io::write_atomic(path, s.as_bytes()).map_err(|e| ReportError::io(path, e))
}

/// The mean of one extra loss of the agent (TD3: `q2_loss`) over the updates since the previous
/// record: a row of `extra_losses.csv` (`step,loss,mean`, written when the agent reports any).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LossRow {
    /// Step of the record.
    pub step: u64,
    /// The loss's name.
    pub loss: String,
    /// Its mean over the updates that reported it.
    pub mean: f64,
}

/// The header of `extra_losses.csv`.
pub const LOSSES_HEADER: &str = "step,loss,mean";

/// Writes `extra_losses.csv` atomically.
///
/// # Errors
/// I/O.
pub fn write_losses(path: &Path, rows: &[LossRow]) -> Result<(), ReportError> {
    let mut s = format!("{LOSSES_HEADER}\n");
    for r in rows {
        s.push_str(&format!("{},{},{}\n", r.step, r.loss, r.mean));
    }
    rl_core::io::write_atomic(path, s.as_bytes()).map_err(|e| ReportError::io(path, e))
}

/// The cells of one CSV line, with their 1-based columns, checked against the header's names.
struct Cells<'a> {
    path: &'a Path,
    line: usize,
    names: &'a [&'a str],
    cells: Vec<(usize, &'a str)>,
}

impl<'a> Cells<'a> {
    fn new(path: &'a Path, line: usize, text: &'a str, names: &'a [&'a str]) -> Result<Self, ReportError> {
        let mut cells = Vec::with_capacity(names.len());
        let mut column = 1;
        for cell in text.split(',') {
            cells.push((column, cell));
            column += cell.chars().count() + 1;
        }
        let err = |column, field: &str, message: String| ReportError::Csv {
            path: path.to_path_buf(),
            line,
            column,
            field: field.into(),
            message,
        };
        if cells.len() < names.len() {
            let end = text.chars().count() + 1;
            return Err(err(
                end,
                names[cells.len()],
                format!("missing: the line has {} of the {} columns", cells.len(), names.len()),
            ));
        }
        if cells.len() > names.len() {
            return Err(err(
                cells[names.len()].0,
                "",
                format!("{} cells, the header has {} columns", cells.len(), names.len()),
            ));
        }
        Ok(Self { path, line, names, cells })
    }

    fn error(&self, i: usize, message: String) -> ReportError {
        ReportError::Csv {
            path: self.path.to_path_buf(),
            line: self.line,
            column: self.cells[i].0,
            field: self.names[i].into(),
            message,
        }
    }

    fn get<T: FromStr>(&self, i: usize, what: &str) -> Result<T, ReportError> {
        let cell = self.cells[i].1;
        cell.parse().map_err(|_| self.error(i, format!("{cell:?} is not {what}")))
    }

    fn opt<T: FromStr>(&self, i: usize, what: &str) -> Result<Option<T>, ReportError> {
        if self.cells[i].1.is_empty() { Ok(None) } else { self.get(i, what).map(Some) }
    }
}

const INT: &str = "a non-negative integer";
const NUM: &str = "a number";

fn read_text(path: &Path) -> Result<String, ReportError> {
    std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))
}

fn bad_header(path: &Path, got: Option<&str>, expected: &str) -> ReportError {
    ReportError::Csv {
        path: path.to_path_buf(),
        line: 1,
        column: 1,
        field: String::new(),
        message: match got {
            Some(h) => format!("unexpected header {h:?}: expected {expected}"),
            None => format!("empty file: expected the header {expected}"),
        },
    }
}

/// Reads a `metrics.csv` (with or without the `server_restarts` column).
///
/// # Errors
/// I/O failures, or a bad header or cell (named by line, column and column name).
pub fn read_metrics(path: &Path) -> Result<Vec<MetricsRow>, ReportError> {
    let text = read_text(path)?;
    let mut lines = text.lines();
    let header = lines.next();
    let with_restarts = match header {
        Some(METRICS_HEADER) => true,
        Some(METRICS_HEADER_V1) => false,
        h => {
            return Err(bad_header(
                path,
                h,
                &format!("{METRICS_HEADER:?} (or {METRICS_HEADER_V1:?} from before server_restarts)"),
            ));
        }
    };
    let names: Vec<&str> = header.unwrap_or_default().split(',').collect();
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let c = Cells::new(path, i + 2, line, &names)?;
        let (restarts, wall) = if with_restarts { (c.get(7, INT)?, 8) } else { (0, 7) };
        rows.push(MetricsRow {
            step: c.get(0, INT)?,
            avg_episode_reward: c.get(1, NUM)?,
            q_loss: c.opt(2, "a number or blank")?,
            policy_loss: c.opt(3, "a number or blank")?,
            categories: c.get(4, INT)?,
            episodes: c.get(5, INT)?,
            obs_clipped: c.get(6, INT)?,
            server_restarts: restarts,
            wall_seconds: c.get(wall, NUM)?,
        });
    }
    Ok(rows)
}

/// Which saved model a generalization episode used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// The model at the end of training.
    Final,
    /// The model of the record with the highest training-layout avg_episode_reward.
    Best,
}

impl Model {
    /// `final` or `best`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Final => "final",
            Self::Best => "best",
        }
    }
}

impl FromStr for Model {
    type Err = ();

    fn from_str(s: &str) -> Result<Self, ()> {
        match s {
            "final" => Ok(Self::Final),
            "best" => Ok(Self::Best),
            _ => Err(()),
        }
    }
}

/// One generalization episode (a row of `generalization.csv`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Final or best model.
    pub model: Model,
    /// Layout name (`generalization:k`).
    pub layout: String,
    /// Episode index k (seed = eval.seed + k).
    pub episode: u32,
    /// External return.
    pub reward: f64,
    /// Steps of the episode.
    pub steps: u64,
    /// The episode ended in a collision.
    pub collided: bool,
    /// Length of the path driven (environment units), if the environment measures it.
    pub path_length: Option<f64>,
    /// Largest distance from the start reached, if measured.
    pub max_distance: Option<f64>,
    /// Grid cells visited, if measured.
    pub cells_visited: Option<u64>,
}

impl EpisodeRow {
    /// The row of greedy episode `episode` of `model` on `layout`.
    pub fn new(model: Model, layout: &str, episode: u32, o: &rl_core::episode::EpisodeOutcome) -> Self {
        Self {
            model,
            layout: layout.to_string(),
            episode,
            reward: o.reward,
            steps: o.steps,
            collided: o.collided,
            path_length: o.trail.map(|t| t.path_length),
            max_distance: o.trail.map(|t| t.max_distance),
            cells_visited: o.trail.map(|t| t.cells_visited),
        }
    }

    fn has_extra(&self) -> bool {
        self.path_length.is_some() || self.max_distance.is_some() || self.cells_visited.is_some()
    }
}

/// Writes `generalization.csv` atomically; the columns `path_length,max_distance,cells_visited`
/// only when some row has one of them (blank cells for the rows without).
///
/// # Errors
/// I/O failures.
pub fn write_generalization(path: &Path, rows: &[EpisodeRow]) -> Result<(), ReportError> {
    let extra = rows.iter().any(EpisodeRow::has_extra);
    let mut s = String::from(if extra { GENERALIZATION_HEADER_EXTRA } else { GENERALIZATION_HEADER });
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{}",
            r.model.as_str(),
            r.layout,
            r.episode,
            r.reward,
            r.steps,
            r.collided
        ));
        if extra {
            s.push_str(&format!(",{},{},{}", opt(r.path_length), opt(r.max_distance), opt(r.cells_visited)));
        }
        s.push('\n');
    }
    rl_core::io::write_atomic(path, s.as_bytes()).map_err(|e| ReportError::io(path, e))
}

/// Reads a `generalization.csv` (with or without the trajectory columns).
///
/// # Errors
/// I/O failures, or a bad header or cell (named by line, column and column name).
pub fn read_generalization(path: &Path) -> Result<Vec<EpisodeRow>, ReportError> {
    let text = read_text(path)?;
    let mut lines = text.lines();
    let header = lines.next();
    let extra = match header {
        Some(GENERALIZATION_HEADER) => false,
        Some(GENERALIZATION_HEADER_EXTRA) => true,
        h => {
            return Err(bad_header(
                path,
                h,
                &format!(
                    "{GENERALIZATION_HEADER:?} (optionally followed by ,path_length,max_distance,cells_visited)"
                ),
            ));
        }
    };
    let names: Vec<&str> = header.unwrap_or_default().split(',').collect();
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let c = Cells::new(path, i + 2, line, &names)?;
        let layout: String = c.get(1, "a layout name")?;
        if layout.is_empty() {
            return Err(c.error(1, "is blank: expected a layout name such as generalization:3".into()));
        }
        rows.push(EpisodeRow {
            model: c.get(0, "final or best")?,
            layout,
            episode: c.get(2, INT)?,
            reward: c.get(3, NUM)?,
            steps: c.get(4, INT)?,
            collided: c.get(5, "true or false")?,
            path_length: if extra { c.opt(6, "a number or blank")? } else { None },
            max_distance: if extra { c.opt(7, "a number or blank")? } else { None },
            cells_visited: if extra { c.opt(8, "a non-negative integer or blank")? } else { None },
        });
    }
    Ok(rows)
}
