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
    replay_from(&[target], f)
}

/// Runs `f` on every file of corpus/`t` and regressions/`t` for each `t` of
/// `targets` (a parse-only target also replays its render target's seeds
/// and crashers); returns (seeds, crashers).
fn replay_from(targets: &[&str], f: fn(&[u8])) -> (usize, usize) {
    let mut counts = [0usize; 2];
    let mut panicked = Vec::new();
    for target in targets {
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
    }
    assert!(
        panicked.is_empty(),
        "{targets:?}: these inputs panicked (messages above): {panicked:#?}"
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

// The parse-only targets.

#[test]
fn scene_parse_seeds_and_crashers() {
    let (seeds, _) = replay_from(&["scene_parse", "scene_toml"], harness::scene_parse);
    assert!(seeds >= 20, "{seeds} scene seeds");
}

#[test]
fn obj_parse_seeds_and_crashers() {
    let (seeds, _) = replay_from(&["obj_parse", "obj"], harness::obj_parse);
    assert!(seeds >= 5, "{seeds} OBJ seeds");
}

#[test]
fn mtl_parse_seeds_and_crashers() {
    let (seeds, _) = replay("mtl_parse", harness::mtl_parse);
    assert!(seeds >= 3, "{seeds} MTL seeds");
}

#[test]
fn gltf_parse_seeds_and_crashers() {
    let (seeds, _) = replay_from(&["gltf_parse", "gltf"], harness::gltf_parse);
    assert!(seeds >= 3, "{seeds} glTF seeds");
}

#[test]
fn image_decode_seeds_and_crashers() {
    let (seeds, _) = replay("image_decode", harness::image_decode);
    assert!(seeds >= 7, "{seeds} image seeds");
}

#[test]
fn image_decode_seeds_decode() {
    // The seeds are real images once the harness puts the signature back:
    // each decodes, so the fuzzer starts inside every decoder.
    let dir = fuzz_dir().join("corpus/image_decode");
    let mut formats = [0usize; 4];
    for e in std::fs::read_dir(&dir).unwrap() {
        let data = std::fs::read(e.unwrap().path()).unwrap();
        let k = data[0] as usize % 4;
        let mut bytes = harness::IMAGE_MAGIC[k].to_vec();
        bytes.extend_from_slice(&data[1..]);
        parvo::Image::decode(&bytes, Path::new("seed"), &parvo::LoadOptions::default()).unwrap();
        formats[k] += 1;
    }
    assert!(
        formats.iter().all(|&n| n >= 1),
        "seeds per format: {formats:?}"
    );
}

#[test]
fn texture_set_seeds_and_crashers() {
    let (seeds, _) = replay("texture_set", harness::texture_set);
    assert!(seeds >= 8, "{seeds} --set seeds");
}
