//! Alpha-to-coverage preservation: a cut-out texture keeps the fraction of
//! texels passing the alpha test down the chain when it is enabled, and
//! loses it without.

use parvo::{ColorSpace, Image, MipKernel, MipOptions, MipPyramid, SampleFormat, TexelData};

fn hash01(x: u32, y: u32, k: u32) -> f32 {
    let mut h =
        x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ k.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Value noise: bilinear interpolation of hashed lattice values, `cell` texels apart.
fn value_noise(x: u32, y: u32, cell: u32) -> f32 {
    let (fx, fy) = (
        (x % cell) as f32 / cell as f32,
        (y % cell) as f32 / cell as f32,
    );
    let (i, j) = (x / cell, y / cell);
    let l = |a: f32, b: f32, t: f32| a + (b - a) * t;
    l(
        l(hash01(i, j, 5), hash01(i + 1, j, 5), fx),
        l(hash01(i, j + 1, 5), hash01(i + 1, j + 1, 5), fx),
        fy,
    )
}

/// A 256x256 "foliage" cut-out: alpha passes 0.5 where a coarse noise plus a
/// fine per-texel grain exceeds 0.8 (thin, ragged blades) and ramps to 0 and
/// 1 around it (soft edges, so that coverage can be matched finely), so that
/// box-filtered alpha falls below the threshold where blades are sparse.
fn foliage(format: SampleFormat) -> Image {
    Image::from_fn(256, 256, 4, format, ColorSpace::Srgb, |x, y| {
        let p = value_noise(x, y, 32) + 0.6 * (hash01(x, y, 9) - 0.5);
        let a = ((p - 0.8) * 5.0 + 0.5).clamp(0.0, 1.0);
        [0.2, 0.6, 0.1, a]
    })
    .unwrap()
}

fn coverage(img: &Image, t: f32) -> f64 {
    let n = (img.width() * img.height()) as f64;
    let passing = match img.data() {
        TexelData::U8(d) => d
            .iter()
            .skip(3)
            .step_by(4)
            .filter(|&&a| a as f32 / 255.0 >= t)
            .count(),
        TexelData::U16(d) => d
            .iter()
            .skip(3)
            .step_by(4)
            .filter(|&&a| a as f32 / 65535.0 >= t)
            .count(),
        TexelData::F32(d) => d.iter().skip(3).step_by(4).filter(|&&a| a >= t).count(),
    };
    passing as f64 / n
}

fn coverages(options: &MipOptions, format: SampleFormat, t: f32) -> Vec<f64> {
    MipPyramid::build(foliage(format), options)
        .unwrap()
        .levels()
        .iter()
        .map(|l| coverage(l, t))
        .collect()
}

#[test]
fn coverage_is_kept_when_enabled_and_drops_without() {
    let t = 0.5;
    for format in [SampleFormat::U8, SampleFormat::U16, SampleFormat::F32] {
        let plain = coverages(&MipOptions::default(), format, t);
        let kept = coverages(
            &MipOptions {
                alpha_coverage: Some(t),
                ..Default::default()
            },
            format,
            t,
        );
        let c0 = plain[0];
        assert!(c0 > 0.1 && c0 < 0.4, "level 0 coverage {c0}");
        assert_eq!(kept[0], c0);
        // Down to 16x16 (256 texels): within 2 % of level 0's coverage
        // (absolute), i.e. about 5 texels on the smallest level checked.
        for (d, &c) in kept.iter().enumerate().take(5) {
            assert!(
                (c - c0).abs() < 0.02,
                "{format:?} level {d}: {c} vs {c0}\n{kept:?}"
            );
        }
        // Without: the sparse blades average to alpha < 0.5 and vanish.
        assert!(plain[4] < 0.5 * c0, "{format:?}: {plain:?}");
    }
}

#[test]
fn coverage_works_with_the_sinc_kernels() {
    let t = 0.5;
    for kernel in [MipKernel::Kaiser, MipKernel::Lanczos] {
        let kept = coverages(
            &MipOptions {
                kernel,
                alpha_coverage: Some(t),
                ..Default::default()
            },
            SampleFormat::U8,
            t,
        );
        for (d, &c) in kept.iter().enumerate().take(5) {
            assert!((c - kept[0]).abs() < 0.02, "{kernel:?} level {d}: {kept:?}");
        }
    }
}

#[test]
fn bad_thresholds_are_refused_and_opaque_images_are_unchanged() {
    for t in [0.0, -1.0, 1.5, f32::NAN] {
        let options = MipOptions {
            alpha_coverage: Some(t),
            ..Default::default()
        };
        assert!(
            matches!(
                MipPyramid::build(foliage(SampleFormat::U8), &options),
                Err(parvo::Error::Parameter(_))
            ),
            "{t}"
        );
    }
    let rgb = Image::from_fn(8, 8, 3, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
        [hash01(x, y, 1); 4]
    })
    .unwrap();
    let with = MipPyramid::build(
        rgb.clone(),
        &MipOptions {
            alpha_coverage: Some(0.5),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        with,
        MipPyramid::build(rgb, &MipOptions::default()).unwrap()
    );
}
