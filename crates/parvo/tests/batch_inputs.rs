//! The files a batch reads (`Jobs::input_files`: models, scenes and the
//! textures, MTL libraries and glTF buffers they name) and jobs expanded
//! over a copy of them under another root (`Jobs::from_toml_under`, what
//! a Ray worker does with the files the driver shipped): the same tasks
//! and the same pixels with the original files gone.

mod common;

use common::fixtures;
use common::shared::shared_assets;
use parvo::{render_task, InputCache, Jobs, RenderOptions, TexelData};
use std::path::{Component, Path, PathBuf};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("parvo-batch-inputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A glTF triangle whose buffer and texture are files beside it (names
/// with spaces, percent-encoded in the URIs).
fn external_gltf(dir: &Path) -> PathBuf {
    let mut bin = Vec::new();
    for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 1.] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    fixtures::write_file(dir, "tri data.bin", bin);
    fixtures::write_file(dir, "tex ture.png", fixtures::png(&fixtures::atlas(8)));
    fixtures::write_file(
        dir,
        "tri.gltf",
        r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
"meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
"materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
"textures": [{"source": 0}], "images": [{"uri": "tex%20ture.png"}],
"accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}],
"bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
"buffers": [{"byteLength": 60, "uri": "tri%20data.bin"}]}"#,
    )
}

/// In `dir`: a textured scene (the repository's phong_spheres and its
/// texture), a Meshlab-style OBJ (MTL `./cube.obj.mtl`, texture `cube
/// uv.jpg`), the glTF above, and `jobs/jobs.toml` naming them through `..`
/// (the scene twice).
fn write_inputs(dir: &Path) -> PathBuf {
    let bench = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bench");
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    for f in ["phong_spheres.toml", "phong_spheres_texture_512.png"] {
        std::fs::copy(bench.join(f), dir.join("scenes").join(f)).unwrap();
    }
    fixtures::textured_cube_obj(&dir.join("obj"));
    external_gltf(&dir.join("gltf"));
    fixtures::write_file(
        &dir.join("jobs"),
        "jobs.toml",
        r#"[defaults]
width = 32
height = 24

[[render]]
scene = "../scenes/phong_spheres.toml"

[[render]]
scene = "./../scenes/phong_spheres.toml"
name = "again"
tiles = 2

[[render]]
model = "../obj/cube.obj"
views = ["front", "30,20"]

[[render]]
model = "../gltf/tri.gltf"
"#,
    )
}

/// Every task's 8-bit samples.
fn render_all(jobs: &Jobs) -> Vec<Vec<u8>> {
    let cache = InputCache::new();
    jobs.tasks
        .iter()
        .map(|t| {
            let r = render_task(t, &cache, &RenderOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", t.id));
            match r.rendered.image.into_data() {
                TexelData::U8(d) => d,
                _ => panic!("{}: not 8-bit", t.id),
            }
        })
        .collect()
}

#[test]
fn input_files_list_textures_mtl_libraries_and_gltf_buffers() {
    let dir = temp("list");
    let jobs = Jobs::load(&write_inputs(&dir)).unwrap();
    let files = jobs.input_files();
    let expected: Vec<PathBuf> = [
        "gltf/tex ture.png",
        "gltf/tri data.bin",
        "gltf/tri.gltf",
        "obj/cube uv.jpg",
        "obj/cube.obj",
        "obj/cube.obj.mtl",
        "scenes/phong_spheres.toml",
        "scenes/phong_spheres_texture_512.png",
    ]
    .iter()
    .map(|f| parvo::absolute_normal(&dir.join(f)))
    .collect();
    assert_eq!(files, expected);
}

#[test]
fn an_input_that_fails_to_load_lists_itself() {
    let dir = temp("failed");
    fixtures::write_file(&dir, "empty.obj", "# nothing but a comment\n");
    fixtures::write_file(
        &dir,
        "bad.toml",
        "[image]\nwidth = 8\nheight = 8\n[textures.t]\nfile = \"gone.png\"\n",
    );
    let jobs_path = fixtures::write_file(
        &dir,
        "jobs.toml",
        "[[render]]\nmodel = \"empty.obj\"\n[[render]]\nscene = \"bad.toml\"\n",
    );
    let jobs = Jobs::load(&jobs_path).unwrap();
    assert_eq!(
        jobs.input_files(),
        [dir.join("bad.toml"), dir.join("empty.obj")]
    );
}

#[test]
fn jobs_under_a_root_read_only_the_copies_and_render_the_same() {
    let dir = temp("orig");
    let jobs_path = write_inputs(&dir);
    let text = std::fs::read_to_string(&jobs_path).unwrap();
    let jobs = Jobs::load(&jobs_path).unwrap();
    let before = render_all(&jobs);
    // The copies, as a worker lays them out: ROOT/absolute/path.
    let root = temp("root");
    for f in jobs.input_files() {
        let mut to = root.clone();
        to.extend(f.components().filter(|c| matches!(c, Component::Normal(_))));
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(&f, &to).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
    // The jobs' folder, which the `..` of their inputs goes through.
    let base = dir.join("jobs");
    std::fs::create_dir_all(root.join(base.strip_prefix("/").unwrap())).unwrap();
    let under = Jobs::from_toml_under(&text, &jobs_path, &base, &root).unwrap();
    assert_eq!(under.tasks.len(), jobs.tasks.len());
    for (a, b) in jobs.tasks.iter().zip(&under.tasks) {
        assert_eq!((&a.id, &a.output, a.band), (&b.id, &b.output, b.band));
        assert!(
            b.input_path.starts_with(&root),
            "{}",
            b.input_path.display()
        );
    }
    assert_eq!(
        render_all(&under),
        before,
        "the same pixels from the copies"
    );
    // Under a root without the copies, the inputs are missing.
    let empty = temp("empty");
    let e = Jobs::from_toml_under(&text, &jobs_path, &base, &empty)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("jobs.toml:line 6") && e.contains("no such file"),
        "{e}"
    );
}

#[test]
fn a_shared_obj_brings_its_mtl_and_texture() {
    let Some(assets) = shared_assets("the fixture OBJ of input_files_list_... covers it") else {
        return;
    };
    let dir = temp("shared");
    let obj = assets.join("obj/capsule.obj");
    let jobs_path = fixtures::write_file(
        &dir,
        "jobs.toml",
        format!("[[render]]\nmodel = {:?}\n", obj.display().to_string()),
    );
    let files = Jobs::load(&jobs_path).unwrap().input_files();
    let obj_dir = parvo::absolute_normal(&assets.join("obj"));
    assert_eq!(
        files,
        ["capsule.mtl", "capsule.obj", "capsule0.jpg"].map(|f| obj_dir.join(f))
    );
}
