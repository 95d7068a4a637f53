//! Image files: exact round trips, the colour-space rule, and every kind of
//! bad input giving the right error, naming the file, without panicking.

use parvo::{ColorSpace, Error, Image, LoadOptions, PngCompression, SampleFormat, TexelData};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// A fresh, empty folder under the system temp dir (no `tempfile` dependency).
fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "parvo-image-io-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn hash(x: u32, y: u32, k: u32) -> u32 {
    let mut h =
        x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ k.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^ (h >> 12)
}

fn noise(w: u32, h: u32, c: u8, format: SampleFormat, space: ColorSpace) -> Image {
    Image::from_fn(w, h, c, format, space, |x, y| {
        let mut v = [0.0; 4];
        for (k, s) in v.iter_mut().enumerate() {
            *s = (hash(x, y, k as u32) >> 8) as f32 / (1u32 << 24) as f32;
        }
        v
    })
    .unwrap()
}

fn open(path: &Path) -> parvo::Result<Image> {
    Image::open(path, &LoadOptions::default())
}

fn assert_names(e: &Error, path: &Path) {
    let msg = e.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "error does not name {}: {msg}",
        path.display()
    );
}

#[test]
fn png_8_bit_round_trips_exactly_for_1_to_4_channels() {
    let dir = temp_dir("png8");
    for c in 1..=4 {
        let img = noise(17, 9, c, SampleFormat::U8, ColorSpace::Srgb);
        let path = dir.join(format!("c{c}.png"));
        img.save(&path).unwrap();
        let back = open(&path).unwrap();
        assert_eq!(back, img, "{c} channels");
        assert_eq!(back.byte_size(), 17 * 9 * c as usize, "compact storage");
    }
}

#[test]
fn png_compression_levels_keep_the_pixels_and_trade_size() {
    let dir = temp_dir("pngz");
    // Smooth (compressible) rows with some noise, 8 and 16 bits.
    for format in [SampleFormat::U8, SampleFormat::U16] {
        let img = Image::from_fn(96, 64, 3, format, ColorSpace::Srgb, |x, y| {
            let n = (hash(x, y, 0) >> 28) as f32 / 255.0;
            [x as f32 / 95.0, y as f32 / 63.0, 0.5 + n, 1.0]
        })
        .unwrap();
        let mut sizes = Vec::new();
        for level in PngCompression::ALL {
            assert_eq!(PngCompression::from_name(level.name()), Some(level));
            let path = dir.join(format!("{}-{format:?}.png", level.name()));
            img.save_with(&path, level).unwrap();
            assert_eq!(open(&path).unwrap(), img, "{level:?} {format:?}");
            sizes.push(std::fs::metadata(&path).unwrap().len());
        }
        // save is the fast level, byte for byte.
        let plain = dir.join(format!("plain-{format:?}.png"));
        img.save(&plain).unwrap();
        let fast = dir.join(format!("fast-{format:?}.png"));
        assert_eq!(
            std::fs::read(&plain).unwrap(),
            std::fs::read(&fast).unwrap()
        );
        // balanced and best: smaller than fast (best is not always smaller
        // than balanced: on this small image it is 9 bytes larger).
        assert!(
            sizes[1] < sizes[0] && sizes[2] < sizes[0],
            "{format:?}: {sizes:?}"
        );
    }
    assert_eq!(PngCompression::from_name("none"), None);
}

#[test]
fn png_16_bit_round_trips_exactly() {
    let dir = temp_dir("png16");
    for c in [1, 3, 4] {
        let img = noise(11, 6, c, SampleFormat::U16, ColorSpace::Srgb);
        let path = dir.join(format!("c{c}.png"));
        img.save(&path).unwrap();
        assert_eq!(open(&path).unwrap(), img, "{c} channels");
    }
}

#[test]
fn exr_round_trips_exactly_and_is_linear() {
    let dir = temp_dir("exr");
    for c in [3, 4] {
        let mut img = noise(7, 5, c, SampleFormat::F32, ColorSpace::Linear);
        // HDR values beyond 1 survive.
        if let TexelData::F32(d) = img.clone().into_data() {
            let d: Vec<f32> = d.iter().map(|v| v * 40.0).collect();
            img = Image::new(7, 5, c, ColorSpace::Linear, TexelData::F32(d)).unwrap();
        }
        let path = dir.join(format!("c{c}.exr"));
        img.save(&path).unwrap();
        let back = open(&path).unwrap();
        assert_eq!(back.color_space(), ColorSpace::Linear);
        assert_eq!(back, img, "{c} channels");
    }
}

