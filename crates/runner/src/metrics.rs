//! The per-run result files: `metrics.csv` and `generalization.csv`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::RunnerError;

/// Header of `metrics.csv`.
pub const METRICS_HEADER: &str =
    "step,avg_episode_reward,q_loss,policy_loss,categories,episodes,obs_clipped,wall_seconds";
/// Header of `generalization.csv`.
pub const GENERALIZATION_HEADER: &str = "model,layout,episode,reward,steps,collided";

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
    /// Wall-clock seconds of training so far (summed over resumed sessions).
    pub wall_seconds: f64,
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

impl MetricsRow {
    /// The CSV line (no newline).
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{:.3}",
            self.step,
            self.avg_episode_reward,
            opt(self.q_loss),
            opt(self.policy_loss),
            self.categories,
            self.episodes,
            self.obs_clipped,
            self.wall_seconds
        )
    }
}

/// Writes `metrics.csv` (atomically, whole file).
///
/// # Errors
/// I/O failures.
pub fn write_metrics(path: &Path, rows: &[MetricsRow]) -> Result<(), RunnerError> {
    let mut s = String::from(METRICS_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv());
        s.push('\n');
    }
    rl_core::io::write_atomic(path, s.as_bytes()).map_err(|e| RunnerError::io(path, e))
}

fn field<T: std::str::FromStr>(
    path: &Path,
    line: usize,
    name: &str,
    s: Option<&str>,
) -> Result<T, RunnerError> {
    s.and_then(|s| s.parse().ok()).ok_or_else(|| RunnerError::Results {
        path: path.to_path_buf(),
        message: format!("line {line}: bad or missing {name}"),
    })
}

fn opt_field(path: &Path, line: usize, name: &str, s: Option<&str>) -> Result<Option<f64>, RunnerError> {
    match s {
        Some("") => Ok(None),
        other => field(path, line, name, other).map(Some),
    }
}

/// Reads a `metrics.csv`.
///
/// # Errors
/// I/O failures or a malformed file.
pub fn read_metrics(path: &Path) -> Result<Vec<MetricsRow>, RunnerError> {
    let text = std::fs::read_to_string(path).map_err(|e| RunnerError::io(path, e))?;
    let mut lines = text.lines();
    if lines.next() != Some(METRICS_HEADER) {
        return Err(RunnerError::Results { path: path.to_path_buf(), message: "unexpected header".into() });
    }
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        let mut f = line.split(',');
        rows.push(MetricsRow {
            step: field(path, n, "step", f.next())?,
            avg_episode_reward: field(path, n, "avg_episode_reward", f.next())?,
            q_loss: opt_field(path, n, "q_loss", f.next())?,
            policy_loss: opt_field(path, n, "policy_loss", f.next())?,
            categories: field(path, n, "categories", f.next())?,
            episodes: field(path, n, "episodes", f.next())?,
            obs_clipped: field(path, n, "obs_clipped", f.next())?,
            wall_seconds: field(path, n, "wall_seconds", f.next())?,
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
}

/// Writes `generalization.csv` atomically.
///
/// # Errors
/// I/O failures.
pub fn write_generalization(path: &Path, rows: &[EpisodeRow]) -> Result<(), RunnerError> {
    let mut s = String::from(GENERALIZATION_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            r.model.as_str(),
            r.layout,
            r.episode,
            r.reward,
            r.steps,
            r.collided
        ));
    }
    rl_core::io::write_atomic(path, s.as_bytes()).map_err(|e| RunnerError::io(path, e))
}

/// Reads a `generalization.csv`.
///
/// # Errors
/// I/O failures or a malformed file.
pub fn read_generalization(path: &Path) -> Result<Vec<EpisodeRow>, RunnerError> {
    let text = std::fs::read_to_string(path).map_err(|e| RunnerError::io(path, e))?;
    let mut lines = text.lines();
    if lines.next() != Some(GENERALIZATION_HEADER) {
        return Err(RunnerError::Results { path: path.to_path_buf(), message: "unexpected header".into() });
    }
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        let mut f = line.split(',');
        let model = match f.next() {
            Some("final") => Model::Final,
            Some("best") => Model::Best,
            _ => {
                return Err(RunnerError::Results {
                    path: path.to_path_buf(),
                    message: format!("line {n}: model must be final or best"),
                });
            }
        };
        rows.push(EpisodeRow {
            model,
            layout: field(path, n, "layout", f.next())?,
            episode: field(path, n, "episode", f.next())?,
            reward: field(path, n, "reward", f.next())?,
            steps: field(path, n, "steps", f.next())?,
            collided: field(path, n, "collided", f.next())?,
        });
    }
    Ok(rows)
}
