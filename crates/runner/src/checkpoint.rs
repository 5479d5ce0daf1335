//! Whole-run checkpoints: written atomically at every record and on a stop request, verified
//! when read, the previous one kept.
//!
//! Layout (`checkpoint.bin`): the checksum header of `rl_core::io::write_verified_with` (tag
//! `ARTPCRC\0`, length, CRC-32), then header `ARTPRUN\0` v4 (v3: records carry server_restarts;
//! v4: the agent's extra losses), then a postcard [`Meta`] (plan, counters, records, extra losses,
//! best, streams), the current state vector, then each component's `Persist` state: agent (with
//! its replay buffer), clusterer, shaper, environment (if resumable mid-episode). A checkpoint
//! written before checksums (starting with `ARTPRUN\0`) is still read, unverified.
//!
//! Each write renames the checkpoint it replaces to `checkpoint.prev.bin`. [`Run::resume`] checks
//! the newest before using a byte of it and, when it is damaged (or missing), resumes from the
//! previous one instead; training on from it gives the numbers of an uninterrupted run.

use std::io::{Read, Write};
use std::path::Path;

use rl_core::io::{Damage, DamagedFile, VerifiedFile, VerifyError};
use rl_core::persist::{read_f32s, read_value, write_f32s, write_header, write_value};
use rl_core::{PersistError, Real};
use serde::{Deserialize, Serialize};

use crate::metrics::MetricsRow;
use crate::record::LossRow;
use crate::train::{Best, Counters, Run, RunPlan, Streams};
use crate::{Factory, RunnerError};

const TAG: &[u8; 8] = b"ARTPRUN\0";
const VERSION: u32 = 4;
pub use report::run_dir::{CHECKPOINT, DAMAGED_CHECKPOINT, PREVIOUS_CHECKPOINT};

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
    /// Writes the checkpoint atomically with its checksum (`<dir>/checkpoint.bin`); the one it
    /// replaces becomes `<dir>/checkpoint.prev.bin`.
    ///
    /// # Errors
    /// I/O or a component that cannot save its state.
    pub fn checkpoint(&self) -> Result<(), RunnerError> {
        let path = self.plan.dir.join(CHECKPOINT);
        let prev = self.plan.dir.join(PREVIOUS_CHECKPOINT);
        let perr = |source| RunnerError::Persist(format!("writing {}", path.display()), source);
        // An environment that is not resumable mid-episode: the episode restarts on resume.
        let mut env_bytes = Vec::new();
        let env_saved = match self.env.save_state(&mut env_bytes) {
            Ok(()) => true,
            Err(PersistError::NotResumable { .. }) => false,
            Err(e) => return Err(perr(e)),
        };
        let mut counters = self.t.counters.clone();
        if !env_saved {
            counters.need_reset = true;
        }
        let meta = Meta {
            plan: self.plan.clone(),
            counters,
            rows: self.rows.clone(),
            losses: self.losses.clone(),
            best: self.best,
            streams: self.t.streams.clone(),
            has_clusterer: self.t.pipeline.clusterer().is_some(),
            has_shaper: self.t.pipeline.shaper().is_some(),
            env_saved,
        };
        rl_core::io::write_verified_with(&path, Some(&prev), |w: &mut dyn Write| {
            write_header(w, TAG, VERSION)?;
            write_value(w, &meta)?;
            write_f32s(w, self.t.pipeline.state())?;
            self.agent.save_state(w)?;
            if let Some(c) = self.t.pipeline.clusterer() {
                c.save_state(w)?;
            }
            if let Some(s) = self.t.pipeline.shaper() {
                s.save_state(w)?;
            }
            if env_saved {
                w.write_all(&env_bytes)?;
            }
            Ok::<(), PersistError>(())
        })
        .map_err(perr)
    }

    /// Rebuilds a run from the checkpoint `path`; the plan must equal the one it was written with.
    ///
    /// # Errors
    /// A missing or foreign checkpoint, a different plan, or component failures;
    /// [`RunnerError::Damaged`] for a damaged checkpoint (nothing of it is used).
    fn resume_from(
        path: &Path,
        plan: RunPlan,
        factory: &dyn Factory,
        job: usize,
    ) -> Result<Run, RunnerError> {
        let (mut r, meta) = read_meta(path)?;
        let checksummed = r.checksummed();
        let perr = |source| persist_err(path, checksummed, source);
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
        let mut run = Run::new_on(plan, factory, job)?;
        if meta.has_clusterer != run.t.pipeline.clusterer().is_some()
            || meta.has_shaper != run.t.pipeline.shaper().is_some()
        {
            return Err(RunnerError::RunDir {
                path: run.plan.dir.clone(),
                message: "the checkpoint's arm has different components; delete the directory".into(),
            });
        }
        let state: Vec<Real> = read_f32s(r, 1 << 20, "state").map_err(perr)?;
        if run.t.pipeline.set_state(&state).is_err() {
            return Err(perr(PersistError::Format {
                what: "state",
                detail: format!("length {}, expected {}", state.len(), run.t.pipeline.state_dim()),
            }));
        }
        run.agent.load_state(r).map_err(perr)?;
        if let Some(c) = run.t.pipeline.clusterer_mut() {
            c.load_state(r).map_err(perr)?;
        }
        if let Some(s) = run.t.pipeline.shaper_mut() {
            s.load_state(r).map_err(perr)?;
        }
        if meta.env_saved {
            run.env.load_state(r).map_err(perr)?;
        }
        run.t.counters = meta.counters;
        run.rows = meta.rows;
        run.losses = meta.losses;
        run.best = meta.best;
        run.t.streams = meta.streams;
        // metrics.csv may hold rows written after this checkpoint: rewrite it from the checkpoint.
        run.write_records()?;
        Ok(run)
    }
}