#[test]
fn exr_of_an_srgb8_image_holds_linear_values() {
    let dir = temp_dir("exr8");
    let img = Image::new(
        2,
        1,
        3,
        ColorSpace::Srgb,
        TexelData::U8(vec![0, 128, 255, 10, 20, 30]),
    )
    .unwrap();
    let path = dir.join("a.exr");
    img.save(&path).unwrap();
    let back = open(&path).unwrap();
    for x in 0..2 {
        assert_eq!(back.texel(x, 0), img.texel(x, 0));
    }
}

#[test]
fn colour_space_rule_and_override() {
    let dir = temp_dir("space");
    let path = dir.join("a.png");
    noise(4, 4, 3, SampleFormat::U8, ColorSpace::Linear)
        .save(&path)
        .unwrap();
    assert_eq!(open(&path).unwrap().color_space(), ColorSpace::Srgb);
    let linear = LoadOptions {
        color_space: Some(ColorSpace::Linear),
        ..Default::default()
    };
    assert_eq!(
        Image::open(&path, &linear).unwrap().color_space(),
        ColorSpace::Linear
    );
    let info = Image::probe(&path, &LoadOptions::default()).unwrap();
    assert_eq!((info.width, info.height, info.channels), (4, 4, 3));
    assert_eq!(
        (info.format, info.color_space),
        (SampleFormat::U8, ColorSpace::Srgb)
    );
}

#[test]
fn float_images_are_written_to_png_as_srgb8() {
    // Linear 0.5 is sRGB code 188; alpha is not encoded (0.5 -> 128).
    let dir = temp_dir("fpng");
    let img = Image::new(
        1,
        1,
        4,
        ColorSpace::Linear,
        TexelData::F32(vec![0.5, 0.0, 1.0, 0.5]),
    )
    .unwrap();
    let path = dir.join("f.png");
    img.save(&path).unwrap();
    let back = open(&path).unwrap();
    assert_eq!(back.data(), &TexelData::U8(vec![188, 0, 255, 128]));
}

#[test]
fn save_is_atomic_and_leaves_no_temporary_files() {
    let dir = temp_dir("atomic");
    let path = dir.join("a.png");
    noise(8, 8, 4, SampleFormat::U8, ColorSpace::Srgb)
        .save(&path)
        .unwrap();
    let img = noise(3, 3, 1, SampleFormat::U8, ColorSpace::Srgb);
    img.save(&path).unwrap(); // Replaces the file.
    assert_eq!(open(&path).unwrap(), img);
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["a.png"]);
}

#[test]
fn unwritable_folder_is_an_io_error_naming_the_path() {
    let dir = temp_dir("unwritable");
    let file = dir.join("regular-file");
    std::fs::write(&file, b"x").unwrap();
    let img = noise(2, 2, 3, SampleFormat::U8, ColorSpace::Srgb);
    for path in [file.join("a.png"), dir.join("missing").join("a.exr")] {
        match img.save(&path) {
            Err(e @ Error::Io { .. }) => assert_names(&e, &path),
            other => panic!("{}: expected an I/O error, got {other:?}", path.display()),
        }
    }
    match img.save(&dir.join("a.bmp")) {
        Err(Error::Unsupported(m)) => assert!(m.contains("a.bmp"), "{m}"),
        other => panic!("expected Unsupported, got {other:?}"),
    }
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let path = temp_dir("missing").join("nope.png");
    match open(&path) {
        Err(e @ Error::Io { .. }) => assert_names(&e, &path),
        other => panic!("expected an I/O error, got {other:?}"),
    }
}

fn expect_decoding(path: &Path) {
    match open(path) {
        Err(e @ Error::Decoding { .. }) => assert_names(&e, path),
        other => panic!(
            "{}: expected a decoding error, got {other:?}",
            path.display()
        ),
    }
}

#[test]
fn truncated_and_corrupt_files_are_decoding_errors() {
    let dir = temp_dir("corrupt");
    let good = dir.join("good.png");
    noise(64, 64, 4, SampleFormat::U8, ColorSpace::Srgb)
        .save(&good)
        .unwrap();
    let bytes = std::fs::read(&good).unwrap();

    for (name, data) in [
        ("half.png", bytes[..bytes.len() / 2].to_vec()),
        ("header-only.png", bytes[..40].to_vec()),
        ("signature-only.png", bytes[..8].to_vec()),
        ("empty.png", Vec::new()),
        (
            "garbage.png",
            (0..4000u32).map(|i| (hash(i, 1, 2) & 255) as u8).collect(),
        ),
        ("text.exr", b"this is not an image".to_vec()),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, &data).unwrap();
        expect_decoding(&path);
    }

    // Corrupt image data behind a valid header: flip bytes in the middle.
    let mut flipped = bytes.clone();
    let mid = flipped.len() / 2;
    for b in &mut flipped[mid..mid + 64] {
        *b ^= 0x5A;
    }
    let path = dir.join("flipped.png");
    std::fs::write(&path, &flipped).unwrap();
    expect_decoding(&path);
}

