//! `parvo mipmap --sheet`: the whole pyramid on one image, run as the built
//! binary.

use parvo::{ColorSpace, Image, LoadOptions, SampleFormat, TexelData};
use std::path::Path;

mod common;
use common::{parvo, s, stderr, temp_dir};

/// 8x4 RGB8 with codes (4x, 16y, 100): as linear data, each 2x2 box
/// average is exact, so level 1 texel (i, j) is (8i + 2, 32j + 8, 100).
fn write_ramp(path: &Path) {
    Image::from_fn(8, 4, 3, SampleFormat::U8, ColorSpace::Linear, |x, y| {
        [
            (4 * x) as f32 / 255.0,
            (16 * y) as f32 / 255.0,
            100.0 / 255.0,
            1.0,
        ]
    })
    .unwrap()
    .save(path)
    .unwrap();
}

fn codes(img: &Image) -> &[u8] {
    match img.data() {
        TexelData::U8(d) => d,
        other => panic!("8-bit image expected, got {:?}", other.format()),
    }
}

fn open_linear(path: &Path) -> Image {
    let load = LoadOptions {
        color_space: Some(ColorSpace::Linear),
        ..LoadOptions::default()
    };
    Image::open(path, &load).unwrap()
}

#[test]
fn sheet_places_every_level_beside_level_0() {
    let dir = temp_dir("layout");
    let input = dir.join("ramp.png");
    write_ramp(&input);
    let levels = dir.join("levels");
    let sheet_path = dir.join("sheet.png");
    let o = parvo(&[
        "mipmap",
        s(&input),
        "--linear",
        "-o",
        s(&levels),
        "--sheet",
        s(&sheet_path),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("sheet"), "{stdout}");

    // 8x4 -> 4x2 -> 2x1 -> 1x1: 8 + 4 wide, max(4, 2 + 1 + 1) high.
    let sheet = open_linear(&sheet_path);
    assert_eq!(
        (sheet.width(), sheet.height(), sheet.channels()),
        (12, 4, 3)
    );
    let d = codes(&sheet);
    let px = |x: usize, y: usize| &d[(y * 12 + x) * 3..(y * 12 + x) * 3 + 3];

    // Values by hand: level 0 as written, level 1 the exact box averages.
    assert_eq!(px(7, 3), [28, 48, 100]);
    for j in 0..2 {
        for i in 0..4 {
            let want = [(8 * i + 2) as u8, (32 * j + 8) as u8, 100];
            assert_eq!(px(8 + i, j), want, "level 1 ({i}, {j})");
        }
    }

    // Every level the command also wrote, byte for byte at its place.
    let places = [(0, 0), (8, 0), (8, 2), (8, 3)];
    for (level_index, &(x0, y0)) in places.iter().enumerate() {
        let level = open_linear(&levels.join(format!("level-{level_index:02}.png")));
        let l = codes(&level);
        let w = level.width() as usize;
        for y in 0..level.height() as usize {
            for x in 0..w {
                assert_eq!(
                    px(x0 + x, y0 + y),
                    &l[(y * w + x) * 3..(y * w + x) * 3 + 3],
                    "level {level_index} texel ({x}, {y})"
                );
            }
        }
    }
    // Uncovered: right of the 2x1 and 1x1 levels.
    for (x, y) in [(10, 2), (11, 2), (9, 3), (11, 3)] {
        assert_eq!(px(x, y), [0, 0, 0], "({x}, {y})");
    }
}

#[test]
fn sheet_alone_writes_no_level_files() {
    let dir = temp_dir("alone");
    let input = dir.join("ramp.png");
    write_ramp(&input);
    let sheet_path = dir.join("sheet.png");
    let o = parvo(&["mipmap", s(&input), "--sheet", s(&sheet_path)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(sheet_path.is_file());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["ramp.png", "sheet.png"]);
}

#[test]
fn mipmap_needs_an_output_folder_or_a_sheet() {
    let dir = temp_dir("neither");
    let input = dir.join("ramp.png");
    write_ramp(&input);
    let o = parvo(&["mipmap", s(&input)]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--output"), "{}", stderr(&o));
}

#[test]
fn sheet_refuses_to_overwrite_the_input_and_names_a_bad_path() {
    let dir = temp_dir("refuse");
    let input = dir.join("ramp.png");
    write_ramp(&input);
    let before = std::fs::read(&input).unwrap();
    let same = dir.join(".").join("ramp.png");
    let o = parvo(&["mipmap", s(&input), "--sheet", s(&same)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("refusing to overwrite"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&input).unwrap(), before);

    let bad_ext = dir.join("sheet.bmp");
    let o = parvo(&["mipmap", s(&input), "--sheet", s(&bad_ext)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(s(&bad_ext)), "{}", stderr(&o));
    assert!(!bad_ext.exists());
}
