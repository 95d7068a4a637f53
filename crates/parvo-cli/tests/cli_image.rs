//! `parvo mipmap` and `parvo info`, run as the built binary.

use parvo::{ColorSpace, Image, LoadOptions, SampleFormat};
use std::path::Path;

mod common;
use common::{parvo, s, stderr, temp_dir};

fn write_image(path: &Path, w: u32, h: u32, c: u8, format: SampleFormat) {
    let space = match format {
        SampleFormat::F32 => ColorSpace::Linear,
        _ => ColorSpace::Srgb,
    };
    Image::from_fn(w, h, c, format, space, |x, y| {
        [
            (x % 5) as f32 / 4.0,
            (y % 3) as f32 / 2.0,
            0.5,
            ((x + y) % 2) as f32,
        ]
    })
    .unwrap()
    .save(path)
    .unwrap();
}

#[test]
fn mipmap_writes_every_level_with_its_size() {
    let dir = temp_dir("levels");
    let input = dir.join("in.png");
    write_image(&input, 20, 6, 4, SampleFormat::U8);
    let out = dir.join("out").join("mips"); // Created, parents too.
    let o = parvo(&["mipmap", s(&input), "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = [(20, 6), (10, 3), (5, 1), (2, 1), (1, 1)];
    for (d, &(w, h)) in expected.iter().enumerate() {
        let path = out.join(format!("level-{d:02}.png"));
        let level = Image::open(&path, &LoadOptions::default()).unwrap();
        assert_eq!(
            (level.width(), level.height(), level.channels()),
            (w, h, 4),
            "level {d}"
        );
    }
    assert!(!out
        .join(format!("level-{:02}.png", expected.len()))
        .exists());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        stdout.lines().count(),
        expected.len(),
        "one line per level:\n{stdout}"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), expected.len());
}

#[test]
fn mipmap_of_float_input_writes_exr_and_takes_every_option() {
    let dir = temp_dir("exr");
    let input = dir.join("in.exr");
    write_image(&input, 8, 8, 4, SampleFormat::F32);
    let out = dir.join("mips");
    let o = parvo(&[
        "mipmap",
        s(&input),
        "-o",
        s(&out),
        "--kernel",
        "lanczos",
        "--wrap",
        "mirror",
        "--alpha-coverage",
        "0.5",
        "--linear",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for d in 0..4 {
        assert!(out.join(format!("level-{d:02}.exr")).is_file(), "level {d}");
    }
}

#[test]
fn mipmap_refuses_to_overwrite_its_input() {
    let dir = temp_dir("overwrite");
    let input = dir.join("level-00.png");
    write_image(&input, 4, 4, 3, SampleFormat::U8);
    let before = std::fs::read(&input).unwrap();
    // The same folder, spelt differently.
    let out = dir.join(".").join("..").join(dir.file_name().unwrap());
    let o = parvo(&["mipmap", s(&input), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("refusing to overwrite"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&input).unwrap(), before);
    assert!(!dir.join("level-01.png").exists(), "nothing written");
}

#[test]
fn bad_input_exits_1_naming_the_file() {
    let dir = temp_dir("bad");
    let corrupt = dir.join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let missing = dir.join("missing.png");
    for input in [&corrupt, &missing] {
        for cmd in ["mipmap", "info"] {
            let mut args = vec![cmd, s(input)];
            if cmd == "mipmap" {
                args.extend(["-o", s(&dir)]);
            }
            let o = parvo(&args);
            assert_eq!(o.status.code(), Some(1), "{cmd} {}", input.display());
            let err = stderr(&o);
            assert!(err.starts_with("parvo: error: "), "{err}");
            assert!(err.contains(s(input)), "{err}");
        }
    }
}

#[test]
fn unwritable_output_folder_exits_1() {
    let dir = temp_dir("unwritable");
    let input = dir.join("in.png");
    write_image(&input, 4, 4, 3, SampleFormat::U8);
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let out = file.join("mips");
    let o = parvo(&["mipmap", s(&input), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains(s(&out)), "{}", stderr(&o));
}

#[test]
fn bad_alpha_coverage_threshold_exits_1() {
    let dir = temp_dir("threshold");
    let input = dir.join("in.png");
    write_image(&input, 4, 4, 4, SampleFormat::U8);
    let o = parvo(&[
        "mipmap",
        s(&input),
        "-o",
        s(&dir.join("m")),
        "--alpha-coverage",
        "1.5",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--alpha-coverage"), "{}", stderr(&o));
}

#[test]
fn info_describes_the_image_and_its_pyramid() {
    let dir = temp_dir("info");
    let input = dir.join("in.png");
    write_image(&input, 16, 8, 3, SampleFormat::U16);
    let o = parvo(&["info", s(&input)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // 16 x 8 x 3 x 2 = 768 bytes; levels 16x8, 8x4, 4x2, 2x1, 1x1:
    // (128 + 32 + 8 + 2 + 1) x 6 = 1026 bytes.
    for needle in [
        "16 x 8",
        "3 (RGB)",
        "16-bit",
        "sRGB",
        "mip levels:   5",
        "768 bytes",
        "1026 bytes",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}
