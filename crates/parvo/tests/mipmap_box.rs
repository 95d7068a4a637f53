//! The box pyramid: the lecture's formula on tiny images with hand-computed
//! values, NPOT chains, the mean, and premultiplied alpha.

use parvo::{ColorSpace, Image, MipOptions, MipPyramid, SampleFormat, TexelData};

fn f32_linear(w: u32, h: u32, c: u8, values: &[f32]) -> Image {
    Image::new(w, h, c, ColorSpace::Linear, TexelData::F32(values.to_vec())).unwrap()
}

fn build(img: Image) -> MipPyramid {
    MipPyramid::build(img, &MipOptions::default()).unwrap()
}

fn f32s(img: &Image) -> &[f32] {
    match img.data() {
        TexelData::F32(d) => d,
        other => panic!("expected f32 samples, got {:?}", other.format()),
    }
}

fn u8s(img: &Image) -> &[u8] {
    match img.data() {
        TexelData::U8(d) => d,
        other => panic!("expected u8 samples, got {:?}", other.format()),
    }
}

/// A small deterministic hash in [0, 1).
fn hash01(x: u32, y: u32, k: u32) -> f32 {
    let mut h =
        x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ k.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

#[test]
fn lecture_formula_on_a_4x4_linear_image() {
    // C^0 (row-major, row 0 first); values are exact binary fractions so the
    // expected averages are exact too.
    #[rustfmt::skip]
    let c0 = [
        0.0,   0.5,   1.0,  1.0,
        0.25,  0.25,  0.0,  0.5,
        0.125, 0.375, 0.75, 0.25,
        0.5,   1.0,   0.25, 0.75,
    ];
    let p = build(f32_linear(4, 4, 1, &c0));
    assert_eq!(p.level_count(), 3);
    // C^1[i,j] = 1/4 (C^0[2i,2j] + C^0[2i+1,2j] + C^0[2i,2j+1] + C^0[2i+1,2j+1]):
    // (0 + .5 + .25 + .25)/4 = .25, (1 + 1 + 0 + .5)/4 = .625,
    // (.125 + .375 + .5 + 1)/4 = .5, (.75 + .25 + .25 + .75)/4 = .5.
    assert_eq!(f32s(&p.levels()[1]), &[0.25, 0.625, 0.5, 0.5]);
    // C^2 = (.25 + .625 + .5 + .5)/4 = .46875.
    assert_eq!(f32s(&p.levels()[2]), &[0.46875]);
}

#[test]
fn lecture_formula_on_a_2x2_linear_u8_image() {
    // Linear 8-bit: (0 + 100 + 200 + 255)/4 = 138.75 -> 139;
    // (10 + 11 + 12 + 12)/4 = 11.25 -> 11; (1 + 2 + 2 + 2)/4 = 1.75 -> 2.
    let img = Image::new(
        2,
        2,
        3,
        ColorSpace::Linear,
        TexelData::U8(vec![0, 10, 1, 100, 11, 2, 200, 12, 2, 255, 12, 2]),
    )
    .unwrap();
    let p = build(img);
    assert_eq!(p.level_count(), 2);
    assert_eq!(u8s(&p.levels()[1]), &[139, 11, 2]);
}

#[test]
fn lecture_formula_on_a_2x2_srgb8_image_averages_in_linear() {
    // sRGB codes 10, 60, 128, 250 decode to 0.0030353, 0.0451862, 0.2158605,
    // 0.9559733; their mean 0.3050138 encodes to 255 * 0.5882586 = 150.006 -> 150.
    // Averaging the codes instead would give 112. Black and white average to
    // linear 0.5 -> 188 (not 128); a constant code stays.
    let img = Image::new(
        2,
        2,
        3,
        ColorSpace::Srgb,
        TexelData::U8(vec![10, 0, 7, 60, 255, 7, 128, 0, 7, 250, 255, 7]),
    )
    .unwrap();
    let p = build(img);
    assert_eq!(u8s(&p.levels()[1]), &[150, 188, 7]);
}

#[test]
fn level_sizes_follow_floor_n_over_2() {
    let sizes = |w, h| {
        let img = Image::from_fn(w, h, 1, SampleFormat::F32, ColorSpace::Linear, |_, _| {
            [0.5; 4]
        })
        .unwrap();
        build(img)
            .levels()
            .iter()
            .map(|l| (l.width(), l.height()))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        sizes(1, 37),
        [(1, 37), (1, 18), (1, 9), (1, 4), (1, 2), (1, 1)]
    );
    assert_eq!(sizes(3, 3), [(3, 3), (1, 1)]);
    assert_eq!(sizes(5, 7), [(5, 7), (2, 3), (1, 1)]);
    assert_eq!(
        sizes(1000, 600),
        [
            (1000, 600),
            (500, 300),
            (250, 150),
            (125, 75),
            (62, 37),
            (31, 18),
            (15, 9),
            (7, 4),
            (3, 2),
            (1, 1)
        ]
    );
    assert_eq!(MipPyramid::level_sizes(1000, 600), sizes(1000, 600));
    assert_eq!(MipPyramid::level_sizes(1, 1), [(1, 1)]);
}

fn means(img: &Image) -> Vec<f64> {
    let c = img.channels() as usize;
    let d = f32s(img);
    (0..c)
        .map(|k| d.iter().skip(k).step_by(c).map(|&v| v as f64).sum::<f64>() / (d.len() / c) as f64)
        .collect()
}

/// Every level keeps the mean of level 0, for linear float images, to 1e-5
/// (absolute, on values in [0, 1]: the odd-size weights are rounded to f32
/// and each level adds a few ulps of summation error).
#[test]
fn npot_chains_keep_the_mean() {
    for (w, h) in [(1000, 600), (1, 37), (3, 3), (5, 7), (37, 1), (9, 2)] {
        let img = Image::from_fn(w, h, 3, SampleFormat::F32, ColorSpace::Linear, |x, y| {
            [
                hash01(x, y, 0),
                hash01(x, y, 1) * hash01(x, y, 2),
                (x % 7) as f32 / 6.0,
                0.0,
            ]
        })
        .unwrap();
        let m0 = means(&img);
        let p = build(img);
        assert_eq!(
            p.levels().last().map(|l| (l.width(), l.height())),
            Some((1, 1))
        );
        for (d, level) in p.levels().iter().enumerate() {
            for (k, (m, m0)) in means(level).iter().zip(&m0).enumerate() {
                assert!(
                    (m - m0).abs() < 1e-5,
                    "{w}x{h} level {d} channel {k}: mean {m} vs {m0}"
                );
            }
        }
    }
}

#[test]
fn odd_sizes_use_the_polyphase_box_weights() {
    // 3x1 -> 1x1: weights (1, 1, 1)/3. 5x1 -> 2x1 (m = 2): output 0 = (2a + 2b + c)/5,
    // output 1 = (c + 2d + 2e)/5.
    let p = build(f32_linear(3, 1, 1, &[0.0, 0.75, 0.75]));
    assert_eq!(f32s(&p.levels()[1]), &[0.5]);
    let p = build(f32_linear(5, 1, 1, &[0.0, 0.5, 1.0, 0.25, 0.5]));
    let l1 = f32s(&p.levels()[1]);
    assert!(
        (l1[0] - (2.0 * 0.0 + 2.0 * 0.5 + 1.0) / 5.0).abs() < 1e-7,
        "{l1:?}"
    );
    assert!(
        (l1[1] - (1.0 + 2.0 * 0.25 + 2.0 * 0.5) / 5.0).abs() < 1e-7,
        "{l1:?}"
    );
}

#[test]
fn transparent_texels_do_not_bleed_colour() {
    // Transparent red beside opaque green, sRGB RGBA8: the average colour is
    // pure green (premultiplied red weighs 0), alpha (0 + 255)/2 -> 0.5 -> 128.
    // Straight averaging would give (188, 188, 0).
    let red_t = [255, 0, 0, 0];
    let green = [0, 255, 0, 255];
    let data: Vec<u8> = [red_t, green, red_t, green].concat();
    let img = Image::new(2, 2, 4, ColorSpace::Srgb, TexelData::U8(data)).unwrap();
    let p = build(img);
    assert_eq!(u8s(&p.levels()[1]), &[0, 255, 0, 128]);

    // Same on an odd-sized float image, through the general path.
    #[rustfmt::skip]
    let img = f32_linear(3, 1, 4, &[
        1.0, 0.0, 0.0, 0.0,
        0.0, 1.0, 0.0, 1.0,
        1.0, 0.0, 0.0, 0.0,
    ]);
    let l1 = f32s(&build(img).levels()[1]).to_vec();
    assert_eq!(&l1[..3], &[0.0, 1.0, 0.0]);
    assert!((l1[3] - 1.0 / 3.0).abs() < 1e-7);

    // All transparent: colour 0.
    let img = Image::new(
        2,
        1,
        2,
        ColorSpace::Srgb,
        TexelData::U8(vec![200, 0, 100, 0]),
    )
    .unwrap();
    assert_eq!(u8s(&build(img).levels()[1]), &[0, 0]);
}

#[test]
fn sixteen_bit_levels_round_to_nearest() {
    // Linear u16 grey + alpha: alpha (65535 + 0 + 0 + 0)/4 = 16383.75 -> 16384.
    let img = Image::new(
        2,
        2,
        2,
        ColorSpace::Linear,
        TexelData::U16(vec![0, 65535, 1, 0, 1, 0, 1, 0]),
    )
    .unwrap();
    let p = build(img);
    // Colour is premultiplied by alpha: only the first texel has alpha, and
    // its colour is 0, so the result colour is 0; alpha 16384.
    assert_eq!(p.levels()[1].data(), &TexelData::U16(vec![0, 16384]));
    // Grey: (0 + 1 + 1 + 1)/4 = 0.75 -> 1.
    let img = Image::new(
        2,
        2,
        1,
        ColorSpace::Linear,
        TexelData::U16(vec![0, 1, 1, 1]),
    )
    .unwrap();
    assert_eq!(build(img).levels()[1].data(), &TexelData::U16(vec![1]));
}

#[test]
fn levels_keep_format_channels_and_colour_space() {
    for (format, space, c) in [
        (SampleFormat::U8, ColorSpace::Srgb, 4),
        (SampleFormat::U8, ColorSpace::Linear, 1),
        (SampleFormat::U16, ColorSpace::Srgb, 3),
        (SampleFormat::F32, ColorSpace::Linear, 2),
    ] {
        let img = Image::from_fn(13, 8, c, format, space, |x, y| [hash01(x, y, 3); 4]).unwrap();
        let p = build(img);
        assert_eq!(p.level_count(), 4);
        for l in p.levels() {
            assert_eq!(
                (l.format(), l.color_space(), l.channels()),
                (format, space, c)
            );
        }
        assert_eq!(
            p.byte_size() as u64,
            MipPyramid::byte_size_for(13, 8, c, format)
        );
    }
}

#[test]
fn srgb8_pyramid_keeps_the_linear_mean_roughly() {
    // 8-bit storage rounds each level (at most half a code in sRGB); the
    // linear mean stays within 0.5 % of level 0's.
    let img = Image::from_fn(256, 128, 3, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
        [hash01(x, y, 0), hash01(x / 8, y / 8, 1), 0.5, 1.0]
    })
    .unwrap();
    let linear_mean = |l: &Image| {
        let mut s = [0.0f64; 3];
        for y in 0..l.height() {
            for x in 0..l.width() {
                let t = l.texel(x, y);
                s[0] += t.x as f64;
                s[1] += t.y as f64;
                s[2] += t.z as f64;
            }
        }
        s.map(|v| v / (l.width() * l.height()) as f64)
    };
    let m0 = linear_mean(&img);
    let p = build(img);
    for (d, l) in p.levels().iter().enumerate() {
        let m = linear_mean(l);
        for k in 0..3 {
            assert!(
                (m[k] - m0[k]).abs() < 0.005,
                "level {d} channel {k}: {m:?} vs {m0:?}"
            );
        }
    }
}
