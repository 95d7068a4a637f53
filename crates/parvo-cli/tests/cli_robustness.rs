//! The `parvo` binary on broken inputs: every case exits with code 1, never
//! panics, and says which file and what is wrong; outputs are written
//! atomically and never over an input. The broken files are written here,
//! in a temporary folder; the shared bad OBJ files are read where they are.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn parvo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parvo"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "parvo-cli-robustness-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `parvo args...`; returns (exit code, stderr).
fn run(args: &[&dyn AsRef<std::ffi::OsStr>]) -> (i32, String) {
    let mut c = parvo();
    for a in args {
        c.arg(a);
    }
    let o = c.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "parvo {:?} panicked: {stderr}",
        c.get_args().collect::<Vec<_>>()
    );
    (o.status.code().expect("an exit code, not a signal"), stderr)
}

/// Asserts exit code 1 and a message holding every one of `needles`.
#[track_caller]
fn fails(args: &[&dyn AsRef<std::ffi::OsStr>], needles: &[&str]) -> String {
    let (code, stderr) = run(args);
    assert_eq!(code, 1, "expected exit code 1, stderr: {stderr}");
    assert!(
        stderr.starts_with("parvo: error: "),
        "one error line: {stderr}"
    );
    for n in needles {
        assert!(stderr.contains(n), "expected `{n}` in: {stderr}");
    }
    stderr
}

