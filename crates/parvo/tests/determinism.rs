//! Determinism: every scene in `scenes/` renders to byte-identical PNGs with
//! 1, 2 and 3 worker threads (each count in a local rayon pool), and the
//! float output has identical bits.

use parvo::{render, PixelFormat, RenderOptions, Scene, TexelData};
use std::path::{Path, PathBuf};

/// Reduced size of every render: small enough for a few seconds in all,
/// not a multiple of the tile size, so edge tiles are partial.
const WIDTH: u32 = 160;
const HEIGHT: u32 = 90;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// Every `.toml` below `dir`, sorted.
fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

fn render_in_pool(scene: &Scene, threads: usize, format: PixelFormat) -> parvo::Image {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    let options = RenderOptions {
        format,
        ..RenderOptions::default()
    };
    pool.install(|| render(scene, &options))
        .unwrap_or_else(|e| panic!("{}: {e}", scene.path.display()))
        .image
}

fn png_bytes(image: &parvo::Image, dir: &Path, name: &str) -> Vec<u8> {
    let p = dir.join(name);
    image.save(&p).unwrap();
    std::fs::read(&p).unwrap()
}

fn f32_bits(image: &parvo::Image) -> Vec<u32> {
    match image.data() {
        TexelData::F32(d) => d.iter().map(|v| v.to_bits()).collect(),
        _ => panic!("expected float output"),
    }
}

#[test]
fn every_scene_renders_identically_with_1_2_and_3_threads() {
    let root = scenes_dir();
    let mut files = Vec::new();
    toml_files(&root, &mut files);
    let rel: Vec<String> = files
        .iter()
        .map(|p| {
            p.strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/")
        })
        .collect();
    // The walk found what the repository holds (counts as of this test's writing).
    for must in [
        "showcase.toml",
        "bench/phong_spheres.toml",
        "bench/plane_grazing.toml",
        "procedural/wood.toml",
        "procedural/mesh_capsule.toml",
        "modes/displacement.toml",
        "modes/alpha.toml",
    ] {
        assert!(rel.iter().any(|r| r == must), "{must} not found in {rel:?}");
    }
    let count = |prefix: &str| rel.iter().filter(|r| r.starts_with(prefix)).count();
    assert!(count("bench/") >= 2, "{rel:?}");
    assert!(count("procedural/") >= 6, "{rel:?}");
    assert!(count("modes/") >= 9, "{rel:?}");

    let tmp = std::env::temp_dir().join(format!("parvo-determinism-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut differing = Vec::new();
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets");
    for (path, name) in files.iter().zip(&rel) {
        // A scene on the team's shared models cannot load on a bare clone.
        let text = std::fs::read_to_string(path).unwrap();
        if text.contains("shared/assets") && !shared.is_dir() {
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr().lock(),
                "skipped {name} in the determinism test: it reads ../shared/assets, not found (a bare clone)"
            );
            continue;
        }
        let mut scene = Scene::load(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        scene.image.width = WIDTH;
        scene.image.height = HEIGHT;
        let tag = name.replace('/', "_");
        let one = render_in_pool(&scene, 1, PixelFormat::U8);
        let reference = png_bytes(&one, &tmp, &format!("{tag}-1.png"));
        // A render that is all background would make the comparison weak.
        let TexelData::U8(px) = one.data() else {
            panic!("{name}: expected 8-bit output")
        };
        assert!(
            px.chunks_exact(3).any(|p| p != &px[..3]),
            "{name}: a uniform image"
        );
        for threads in [2, 3] {
            let png = png_bytes(
                &render_in_pool(&scene, threads, PixelFormat::U8),
                &tmp,
                &format!("{tag}-{threads}.png"),
            );
            if png != reference {
                differing.push(format!("{name}: PNG with {threads} threads"));
            }
        }
        let f1 = f32_bits(&render_in_pool(&scene, 1, PixelFormat::F32));
        let f3 = f32_bits(&render_in_pool(&scene, 3, PixelFormat::F32));
        if f1 != f3 {
            differing.push(format!("{name}: float output with 3 threads"));
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    assert!(differing.is_empty(), "not deterministic: {differing:#?}");
}
