//! `parvo batch` and `parvo render --crop`: a jobs file of models and
//! scenes renders to the same pixels as `parvo render`, tiled frames give
//! the same bytes as whole ones, the manifest records every output, a
//! broken input fails alone, `--resume` renders only what is missing or
//! changed, and bad jobs files stop before anything runs.

mod common;

use common::fixtures::{textured_cube_gltf, textured_cube_obj, write_file};
use common::{parvo, s, stderr, temp_dir};
use std::path::Path;

fn scenes() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn pixels(p: &Path) -> image::RgbaImage {
    image::open(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .to_rgba8()
}

fn manifest(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("manifest.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Files in `dir` and below (relative, sorted).
fn files(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

fn jobs_text(obj: &Path, gltf: &Path) -> String {
    format!(
        r#"
[defaults]
width = 96
height = 72

[[render]]
model = "{obj}"
views = ["iso", "30,20"]
output = "obj/{{name}}_{{view}}.png"

[[render]]
model = "{gltf}"
turntable = 3
tiles = 4
spp = 4
output = "turn/{{name}}_{{frame}}.png"

[[render]]
scene = "{showcase}"
name = "tiled"
width = 97
height = 61
tiles = 7
background = "transparent"

[[render]]
scene = "{showcase}"
name = "whole"
width = 97
height = 61
background = "transparent"
"#,
        obj = obj.display(),
        gltf = gltf.display(),
        showcase = scenes().join("showcase.toml").display(),
    )
}

#[test]
fn a_batch_renders_what_parvo_render_does_and_resume_renders_nothing_twice() {
    let dir = temp_dir("batch");
    let obj = textured_cube_obj(&dir.join("in"));
    let gltf = textured_cube_gltf(&dir.join("in/cube.gltf"), false);
    let jobs = write_file(&dir, "jobs.toml", jobs_text(&obj, &gltf));
    let out = dir.join("out");
    let o = parvo(&["batch", s(&jobs), "--out", s(&out), "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = [
        "manifest.jsonl",
        "obj/cube_30_20.png",
        "obj/cube_iso.png",
        "tiled.png",
        "turn/cube_000.png",
        "turn/cube_001.png",
        "turn/cube_002.png",
        "whole.png",
    ];
    assert_eq!(files(&out), want, "no temporary or partial files");
    // Tiled frames are byte for byte the whole frame (7 bands of 61 rows,
    // RGBA).
    let tiled = std::fs::read(out.join("tiled.png")).unwrap();
    assert!(tiled == std::fs::read(out.join("whole.png")).unwrap());
    assert_eq!(pixels(&out.join("tiled.png")).dimensions(), (97, 61));
    // The same pixels as `parvo render` with the same settings.
    let r = dir.join("r.png");
    let o = parvo(&[
        "render",
        s(&gltf),
        "-o",
        s(&r),
        "--width",
        "96",
        "--height",
        "72",
        "--spp",
        "4",
        "--turntable",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let frame1 = pixels(&dir.join("r_001.png"));
    assert!(
        frame1 == pixels(&out.join("turn/cube_001.png")),
        "turntable frame 1"
    );
    let o = parvo(&[
        "render",
        s(&obj),
        "-o",
        s(&r),
        "--width",
        "96",
        "--height",
        "72",
        "--view",
        "30,20",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        pixels(&r) == pixels(&out.join("obj/cube_30_20.png")),
        "view 30,20"
    );
    // The manifest: one line per output, its sha256 and size, the tasks.
    let lines = manifest(&out);
    assert_eq!(lines.len(), 7);
    for l in &lines {
        assert_eq!(l["status"], "ok", "{l}");
        let bytes = std::fs::read(out.join(l["output"].as_str().unwrap())).unwrap();
        assert_eq!(l["size"].as_u64().unwrap(), bytes.len() as u64);
        assert_eq!(l["sha256"].as_str().unwrap().len(), 64);
        assert_eq!(l["attempt"], 1);
    }
    let turn = lines
        .iter()
        .find(|l| l["output"] == "turn/cube_002.png")
        .unwrap();
    assert_eq!(
        turn["tasks"],
        serde_json::json!([
            "turn/cube_002.png#1/4",
            "turn/cube_002.png#2/4",
            "turn/cube_002.png#3/4",
            "turn/cube_002.png#4/4"
        ])
    );

    // A second run with --resume renders nothing.
    let o = parvo(&["batch", s(&jobs), "--out", s(&out), "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("0 output(s) written, 7 already done"),
        "{}",
        stderr(&o)
    );
    assert_eq!(manifest(&out).len(), 7);
    // A missing output and a changed one are rendered again, only they.
    std::fs::remove_file(out.join("obj/cube_iso.png")).unwrap();
    std::fs::write(out.join("whole.png"), b"not the image").unwrap();
    let o = parvo(&["batch", s(&jobs), "--out", s(&out), "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 output(s) written, 5 already done"),
        "{}",
        stderr(&o)
    );
    assert!(std::fs::read(out.join("whole.png")).unwrap() == tiled);
    let again: Vec<String> = manifest(&out)[7..]
        .iter()
        .map(|l| l["output"].as_str().unwrap().to_string())
        .collect();
    let mut again = again;
    again.sort();
    assert_eq!(again, ["obj/cube_iso.png", "whole.png"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_input_fails_alone_and_is_recorded() {
    let dir = temp_dir("batch-broken");
    let obj = textured_cube_obj(&dir.join("in"));
    let broken = write_file(&dir, "in/broken.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
    let jobs = write_file(
        &dir,
        "jobs.toml",
        format!(
            "[defaults]\nwidth = 32\nheight = 24\n\n[[render]]\nmodel = \"{}\"\n\n[[render]]\nmodel = \"{}\"\n",
            broken.display(),
            obj.display()
        ),
    );
    let out = dir.join("out");
    let o = parvo(&["batch", s(&jobs), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("1 of 2 output(s) failed"), "{err}");
    assert!(err.contains("broken.obj"), "{err}");
    assert_eq!(files(&out), ["cube.png", "manifest.jsonl"]);
    let lines = manifest(&out);
    let failed = lines.iter().find(|l| l["status"] == "failed").unwrap();
    assert_eq!(failed["id"], "broken.png");
    assert!(
        failed["error"].as_str().unwrap().contains("broken.obj"),
        "{failed}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn batch_takes_one_texture_cache_cap() {
    let dir = temp_dir("batch-cache");
    let obj = textured_cube_obj(&dir.join("in"));
    let jobs = write_file(
        &dir,
        "jobs.toml",
        format!(
            "[defaults]\nwidth = 32\nheight = 24\n\n[[render]]\nmodel = \"{}\"\n",
            obj.display()
        ),
    );
    let out = dir.join("out");
    let o = parvo(&[
        "batch",
        s(&jobs),
        "--out",
        s(&out),
        "--texture-cache-mib",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--texture-cache-mib"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing runs on a usage error");
    let o = parvo(&[
        "batch",
        s(&jobs),
        "--out",
        s(&out),
        "--texture-cache-mib",
        "8",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files(&out), ["cube.png", "manifest.jsonl"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_jobs_files_stop_before_anything_runs() {
    let dir = temp_dir("batch-bad");
    let obj = textured_cube_obj(&dir.join("in"));
    let m = obj.display();
    let cases: Vec<(String, &str, &str)> = vec![
        (
            format!("[[render]]\nmodel = \"{m}\"\nwidht = 3\n"),
            "line 3",
            "unknown field `widht`",
        ),
        (
            "[[render]]\nmodel = \"missing.glb\"\n".into(),
            "line 2",
            "no such file",
        ),
        (
            format!("[[render]]\nmodel = \"{m}\"\nwidth = -4\n"),
            "line 3",
            "width",
        ),
        (
            format!("[[render]]\nmodel = \"{m}\"\nviews = [\"iso\", \"up\"]\n"),
            "line 3",
            "view \"up\"",
        ),
        (
            format!("[[render]]\nmodel = \"{m}\"\nfilter = \"sinc\"\n"),
            "line 3",
            "filter \"sinc\"",
        ),
        (
            format!(
                "[[render]]\nmodel = \"{m}\"\nviews = [\"iso\", \"top\"]\noutput = \"a.png\"\n"
            ),
            "line 4",
            "written twice",
        ),
        (
            format!("[[render]]\nmodel = \"{m}\"\noutput = \"../x.png\"\n"),
            "line 3",
            "inside the output folder",
        ),
        (
            format!("[[render]]\nmodel = \"{m}\"\noutput = \"{{nam}}.png\"\n"),
            "line 3",
            "unknown placeholder",
        ),
        (
            format!("[[render]]\nmodel = \"{m}\"\nheight = 10\ntiles = 11\n"),
            "line 4",
            "tiles",
        ),
        (
            format!("[defaults]\nmodel = \"{m}\"\n"),
            "line 2",
            "[[render]]",
        ),
        ("[defaults]\nwidth = 3\n".into(), "line 1", "no [[render]]"),
        (
            format!("[[render]]\nscene = \"{m}\"\n"),
            "line 2",
            "a scene is a .toml file",
        ),
    ];
    for (text, line, what) in &cases {
        let jobs = write_file(&dir, "jobs.toml", text);
        let out = dir.join("out");
        let o = parvo(&["batch", s(&jobs), "--out", s(&out)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{text}: {err}");
        assert!(
            err.contains("jobs.toml") && err.contains(line),
            "{text}: {err}"
        );
        assert!(err.contains(what), "{text}: expected {what:?} in {err}");
        assert!(!out.exists(), "{text}: nothing is written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_crop_writes_that_part_of_the_frame() {
    let dir = temp_dir("crop");
    let scene = scenes().join("showcase.toml");
    let full = dir.join("full.png");
    let crop = dir.join("crop.png");
    let size = ["--width", "90", "--height", "70"];
    let o = parvo(&[&["render", s(&scene), "-o", s(&full)][..], &size].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = parvo(
        &[
            &["render", s(&scene), "-o", s(&crop), "--crop", "10,20,75,70"][..],
            &size,
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (f, c) = (pixels(&full), pixels(&crop));
    assert_eq!(c.dimensions(), (65, 50));
    let sub = image::imageops::crop_imm(&f, 10, 20, 65, 50).to_image();
    assert!(sub == c, "the crop differs from that part of the frame");
    // A window outside the frame is an error (1), a malformed one a usage
    // error (2); no image either way.
    let o = parvo(
        &[
            &[
                "render",
                s(&scene),
                "-o",
                s(&dir.join("x.png")),
                "--crop",
                "0,0,91,70",
            ][..],
            &size,
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("crop window"), "{}", stderr(&o));
    let o = parvo(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.join("x.png")),
        "--crop",
        "0,0,9",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.join("x.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
