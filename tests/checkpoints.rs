//! Checkpoints and saved models verified when read, on quick-2d with the real crates: a damaged
//! newest checkpoint is reported and the run resumes from the previous one, to the numbers of an
//! uninterrupted run; with no undamaged checkpoint left the error names the files, the damage and
//! what to do; checkpoints written before checksums still resume; damaged models are refused.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use runner::experiment::{execute_run, plans, prepare};
use runner::metrics::Model;
use runner::{
    CHECKPOINT, DAMAGED_CHECKPOINT, Experiment, Overrides, PREVIOUS_CHECKPOINT, Registry, RunOptions,
    RunStatus, config,
};

use crate::{run, run_dirs, tmp, valid, without_wall};

/// quick-2d with one seed: 600 steps, records every 200 (checkpoints at 200 and 400 before a stop
/// at 450).
fn quick(out: &Path) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/quick-2d.toml");
    let o = Overrides { seeds: Some(1), steps: Some(600), out: Some(out.into()) };
    let mut exp = config::load(&path, &o, &Registry::default()).unwrap().experiment().clone();
    exp.eval.every = 200;
    exp.eval.episodes = 2;
    exp.eval.generalization_episodes = 1;
    exp
}

/// Resumes (or starts) every run of `exp`, one after another, stopping at `stop_at`: each run's
/// status or error text, and the notes the runs gave.
fn resume_noting(exp: &Experiment, stop_at: Option<u64>) -> (Vec<Result<RunStatus, String>>, Vec<String>) {
    let v = valid(exp);
    prepare(&v).unwrap();
    let stop = AtomicBool::new(false);
    let opts = RunOptions { jobs: 1, resume: true, stop: &stop, stop_at, progress: false };
    let notes = RefCell::new(Vec::new());
    let note = |t: &str| notes.borrow_mut().push(t.to_string());
    let results = plans(exp)
        .into_iter()
        .map(|p| execute_run(&v, p, 0, &opts, &|_| {}, &note).map_err(|e| e.to_string()))
        .collect();
    (results, notes.into_inner())
}

fn edit(path: &Path, f: impl FnOnce(&mut Vec<u8>)) {
    let mut b = std::fs::read(path).unwrap();
    f(&mut b);
    std::fs::write(path, b).unwrap();
}

fn flip_middle(b: &mut [u8]) {
    let mid = b.len() / 2;
    b[mid] ^= 0x08;
}

/// The checkpoint as the code before checksums wrote it: the bytes after the checksum header
/// (which the checksum header was put in front of, unchanged).
fn strip_checksum(b: &mut Vec<u8>) {
    assert_eq!(&b[..8], b"ARTPCRC\0");
    b.drain(..rl_core::io::VERIFIED_HEADER_LEN as usize);
    assert_eq!(&b[..8], b"ARTPRUN\0");
}

fn assert_same_results(a: &Experiment, b: &Experiment) {
    for (da, db) in run_dirs(a).into_iter().zip(run_dirs(b)) {
        assert_eq!(
            without_wall(&da.join("metrics.csv")),
            without_wall(&db.join("metrics.csv")),
            "{}",
            db.display()
        );
        assert_eq!(
            std::fs::read(da.join("generalization.csv")).unwrap(),
            std::fs::read(db.join("generalization.csv")).unwrap(),
            "{}",
            db.display()
        );
        for name in [CHECKPOINT, PREVIOUS_CHECKPOINT, DAMAGED_CHECKPOINT] {
            assert!(!db.join(name).exists(), "a finished run keeps no {name}");
        }
    }
}

/// The run directories of `exp`, DDPG, FARTDDPG and curiosity-FARTDDPG.
fn three(exp: &Experiment) -> [PathBuf; 3] {
    run_dirs(exp).try_into().unwrap()
}