/// A valid `w x h` RGB PNG (a gradient).
fn png_bytes(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb([x as u8, y as u8, 128]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG whose header claims `w x h` RGBA 16-bit, with a tiny IDAT: the size
/// must be refused from the header, before anything is allocated.
fn absurd_png(w: u32, h: u32) -> Vec<u8> {
    let chunk = |t: &[u8], d: &[u8]| {
        let mut c = (d.len() as u32).to_be_bytes().to_vec();
        let mut td = t.to_vec();
        td.extend_from_slice(d);
        c.extend_from_slice(&td);
        c.extend_from_slice(&crc32(&td).to_be_bytes());
        c
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[16, 6, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    out.extend(chunk(b"IHDR", &ihdr));
    // zlib of nothing (a stored empty final block).
    out.extend(chunk(
        b"IDAT",
        &[0x78, 0x01, 0x01, 0x00, 0x00, 0xFF, 0xFF, 0, 0, 0, 1],
    ));
    out.extend(chunk(b"IEND", &[]));
    out
}

/// A scene with one textured plane; `extra` is appended.
fn scene_with_texture(texture: &str, extra: &str) -> String {
    format!(
        "[image]\nwidth = 32\nheight = 24\n\n[textures.t]\nfile = \"{texture}\"\n\n\
         [materials.m]\nlayers = [{{ texture = \"t\", mode = \"modulate\" }}]\n\n\
         [[objects]]\nmaterial = \"m\"\nplane = {{ size = [2.0, 2.0] }}\n\n\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 1.0, 4.0]\n{extra}"
    )
}

/// The folder holds no file but `keep` (no output, no temporary left behind).
#[track_caller]
fn only(dir: &Path, keep: &[&str]) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = keep.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names, want, "files in {}", dir.display());
}

#[test]
fn broken_images_are_refused_with_the_file_and_the_problem() {
    let d = temp_dir("images");
    let good = png_bytes(64, 48);
    let trunc = d.join("trunc.png");
    std::fs::write(&trunc, &good[..good.len() / 2]).unwrap();
    let bad_jpeg = d.join("bad.jpg");
    std::fs::write(
        &bad_jpeg,
        b"\xFF\xD8\xFF\xE0\x00\x10JFIF\x00garbage, not a JPEG",
    )
    .unwrap();
    let empty = d.join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    let text = d.join("notes.png");
    std::fs::write(&text, b"just some text, named .png").unwrap();
    let huge = d.join("huge.png");
    std::fs::write(&huge, absurd_png(60_000, 60_000)).unwrap();
    let zero = d.join("zero.png");
    std::fs::write(&zero, absurd_png(0, 10)).unwrap();
    let out = d.join("out");

    fails(
        &[&"mipmap", &trunc, &"-o", &out],
        &["trunc.png", "cannot decode"],
    );
    fails(
        &[&"mipmap", &bad_jpeg, &"-o", &out],
        &["bad.jpg", "cannot decode"],
    );
    fails(&[&"info", &bad_jpeg], &["bad.jpg", "cannot decode"]);
    fails(&[&"mipmap", &empty, &"-o", &out], &["empty.png"]);
    fails(
        &[&"info", &text],
        &["notes.png", "cannot decode", "PNG signature"],
    );
    let unknown = d.join("notes.dat");
    std::fs::write(&unknown, b"just some text").unwrap();
    fails(&[&"info", &unknown], &["notes.dat", "unknown image format"]);
    fails(
        &[&"normalmap", &trunc, &"-o", &d.join("n.png")],
        &["trunc.png", "cannot decode"],
    );
    fails(
        &[&"compare", &trunc, &trunc],
        &["trunc.png", "cannot decode"],
    );
    // 60000 x 60000 x 4 x 2 bytes: refused from the header, saying how to raise the limit.
    fails(
        &[&"mipmap", &huge, &"-o", &out],
        &["huge.png", "limit", "28800000000 bytes", "--max-bytes"],
    );
    fails(
        &[&"mipmap", &huge, &"-o", &out, &"--max-bytes", &"1000"],
        &["huge.png", "limit of 1000 bytes"],
    );
    fails(
        &[&"normalmap", &huge, &"-o", &d.join("n.png")],
        &["huge.png", "--max-bytes"],
    );
    fails(&[&"compare", &huge, &huge], &["huge.png", "limit"]);
    fails(&[&"mipmap", &zero, &"-o", &out], &["zero.png"]);
    // `info` reads the header only: the absurd size is described, not refused.
    let (code, _) = run(&[&"info", &huge]);
    assert_eq!(code, 0);
    fails(&[&"info", &d.join("missing.png")], &["missing.png"]);
    // No output folder or file was created by the failures.
    only(
        &d,
        &[
            "trunc.png",
            "bad.jpg",
            "empty.png",
            "notes.png",
            "notes.dat",
            "huge.png",
            "zero.png",
        ],
    );
}

#[test]
fn broken_scenes_are_refused_with_the_file_line_and_field() {
    let d = temp_dir("scenes");
    std::fs::write(d.join("t.png"), png_bytes(8, 8)).unwrap();
    let good = scene_with_texture("t.png", "");
    let out = d.join("out.png");
    let case = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // The good scene renders: the cases below differ from it in one place.
    let ok = case("good.toml", &good);
    let (code, stderr) = run(&[&"render", &ok, &"-o", &out]);
    assert_eq!(code, 0, "{stderr}");
    std::fs::remove_file(&out).unwrap();

    let nan = case(
        "nan.toml",
        &good.replace("[0.0, 1.0, 4.0]", "[nan, 1.0, 4.0]"),
    );
    fails(
        &[&"render", &nan, &"-o", &out],
        &["nan.toml", "line 17", "finite number"],
    );
    let inf = case(
        "inf.toml",
        &good.replace("width = 32", "width = 32\nbackground = [inf, 0, 0]"),
    );
    fails(
        &[&"render", &inf, &"-o", &out],
        &["inf.toml", "line 3", "finite number"],
    );
    let spp0 = case(
        "spp0.toml",
        &good.replace("height = 24", "height = 24\nspp = 0"),
    );
    fails(
        &[&"render", &spp0, &"-o", &out],
        &["spp0.toml", "image", "at least 1"],
    );
    let wide = case(
        "wide.toml",
        &good.replace("width = 32", "width = 4000000000"),
    );
    fails(
        &[&"render", &wide, &"-o", &out],
        &[
            "wide.toml: image: ",
            "4000000000x24",
            "limited to 32768",
            "lower --width/--height or [image] width/height",
        ],
    );
    fails(
        &[
            &"render",
            &ok,
            &"-o",
            &out,
            &"--width",
            &"30000",
            &"--height",
            &"30000",
        ],
        &["30000x30000", "frame memory", "lower --width/--height"],
    );
    // Out-of-range option values are usage errors (exit code 2), see
    // cli_messages.rs; the same values in a scene are bad input.
    let many = case(
        "many.toml",
        &good.replace("height = 24", "height = 24\nspp = 100000"),
    );
    fails(
        &[&"render", &many, &"-o", &out],
        &[
            "100000 samples",
            "limited to 4096",
            "lower --spp or [image] spp",
        ],
    );
    let neg = case("neg.toml", &good.replace("width = 32", "width = -5"));
    fails(
        &[&"render", &neg, &"-o", &out],
        &["neg.toml", "line 2", "width"],
    );
    let unknown = case("unknown.toml", &good.replace("width = 32", "widht = 32"));
    fails(
        &[&"render", &unknown, &"-o", &out],
        &["unknown.toml", "line 2", "widht"],
    );
    let tess = case(
        "tess.toml",
        &good.replace(
            "plane = { size = [2.0, 2.0] }",
            "sphere = { radius = 1.0, slices = 1000000 }",
        ),
    );
    fails(
        &[&"render", &tess, &"-o", &out],
        &["objects[0].sphere.slices = 1000000", "limited to 4096"],
    );
    let disp = case(
        "disp.toml",
        &good.replace(
            "[materials.m]\n",
            "[materials.m]\ntessellation = { edge_length = 1.0, max_triangles = 99999999999 }\n",
        ),
    );
    fails(
        &[&"render", &disp, &"-o", &out],
        &[
            "disp.toml: materials.m.tessellation.max_triangles",
            "SceneLimits::max_displaced_triangles",
        ],
    );
    // Displacement: the triangles after tessellation are counted before
    // the mesh is built.
    let fine = case(
        "fine.toml",
        &good.replace(
            "layers = [{ texture = \"t\", mode = \"modulate\" }]",
            "tessellation = { edge_length = 0.01, max_triangles = 1000 }\n\
             layers = [{ texture = \"t\", mode = \"displacement\", factor = 0.1 }]",
        ),
    );
    fails(
        &[&"render", &fine, &"-o", &out],
        &[
            "object `objects[0]`",
            "tessellation.max_triangles = 1000",
            "raise tessellation.edge_length",
        ],
    );
    let pattern = case(
        "pattern.toml",
        &good.replace(
            "file = \"t.png\"",
            "pattern = { kind = \"checker\", size = 1000000 }",
        ),
    );
    fails(
        &[&"render", &pattern, &"-o", &out],
        &[
            "pattern.toml: textures.t.pattern.size = 1000000",
            "SceneLimits::max_pattern_size",
        ],
    );
    // A texture that is a folder, one that is truncated, one that is missing.
    std::fs::create_dir(d.join("folder.png")).unwrap();
    let folder = case("folder.toml", &scene_with_texture("folder.png", ""));
    fails(
        &[&"render", &folder, &"-o", &out],
        &["folder.toml", "textures.t.file", "folder.png"],
    );
    let png = png_bytes(64, 64);
    std::fs::write(d.join("trunc.png"), &png[..png.len() - 40]).unwrap();
    let trunc = case("trunc.toml", &scene_with_texture("trunc.png", ""));
    fails(
        &[&"render", &trunc, &"-o", &out],
        &[
            "trunc.toml",
            "line 5",
            "textures.t.file",
            "trunc.png",
            "cannot decode",
        ],
    );
    std::fs::write(d.join("huge.png"), absurd_png(60_000, 60_000)).unwrap();
    let huge = case("huge.toml", &scene_with_texture("huge.png", ""));
    fails(
        &[&"render", &huge, &"-o", &out],
        &[
            "huge.toml: textures.t",
            "huge.png",
            "limit",
            "--max-texture-mib",
        ],
    );
    let missing = case("missing.toml", &scene_with_texture("nowhere.png", ""));
    fails(
        &[&"render", &missing, &"-o", &out],
        &["missing.toml", "nowhere.png"],
    );
    // Scene files cannot include scene files: one that names itself as a
    // model is refused, not followed.
    let selfref = case(
        "self.toml",
        &format!("{good}\n[[objects]]\nfile = \"self.toml\"\n"),
    );
    fails(
        &[&"render", &selfref, &"-o", &out],
        &["self.toml", "objects[1].file", "not a model file"],
    );
    // Not UTF-8, not TOML, a folder, nothing.
    let binary = d.join("binary.toml");
    std::fs::write(&binary, [0xFFu8, 0xFE, 0x00, 0x80, 0x81]).unwrap();
    fails(
        &[&"render", &binary, &"-o", &out],
        &["binary.toml", "not UTF-8"],
    );
    // A device named as a scene: refused before reading, not read forever.
    if Path::new("/dev/zero").exists() {
        fails(
            &[&"render", &"/dev/zero", &"-o", &out],
            &["/dev/zero", "not a regular file"],
        );
    }
    let garbage = case("garbage.toml", "[[[ this is not toml");
    fails(
        &[&"render", &garbage, &"-o", &out],
        &["garbage.toml", "line 1"],
    );
    fails(&[&"render", &d, &"-o", &out], &[&d.display().to_string()]);
    fails(
        &[&"render", &d.join("none.toml"), &"-o", &out],
        &["none.toml"],
    );
    // No failure left an output or a temporary file.
    assert!(!out.exists());
    assert!(std::fs::read_dir(&d).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".tmp")));
}

