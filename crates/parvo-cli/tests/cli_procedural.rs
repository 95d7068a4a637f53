//! Every scene of `scenes/procedural/` (solid wood and marble, the lecture's
//! wood, the grazing-plane filtering demonstrations) renders with the built
//! `parvo` binary at a tiny size, and the image is not blank.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The scene files the folder must hold (and no other `.toml`).
const EXPECTED: [&str; 6] = [
    "grazing_noise.toml",
    "grazing_wood.toml",
    "lecture_wood.toml",
    "marble.toml",
    "mesh_capsule.toml",
    "wood.toml",
];

/// Scenes that load a model of the shared assets (`../shared/assets`
/// beside the repository): rendered only where they exist.
const EXTERNAL: [&str; 1] = ["mesh_capsule.toml"];

fn folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/procedural")
}

fn scene_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(folder())
        .expect("scenes/procedural exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn the_folder_holds_the_expected_scenes() {
    let found: BTreeSet<String> = scene_files()
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let expected: BTreeSet<String> = EXPECTED.iter().map(|s| s.to_string()).collect();
    assert_eq!(found, expected);
}

#[test]
fn every_procedural_scene_renders_a_non_blank_image() {
    let files = scene_files();
    assert!(
        files.len() >= EXPECTED.len(),
        "found only {} scenes in {}",
        files.len(),
        folder().display()
    );
    let dir = std::env::temp_dir().join(format!("parvo-cli-procedural-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rendered = 0;
    let shared = common::shared::shared_assets(&format!(
        "{} not rendered, the other scenes are",
        EXTERNAL.join(", ")
    ));
    for scene in &files {
        let name = scene.file_name().unwrap().to_string_lossy().into_owned();
        if shared.is_none() && EXTERNAL.contains(&name.as_str()) {
            continue;
        }
        let out = dir.join(name.replace(".toml", ".png"));
        let o = Command::new(env!("CARGO_BIN_EXE_parvo"))
            .arg("render")
            .arg(scene)
            .arg("-o")
            .arg(&out)
            .args(["--width", "64", "--height", "48", "--threads", "2"])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let img = image::open(&out).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (64, 48), "{name}");

        // Some variance: the standard deviation of the channel values is
        // more than a few 8-bit codes, and there are many distinct colours.
        let values: Vec<f64> = img.pixels().flat_map(|p| p.0).map(f64::from).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64;
        assert!(
            var.sqrt() > 4.0,
            "{name}: standard deviation {}",
            var.sqrt()
        );
        let colours: BTreeSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        assert!(colours.len() > 50, "{name}: {} colours", colours.len());
        // Not mostly background (the top-left pixel is sky in every scene).
        let bg = img.get_pixel(0, 0).0;
        let other = img.pixels().filter(|p| p.0 != bg).count();
        assert!(other * 2 > img.pixels().len(), "{name}: mostly background");
        rendered += 1;
    }
    assert!(
        rendered >= EXPECTED.len() - EXTERNAL.len(),
        "rendered {rendered}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