/// CRC-32 (ISO 3309, as PNG uses), bitwise.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut c = (data.len() as u32).to_be_bytes().to_vec();
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    c.extend_from_slice(&body);
    c.extend_from_slice(&crc32(&body).to_be_bytes());
    c
}

/// A PNG whose IHDR announces `w x h` RGBA8, with a tiny IDAT and IEND.
fn png_with_header(w: u32, h: u32) -> Vec<u8> {
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]); // 8 bit, RGBA, deflate, adaptive, no interlace
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(
        b"IDAT",
        &[0x78, 0x9C, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    ));
    png.extend(chunk(b"IEND", &[]));
    png
}

#[test]
fn crc32_matches_the_png_iend_constant() {
    assert_eq!(crc32(b"IEND"), 0xAE42_6082);
}

#[test]
fn zero_sized_image_is_a_decoding_error() {
    let dir = temp_dir("zero");
    for (w, h) in [(0, 0), (0, 5), (5, 0)] {
        let path = dir.join(format!("{w}x{h}.png"));
        std::fs::write(&path, png_with_header(w, h)).unwrap();
        expect_decoding(&path);
    }
}

#[test]
fn huge_header_is_refused_before_allocating() {
    // 100000 x 100000 RGBA8 = 40 GB: refused from the header alone (the file
    // has no pixel data to decode, and 40 GB is never allocated).
    let dir = temp_dir("huge");
    let path = dir.join("huge.png");
    std::fs::write(&path, png_with_header(100_000, 100_000)).unwrap();
    match open(&path) {
        Err(Error::Limits(m)) => {
            assert!(m.contains(&path.display().to_string()), "{m}");
            assert!(m.contains("100000x100000"), "{m}");
            assert!(m.contains("40000000000"), "{m}");
            assert!(m.contains("max_bytes"), "says how to raise the limit: {m}");
        }
        other => panic!("expected a limits error, got {other:?}"),
    }
    // The header itself is fine.
    let info = Image::probe(&path, &LoadOptions::default()).unwrap();
    assert_eq!(
        (info.width, info.height, info.channels),
        (100_000, 100_000, 4)
    );
}

#[test]
fn max_bytes_is_exact() {
    let dir = temp_dir("limit");
    let path = dir.join("a.png");
    noise(32, 16, 4, SampleFormat::U8, ColorSpace::Srgb)
        .save(&path)
        .unwrap();
    let with = |max_bytes| {
        Image::open(
            &path,
            &LoadOptions {
                max_bytes,
                ..Default::default()
            },
        )
    };
    assert!(with(32 * 16 * 4).is_ok());
    assert!(matches!(with(32 * 16 * 4 - 1), Err(Error::Limits(_))));
}

#[test]
fn jpeg_and_radiance_hdr_load_with_the_default_colour_space() {
    let dir = temp_dir("jpeg-hdr");
    // Written with the `image` crate itself (parvo writes only PNG and EXR).
    let jpeg = dir.join("a.jpg");
    let rgb = image::RgbImage::from_fn(16, 8, |x, y| {
        image::Rgb([(x * 16) as u8, (y * 32) as u8, 90])
    });
    rgb.save(&jpeg).unwrap();
    let img = open(&jpeg).unwrap();
    assert_eq!((img.width(), img.height(), img.channels()), (16, 8, 3));
    assert_eq!(
        (img.format(), img.color_space()),
        (SampleFormat::U8, ColorSpace::Srgb)
    );

    let hdr = dir.join("a.hdr");
    let f = image::Rgb32FImage::from_fn(5, 3, |x, _| image::Rgb([x as f32 * 2.0, 0.5, 0.25]));
    image::DynamicImage::ImageRgb32F(f).save(&hdr).unwrap();
    let img = open(&hdr).unwrap();
    assert_eq!((img.width(), img.height(), img.channels()), (5, 3, 3));
    assert_eq!(
        (img.format(), img.color_space()),
        (SampleFormat::F32, ColorSpace::Linear)
    );
    // RGBE keeps 8 mantissa bits: 8.0 and 0.5 are exact.
    assert_eq!(img.texel(4, 0).x, 8.0);
    assert_eq!(img.texel(4, 0).y, 0.5);
}