/// A tiny glTF (JSON with a data URI) whose POSITION accessor claims
/// `count` vertices of a 3-vertex buffer.
fn gltf_with_count(count: usize, offset: usize) -> String {
    let floats: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let bytes: Vec<u8> = floats.iter().flat_map(|v| v.to_le_bytes()).collect();
    let uri = data_uri(&bytes);
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
  "buffers": [{{"byteLength": 36, "uri": "{uri}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 36}}],
  "accessors": [{{"bufferView": 0, "byteOffset": {offset}, "componentType": 5126, "count": {count}, "type": "VEC3",
                  "min": [0, 0, 0], "max": [1, 1, 0]}}]}}"#
    )
}

/// A glTF whose one POSITION accessor has `count` vertices, no buffer view
/// (zeros) and one sparse value.
fn sparse_gltf(count: usize) -> String {
    // Sparse index 0 (u32), then the value (1, 1, 1) as f32: 16 bytes.
    let mut bytes = 0u32.to_le_bytes().to_vec();
    for v in [1.0f32; 3] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
  "buffers": [{{"byteLength": 16, "uri": "{}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 4}}, {{"buffer": 0, "byteOffset": 4, "byteLength": 12}}],
  "accessors": [{{"componentType": 5126, "count": {count}, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1],
    "sparse": {{"count": 1, "indices": {{"bufferView": 0, "componentType": 5125}}, "values": {{"bufferView": 1}}}}}}]}}"#,
        data_uri(&bytes)
    )
}