#[test]
fn a_damaged_newest_checkpoint_resumes_from_the_previous_one_to_the_same_numbers() {
    let (a, b, c) = (tmp("ck-whole"), tmp("ck-damaged"), tmp("ck-missing"));
    let whole = quick(&a);
    run(&whole, false, None);

    // Stopped at 450: checkpoint.bin at 450, checkpoint.prev.bin the record at 400.
    let part = quick(&b);
    assert!(run(&part, false, Some(450)).iter().all(|s| *s == RunStatus::Interrupted));
    let [ddpg, fart, curious] = three(&part);
    for d in [&ddpg, &fart, &curious] {
        assert_eq!(runner::checkpoint_step(&d.join(CHECKPOINT)).unwrap(), 450);
        assert_eq!(runner::checkpoint_step(&d.join(PREVIOUS_CHECKPOINT)).unwrap(), 400);
    }
    edit(&ddpg.join(CHECKPOINT), |b| b.truncate(b.len() / 2));
    edit(&fart.join(CHECKPOINT), |b| flip_middle(b));
    edit(&curious.join(CHECKPOINT), |b| b[16..20].fill(0));
    // `status` gives the step the run will resume from.
    assert_eq!(runner::checkpoint_step(&ddpg.join(CHECKPOINT)).unwrap(), 400);
    let (results, notes) = resume_noting(&part, None);
    assert!(results.iter().all(|r| *r == Ok(RunStatus::Finished)), "{results:?}");
    assert_eq!(notes.len(), 3, "{notes:#?}");
    for (note, dir, what) in [
        (&notes[0], &ddpg, "damaged: truncated: "),
        (&notes[1], &fart, "damaged: checksum mismatch: CRC-32 "),
        (&notes[2], &curious, "damaged: bad header: the header's own checksum does not match"),
    ] {
        assert!(note.starts_with(&format!("{}: {what}", dir.join(CHECKPOINT).display())), "{note}");
        assert!(
            note.contains(
                "; resuming from the checkpoint before it, checkpoint.prev.bin (step 400): the steps after it \
                 are trained again, to the same numbers; the damaged file is kept as checkpoint.damaged.bin"
            ),
            "{note}"
        );
    }
    assert_same_results(&whole, &part);

    // The newest missing (a crash between the two renames of a write): the previous one is used.
    // A checkpoint written before checksums resumes as before. After a recovery, the next
    // checkpoint keeps the good previous one, not the damaged file.
    let part = quick(&c);
    assert!(run(&part, false, Some(450)).iter().all(|s| *s == RunStatus::Interrupted));
    let [ddpg, fart, curious] = three(&part);
    std::fs::remove_file(ddpg.join(CHECKPOINT)).unwrap();
    edit(&fart.join(CHECKPOINT), strip_checksum);
    std::fs::remove_file(fart.join(PREVIOUS_CHECKPOINT)).unwrap();
    edit(&curious.join(CHECKPOINT), |b| flip_middle(b));
    let (results, notes) = resume_noting(&part, Some(550));
    assert!(results.iter().all(|r| *r == Ok(RunStatus::Interrupted)), "{results:?}");
    assert_eq!(notes.len(), 2, "{notes:#?}");
    let missing =
        format!("{} is missing; resuming from the checkpoint before it", ddpg.join(CHECKPOINT).display());
    assert!(notes[0].starts_with(&missing) && notes[0].contains("(step 400)"), "{}", notes[0]);
    assert!(!notes[0].contains("kept as"), "{}", notes[0]);
    assert!(
        notes[1].contains("damaged: checksum mismatch") && notes[1].contains("(step 400)"),
        "{}",
        notes[1]
    );
    assert!(curious.join(DAMAGED_CHECKPOINT).exists());
    assert_eq!(runner::checkpoint_step(&curious.join(CHECKPOINT)).unwrap(), 550);
    assert_eq!(runner::checkpoint_step(&curious.join(PREVIOUS_CHECKPOINT)).unwrap(), 400);
    let (results, notes) = resume_noting(&part, None);
    assert!(results.iter().all(|r| *r == Ok(RunStatus::Finished)), "{results:?}");
    assert!(notes.is_empty(), "{notes:#?}");
    assert_same_results(&whole, &part);
    for d in [&a, &b, &c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn no_undamaged_checkpoint_left_is_an_error_that_names_the_files_and_what_to_do() {
    let out = tmp("ck-none");
    let exp = quick(&out);
    assert!(run(&exp, false, Some(450)).iter().all(|s| *s == RunStatus::Interrupted));
    let [ddpg, fart, curious] = three(&exp);
    // Both damaged.
    edit(&ddpg.join(CHECKPOINT), |b| b.truncate(1000));
    edit(&ddpg.join(PREVIOUS_CHECKPOINT), |b| flip_middle(b));
    // The newest missing, the previous one damaged.
    std::fs::remove_file(fart.join(CHECKPOINT)).unwrap();
    edit(&fart.join(PREVIOUS_CHECKPOINT), |b| b[16..20].fill(0));
    // A checkpoint written before checksums, truncated (the message of the issue, now with the
    // damage and a way out), and no previous one.
    edit(&curious.join(CHECKPOINT), |b| {
        strip_checksum(b);
        b.truncate(b.len() - 100);
    });
    std::fs::remove_file(curious.join(PREVIOUS_CHECKPOINT)).unwrap();
    let before: Vec<Vec<String>> = [&ddpg, &fart, &curious]
        .iter()
        .map(|d| {
            let mut v: Vec<String> = std::fs::read_dir(d)
                .unwrap()
                .map(|e| e.unwrap().file_name().into_string().unwrap())
                .collect();
            v.sort();
            v
        })
        .collect();
    let (results, notes) = resume_noting(&exp, None);
    assert!(notes.is_empty(), "{notes:#?}");
    let errs: Vec<String> = results.into_iter().map(|r| r.unwrap_err()).collect();
    let start_over =
        |d: &Path| format!("delete the run directory {} to train this run again from the start", d.display());
    let e = &errs[0];
    assert!(
        e.starts_with(&format!("{}: damaged: truncated: 1000 bytes, of ", ddpg.join(CHECKPOINT).display())),
        "{e}"
    );
    assert!(
        e.contains(&format!(
            "; the checkpoint before it, {}, is damaged too (checksum mismatch: CRC-32 ",
            ddpg.join(PREVIOUS_CHECKPOINT).display()
        )),
        "{e}"
    );
    assert!(e.ends_with(&start_over(&ddpg)), "{e}");
    let e = &errs[1];
    assert!(
        e.starts_with(&format!(
            "{}: damaged: bad header: the header's own checksum does not match; the newest checkpoint {} is \
             missing, so no undamaged checkpoint is left: ",
            fart.join(PREVIOUS_CHECKPOINT).display(),
            fart.join(CHECKPOINT).display()
        )),
        "{e}"
    );
    assert!(e.ends_with(&start_over(&fart)), "{e}");
    let e = &errs[2];
    assert!(
        e.starts_with(&format!(
            "{}: damaged: unreadable (i/o: failed to fill whole buffer); it was written before checksums, so \
             the damage cannot be located; there is no earlier checkpoint to resume from: ",
            curious.join(CHECKPOINT).display()
        )),
        "{e}"
    );
    assert!(e.ends_with(&start_over(&curious)), "{e}");
    // Nothing was deleted, moved or trained over; the error is kept beside the run (for `status`).
    for (d, was) in [&ddpg, &fart, &curious].iter().zip(&before) {
        let mut now: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        now.retain(|f| f != runner::experiment::ERROR_FILE);
        now.sort();
        assert_eq!(&now, was, "{}", d.display());
        let kept = std::fs::read_to_string(d.join(runner::experiment::ERROR_FILE)).unwrap();
        assert!(kept.contains("damaged") && kept.contains(&start_over(d)), "{kept}");
    }
    // status reports the damage instead of a step.
    let e = runner::checkpoint_step(&ddpg.join(CHECKPOINT)).unwrap_err().to_string();
    assert!(e.contains("damaged: truncated"), "{e}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn damaged_saved_models_are_refused_and_old_ones_still_load() {
    let out = tmp("ck-models");
    let mut exp = quick(&out);
    exp.arms.retain(|a| a.name == "FARTDDPG");
    run(&exp, false, None);
    let dir = run_dirs(&exp).remove(0);
    let reg = Registry::default();
    let eval = |model| {
        runner::evaluate::eval_run(&dir, model, Some("generalization:3"), Some(1), &reg)
            .map(|v| v[0].1[0].reward)
            .map_err(|e| e.to_string())
    };
    let best = eval(Model::Best).unwrap();
    eval(Model::Final).unwrap();
    // Saved with checksums: clusterer.bin inside, the agent's files beside.
    assert_eq!(&std::fs::read(dir.join("best/clusterer.bin")).unwrap()[..8], b"ARTPCRC\0");
    assert!(dir.join("best/agent/model.safetensors.crc32").is_file());
    let cl = dir.join("best/clusterer.bin");
    let good = std::fs::read(&cl).unwrap();
    edit(&cl, |b| flip_middle(b));
    let e = eval(Model::Best).unwrap_err();
    assert!(e.starts_with(&format!("{}: damaged: checksum mismatch", cl.display())), "{e}");
    assert!(e.contains("this model cannot be used: delete the run directory that holds it"), "{e}");
    // Saved before checksums: read as it is.
    std::fs::write(&cl, &good[rl_core::io::VERIFIED_HEADER_LEN as usize..]).unwrap();
    assert_eq!(eval(Model::Best).unwrap(), best);
    let w = dir.join("final/agent/model.safetensors");
    edit(&w, |b| b.truncate(b.len() - 4));
    let e = eval(Model::Final).unwrap_err();
    assert!(e.contains(&format!("{}: damaged: truncated", w.display())), "{e}");
    assert!(e.contains("this model cannot be used"), "{e}");
    std::fs::remove_file(rl_core::io::checksum_path(&w)).unwrap();
    let e = eval(Model::Final).unwrap_err();
    assert!(!e.contains("damaged"), "without its checksum the file is parsed, and refused: {e}");
    // A model whose agent files were saved before checksums loads as before.
    let w = dir.join("best/agent/model.safetensors");
    std::fs::remove_file(rl_core::io::checksum_path(&w)).unwrap();
    std::fs::remove_file(rl_core::io::checksum_path(&dir.join("best/agent/model.json"))).unwrap();
    assert_eq!(eval(Model::Best).unwrap(), best);
    std::fs::remove_dir_all(&out).unwrap();
}
