//! `parvo normalmap`, run as the built binary.

use parvo::{ColorSpace, Image, LoadOptions, TexelData};
use std::path::Path;

mod common;
use common::{parvo, s, stderr, temp_dir};

/// An 8-bit grey PNG whose codes are `f(x, y)`.
fn write_height(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> u8) {
    Image::new(
        w,
        h,
        1,
        ColorSpace::Srgb, // PNG stores no colour space: the CLI reads it as data.
        TexelData::U8(
            (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| f(x, y))
                .collect(),
        ),
    )
    .unwrap()
    .save(path)
    .unwrap();
}

fn load(path: &Path) -> Image {
    Image::open(
        path,
        &LoadOptions {
            color_space: Some(ColorSpace::Linear),
            ..Default::default()
        },
    )
    .unwrap()
}

fn rgb(img: &Image) -> Vec<[u8; 3]> {
    match img.data() {
        TexelData::U8(d) => d.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
        _ => panic!("expected 8-bit"),
    }
}

fn encode(c: f64) -> u8 {
    (255.0 * (0.5 * c + 0.5) + 0.5).floor() as u8
}

#[test]
fn bakes_a_ramp_with_strength_convention_and_wrap() {
    let dir = temp_dir("ramp");
    let input = dir.join("height.png");
    // Codes 10 x: dh/dx = 10/255 per texel; linear data, not sRGB-decoded.
    write_height(&input, 12, 4, |x, _| 10 * x as u8);
    let out = dir.join("normal.png");
    let o = parvo(&[
        "normalmap",
        s(&input),
        "-o",
        s(&out),
        "--strength",
        "25.5",
        "--wrap",
        "clamp",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("12 x 4"));
    // s dh/dx = 25.5 * 10/255 = 1: n = (-1, 0, 1)/sqrt 2.
    let expected = [encode(-0.5f64.sqrt()), 128, encode(0.5f64.sqrt())];
    let img = load(&out);
    assert_eq!((img.width(), img.height(), img.channels()), (12, 4, 3));
    assert!(rgb(&img).iter().all(|&c| c == expected), "{:?}", rgb(&img));

    // Repeat: the border columns see the jump from 110 to 0.
    let o = parvo(&["normalmap", s(&input), "-o", s(&out), "--strength", "25.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let px = rgb(&load(&out));
    assert_eq!(px[5], expected);
    assert!(
        px[0][0] > 128,
        "column 0 falls towards the wrapped 110: {:?}",
        px[0]
    );

    // DirectX: a ramp along y flips green.
    let input_y = dir.join("height_y.png");
    write_height(&input_y, 3, 8, |_, y| 10 * y as u8);
    let gl = dir.join("gl.png");
    let dx = dir.join("dx.png");
    for (path, conv) in [(&gl, "gl"), (&dx, "dx")] {
        let o = parvo(&[
            "normalmap",
            s(&input_y),
            "-o",
            s(path),
            "--strength",
            "25.5",
            "--wrap",
            "clamp",
            "--convention",
            conv,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // Height grows down the rows: the surface falls towards the top, so
    // the normal leans up the image (green > 0.5 in GL).
    let up = [128, encode(0.5f64.sqrt()), encode(0.5f64.sqrt())];
    let down = [128, encode(-0.5f64.sqrt()), encode(0.5f64.sqrt())];
    assert!(
        rgb(&load(&gl)).iter().all(|&c| c == up),
        "{:?}",
        rgb(&load(&gl))
    );
    assert!(rgb(&load(&dx)).iter().all(|&c| c == down));
}

#[test]
fn refuses_to_overwrite_its_input() {
    let dir = temp_dir("overwrite");
    let input = dir.join("h.png");
    write_height(&input, 4, 4, |x, y| (x * y) as u8);
    let before = std::fs::read(&input).unwrap();
    let sneaky = dir.join("sub").join("..").join("h.png");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    for out in [input.clone(), sneaky] {
        let o = parvo(&["normalmap", s(&input), "-o", s(&out)]);
        assert!(!o.status.success());
        assert!(
            stderr(&o).contains("refusing to overwrite"),
            "{}",
            stderr(&o)
        );
    }
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = temp_dir("bad");
    let broken = dir.join("broken.png");
    std::fs::write(&broken, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let o = parvo(&["normalmap", s(&broken), "-o", s(&dir.join("n.png"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("broken.png"), "{}", stderr(&o));
    assert!(!dir.join("n.png").exists());

    let missing = dir.join("missing.png");
    let o = parvo(&["normalmap", s(&missing), "-o", s(&dir.join("n.png"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("missing.png"), "{}", stderr(&o));

    let input = dir.join("h.png");
    write_height(&input, 2, 2, |_, _| 0);
    let o = parvo(&[
        "normalmap",
        s(&input),
        "-o",
        s(&dir.join("n.png")),
        "--strength",
        "nan",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--strength"), "{}", stderr(&o));
    let o = parvo(&["normalmap", s(&input), "-o", s(&dir.join("n.tga"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("n.tga"), "{}", stderr(&o));
    // Nothing half-written left behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| ["broken.png", "h.png"].contains(&n.as_str())),
        "{names:?}"
    );
}