/// `bytes` as a base64 data URI.
fn data_uri(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut b64 = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            b64.push(if k <= c.len() {
                A[(n >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    format!("data:application/octet-stream;base64,{b64}")
}

#[test]
fn broken_models_are_refused_with_the_file_and_the_element() {
    let d = temp_dir("models");
    let out = d.join("out.png");
    let case = |name: &str, text: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // The well-formed triangle renders (the broken ones below differ in one number).
    let good = case("good.gltf", gltf_with_count(3, 0).as_bytes());
    let (code, stderr) = run(&[
        &"render",
        &good,
        &"-o",
        &out,
        &"--width",
        &"32",
        &"--height",
        &"32",
    ]);
    assert_eq!(code, 0, "{stderr}");
    std::fs::remove_file(&out).unwrap();
    let oob = case("oob.gltf", gltf_with_count(1000, 0).as_bytes());
    fails(
        &[&"render", &oob, &"-o", &out],
        &["oob.gltf", "accessors[0]"],
    );
    let shifted = case("shifted.gltf", gltf_with_count(3, 24).as_bytes());
    fails(
        &[&"render", &shifted, &"-o", &out],
        &["shifted.gltf", "accessors[0]"],
    );
    let huge = case("huge.gltf", gltf_with_count(usize::MAX / 2, 0).as_bytes());
    fails(&[&"render", &huge, &"-o", &out], &["huge.gltf"]);
    let json = case(
        "json.gltf",
        b"{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [",
    );
    fails(&[&"render", &json, &"-o", &out], &["json.gltf"]);
    let glb = case("trunc.glb", b"glTF\x02\x00\x00\x00\xff\xff\x00\x00");
    fails(&[&"render", &glb, &"-o", &out], &["trunc.glb"]);

    // OBJ: indices past the end, zero, and before the start.
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let past = case("past.obj", format!("{tri}f 1 2 9\n").as_bytes());
    fails(&[&"render", &past, &"-o", &out], &["past.obj", "line 4"]);
    let zero = case("zero.obj", format!("{tri}f 0 1 2\n").as_bytes());
    fails(&[&"render", &zero, &"-o", &out], &["zero.obj", "line 4"]);
    let before = case("before.obj", format!("{tri}f -1 -2 -4\n").as_bytes());
    fails(
        &[&"render", &before, &"-o", &out],
        &["before.obj", "line 4"],
    );
    // A texture coordinate past the end is a warning (the uvs are dropped;
    // tests/cli_messages.rs), not a refusal.
    let nan = case("nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    fails(&[&"render", &nan, &"-o", &out], &["nan.obj", "line 2"]);
    // The same OBJ through a scene's `file` object: the scene and the model are named.
    let scene = case("model.toml", b"[[objects]]\nfile = \"past.obj\"\n");
    fails(
        &[&"render", &scene, &"-o", &out],
        &["model.toml", "objects[0].file", "past.obj", "line 4"],
    );
    assert!(!out.exists());
}

#[test]
fn bad_obj_files_of_the_kinds_found_in_the_wild_never_panic() {
    check_bad_obj_files(
        &common::fixtures::bad_objs(&temp_dir("bad-objs")),
        "fixtures",
    );
}

#[test]
fn the_shared_bad_obj_files_never_panic() {
    let covered_by =
        "bad_obj_files_of_the_kinds_found_in_the_wild_never_panic covers the same kinds";
    if let Some(assets) = common::shared::shared_assets(covered_by) {
        check_bad_obj_files(&assets.join("bad"), "shared");
    }
}

/// Every OBJ of `dir` (the five kinds of `fixtures::BAD_OBJS`) rendered:
/// refused or rendered with warnings as each kind should be.
fn check_bad_obj_files(dir: &Path, label: &str) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".obj"))
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "empty.obj",
            "face_in_group_name.obj",
            "notenoughindices.obj",
            "obj_with_no_face_in_chunk.obj",
            "polygonfaces.obj"
        ]
    );
    let d = temp_dir(&format!("bad-obj-renders-{label}"));
    for name in &names {
        let input = dir.join(name);
        let out = d.join(name.replace(".obj", ".png"));
        let (code, stderr) = run(&[
            &"render",
            &input,
            &"-o",
            &out,
            &"--width",
            &"48",
            &"--height",
            &"32",
        ]);
        match name.as_str() {
            // No face (a comment; one vertex and an `f` inside a group name):
            // refused, saying so.
            "empty.obj" | "face_in_group_name.obj" => {
                assert_eq!(code, 1, "{stderr}");
                assert!(
                    stderr.contains(name.as_str()) && stderr.contains("no face"),
                    "{stderr}"
                );
                assert!(!out.exists());
            }
            // The others hold a triangle or a polygon: rendered, the problems
            // (a missing MTL, a two-corner face) as warnings naming the file.
            _ => {
                assert_eq!(code, 0, "{name}: {stderr}");
                assert!(out.is_file(), "{name}");
                // (The iso view sees the triangle of
                // obj_with_no_face_in_chunk.obj edge-on: a blank-frame
                // warning naming its image.)
                let stem = name.trim_end_matches(".obj");
                assert!(
                    stderr
                        .lines()
                        .all(|l| l.starts_with("parvo: warning: ") && l.contains(stem)),
                    "{stderr}"
                );
                if name == "notenoughindices.obj" {
                    assert!(
                        stderr.contains("fewer than 3 vertices skipped (line 9)"),
                        "{stderr}"
                    );
                }
            }
        }
    }
}

