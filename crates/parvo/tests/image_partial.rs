//! Partial decodes: a truncated or corrupt PNG, JPEG, OpenEXR or Radiance
//! HDR file is an error naming the file, never an image whose lower part is
//! grey or black. Every file is encoded here with the `image` crate, then cut
//! or damaged; a cut or a flip either gives a decoding error or, where it only
//! touches bytes after the image data, exactly the original texels.

use image::ImageEncoder;
use parvo::{Asset, AssetOptions, ColorSpace, Error, Image, LoadOptions, TexelData};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "parvo-image-partial-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const W: u32 = 64;
const H: u32 = 48;

/// Smooth gradients plus a hashed grain: enough detail that every format
/// spends most of its bytes on texel data.
fn rgb8() -> Vec<u8> {
    let mut v = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let g = (x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503)) >> 27;
            v.extend_from_slice(&[(x * 4) as u8, (y * 5) as u8, ((x + y) * 2 + g) as u8]);
        }
    }
    v
}

fn rgb32f() -> Vec<u8> {
    rgb8()
        .iter()
        .flat_map(|&b| (b as f32 / 64.0).to_ne_bytes())
        .collect()
}

fn encode(format: &str) -> Vec<u8> {
    let mut out = Vec::new();
    match format {
        "png" => image::codecs::png::PngEncoder::new(&mut out)
            .write_image(&rgb8(), W, H, image::ExtendedColorType::Rgb8)
            .unwrap(),
        "jpg" => image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90)
            .write_image(&rgb8(), W, H, image::ExtendedColorType::Rgb8)
            .unwrap(),
        "exr" => {
            let mut c = std::io::Cursor::new(Vec::new());
            image::codecs::openexr::OpenExrEncoder::new(&mut c)
                .write_image(&rgb32f(), W, H, image::ExtendedColorType::Rgb32F)
                .unwrap();
            out = c.into_inner();
        }
        "hdr" => image::codecs::hdr::HdrEncoder::new(&mut out)
            .write_image(&rgb32f(), W, H, image::ExtendedColorType::Rgb32F)
            .unwrap(),
        _ => unreachable!(),
    }
    out
}

fn open(path: &Path) -> parvo::Result<Image> {
    Image::open(path, &LoadOptions::default())
}

/// `bytes` written to `dir/name` must be refused with a decoding error
/// naming the file, both from a file and from memory.
fn expect_refused(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let from_memory = Image::decode(bytes, &path, &LoadOptions::default());
    for got in [open(&path), from_memory] {
        match got {
            Err(e @ Error::Decoding { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(&path.display().to_string()), "{msg}");
            }
            Ok(img) => panic!(
                "{name} ({} of the bytes): loaded as a {}x{} image instead of an error",
                bytes.len(),
                img.width(),
                img.height()
            ),
            Err(e) => panic!("{name}: expected a decoding error, got {e}"),
        }
    }
    open(&path).unwrap_err().to_string()
}

/// `bytes` must be refused, or load to exactly `whole`.
fn expect_refused_or_whole(dir: &Path, name: &str, bytes: &[u8], whole: &Image) {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    match open(&path) {
        Err(e @ Error::Decoding { .. }) => {
            assert!(e.to_string().contains(&path.display().to_string()), "{e}")
        }
        Err(e) => panic!("{name}: expected a decoding error, got {e}"),
        Ok(img) => assert!(img == *whole, "{name}: a changed image loaded silently"),
    }
}

/// The offset where the texel data ends and only trailing bytes follow:
/// the JPEG end-of-image marker, the PNG `IEND` chunk; EXR and HDR have no
/// trailer.
fn data_end(format: &str, bytes: &[u8]) -> usize {
    match format {
        "jpg" => bytes.len() - 2,
        "png" => bytes.len() - 12,
        _ => bytes.len(),
    }
}

/// Where a format's texel data starts (after the header), roughly: cuts
/// from here on are inside the data.
fn data_start(format: &str, bytes: &[u8]) -> usize {
    let find = |pat: &[u8]| bytes.windows(pat.len()).position(|w| w == pat).unwrap();
    match format {
        "jpg" => find(&[0xFF, 0xDA]) + 14,
        "png" => find(b"IDAT") + 4,
        "hdr" => find(b"\n\n").max(find(b"+X")) + 8,
        _ => 400,
    }
}

#[test]
fn every_decoder_refuses_every_cut_inside_the_texel_data() {
    let dir = temp_dir("cuts");
    for format in ["png", "jpg", "exr", "hdr"] {
        let bytes = encode(format);
        let whole = Image::decode(&bytes, Path::new(format), &LoadOptions::default()).unwrap();
        assert_eq!((whole.width(), whole.height()), (W, H), "{format}");
        let (start, end) = (data_start(format, &bytes), data_end(format, &bytes));
        assert!(start + 64 < end, "{format}: {start}..{end}");
        // Cuts in the header, then 24 cuts spread over the data up to 16
        // bytes before its end: texels are missing, so each is an error.
        let mut cuts: Vec<usize> = vec![0, 1, 2, 4, 8, 16, start / 2];
        cuts.extend((0..=24).map(|k| start + (end - 16 - start) * k / 24));
        for cut in cuts {
            expect_refused(&dir, &format!("cut-{cut}.{format}"), &bytes[..cut]);
        }
        // The last bytes of the data (checksums, padding bits) and the
        // trailer: an error, or the whole picture.
        for cut in end - 15..bytes.len() {
            expect_refused_or_whole(&dir, &format!("tail-{cut}.{format}"), &bytes[..cut], &whole);
        }
    }
}

