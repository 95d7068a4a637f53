use super::*;
use crate::color::ColorSpace;
use crate::image::{Image, SampleFormat, TexelData};
use exr::math::RoundingMode;
use exr::prelude::{
    AnyChannel, AnyChannels, Blocks, Compression, Encoding, FlatSamples, Layer, LayerAttributes,
    Levels, LineOrder, Vec2, WritableImage,
};
use std::path::PathBuf;

/// Reading through the texture cache.
mod cache;

pub(super) fn hash(x: u32, y: u32, k: u32) -> u32 {
    let mut h =
        x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ k.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    h
}

/// Noise of `c` channels; with alpha, some texels transparent or partly so.
pub(super) fn noise(w: u32, h: u32, c: u8, format: SampleFormat, space: ColorSpace) -> Image {
    Image::from_fn(w, h, c, format, space, |x, y| {
        let mut v = [0.0; 4];
        for (k, s) in v.iter_mut().enumerate() {
            *s = (hash(x, y, k as u32) & 1023) as f32 / 1023.0;
        }
        let a = if c == 2 { 1 } else { 3 };
        v[a] = match hash(x, y, 9) % 4 {
            0 => 0.0,
            1 => v[a],
            _ => 1.0,
        };
        v
    })
    .unwrap()
}

pub(super) struct Dir(pub(super) PathBuf);

