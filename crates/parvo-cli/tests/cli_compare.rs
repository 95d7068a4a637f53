//! `parvo compare` end to end: files in, figures and exit codes out.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn parvo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_parvo"))
        .args(args)
        .output()
        .expect("run parvo")
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("parvo-cli-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write_rgb(path: &Path, w: u32, h: u32, data: Vec<u8>) {
    image::RgbImage::from_raw(w, h, data)
        .unwrap()
        .save(path)
        .unwrap();
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(text.lines().count(), 1, "one JSON line expected: {text}");
    serde_json::from_str(text.trim()).unwrap()
}

#[test]
fn one_pixel_off_by_one_code() {
    let dir = scratch("offbyone");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    write_rgb(&a, 2, 1, vec![0, 0, 0, 100, 100, 100]);
    write_rgb(&b, 2, 1, vec![0, 0, 0, 101, 101, 101]);
    let out = parvo(&["compare", s(&a), s(&b), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    let p = v["psnr_srgb"].as_f64().unwrap();
    assert!((p - 51.141_103_565_3).abs() < 1e-9, "{p}");
    let p = v["psnr_linear"].as_f64().unwrap();
    assert!((p - 54.386_897_980_9).abs() < 1e-6, "{p}");
    assert_eq!(v["max_error"], 1);
    assert_eq!(v["pixels"], 2);
    assert_eq!(v["differing"], 1);
    assert_eq!(v["mask"], "all");
    // Too small for an SSIM window.
    assert!(v["ssim"].is_null());

    let out = parvo(&["compare", s(&a), s(&b)]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("psnr_srgb:   51.1411 dB"), "{text}");
    assert!(text.contains("max_error:   1"), "{text}");
    assert!(text.contains("pixels:      2"), "{text}");
}

#[test]
fn identical_images_print_inf() {
    let dir = scratch("identical");
    let a = dir.join("a.png");
    write_rgb(
        &a,
        16,
        16,
        (0..16 * 16 * 3).map(|i| (i * 7 % 256) as u8).collect(),
    );
    let out = parvo(&["compare", s(&a), s(&a)]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("psnr_srgb:   inf dB"), "{text}");
    assert!(text.contains("psnr_linear: inf dB"), "{text}");
    assert!(text.contains("ssim:        1.000000"), "{text}");
    let v = json(&parvo(&["compare", s(&a), s(&a), "--json"]));
    assert_eq!(v["psnr_srgb"], "inf");
    assert_eq!(v["psnr_linear"], "inf");
    assert_eq!(v["ssim"], 1.0);
    assert_eq!(v["max_error"], 0);
}

#[test]
fn masks_and_heatmap() {
    let dir = scratch("masks");
    let (a, b, heat) = (dir.join("a.png"), dir.join("b.png"), dir.join("heat.png"));
    let (w, h) = (192u32, 108u32);
    let base: Vec<u8> = (0..w * h * 3).map(|i| (i % 251) as u8).collect();
    // b differs only in the top 10 rows.
    let mut other = base.clone();
    for v in other.iter_mut().take((w * 10 * 3) as usize) {
        *v = v.wrapping_add(9);
    }
    write_rgb(&a, w, h, base);
    write_rgb(&b, w, h, other);
    let v = json(&parvo(&[
        "compare",
        s(&a),
        s(&b),
        "--mask",
        "plane_grazing",
        "--json",
    ]));
    // SCENES.md mask at 192x108: rows 39..107 (the far edge is at row 38.47).
    assert_eq!(v["mask"], "plane_grazing");
    assert_eq!(v["pixels"], 69 * 192);
    assert_eq!(v["psnr_srgb"], "inf");
    // The same mask from the scene file's camera and plane.
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench/plane_grazing.toml"
    );
    let mask = format!("scene:{scene}:mid");
    let v = json(&parvo(&[
        "compare",
        s(&a),
        s(&b),
        "--mask",
        &mask,
        "--json",
    ]));
    assert_eq!(v["mask"], mask);
    // Mid band: rows ceil(0.42 H) .. ceil(0.60 H) - 1 = 46..64.
    assert_eq!(v["pixels"], 19 * 192);
    let v = json(&parvo(&[
        "compare",
        s(&a),
        s(&b),
        "--mask",
        "rows:0..9",
        "--json",
        "--heatmap",
        s(&heat),
    ]));
    assert_eq!(v["pixels"], 10 * 192);
    assert!(v["psnr_srgb"].as_f64().unwrap() < 30.0);
    let map = image::open(&heat).unwrap().to_rgb8();
    assert_eq!(map.dimensions(), (w, h));
    // Outside the mask the heat map is grey.
    assert_eq!(map.get_pixel(5, 50).0, [64, 64, 64]);
    for band in ["far", "mid", "near"] {
        let mask = format!("plane_grazing:{band}");
        let out = parvo(&[
            "compare",
            s(&a),
            s(&b),
            "--mask",
            &mask,
            "--json",
            "--no-ssim",
        ]);
        assert!(out.status.success(), "{band}");
        assert_eq!(json(&out)["mask"], mask);
    }
}

#[test]
fn errors_exit_with_code_1_and_a_message() {
    let dir = scratch("errors");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    write_rgb(&a, 4, 2, vec![0; 24]);
    write_rgb(&b, 2, 4, vec![0; 24]);
    let out = parvo(&["compare", s(&a), s(&b)]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("a.png is 4x2") && err.contains("b.png is 2x4"),
        "{err}"
    );

    let missing = dir.join("missing.png");
    let out = parvo(&["compare", s(&a), s(&missing)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("missing.png"));

    // A mask that selects nothing at this size.
    let out = parvo(&["compare", s(&a), s(&a), "--mask", "rows:50..60"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("selects no pixel"));

    // A malformed mask is a usage error.
    let out = parvo(&["compare", s(&a), s(&a), "--mask", "rows:9..2"]);
    assert!(!out.status.success());
    // A mask scene that does not exist names the file.
    let out = parvo(&["compare", s(&a), s(&a), "--mask", "scene:nowhere.toml"]);
    assert!(!out.status.success());
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("nowhere.toml"));
}