#[test]
fn a_truncated_jpeg_names_the_file_and_says_why() {
    let dir = temp_dir("jpeg-msg");
    let bytes = encode("jpg");
    let msg = expect_refused(&dir, "half.jpg", &bytes[..bytes.len() / 2]);
    assert!(msg.contains("half.jpg") && msg.contains("JPEG"), "{msg}");
}

#[test]
fn corrupt_jpeg_scan_data_is_refused() {
    let dir = temp_dir("jpeg-corrupt");
    let bytes = encode("jpg");
    let (start, end) = (data_start("jpg", &bytes), data_end("jpg", &bytes));
    // A run of one bits (stuffed `FF 00` pairs) is no valid Huffman code.
    for at in [start + 8, (start + end) / 2, end - 40] {
        let mut bad = bytes.clone();
        for (i, b) in bad[at..at + 16].iter_mut().enumerate() {
            *b = if i % 2 == 0 { 0xFF } else { 0x00 };
        }
        expect_refused(&dir, &format!("ones-{at}.jpg"), &bad);
    }
    // A marker in the middle of the scan that has no business there.
    let mut bad = bytes.clone();
    let mid = (start + end) / 2;
    bad[mid..mid + 2].copy_from_slice(&[0xFF, 0xC4]);
    expect_refused(&dir, "marker.jpg", &bad);
}

#[test]
fn corrupt_png_data_is_refused_by_its_checksums() {
    let dir = temp_dir("png-corrupt");
    let bytes = encode("png");
    let (start, end) = (data_start("png", &bytes), data_end("png", &bytes));
    for k in 0..16 {
        let at = start + 4 + (end - start - 12) * k / 16;
        let mut bad = bytes.clone();
        bad[at] ^= 0x10;
        expect_refused(&dir, &format!("flip-{at}.png"), &bad);
    }
}

#[test]
fn byte_flips_never_panic_and_never_change_the_size() {
    // JPEG, EXR and HDR carry no checksum over their texels: a flipped bit
    // may decode to other colours. It must still give an error naming the
    // file or a whole image of the header's size, never a panic.
    let dir = temp_dir("flips");
    for format in ["jpg", "exr", "hdr"] {
        let bytes = encode(format);
        for k in 0..64 {
            let at = bytes.len() * k / 64;
            let mut bad = bytes.clone();
            bad[at] ^= 0xA5;
            let path = dir.join(format!("flip-{at}.{format}"));
            std::fs::write(&path, &bad).unwrap();
            match open(&path) {
                Ok(img) => assert_eq!((img.width(), img.height()), (W, H), "{}", path.display()),
                Err(e) => assert!(e.to_string().contains(&path.display().to_string()), "{e}"),
            }
        }
    }
}

#[test]
fn a_jpeg_with_fill_bytes_between_headers_still_loads_and_its_truncation_is_caught() {
    // Real files have stray bytes between header segments; strict decoding
    // refuses those headers, the lenient fallback needs the end marker.
    let dir = temp_dir("jpeg-fill");
    let bytes = encode("jpg");
    let whole = Image::decode(&bytes, Path::new("a.jpg"), &LoadOptions::default()).unwrap();
    let dqt = bytes.windows(2).position(|w| w == [0xFF, 0xDB]).unwrap();
    let mut padded = bytes[..dqt].to_vec();
    padded.extend_from_slice(&[0x00; 8]);
    padded.extend_from_slice(&bytes[dqt..]);
    let path = dir.join("padded.jpg");
    std::fs::write(&path, &padded).unwrap();
    assert!(open(&path).unwrap() == whole);
    let msg = expect_refused(&dir, "padded-cut.jpg", &padded[..padded.len() * 2 / 3]);
    assert!(msg.contains("end-of-image marker"), "{msg}");
}

#[test]
fn jpeg_texels_are_those_image_decodes() {
    // The strict decoder gives the same texels as `image`'s own JPEG path
    // on a whole file, for grey and colour.
    for (color, c) in [
        (image::ExtendedColorType::L8, 1usize),
        (image::ExtendedColorType::Rgb8, 3),
    ] {
        let src: Vec<u8> = rgb8().chunks(3).flat_map(|p| &p[..c]).copied().collect();
        let mut bytes = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 85)
            .write_image(&src, W, H, color)
            .unwrap();
        let ours = Image::decode(&bytes, Path::new("a.jpg"), &LoadOptions::default()).unwrap();
        let theirs = image::load_from_memory(&bytes).unwrap();
        assert_eq!(ours.channels() as usize, c);
        assert_eq!(ours.color_space(), ColorSpace::Srgb);
        let expected = match c {
            1 => theirs.into_luma8().into_raw(),
            _ => theirs.into_rgb8().into_raw(),
        };
        assert!(*ours.data() == TexelData::U8(expected));
    }
}

#[test]
fn a_truncated_jpeg_texture_is_a_warning_and_the_material_colour() {
    let dir = temp_dir("obj");
    let bytes = encode("jpg");
    std::fs::write(dir.join("cut.jpg"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl m\nKd 0.2 0.6 0.3\nmap_Kd cut.jpg\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    let asset = Asset::load(&dir.join("m.obj"), &AssetOptions::default()).unwrap();
    let warning = asset
        .warnings
        .iter()
        .find(|w| w.contains("cut.jpg"))
        .unwrap_or_else(|| panic!("no warning names cut.jpg: {:?}", asset.warnings));
    assert!(warning.contains("JPEG"), "{warning}");
    // The material keeps its colour and has no texture.
    assert!(asset.textures.is_empty(), "{:?}", asset.texture_names);
}