impl Dir {
    pub(super) fn new(name: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("parvo-tiled-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

pub(super) fn tx(tile: u32, format: TxFormat, mip: MipOptions) -> TxOptions {
    TxOptions { tile, format, mip }
}

pub(super) fn open(path: &Path) -> Result<MipPyramid> {
    MipPyramid::open(path, &LoadOptions::default(), &MipOptions::default())
}

fn f32s(level: &Image) -> &[f32] {
    match level.data() {
        TexelData::F32(d) => d,
        _ => panic!("tiled levels load as float"),
    }
}

/// The bound of one rounding to half: relative 2^-11 for normal numbers,
/// absolute 2^-25 (half an ulp of the subnormals) below 2^-14.
fn half_bound(v: f32) -> f32 {
    (v.abs() * (-11f32).exp2()).max((-25f32).exp2())
}

#[test]
fn half_levels_are_the_in_memory_pyramid_rounded_to_half() {
    let d = Dir::new("half");
    for (c, w, h, tile) in [
        (3u8, 37u32, 20u32, 8u32),
        (4, 64, 64, 16),
        (1, 5, 9, 8),
        (2, 9, 33, 8),
    ] {
        let img = noise(w, h, c, SampleFormat::U8, ColorSpace::Srgb);
        let built = MipPyramid::build(img, &MipOptions::default()).unwrap();
        let path = d.0.join(format!("t{c}.exr"));
        built
            .write_tx(&path, &tx(tile, TxFormat::Half, MipOptions::default()))
            .unwrap();
        let read = open(&path).unwrap();
        assert_eq!(read.level_count(), built.level_count(), "{c} channels");
        for (l, (r, b)) in read.levels().iter().zip(built.levels()).enumerate() {
            assert_eq!((r.width(), r.height()), (b.width(), b.height()));
            assert_eq!(r.channels(), c);
            assert_eq!(r.color_space(), ColorSpace::Linear);
            // Linear straight-alpha values by the image's own general accessor
            // (independent of the writer's conversion).
            let want: Vec<f32> = (0..b.height())
                .flat_map(|y| (0..b.width()).map(move |x| (x, y)))
                .flat_map(|(x, y)| {
                    let t = b.texel(x, y);
                    let all = [t.x, t.y, t.z, t.w];
                    match c {
                        1 => vec![t.x],
                        2 => vec![t.x, t.w],
                        _ => all[..c as usize].to_vec(),
                    }
                })
                .collect();
            let got = f32s(r);
            for (t, (g, x)) in got
                .chunks_exact(c as usize)
                .zip(want.chunks_exact(c as usize))
                .enumerate()
            {
                // Colour is stored premultiplied: compare premultiplied values.
                let (ga, xa) = if c.is_multiple_of(2) {
                    (g[c as usize - 1], x[c as usize - 1])
                } else {
                    (1.0, 1.0)
                };
                for k in 0..c as usize {
                    let (gv, xv) = if c.is_multiple_of(2) && k != c as usize - 1 {
                        (g[k] * ga, x[k] * xa)
                    } else {
                        (g[k], x[k])
                    };
                    if !c.is_multiple_of(2) {
                        // No alpha: exactly the value rounded to half.
                        assert_eq!(gv, half::f16::from_f32(xv).to_f32(), "level {l} texel {t}");
                    }
                    let bound = half_bound(xv) * 1.01 + f32::EPSILON * xv.abs();
                    assert!(
                        (gv - xv).abs() <= bound,
                        "{c} channels, level {l}, texel {t}, channel {k}: {gv} vs {xv}"
                    );
                }
            }
        }
    }
}

#[test]
fn float_levels_are_the_in_memory_pyramid_exactly_for_every_kernel() {
    let d = Dir::new("float");
    let img = noise(45, 30, 4, SampleFormat::F32, ColorSpace::Linear);
    for kernel in [MipKernel::Box, MipKernel::Kaiser, MipKernel::Lanczos] {
        let mip = MipOptions {
            kernel,
            wrap: [Wrap::MirroredRepeat, Wrap::ClampToEdge],
            ..MipOptions::default()
        };
        let built = MipPyramid::build(img.clone(), &mip).unwrap();
        // Premultiplying and dividing again is not exact: compare opaque
        // colour channels exactly, using the RGB pyramid.
        let rgb = MipPyramid::build(img.without_alpha(), &mip).unwrap();
        let path = d.0.join("f.exr");
        rgb.write_tx(&path, &tx(16, TxFormat::Float, mip)).unwrap();
        let read = open(&path).unwrap();
        assert_eq!(read, rgb, "{kernel:?}");
        let info = TiledInfo::probe(&path).unwrap().unwrap();
        assert_eq!(info.format, TxFormat::Float);
        assert_eq!(info.wrap_modes.as_deref(), Some("mirror,clamp"));
        built
            .write_tx(&path, &tx(16, TxFormat::Float, mip))
            .unwrap();
        assert_eq!(open(&path).unwrap().level_count(), built.level_count());
    }
}

#[test]
fn probe_lists_the_levels_and_tiles() {
    let d = Dir::new("probe");
    let img = noise(300, 70, 3, SampleFormat::U8, ColorSpace::Srgb);
    let p = MipPyramid::build(img, &MipOptions::default()).unwrap();
    let path = d.0.join("p.exr");
    p.write_tx(&path, &TxOptions::default()).unwrap();
    let info = TiledInfo::probe(&path).unwrap().unwrap();
    assert_eq!((info.width, info.height, info.channels), (300, 70, 3));
    assert_eq!((info.tile_width, info.tile_height), (64, 64));
    assert_eq!(info.levels, TiledLevels::MipMap);
    assert_eq!(info.level_sizes, MipPyramid::level_sizes(300, 70));
    assert_eq!(info.level_sizes.len(), 9);
    assert_eq!(info.format, TxFormat::Half);
    assert_eq!(info.wrap_modes.as_deref(), Some("periodic,periodic"));
    // A PNG is not a tiled file.
    let png = d.0.join("p.png");
    p.base().save(&png).unwrap();
    assert_eq!(TiledInfo::probe(&png).unwrap(), None);
    // `Image::save` writes OpenEXR as one tiled level: an image, not a pyramid.
    let flat = d.0.join("flat.exr");
    p.base().save(&flat).unwrap();
    let info = TiledInfo::probe(&flat).unwrap().unwrap();
    assert_eq!(info.levels, TiledLevels::Single);
    assert_eq!(info.level_sizes, vec![(300, 70)]);
    assert_eq!(open(&flat).unwrap().level_count(), 9);
}

#[test]
fn the_bytes_do_not_depend_on_the_thread_count() {
    let d = Dir::new("threads");
    let img = noise(200, 130, 4, SampleFormat::U8, ColorSpace::Srgb);
    let p = MipPyramid::build(img, &MipOptions::default()).unwrap();
    let write = |n: usize, name: &str| {
        let path = d.0.join(name);
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| p.write_tx(&path, &tx(32, TxFormat::Half, MipOptions::default())))
            .unwrap();
        std::fs::read(path).unwrap()
    };
    let (one, four) = (write(1, "one.exr"), write(4, "four.exr"));
    let first = one.iter().zip(&four).position(|(a, b)| a != b);
    assert!(
        one == four,
        "{} vs {} bytes, first difference at {first:?}",
        one.len(),
        four.len()
    );
}

#[test]
fn bad_tile_sizes_are_refused_on_writing() {
    let d = Dir::new("badtile");
    let p = MipPyramid::build(
        noise(16, 16, 3, SampleFormat::U8, ColorSpace::Srgb),
        &MipOptions::default(),
    )
    .unwrap();
    for tile in [0, 4, 48, 8192] {
        let path = d.0.join("t.exr");
        let e = p
            .write_tx(&path, &tx(tile, TxFormat::Half, MipOptions::default()))
            .unwrap_err();
        assert!(e.to_string().contains("power of two"), "{e}");
        assert!(!path.exists());
    }
}

/// Writes a tiled file with the exr crate directly (layouts parvo does not write).
fn write_raw(path: &Path, size: usize, tile: usize, levels: Levels<FlatSamples>, names: &[&str]) {
    let channels = AnyChannels::sort(
        names
            .iter()
            .map(|&n| AnyChannel::new(n, levels.clone()))
            .collect(),
    );
    let layer = Layer::new(
        Vec2(size, size),
        LayerAttributes::default(),
        Encoding {
            compression: Compression::ZIP16,
            blocks: Blocks::Tiles(Vec2(tile, tile)),
            line_order: LineOrder::Increasing,
        },
        channels,
    );
    exr::prelude::Image::from_layer(layer)
        .write()
        .to_file(path)
        .unwrap();
}

fn mip_levels(size: usize, round: RoundingMode) -> Vec<FlatSamples> {
    exr::meta::mip_map_levels(round, Vec2(size, size))
        .map(|(_, s)| FlatSamples::F32(vec![0.5; s.area()]))
        .collect()
}

#[test]
fn other_layouts_are_built_or_refused_with_a_clear_error() {
    let d = Dir::new("layouts");
    // A single-level tiled file is an ordinary image: its pyramid is built.
    let single = d.0.join("single.exr");
    write_raw(
        &single,
        20,
        8,
        Levels::Singular(FlatSamples::F32(vec![0.25; 400])),
        &["R", "G", "B"],
    );
    let info = TiledInfo::probe(&single).unwrap().unwrap();
    assert_eq!(info.levels, TiledLevels::Single);
    let p = open(&single).unwrap();
    assert_eq!(p.level_count(), 5);
    // Rounded-up levels and rip maps are refused.
    let up = d.0.join("up.exr");
    write_raw(
        &up,
        20,
        8,
        Levels::Mip {
            rounding_mode: RoundingMode::Up,
            level_data: mip_levels(20, RoundingMode::Up),
        },
        &["Y"],
    );
    let e = open(&up).unwrap_err().to_string();
    assert!(e.contains("up.exr") && e.contains("rounded up"), "{e}");
    // A tile side that is not a power of two.
    let odd = d.0.join("odd.exr");
    write_raw(
        &odd,
        20,
        12,
        Levels::Mip {
            rounding_mode: RoundingMode::Down,
            level_data: mip_levels(20, RoundingMode::Down),
        },
        &["Y"],
    );
    let e = open(&odd).unwrap_err().to_string();
    assert!(e.contains("odd.exr") && e.contains("12x12"), "{e}");
    // Channels that are not a texture's.
    let z = d.0.join("z.exr");
    write_raw(
        &z,
        16,
        8,
        Levels::Mip {
            rounding_mode: RoundingMode::Down,
            level_data: mip_levels(16, RoundingMode::Down),
        },
        &["Z"],
    );
    let e = open(&z).unwrap_err().to_string();
    assert!(e.contains("z.exr") && e.contains("channels Z"), "{e}");
    // A good OpenEXR-crate mip map loads with its levels.
    let good = d.0.join("good.exr");
    write_raw(
        &good,
        20,
        8,
        Levels::Mip {
            rounding_mode: RoundingMode::Down,
            level_data: mip_levels(20, RoundingMode::Down),
        },
        &["Y"],
    );
    let p = open(&good).unwrap();
    assert_eq!(p.level_count(), 5);
    assert!(p.levels().iter().all(|l| f32s(l).iter().all(|&v| v == 0.5)));
}

#[test]
fn truncated_and_corrupt_files_are_errors_that_name_the_file_and_tile() {
    let d = Dir::new("broken");
    let img = noise(128, 96, 4, SampleFormat::U8, ColorSpace::Srgb);
    let p = MipPyramid::build(img, &MipOptions::default()).unwrap();
    let path = d.0.join("good.exr");
    p.write_tx(&path, &tx(16, TxFormat::Half, MipOptions::default()))
        .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let broken = d.0.join("broken.exr");
    // Truncated anywhere after the header: never a panic, always an error
    // naming the file (and a tile once the tile data is reached).
    for cut in (bytes.len() / 20..bytes.len()).step_by(bytes.len() / 23) {
        std::fs::write(&broken, &bytes[..cut]).unwrap();
        match open(&broken) {
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("broken.exr"), "cut at {cut}: {e}");
                assert!(
                    e.contains("tile") || e.contains("offset"),
                    "cut at {cut}: {e}"
                );
            }
            Ok(_) => panic!("cut at {cut} of {}: loaded", bytes.len()),
        }
    }
    // Corrupt tile data (bytes flipped inside the compressed tiles).
    let mut hits = 0;
    for at in (bytes.len() / 3..bytes.len()).step_by(bytes.len() / 17) {
        let mut b = bytes.clone();
        for v in &mut b[at..(at + 64).min(bytes.len())] {
            *v ^= 0x5A;
        }
        std::fs::write(&broken, &b).unwrap();
        if let Err(e) = open(&broken) {
            let e = e.to_string();
            assert!(e.contains("broken.exr") && e.contains("tile"), "{e}");
            hits += 1;
        }
    }
    assert!(hits > 0, "no corruption was detected");
}

#[test]
fn the_size_limit_is_checked_before_reading() {
    let d = Dir::new("limit");
    let p = MipPyramid::build(
        noise(64, 64, 4, SampleFormat::U8, ColorSpace::Srgb),
        &MipOptions::default(),
    )
    .unwrap();
    let path = d.0.join("big.exr");
    p.write_tx(&path, &TxOptions::default()).unwrap();
    let load = LoadOptions {
        max_bytes: 64 * 64 * 4 * 4 - 1,
        ..LoadOptions::default()
    };
    let e = MipPyramid::open(&path, &load, &MipOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Limits(_)), "{e}");
    assert!(e.to_string().contains("big.exr"), "{e}");
    let load = LoadOptions {
        max_bytes: 64 * 64 * 4 * 4,
        ..LoadOptions::default()
    };
    assert!(MipPyramid::open(&path, &load, &MipOptions::default()).is_ok());
}
