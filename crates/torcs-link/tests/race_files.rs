//! The race files shipped at the repository root (`configs/torcs/`) are the ones this crate tests
//! (`tests/data/`), and each rewrites to every scr_server index.

use std::path::PathBuf;

use torcs_link::{SCR_MAX_INDEX, race_file_for_index, scr_port};

#[test]
fn shipped_race_files_equal_the_test_copies_and_take_every_index() {
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for name in ["race-alpine-1.xml", "race-ruudskogen.xml"] {
        let data = std::fs::read_to_string(crate_dir.join("tests/data").join(name)).unwrap();
        let shipped = crate_dir.join("../../configs/torcs").join(name);
        // In the repository the two are the same file content (a published crate has only the copy).
        if let Ok(text) = std::fs::read_to_string(&shipped) {
            assert_eq!(text, data, "{} differs from tests/data/{name}", shipped.display());
        }
        for k in 0..=SCR_MAX_INDEX {
            let out = race_file_for_index(&data, k).unwrap();
            assert_eq!(out.matches(&format!("name=\"idx\" val=\"{k}\"")).count(), 1);
            assert_eq!(out.matches(&format!("name=\"focused idx\" val=\"{k}\"")).count(), 1);
            assert_eq!(out.len(), data.len(), "one digit replaces one digit");
            assert_eq!(scr_port(k), 3001 + k as u16);
        }
    }
}
