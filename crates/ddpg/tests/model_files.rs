//! Model files are verified when read: each is saved with a CRC-32 beside it (`NAME.crc32`), a
//! damaged one is reported (path, what is wrong, what to do) and nothing of it is loaded, and a
//! model saved before checksums still loads.

use std::path::{Path, PathBuf};

use ddpg::{Ddpg, DdpgError, DdpgParams, METADATA_FILE, Td3, Td3Params, WEIGHTS_FILE};
use rl_core::io::{Damage, checksum_path};
use rl_core::rng::stream;
use rl_core::{Agent, Mode};

/// A case: the file, what the error must say, how the file is damaged.
type Case = (&'static str, &'static str, fn(&mut Vec<u8>));

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ddpg-model-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ddpg(seed: u64) -> Ddpg {
    let p = DdpgParams::default().hidden(vec![16, 12]).batch_size(8).replay_capacity(100);
    Ddpg::new(p.check().unwrap(), 3, 2, &mut stream(seed, "init")).unwrap()
}

fn edit(path: &Path, f: impl FnOnce(&mut Vec<u8>)) {
    let mut b = std::fs::read(path).unwrap();
    f(&mut b);
    std::fs::write(path, b).unwrap();
}

fn greedy(ag: &mut dyn Agent) -> Vec<f32> {
    ag.act(&[0.3, 0.1, -0.5], Mode::Greedy, &mut stream(0, "x")).unwrap()
}

#[test]
fn saved_models_carry_a_checksum_beside_each_file() {
    let dir = tmpdir("sums");
    ddpg(1).save_model(&dir).unwrap();
    for name in [WEIGHTS_FILE, METADATA_FILE] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        // `CRC32HEX LENGTH NAME` (the CRC itself is checked in rl-core's tests).
        let line = std::fs::read_to_string(checksum_path(&dir.join(name))).unwrap();
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words.len(), 3, "{line}");
        assert!(words[0].len() == 8 && u32::from_str_radix(words[0], 16).is_ok(), "{line}");
        assert_eq!((words[1], words[2]), (bytes.len().to_string().as_str(), name), "{line}");
    }
    // model.safetensors is still plain safetensors, model.json plain JSON.
    let bytes = std::fs::read(dir.join(WEIGHTS_FILE)).unwrap();
    assert!(safetensors::SafeTensors::deserialize(&bytes).is_ok());
    let _: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(METADATA_FILE)).unwrap()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_damaged_model_file_is_reported_and_nothing_is_loaded() {
    let dir = tmpdir("damaged");
    ddpg(1).save_model(&dir).unwrap();
    let cases: [Case; 4] = [
        (WEIGHTS_FILE, "checksum mismatch", |b| {
            let mid = b.len() / 2;
            b[mid] ^= 0x40;
        }),
        (WEIGHTS_FILE, "truncated", |b| b.truncate(b.len() / 3)),
        (METADATA_FILE, "truncated", |b| b.truncate(10)),
        (METADATA_FILE, "the file is empty", |b| b.clear()),
    ];
    for (name, what, damage) in cases {
        let file = dir.join(name);
        let good = std::fs::read(&file).unwrap();
        edit(&file, damage);
        let mut fresh = ddpg(2);
        let before = greedy(&mut fresh);
        let e = fresh.load_model(&dir).unwrap_err();
        let DdpgError::Damaged(d) = &e else { panic!("{name}: not damage: {e}") };
        assert_eq!(d.path, file);
        let text = e.to_string();
        assert!(text.starts_with(&format!("{}: damaged: ", file.display())), "{text}");
        assert!(text.contains(what), "{name}: {text}");
        assert!(text.contains("this model cannot be used: save it again"), "{text}");
        assert!(text.contains("delete its .crc32"), "{text}");
        // Through the Agent trait too (the runner's path), and the agent is unchanged.
        let e = Agent::load(&mut fresh, &dir).unwrap_err().to_string();
        assert!(e.contains("damaged") && e.contains(name), "{e}");
        assert_eq!(greedy(&mut fresh), before);
        std::fs::write(&file, good).unwrap();
    }
    // A damaged checksum file is damage too.
    std::fs::write(checksum_path(&dir.join(WEIGHTS_FILE)), "zz\n").unwrap();
    let e = ddpg(2).load_model(&dir).unwrap_err();
    assert!(matches!(&e, DdpgError::Damaged(d) if matches!(d.damage, Damage::ChecksumFile(_))), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_model_saved_before_checksums_still_loads() {
    let dir = tmpdir("legacy");
    let mut saved = ddpg(1);
    saved.save_model(&dir).unwrap();
    for name in [WEIGHTS_FILE, METADATA_FILE] {
        std::fs::remove_file(checksum_path(&dir.join(name))).unwrap();
    }
    let mut fresh = ddpg(2);
    fresh.load_model(&dir).unwrap();
    assert_eq!(greedy(&mut fresh), greedy(&mut saved));
    assert_eq!(fresh.critic(), saved.critic());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn td3_models_are_verified_the_same_way() {
    let dir = tmpdir("td3");
    let p = Td3Params::default().hidden(vec![16, 12]).batch_size(8).replay_capacity(100);
    let mk = |seed| Td3::new(p.clone().check().unwrap(), 3, 2, &mut stream(seed, "init")).unwrap();
    let mut saved = mk(1);
    saved.save_model(&dir).unwrap();
    edit(&dir.join(WEIGHTS_FILE), |b| {
        let k = b.len() - 5;
        b[k] = !b[k];
    });
    let mut fresh = mk(2);
    let e = fresh.load_model(&dir).unwrap_err().to_string();
    assert!(e.contains("model.safetensors: damaged: checksum mismatch"), "{e}");
    saved.save_model(&dir).unwrap();
    fresh.load_model(&dir).unwrap();
    assert_eq!(greedy(&mut fresh), greedy(&mut saved));
    std::fs::remove_dir_all(&dir).unwrap();
}