impl Run {
    /// Rebuilds a run from its checkpoint; the plan must equal the one it was written with. The
    /// newest checkpoint is verified first; when it is damaged or missing, the run resumes from
    /// the previous one, says so through `note` (the damage, the step it resumes from) and moves the
    /// damaged file aside to `checkpoint.damaged.bin` (so that the next checkpoint keeps the
    /// previous one). Training on from there gives the numbers of an uninterrupted run.
    ///
    /// # Errors
    /// No checkpoint, a different plan, or component failures; [`RunnerError::Damaged`] when no
    /// undamaged checkpoint is left, naming the file, what is wrong and what to do.
    pub fn resume_noting(
        plan: RunPlan,
        factory: &dyn Factory,
        job: usize,
        note: &dyn Fn(&str),
    ) -> Result<Run, RunnerError> {
        let dir = plan.dir.clone();
        let (newest, prev) = (dir.join(CHECKPOINT), dir.join(PREVIOUS_CHECKPOINT));
        let damage = if newest.exists() || !prev.exists() {
            match Run::resume_from(&newest, plan.clone(), factory, job) {
                Err(RunnerError::Damaged(d)) => Some(d),
                r => return r,
            }
        } else {
            None
        };
        let start_over =
            format!("delete the run directory {} to train this run again from the start", dir.display());
        match damage {
            Some(d) if !prev.exists() => Err(RunnerError::Damaged(
                d.advice(format!("there is no earlier checkpoint to resume from: {start_over}")),
            )),
            damage => Run::resume_previous(plan, factory, job, damage, note, &start_over),
        }
    }

    /// [`Run::resume_noting`] as job 0, without the note.
    ///
    /// # Errors
    /// As [`Run::resume_noting`].
    pub fn resume(plan: RunPlan, factory: &dyn Factory) -> Result<Run, RunnerError> {
        Run::resume_noting(plan, factory, 0, &|_| {})
    }

