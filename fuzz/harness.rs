//! The fuzz harnesses: one function per parser, each feeding arbitrary bytes
//! to parvo's public API under small resource limits, then rendering what
//! loaded at a tiny size (so NaN-free but absurd geometry, odd materials and
//! lights reach the renderer too).
//!
//! Shared by the cargo-fuzz targets (`fuzz/fuzz_targets/*.rs`) and by the
//! stable regression test `crates/parvo/tests/fuzz_regressions.rs`, which
//! replays `fuzz/corpus/` and `fuzz/regressions/` through the same code.
//!
//! The parse-only harnesses (`*_parse`, `image_decode`, `texture_set`) stop
//! after loading: no render, so they run at thousands of inputs a second
//! where the render harnesses run at hundreds. Both kinds are kept: the
//! parse-only ones for breadth, the render ones for depth.
//!
//! A harness only returns or panics: an `Err` is the expected answer to bad
//! input; a panic, an abort, a hang or an out-of-memory is a bug.

use parvo::{
    Asset, AssetOptions, ColorSpace, DebugView, Image, LoadOptions, MipOptions, MipPyramid,
    PixelFormat, Procedural, RenderLimits, RenderOptions, Scene, SceneLimits, StageOptions,
    TexelData, TextureEvalContext,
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
            // A small A-buffer (512 KiB a thread) within the 4 MiB, peeling
            // deep stacks in more passes.
            max_fragments: 4,
        },
        progress: None,
        cancel: None,
        unclamped_light: false,
        crop: None,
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

// -- Parse-only harnesses ---------------------------------------------------

thread_local! {
    /// One scratch folder per thread for the parse-only harnesses (the files
    /// an input may reference are written once, not for every input).
    static PARSE_DIR: Scratch = Scratch::new("parse");
}

fn parse_limits() -> SceneLimits {
    SceneLimits {
        max_texture_bytes: MAX_BYTES,
        max_tessellation: 64,
        max_pattern_size: 64,
        max_displaced_triangles: 20_000,
        ..SceneLimits::default()
    }
}

/// Loads a model and walks what loaded (counts, bounds, material indices), no render.
fn load_only(path: &Path) {
    if let Ok(asset) = Asset::load(path, &asset_options()) {
        let _ = (asset.vertex_count(), asset.triangle_count(), asset.bounds());
        for part in &asset.parts {
            assert!(part.material < asset.materials.len(), "a part's material");
        }
    }
}

/// The scene TOML loader without rendering: parse, validate and resolve
/// (materials, textures `t.png`, meshes `m.obj`, tessellation, displacement).
pub fn scene_parse(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    PARSE_DIR.with(|dir| {
        let _ = Scene::from_toml(text, &dir.0.join("fuzz.toml"), &dir.0, &parse_limits());
    });
}

/// The OBJ loaders without rendering: bytes before the first NUL are the
/// OBJ, those after it `p.mtl` (as in [`obj`], but the library is `p.mtl`
/// and `m.mtl` both); through [`Asset::load`] and a scene's `mesh.file`.
pub fn obj_parse(data: &[u8]) {
    let (obj, mtl) = split_nul(data);
    PARSE_DIR.with(|dir| {
        let path = dir.write("parse.obj", obj);
        dir.write("m.mtl", mtl);
        load_only(&path);
        let scene =
            "[materials.m]\n[[objects]]\nmaterial = \"m\"\nmesh = { file = \"parse.obj\" }\n";
        let _ = Scene::from_toml(scene, &dir.0.join("obj.toml"), &dir.0, &parse_limits());
    });
}

/// The MTL parser of the asset loader: the bytes are `lib.mtl`, used by a
/// fixed OBJ whose faces use materials `m` and `n` (with uvs and normals,
/// so texture maps, bump maps and options are resolved; `t.png` is there).
pub fn mtl_parse(data: &[u8]) {
    PARSE_DIR.with(|dir| {
        dir.write("lib.mtl", data);
        let path = dir.0.join("mtl.obj");
        if !path.exists() {
            dir.write(
                "mtl.obj",
                b"mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
                  vt 1 1\nvn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1\nusemtl n\nf 2/2/1 4/4/1 3/3/1\n",
            );
        }
        load_only(&path);
    });
}

/// The glTF loader without rendering: GLB bytes, or JSON, NUL, `b.bin`.
pub fn gltf_parse(data: &[u8]) {
    PARSE_DIR.with(|dir| {
        let path = if data.starts_with(b"glTF") {
            dir.write("parse.glb", data)
        } else {
            let (json, bin) = split_nul(data);
            dir.write("b.bin", bin);
            dir.write("parse.gltf", json)
        };
        load_only(&path);
    });
}

/// The signatures [`image_decode`] puts in front of its input, by format byte.
pub const IMAGE_MAGIC: [&[u8]; 4] = [
    b"\x89PNG\r\n\x1a\n",
    b"\xFF\xD8",
    b"\x76\x2F\x31\x01",
    b"#?RADIANCE\n",
];

/// Our image loader ([`Image::decode`]), one decoder at a time: the first
/// byte picks PNG, JPEG, OpenEXR or Radiance HDR (modulo 4), whose
/// signature is put before the rest, so mutations stay inside that decoder.
/// A decoded image must have the header's size and a sample per channel.
pub fn image_decode(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let mut bytes = IMAGE_MAGIC[pick as usize % 4].to_vec();
    bytes.extend_from_slice(rest);
    let options = LoadOptions {
        color_space: None,
        max_bytes: MAX_BYTES,
    };
    if let Ok(img) = Image::decode(&bytes, Path::new("fuzz-input"), &options) {
        let n = img.width() as usize * img.height() as usize * img.channels() as usize;
        assert_eq!(img.data().len(), n);
    }
}

/// The `--set` parser of `parvo texture` ([`Procedural::from_settings`], the
/// function the CLI calls): the first line is the kind, each further line a
/// `key=value` split at the first `=` and trimmed as the CLI does (a line
/// without `=` ends the input, as the CLI refuses it). What builds gets a
/// seed, maybe `tileable`, and is evaluated at the 4 texel centres of a
/// 2 x 2 bake.
pub fn texture_set(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut lines = text.split('\n');
    let kind = lines.next().unwrap_or("").trim();
    let mut sets = Vec::new();
    for line in lines {
        let Some((k, v)) = line.split_once('=') else {
            return;
        };
        sets.push((k.trim(), v.trim()));
    }
    if let Ok(mut texture) = Procedural::from_settings(kind, &sets) {
        let _ = texture.set_seed(data.len() as u32);
        if data.len() % 2 == 1 {
            let _ = texture.set_tileable();
        }
        for j in 0..2 {
            for i in 0..2 {
                let _ = texture.eval(&TextureEvalContext::texel_centre(i, j, 2));
            }
        }
    }
}
