//! Crop windows: bands of a frame rendered apart and stitched are byte for
//! byte the unsplit render, for odd sizes (tiles cut at the borders), band
//! counts that cut tiles anywhere, several samples per pixel, filters,
//! transparent surfaces and a transparent background; a window anywhere
//! is that part of the frame; bad windows are errors.

use parvo::{render, Crop, Filter, PixelFormat, RenderLimits, RenderOptions, Scene, TexelData};
use std::path::{Path, PathBuf};

fn scene(rel: &str, width: u32, height: u32, spp: u32) -> Scene {
    let path: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(rel);
    let mut s = Scene::load(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
    s.image.width = width;
    s.image.height = height;
    s.image.spp = spp;
    s
}

fn samples(s: &Scene, format: PixelFormat, crop: Option<Crop>) -> (Vec<u8>, u32, u32, usize) {
    let r = render(
        s,
        &RenderOptions {
            format,
            crop,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", s.path.display()));
    let (w, h, c) = (r.image.width(), r.image.height(), r.image.channels());
    let bytes = match r.image.into_data() {
        TexelData::U8(d) => d,
        TexelData::F32(d) => d.iter().flat_map(|v| v.to_bits().to_le_bytes()).collect(),
        _ => panic!("unexpected sample type"),
    };
    (bytes, w, h, c as usize)
}

/// The frame rendered in `n` row bands, stitched.
fn stitched(s: &Scene, format: PixelFormat, n: u32) -> Vec<u8> {
    let (w, h) = (s.image.width, s.image.height);
    let mut out = Vec::new();
    for i in 0..n {
        let band = Crop::band(w, h, i, n);
        let (bytes, bw, bh, _) = samples(s, format, Some(band));
        assert_eq!((bw, bh), (w, band.height()), "band {i} of {n}");
        out.extend_from_slice(&bytes);
    }
    out
}

fn check_bands(s: &Scene, format: PixelFormat, counts: &[u32], what: &str) {
    let (full, ..) = samples(s, format, None);
    // The comparison is worth something only on a non-uniform image.
    assert!(
        full.iter().any(|&b| b != full[0]),
        "{what}: a uniform image"
    );
    for &n in counts {
        let bands = stitched(s, format, n);
        assert_eq!(bands.len(), full.len(), "{what}, {n} bands");
        if let Some(at) = bands.iter().zip(&full).position(|(a, b)| a != b) {
            panic!("{what}, {n} bands: first different byte at {at}");
        }
    }
}

#[test]
fn bands_stitch_to_the_unsplit_render() {
    // 97 x 61: one tile row, the second tile column 33 wide.
    let s = scene("showcase.toml", 97, 61, 1);
    check_bands(&s, PixelFormat::U8, &[1, 2, 3, 7], "showcase 97x61");
    // 131 x 150, 5 samples (a lattice): bands cut the tile rows anywhere.
    let s = scene("showcase.toml", 131, 150, 5);
    check_bands(&s, PixelFormat::U8, &[2, 3, 7], "showcase 131x150 spp 5");
    check_bands(&s, PixelFormat::F32, &[3], "showcase 131x150 spp 5, float");
}

#[test]
fn bands_stitch_with_every_filter_and_transparency() {
    for filter in [Filter::Trilinear, Filter::Ewa, Filter::Area, Filter::Fpa] {
        let mut s = scene("bench/plane_grazing.toml", 97, 61, 4);
        s.set_filter(filter);
        check_bands(&s, PixelFormat::U8, &[2, 7], &format!("plane {filter:?}"));
    }
    // Blended transparent surfaces (the A-buffer), with a transparent
    // background (RGBA, straight colour) and in float (premultiplied).
    let mut s = scene("modes/alpha.toml", 97, 61, 4);
    check_bands(&s, PixelFormat::U8, &[3], "alpha");
    s.image.transparent = true;
    check_bands(
        &s,
        PixelFormat::U8,
        &[2, 7],
        "alpha, transparent background",
    );
    check_bands(&s, PixelFormat::F32, &[3], "alpha, transparent, float");
    // Shadow maps.
    let s = scene("shadows/spot.toml", 97, 61, 1);
    check_bands(&s, PixelFormat::U8, &[3], "spot shadows");
}

#[test]
fn a_window_anywhere_is_that_part_of_the_frame() {
    let s = scene("showcase.toml", 150, 131, 2);
    let (full, w, _, c) = samples(&s, PixelFormat::U8, None);
    // Not on tile borders, in the middle of tiles on all four sides.
    let crop = Crop {
        x0: 37,
        y0: 50,
        x1: 101,
        y1: 77,
    };
    let (got, cw, ch, _) = samples(&s, PixelFormat::U8, Some(crop));
    assert_eq!((cw, ch), (64, 27));
    let mut want = Vec::new();
    for y in crop.y0..crop.y1 {
        let at = (y * w + crop.x0) as usize * c;
        want.extend_from_slice(&full[at..at + (crop.width() as usize) * c]);
    }
    assert!(got == want, "the window differs from the frame's pixels");
    // One pixel.
    let px = Crop {
        x0: 149,
        y0: 130,
        x1: 150,
        y1: 131,
    };
    let (one, ..) = samples(&s, PixelFormat::U8, Some(px));
    let at = (130 * w + 149) as usize * c;
    assert_eq!(one, full[at..at + c]);
}

#[test]
fn bad_windows_are_errors_and_the_memory_limit_counts_the_window() {
    let s = scene("showcase.toml", 97, 61, 1);
    for crop in [
        Crop {
            x0: 0,
            y0: 0,
            x1: 98,
            y1: 61,
        },
        Crop {
            x0: 5,
            y0: 0,
            x1: 5,
            y1: 10,
        },
        Crop {
            x0: 0,
            y0: 40,
            x1: 97,
            y1: 30,
        },
    ] {
        let options = RenderOptions {
            crop: Some(crop),
            ..Default::default()
        };
        let e = render(&s, &options).expect_err("an error").to_string();
        assert!(e.contains("crop window"), "{e}");
    }
    // A frame over the memory limit renders in a band under it.
    let mut big = scene("showcase.toml", 4000, 3000, 1);
    big.objects.clear();
    let limits = RenderLimits {
        max_bytes: 64 << 20,
        ..Default::default()
    };
    let full = RenderOptions {
        limits,
        ..Default::default()
    };
    assert!(matches!(render(&big, &full), Err(parvo::Error::Limits(_))));
    let band = RenderOptions {
        limits,
        crop: Some(Crop::band(4000, 3000, 0, 30)),
        ..Default::default()
    };
    let r = render(&big, &band).unwrap();
    assert_eq!((r.image.width(), r.image.height()), (4000, 100));
}

#[test]
fn windows_parse_from_text() {
    let c: Crop = "0, 10,640,120".parse().unwrap();
    assert_eq!(
        c,
        Crop {
            x0: 0,
            y0: 10,
            x1: 640,
            y1: 120
        }
    );
    for bad in ["", "1,2,3", "1,2,3,4,5", "a,0,1,1", "-1,0,1,1"] {
        assert!(bad.parse::<Crop>().is_err(), "{bad:?}");
    }
    // Bands cover the rows once, in order.
    let rows: Vec<(u32, u32)> = (0..7)
        .map(|i| {
            let b = Crop::band(10, 61, i, 7);
            (b.y0, b.y1)
        })
        .collect();
    assert_eq!(rows[0].0, 0);
    assert_eq!(rows[6].1, 61);
    assert!(rows.windows(2).all(|p| p[0].1 == p[1].0 && p[0].0 < p[0].1));
}
