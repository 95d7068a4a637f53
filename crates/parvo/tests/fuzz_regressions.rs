//! The fuzz harnesses on stable: every seed of `fuzz/corpus/<target>/` and
//! every kept crasher of `fuzz/regressions/<target>/` goes through the same
//! code as the cargo-fuzz targets (`fuzz/harness.rs`). A panic here is a
//! regression of a bug the fuzzer once found (see docs/robustness.md).

#[path = "../../../fuzz/harness.rs"]
mod harness;

use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// Runs `f` on every file of corpus/`target` and regressions/`target`;
/// returns (seeds, crashers).
fn replay(target: &str, f: fn(&[u8])) -> (usize, usize) {
    let mut counts = [0usize; 2];
    let mut panicked = Vec::new();
    for (k, kind) in ["corpus", "regressions"].iter().enumerate() {
        let dir = fuzz_dir().join(kind).join(target);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
        files.sort();
        for p in files.iter().filter(|p| p.is_file()) {
            let data = std::fs::read(p).unwrap();
            if std::panic::catch_unwind(|| f(&data)).is_err() {
                panicked.push(p.display().to_string());
            }
            counts[k] += 1;
        }
    }
    assert!(
        panicked.is_empty(),
        "{target}: these inputs panicked (messages above): {panicked:#?}"
    );
    (counts[0], counts[1])
}

#[test]
fn scene_toml_seeds_and_crashers() {
    let (seeds, _) = replay("scene_toml", harness::scene_toml);
    assert!(seeds >= 20, "{seeds} scene seeds");
}

#[test]
fn obj_seeds_and_crashers() {
    let (seeds, _) = replay("obj", harness::obj);
    assert!(seeds >= 5, "{seeds} OBJ seeds");
}

#[test]
fn gltf_seeds_and_crashers() {
    let (seeds, _) = replay("gltf", harness::gltf);
    assert!(seeds >= 3, "{seeds} glTF seeds");
}

#[test]
fn image_seeds_and_crashers() {
    let (seeds, _) = replay("image", harness::image);
    assert!(seeds >= 6, "{seeds} image seeds");
}
