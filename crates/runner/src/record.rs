//! Records of a run: `metrics.csv` rows, the agent's extra losses (`extra_losses.csv`), the best
//! model, and saved models.

use std::path::Path;

use rl_core::episode::ComponentError;
use rl_core::rng::stream;
use rl_core::{Agent, Clusterer, EnvSpec};

pub use crate::metrics::LossRow;
use crate::metrics::{self, MetricsRow};
use crate::train::{Best, Run};
use crate::{Factory, RunnerError};

impl Run {
    /// A record: evaluation, the means of the losses since the previous record, the files, and the
    /// best model when the evaluation is the best so far.
    pub(crate) fn record(&mut self) -> Result<(), RunnerError> {
        let reward = self.evaluate()?;
        let categories = self.t.pipeline.clusterer().map_or(0, |c| c.n_categories() as u64);
        let c = &mut self.t.counters;
        let means = c.losses.take_means();
        self.rows.push(MetricsRow {
            step: c.step,
            avg_episode_reward: reward,
            q_loss: means.q_loss,
            policy_loss: means.policy_loss,
            categories,
            episodes: c.episodes,
            obs_clipped: c.obs_clipped,
            server_restarts: c.server_restarts,
            wall_seconds: c.wall,
        });
        let step = c.step;
        self.losses.extend(means.extra.into_iter().map(|(loss, mean)| LossRow { step, loss, mean }));
        self.write_records()?;
        if self.best.is_none_or(|b| reward > b.reward) {
            self.best = Some(Best { step: self.t.counters.step, reward });
            self.save_model(&self.plan.dir.join("best"))?;
        }
        Ok(())
    }

    /// Writes `metrics.csv` (and `extra_losses.csv` if there are extra losses) from the records.
    pub(crate) fn write_records(&self) -> Result<(), RunnerError> {
        metrics::write_metrics(&self.plan.dir.join("metrics.csv"), &self.rows)?;
        if !self.losses.is_empty() {
            metrics::write_losses(&self.plan.dir.join("extra_losses.csv"), &self.losses)?;
        }
        Ok(())
    }

    /// Saves the trained model: `dir/agent/` (Agent::save) and `dir/clusterer.bin` (its state, with
    /// a checksum: `rl_core::io::write_verified_with`).
    ///
    /// # Errors
    /// I/O or component failures.
    pub fn save_model(&self, dir: &Path) -> Result<(), RunnerError> {
        let tmp = dir.with_extension("tmp");
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| RunnerError::io(&tmp, e))?;
        }
        std::fs::create_dir_all(tmp.join("agent")).map_err(|e| RunnerError::io(&tmp, e))?;
        self.agent
            .save(&tmp.join("agent"))
            .map_err(|source| ComponentError::Agent(format!("saving {}", dir.display()), source))?;
        if let Some(c) = self.t.pipeline.clusterer() {
            let path = tmp.join("clusterer.bin");
            rl_core::io::write_verified_with(&path, None, |w| c.save_state(w))
                .map_err(|source| RunnerError::Persist(format!("saving {}", path.display()), source))?;
        }
        if dir.exists() {
            std::fs::remove_dir_all(dir).map_err(|e| RunnerError::io(dir, e))?;
        }
        std::fs::rename(&tmp, dir).map_err(|e| RunnerError::io(dir, e))
    }
}

/// A saved model loaded into fresh components: the agent and the clusterer (if the arm has one).
pub type LoadedModel = (Box<dyn Agent>, Option<Box<dyn Clusterer>>);

/// Loads a model saved by [`Run::save_model`] into fresh components of arm `arm`; each file is
/// verified first (a `clusterer.bin` saved before checksums is read unverified).
///
/// # Errors
/// Missing files or components that do not match; a damaged file ([`RunnerError::Damaged`] for
/// `clusterer.bin`, the agent's own error for its files), naming it, what is wrong and what to do.
pub fn load_model(
    factory: &dyn Factory,
    arm: usize,
    seed: u64,
    dir: &Path,
    spec: &EnvSpec,
) -> Result<LoadedModel, RunnerError> {
    let mut clusterer = factory.clusterer(arm, spec.obs_dim)?;
    let state_dim = clusterer.as_ref().map_or(spec.obs_dim, |c| c.state_dim());
    let mut agent = factory.agent(arm, state_dim, spec.act_dim, &mut stream(seed, "ddpg.init"))?;
    agent
        .load(&dir.join("agent"))
        .map_err(|source| ComponentError::Agent(format!("loading {}", dir.display()), source))?;
    if let Some(c) = clusterer.as_mut() {
        let path = dir.join("clusterer.bin");
        let advice = "this model cannot be used: delete the run directory that holds it and run it again to \
                      train it again";
        let mut r = rl_core::io::open_verified(&path).map_err(|e| match e.advice(advice) {
            rl_core::io::VerifyError::Damaged(d) => RunnerError::Damaged(d),
            rl_core::io::VerifyError::Io { path, source } => RunnerError::io(path, source),
            e => RunnerError::io(&path, std::io::Error::other(e)),
        })?;
        c.load_state(&mut r).map_err(|source| match source {
            rl_core::PersistError::Io(_) | rl_core::PersistError::Format { .. } if !r.checksummed() => {
                RunnerError::Damaged(r.unverified_damage(&source).advice(advice))
            }
            source => RunnerError::Persist(format!("loading {}", path.display()), source),
        })?;
    }
    Ok((agent, clusterer))
}
