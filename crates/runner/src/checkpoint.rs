//! Whole-run checkpoints: written atomically at every record and on a stop request.
//!
//! Layout (`checkpoint.bin`): header `ARTPRUN\0` v4 (v3: records carry server_restarts; v4: the
//! agent's extra losses), then a postcard [`Meta`] (plan, counters, records, extra losses, best,
//! streams), the current state vector, then each component's `Persist` state: agent (with its
//! replay buffer), clusterer, shaper, environment (if resumable mid-episode).

use std::io::{BufReader, Read, Write};
use std::path::Path;

use rl_core::persist::{read_f32s, read_header, read_value, write_f32s, write_header, write_value};
use rl_core::{PersistError, Real};
use serde::{Deserialize, Serialize};

use crate::metrics::MetricsRow;
use crate::record::LossRow;
use crate::train::{Best, Counters, Run, RunPlan, Streams};
use crate::{Factory, RunnerError};

const TAG: &[u8; 8] = b"ARTPRUN\0";
const VERSION: u32 = 4;
pub use report::run_dir::CHECKPOINT;

#[derive(Serialize, Deserialize)]
struct Meta {
    plan: RunPlan,
    counters: Counters,
    rows: Vec<MetricsRow>,
    losses: Vec<LossRow>,
    best: Option<Best>,
    streams: Streams,
    has_clusterer: bool,
    has_shaper: bool,
    env_saved: bool,
}

impl Run {
    /// Writes the checkpoint atomically (`<dir>/checkpoint.bin`).
    ///
    /// # Errors
    /// I/O or a component that cannot save its state.
    pub fn checkpoint(&self) -> Result<(), RunnerError> {
        let path = self.plan.dir.join(CHECKPOINT);
        let perr = |source| RunnerError::Persist(format!("writing {}", path.display()), source);
        // An environment that is not resumable mid-episode: the episode restarts on resume.
        let mut env_bytes = Vec::new();
        let env_saved = match self.env.save_state(&mut env_bytes) {
            Ok(()) => true,
            Err(PersistError::NotResumable { .. }) => false,
            Err(e) => return Err(perr(e)),
        };
        let mut counters = self.c.clone();
        if !env_saved {
            counters.need_reset = true;
        }
        let meta = Meta {
            plan: self.plan.clone(),
            counters,
            rows: self.rows.clone(),
            losses: self.losses.clone(),
            best: self.best,
            streams: self.rng.clone(),
            has_clusterer: self.clusterer.is_some(),
            has_shaper: self.shaper.is_some(),
            env_saved,
        };
        rl_core::io::write_atomic_with(&path, |w: &mut dyn Write| {
            write_header(w, TAG, VERSION)?;
            write_value(w, &meta)?;
            write_f32s(w, &self.state)?;
            self.agent.save_state(w)?;
            if let Some(c) = &self.clusterer {
                c.save_state(w)?;
            }
            if let Some(s) = &self.shaper {
                s.save_state(w)?;
            }
            if env_saved {
                w.write_all(&env_bytes)?;
            }
            Ok::<(), PersistError>(())
        })
        .map_err(perr)
    }

    /// Rebuilds a run from its checkpoint; the plan must equal the one it was written with.
    ///
    /// # Errors
    /// A missing or foreign checkpoint, a different plan, or component failures.
    pub fn resume(plan: RunPlan, factory: &dyn Factory) -> Result<Run, RunnerError> {
        let path = plan.dir.join(CHECKPOINT);
        let perr = |source| RunnerError::Persist(format!("reading {}", path.display()), source);
        let (mut r, meta) = read_meta(&path)?;
        let r: &mut dyn Read = &mut r;
        if meta.plan != plan {
            return Err(RunnerError::RunDir {
                path: plan.dir.clone(),
                message: format!(
                    "the checkpoint was written by a different configuration ({:?}, now {:?}); delete the \
                     directory or use another --out",
                    meta.plan, plan
                ),
            });
        }
        let mut run = Run::new(plan, factory)?;
        if meta.has_clusterer != run.clusterer.is_some() || meta.has_shaper != run.shaper.is_some() {
            return Err(RunnerError::RunDir {
                path: run.plan.dir.clone(),
                message: "the checkpoint's arm has different components; delete the directory".into(),
            });
        }
        let state: Vec<Real> = read_f32s(r, 1 << 20, "state").map_err(perr)?;
        if state.len() != run.state.len() {
            return Err(perr(PersistError::Format {
                what: "state",
                detail: format!("length {}, expected {}", state.len(), run.state.len()),
            }));
        }
        run.state = state;
        run.agent.load_state(r).map_err(perr)?;
        if let Some(c) = run.clusterer.as_mut() {
            c.load_state(r).map_err(perr)?;
        }
        if let Some(s) = run.shaper.as_mut() {
            s.load_state(r).map_err(perr)?;
        }
        if meta.env_saved {
            run.env.load_state(r).map_err(perr)?;
        }
        run.c = meta.counters;
        run.rows = meta.rows;
        run.losses = meta.losses;
        run.best = meta.best;
        run.rng = meta.streams;
        // metrics.csv may hold rows written after this checkpoint: rewrite it from the checkpoint.
        run.write_records()?;
        Ok(run)
    }
}

/// Opens a checkpoint and reads its header and metadata.
fn read_meta(path: &Path) -> Result<(BufReader<std::fs::File>, Meta), RunnerError> {
    let f = std::fs::File::open(path).map_err(|e| RunnerError::io(path, e))?;
    let mut r = BufReader::new(f);
    let perr = |source| RunnerError::Persist(format!("reading {}", path.display()), source);
    read_header(&mut r, TAG, VERSION, "run checkpoint").map_err(perr)?;
    let meta: Meta = read_value(&mut r, "run checkpoint").map_err(perr)?;
    Ok((r, meta))
}

/// The training step a run's checkpoint holds (its header and metadata only are read).
///
/// # Errors
/// A missing, foreign or malformed checkpoint.
pub fn checkpoint_step(path: &Path) -> Result<u64, RunnerError> {
    Ok(read_meta(path)?.1.counters.step)
}