    /// Resumes from `checkpoint.prev.bin`, the newest being damaged (`damage`) or missing (`None`).
    fn resume_previous(
        plan: RunPlan,
        factory: &dyn Factory,
        job: usize,
        damage: Option<DamagedFile>,
        note: &dyn Fn(&str),
        start_over: &str,
    ) -> Result<Run, RunnerError> {
        let dir = plan.dir.clone();
        let (newest, prev) = (dir.join(CHECKPOINT), dir.join(PREVIOUS_CHECKPOINT));
        let run = match Run::resume_from(&prev, plan, factory, job) {
            Ok(run) => run,
            Err(RunnerError::Damaged(d2)) => {
                let advice = match &damage {
                    Some(_) => format!(
                        "the checkpoint before it, {}, is damaged too ({}): {start_over}",
                        d2.path.display(),
                        d2.damage
                    ),
                    None => String::new(),
                };
                return Err(RunnerError::Damaged(match damage {
                    Some(d) => d.advice(advice),
                    None => d2.advice(format!(
                        "the newest checkpoint {} is missing, so no undamaged checkpoint is left: {start_over}",
                        newest.display()
                    )),
                }));
            }
            Err(e) => return Err(e),
        };
        let step = checkpoint_step(&prev)?;
        let (what, kept) = match &damage {
            Some(d) => {
                let aside = dir.join(DAMAGED_CHECKPOINT);
                std::fs::rename(&newest, &aside).map_err(|e| RunnerError::io(&newest, e))?;
                (
                    format!("{}: damaged: {}", newest.display(), d.damage),
                    format!("; the damaged file is kept as {DAMAGED_CHECKPOINT}"),
                )
            }
            None => (format!("{} is missing", newest.display()), String::new()),
        };
        note(&format!(
            "{what}; resuming from the checkpoint before it, {PREVIOUS_CHECKPOINT} (step {step}): the steps \
             after it are trained again, to the same numbers{kept}"
        ));
        Ok(run)
    }
}

/// An error reading the checkpoint `path`: damage when the file has no checksum (written before
/// checksums) and cannot be parsed, else the component's error.
fn persist_err(path: &Path, checksummed: bool, source: PersistError) -> RunnerError {
    match source {
        PersistError::Io(_) | PersistError::Format { .. } if !checksummed => {
            RunnerError::Damaged(DamagedFile::new(path, Damage::Unverified(source.to_string())))
        }
        source => RunnerError::Persist(format!("reading {}", path.display()), source),
    }
}

/// Opens a checkpoint, verifies it, and reads its header and metadata.
fn read_meta(path: &Path) -> Result<(VerifiedFile, Meta), RunnerError> {
    let mut r = rl_core::io::open_verified(path).map_err(|e| match e {
        VerifyError::Damaged(d) => RunnerError::Damaged(d),
        VerifyError::Io { path, source } => RunnerError::io(path, source),
        e => RunnerError::io(path, std::io::Error::other(e)),
    })?;
    let checksummed = r.checksummed();
    let perr = |source| persist_err(path, checksummed, source);
    let mut head = [0u8; 12];
    r.read_exact(&mut head).map_err(|e| perr(e.into()))?;
    if &head[..8] != TAG {
        let detail = format!(
            "it starts with {:?}, not a run checkpoint's {:?}",
            String::from_utf8_lossy(&head[..8]),
            String::from_utf8_lossy(TAG)
        );
        return Err(match checksummed {
            false => RunnerError::Damaged(DamagedFile::new(path, Damage::Header(detail))),
            true => perr(PersistError::Format { what: "run checkpoint", detail }),
        });
    }
    let version = u32::from_le_bytes([head[8], head[9], head[10], head[11]]);
    if version != VERSION {
        let detail = format!("format version {version}, expected {VERSION}");
        return Err(RunnerError::Persist(
            format!("reading {}", path.display()),
            PersistError::Format { what: "run checkpoint", detail },
        ));
    }
    let meta: Meta = read_value(&mut r, "run checkpoint").map_err(perr)?;
    Ok((r, meta))
}

/// The training step a run's checkpoint holds (its header and metadata only are read, after the
/// file is verified). For the newest checkpoint (`checkpoint.bin`), when it is damaged or missing,
/// that of the previous one, which a resume would continue from.
///
/// # Errors
/// A missing, foreign or malformed checkpoint; [`RunnerError::Damaged`] when it is damaged (and so
/// is the previous one).
pub fn checkpoint_step(path: &Path) -> Result<u64, RunnerError> {
    let prev = path.with_file_name(PREVIOUS_CHECKPOINT);
    match read_meta(path) {
        Ok((_, meta)) => Ok(meta.counters.step),
        Err(e)
            if path.file_name() == Some(CHECKPOINT.as_ref())
                && (matches!(e, RunnerError::Damaged(_)) || !path.exists())
                && prev.is_file() =>
        {
            checkpoint_step(&prev).map_err(|_| e)
        }
        Err(e) => Err(e),
    }
}
