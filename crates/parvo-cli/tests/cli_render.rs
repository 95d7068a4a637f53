//! `parvo render` and `parvo` with no arguments, run as a process.

use std::path::{Path, PathBuf};
use std::process::Command;

fn parvo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parvo"))
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("parvo-cli-render-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn renders_a_bench_scene_with_stats() {
    let dir = temp_dir("stats");
    let out = dir.join("pg.png");
    let o = parvo()
        .args(["render"])
        .arg(scenes().join("bench/plane_grazing.toml"))
        .arg("-o")
        .arg(&out)
        .args([
            "--width",
            "160",
            "--height",
            "90",
            "--threads",
            "2",
            "--filter",
            "bilinear",
        ])
        .args(["--stats", "--repeat", "3"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "one JSON line: {stdout}");
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    for key in [
        "load_ms",
        "setup_ms",
        "raster_ms",
        "shade_ms",
        "render_ms",
        "total_ms",
    ] {
        assert!(v[key].as_f64().is_some(), "missing {key} in {stdout}");
    }
    assert_eq!(v["repeat"], 3);
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (160, 90));
    assert_eq!(img.get_pixel(80, 10).0, [0, 0, 0]);
    assert_ne!(img.get_pixel(80, 89).0, [0, 0, 0]);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn thread_count_does_not_change_the_image() {
    let dir = temp_dir("threads");
    let mut files = Vec::new();
    for t in ["1", "3"] {
        let out = dir.join(format!("ps{t}.png"));
        let o = parvo()
            .arg("render")
            .arg(scenes().join("bench/phong_spheres.toml"))
            .arg("-o")
            .arg(&out)
            .args(["--width", "200", "--height", "120", "--threads", t])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(image::open(&out).unwrap().to_rgb8().into_raw());
    }
    assert_eq!(files[0], files[1]);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn png_compression_changes_the_file_not_the_pixels() {
    let dir = temp_dir("pngz");
    let mut out = Vec::new();
    for level in ["fast", "balanced", "best"] {
        let path = dir.join(format!("ps-{level}.png"));
        let o = parvo()
            .arg("render")
            .arg(scenes().join("bench/phong_spheres.toml"))
            .arg("-o")
            .arg(&path)
            .args(["--width", "200", "--height", "120"])
            .args(["--png-compression", level])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let size = std::fs::metadata(&path).unwrap().len();
        out.push((image::open(&path).unwrap().to_rgba8().into_raw(), size));
    }
    assert!(out[0].0 == out[1].0 && out[0].0 == out[2].0);
    assert!(out[1].1 < out[0].1 && out[2].1 < out[0].1, "sizes");
    let o = parvo()
        .arg("render")
        .arg(scenes().join("bench/phong_spheres.toml"))
        .arg("-o")
        .arg(dir.join("x.png"))
        .args(["--png-compression", "none"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("fast, balanced, best"), "{e}");
    assert!(!dir.join("x.png").exists());
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn writes_exr() {
    let dir = temp_dir("exr");
    let out = dir.join("ps.exr");
    let o = parvo()
        .arg("render")
        .arg(scenes().join("bench/phong_spheres.toml"))
        .arg("-o")
        .arg(&out)
        .args(["--width", "64", "--height", "36"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (64, 36));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn errors_exit_with_code_1_and_a_message() {
    let dir = temp_dir("errors");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[image]\nwidht = 3\n").unwrap();
    let o = parvo()
        .arg("render")
        .arg(&bad)
        .arg("-o")
        .arg(dir.join("x.png"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("line 2") && err.contains("widht"), "{err}");

    // The output may not overwrite an input.
    let o = parvo()
        .arg("render")
        .arg(&bad)
        .arg("-o")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let scene = scenes().join("bench/plane_grazing.toml");
    let tex = scenes().join("bench/plane_grazing_checker_1024.png");
    let before = std::fs::read(&tex).unwrap();
    let o = parvo()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&tex)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("overwrite"));
    assert_eq!(std::fs::read(&tex).unwrap(), before);

    // Bad option values: usage errors, exit code 2 (cli_messages.rs checks the words).
    for args in [
        vec!["--filter", "cubic"],
        vec!["--threads", "0"],
        vec!["--width", "0"],
        vec!["--width", "100000"],
    ] {
        let o = parvo()
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(dir.join("y.png"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(!o.stderr.is_empty());
    }
    let o = parvo()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(dir.join("y.bmp"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn no_arguments_renders_the_showcase() {
    let dir = temp_dir("default");
    let o = parvo().current_dir(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(dir.join("showcase.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1280, 720));
    std::fs::remove_dir_all(dir).ok();
}
