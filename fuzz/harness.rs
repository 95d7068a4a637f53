//! The fuzz harnesses: one function per parser, each feeding arbitrary bytes
//! to parvo's public API under small resource limits, then rendering what
//! loaded at a tiny size (so NaN-free but absurd geometry, odd materials and
//! lights reach the renderer too).
//!
//! Shared by the cargo-fuzz targets (`fuzz/fuzz_targets/*.rs`) and by the
//! stable regression test `crates/parvo/tests/fuzz_regressions.rs`, which
//! replays `fuzz/corpus/` and `fuzz/regressions/` through the same code.
//!
//! A harness only returns or panics: an `Err` is the expected answer to bad
//! input; a panic, an abort, a hang or an out-of-memory is a bug.

use parvo::{
    Asset, AssetOptions, ColorSpace, DebugView, Image, LoadOptions, MipOptions, MipPyramid,
    PixelFormat, RenderLimits, RenderOptions, Scene, SceneLimits, StageOptions, TexelData,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Limits of every harness: small enough that one input costs milliseconds.
const MAX_BYTES: u64 = 4 << 20;
/// The largest rendered side and spp.
const RENDER_SIDE: u32 = 24;
const RENDER_SPP: u32 = 2;

/// A fresh folder for one input, holding a 2x2 RGBA texture `t.png` and a
/// one-triangle mesh `m.obj` that inputs may reference; removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Scratch {
        static N: AtomicU64 = AtomicU64::new(0);
        let dir = std::env::temp_dir().join(format!(
            "parvo-fuzz-{}-{tag}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("a temporary folder");
        let texels = vec![
            255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 0, 255, 255, 255, 255,
        ];
        Image::new(2, 2, 4, ColorSpace::Srgb, TexelData::U8(texels))
            .and_then(|t| t.save(&dir.join("t.png")))
            .expect("the scratch texture");
        std::fs::write(
            dir.join("m.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
        )
        .expect("the scratch mesh");
        Scratch(dir)
    }

    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, bytes).expect("a scratch file");
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `data` split at its first NUL byte: (before, after); no NUL = (all, empty).
fn split_nul(data: &[u8]) -> (&[u8], &[u8]) {
    match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[]),
    }
}

/// Renders `scene` at most [`RENDER_SIDE`] pixels a side and [`RENDER_SPP`]
/// samples, with a debug view and a pixel format picked by `pick`. An error
/// is fine; a panic is not.
fn render_small(mut scene: Scene, pick: usize) {
    scene.image.width = scene.image.width.clamp(1, RENDER_SIDE);
    scene.image.height = scene.image.height.clamp(1, RENDER_SIDE);
    scene.image.spp = scene.image.spp.clamp(1, RENDER_SPP);
    let options = RenderOptions {
        debug: DebugView::ALL[pick % DebugView::ALL.len()],
        format: if (pick / DebugView::ALL.len()) & 1 == 0 {
            PixelFormat::U8
        } else {
            PixelFormat::F32
        },
        limits: RenderLimits {
            max_side: RENDER_SIDE,
            max_spp: RENDER_SPP,
            max_bytes: MAX_BYTES,
        },
        progress: None,
    };
    if let Ok(r) = parvo::render(&scene, &options) {
        assert_eq!(
            (r.image.width(), r.image.height()),
            (scene.image.width, scene.image.height)
        );
    }
}

fn asset_options() -> AssetOptions {
    AssetOptions {
        max_file_bytes: MAX_BYTES,
        max_texture_bytes: MAX_BYTES,
        max_triangles: 100_000,
        ..AssetOptions::default()
    }
}

/// Loads a model file and renders it on stage.
fn load_and_stage(path: &Path, pick: usize) {
    if let Ok(asset) = Asset::load(path, &asset_options()) {
        let stage = StageOptions {
            width: 16,
            height: 12,
            ..StageOptions::default()
        };
        render_small(asset.stage(&stage), pick);
    }
}

/// The scene TOML loader ([`Scene::from_toml`]), with `t.png` and `m.obj`
/// beside the scene, then a tiny render of what loaded.
pub fn scene_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let dir = Scratch::new("scene");
    let limits = SceneLimits {
        max_texture_bytes: MAX_BYTES,
        max_tessellation: 64,
        max_pattern_size: 64,
        max_displaced_triangles: 20_000,
        // Sizes and spp are checked at load as they are, then clamped to render.
        ..SceneLimits::default()
    };
    if let Ok(scene) = Scene::from_toml(text, &dir.0.join("fuzz.toml"), &dir.0, &limits) {
        render_small(scene, data.len());
    }
}

/// The OBJ loader: the bytes before the first NUL are `model.obj`, those
/// after it `m.mtl` (seeds say `mtllib m.mtl`); `t.png` is beside them.
/// The OBJ also goes through the scene's inline `mesh.file` path.
pub fn obj(data: &[u8]) {
    let (obj, mtl) = split_nul(data);
    let dir = Scratch::new("obj");
    let path = dir.write("model.obj", obj);
    dir.write("m.mtl", mtl);
    load_and_stage(&path, data.len());
    let scene = "[materials.m]\n[[objects]]\nmaterial = \"m\"\nmesh = { file = \"model.obj\" }\n";
    let limits = SceneLimits::default();
    if let Ok(s) = Scene::from_toml(scene, &dir.0.join("obj.toml"), &dir.0, &limits) {
        render_small(s, data.len() + 1);
    }
}

/// The glTF loader: bytes starting with the GLB magic are `model.glb`;
/// otherwise the bytes before the first NUL are `model.gltf` and those after
/// it `b.bin` (seeds reference `b.bin` and `t.png`).
pub fn gltf(data: &[u8]) {
    let dir = Scratch::new("gltf");
    let path = if data.starts_with(b"glTF") {
        dir.write("model.glb", data)
    } else {
        let (json, bin) = split_nul(data);
        dir.write("b.bin", bin);
        dir.write("model.gltf", json)
    };
    load_and_stage(&path, data.len());
}

/// Image decoding from memory ([`Image::decode`]: PNG, JPEG, EXR, HDR), then
/// a pyramid of what decoded when it is small.
pub fn image(data: &[u8]) {
    let options = LoadOptions {
        color_space: None,
        max_bytes: MAX_BYTES,
    };
    if let Ok(img) = Image::decode(data, Path::new("fuzz-input"), &options) {
        assert!(img.width() >= 1 && img.height() >= 1);
        if img.width() as u64 * img.height() as u64 <= 1 << 16 {
            let p = MipPyramid::build(img, &MipOptions::default())
                .expect("a pyramid of a decoded image");
            assert!(p.level_count() >= 1);
        }
    }
}