#[test]
fn outputs_never_overwrite_inputs() {
    let d = temp_dir("overwrite");
    let t = d.join("t.png");
    let png = png_bytes(16, 16);
    std::fs::write(&t, &png).unwrap();
    let scene = d.join("s.toml");
    std::fs::write(&scene, scene_with_texture("t.png", "")).unwrap();
    let obj = d.join("m.obj");
    std::fs::write(&obj, "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n").unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl a\nmap_Kd t.png\n").unwrap();
    // The same file under another spelling.
    let t_alias = d.join("sub/../t.png");
    std::fs::create_dir(d.join("sub")).unwrap();

    fails(
        &[&"render", &scene, &"-o", &t],
        &["t.png", "overwrite an input"],
    );
    fails(
        &[&"render", &scene, &"-o", &t_alias],
        &["overwrite an input"],
    );
    fails(
        &[&"render", &obj, &"-o", &t],
        &["t.png", "overwrite an input"],
    );
    fails(
        &[&"mipmap", &t, &"--sheet", &t_alias],
        &["refusing to overwrite the input"],
    );
    fails(
        &[&"normalmap", &t, &"-o", &t_alias],
        &["refusing to overwrite the input"],
    );
    fails(
        &[&"compare", &t, &t, &"--heatmap", &t_alias],
        &["refusing to overwrite the input"],
    );
    let copy = d.join("copy.png");
    std::fs::write(&copy, &png).unwrap();
    fails(
        &[&"compare", &copy, &t, &"--heatmap", &t],
        &["refusing to overwrite the input"],
    );
    assert_eq!(std::fs::read(&t).unwrap(), png, "the input is untouched");

    // A folder where the output should go, and a missing folder: refused,
    // nothing left behind.
    std::fs::create_dir(d.join("taken.png")).unwrap();
    fails(
        &[
            &"texture",
            &"checker",
            &"--size",
            &"8",
            &"-o",
            &d.join("taken.png"),
        ],
        &["taken.png"],
    );
    fails(
        &[
            &"texture",
            &"checker",
            &"--size",
            &"8",
            &"-o",
            &d.join("no/such/x.png"),
        ],
        &["x.png"],
    );
    fails(&[&"render", &scene, &"-o", &d.join("no/x.png")], &["x.png"]);
    only(
        &d,
        &[
            "t.png",
            "s.toml",
            "m.obj",
            "m.mtl",
            "sub",
            "copy.png",
            "taken.png",
        ],
    );

    // A successful write leaves exactly the output (the temporary was renamed).
    let (code, stderr) = run(&[
        &"texture",
        &"checker",
        &"--size",
        &"8",
        &"-o",
        &d.join("c.png"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    only(
        &d,
        &[
            "t.png",
            "s.toml",
            "m.obj",
            "m.mtl",
            "sub",
            "copy.png",
            "taken.png",
            "c.png",
        ],
    );
}

#[test]
fn fuzzer_found_obj_zero_normal_renders() {
    let d = temp_dir("zero-vn");
    let out = d.join("out.png");
    let case = |name: &str, text: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // Found by the fuzzer (fuzz/regressions/obj/): a zero `vn` makes the
    // loader compute a normal from the neighbouring faces, which it had not
    // indexed (obj.rs panicked with an index out of bounds). The face is
    // fine: it renders, lit by its own face normal.
    let zero_vn = case(
        "zero_vn.obj",
        format!("{tri}vn 0 0 0\nf 1//1 2//1 3//1\n").as_bytes(),
    );
    let (code, stderr) = run(&[
        &"render",
        &zero_vn,
        &"-o",
        &out,
        &"--width",
        &"16",
        &"--height",
        &"16",
    ]);
    assert_eq!(code, 0, "{stderr}");
    std::fs::remove_file(&out).unwrap();
    let _ = tri;
}

#[test]
fn fuzzer_found_obj_short_mtl_colour_renders() {
    let d = temp_dir("short-kd");
    let out = d.join("out.png");
    let case = |name: &str, text: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // Found by the fuzzer: tobj's MTL parser panicked on a colour with
    // fewer than three numbers (`Kd 0.8`) when a scene's `mesh.file` named
    // an OBJ with that library. Scene meshes do not read MTL files now; the
    // asset loader reads its own and warns.
    std::fs::write(d.join("short.mtl"), "newmtl red\nKd 0.8\n").unwrap();
    case(
        "short_kd.obj",
        format!("mtllib short.mtl\nusemtl red\n{tri}f 1 2 3\n").as_bytes(),
    );
    let mesh_scene = case(
        "mesh.toml",
        b"[materials.m]\n[[objects]]\nmaterial = \"m\"\nmesh = { file = \"short_kd.obj\" }\n",
    );
    let (code, stderr) = run(&[
        &"render",
        &mesh_scene,
        &"-o",
        &out,
        &"--width",
        &"16",
        &"--height",
        &"16",
    ]);
    assert_eq!(code, 0, "{stderr}");
    std::fs::remove_file(&out).unwrap();
    let (code, stderr) = run(&[
        &"render",
        &d.join("short_kd.obj"),
        &"-o",
        &out,
        &"--width",
        &"16",
        &"--height",
        &"16",
    ]);
    assert_eq!(code, 0, "{stderr}");
    std::fs::remove_file(&out).unwrap();
    let _ = tri;
}

#[test]
fn fuzzer_found_gltf_missing_accessor_is_refused() {
    let d = temp_dir("no-acc");
    let out = d.join("out.png");
    let case = |name: &str, text: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // Found by the fuzzer (fuzz/regressions/gltf/): a POSITION attribute
    // naming an accessor that does not exist made the gltf crate's
    // validation index out of bounds.
    let no_acc = case(
        "no_accessor.gltf",
        br#"{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": 5}}]}]}"#,
    );
    fails(
        &[&"render", &no_acc, &"-o", &out],
        &["no_accessor.gltf", "accessor"],
    );
    let _ = tri;
}

#[test]
fn gltf_sparse_accessor_is_refused_before_allocating() {
    let d = temp_dir("sparse");
    let out = d.join("out.png");
    let case = |name: &str, text: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // A 600-byte glTF whose sparse POSITION accessor (no buffer view: all
    // zeros but one) claims 80 million vertices: refused before allocating
    // gigabytes. Run under a 2 GB address-space limit, so a regression
    // aborts this process instead of exhausting the machine.
    let sparse = case("sparse.gltf", sparse_gltf(80_000_000).as_bytes());
    if Path::new("/bin/sh").exists() {
        let o = Command::new("/bin/sh")
            .arg("-c")
            .arg("ulimit -v 2000000 && exec \"$0\" render \"$1\" -o \"$2\"")
            .arg(env!("CARGO_BIN_EXE_parvo"))
            .arg(&sparse)
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{stderr}");
        assert!(
            !stderr.contains("panicked") && !stderr.contains("memory allocation"),
            "{stderr}"
        );
        assert!(
            stderr.contains("sparse.gltf") && stderr.contains("limit"),
            "{stderr}"
        );
    }
    let _ = tri;
}
