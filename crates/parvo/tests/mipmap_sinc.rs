//! Kaiser and Lanczos pyramids: constants stay constant, the mean is kept
//! approximately, wrap modes are honoured.

use parvo::{ColorSpace, Image, MipKernel, MipOptions, MipPyramid, SampleFormat, TexelData, Wrap};

fn hash01(x: u32, y: u32, k: u32) -> f32 {
    let mut h =
        x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ k.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

const KERNELS: [MipKernel; 2] = [MipKernel::Kaiser, MipKernel::Lanczos];
const WRAPS: [Wrap; 4] = [
    Wrap::Repeat,
    Wrap::MirroredRepeat,
    Wrap::ClampToEdge,
    Wrap::ClampToBorder,
];

fn options(kernel: MipKernel, wrap: Wrap) -> MipOptions {
    MipOptions {
        kernel,
        wrap: [wrap; 2],
        alpha_coverage: None,
    }
}

#[test]
fn a_constant_image_stays_constant() {
    for kernel in KERNELS {
        for wrap in WRAPS {
            for (w, h) in [(64, 64), (37, 10), (5, 7), (1, 9)] {
                let rgba = [200u8, 100, 50, 77];
                let data = rgba.repeat((w * h) as usize);
                let img = Image::new(w, h, 4, ColorSpace::Srgb, TexelData::U8(data)).unwrap();
                let p = MipPyramid::build(img, &options(kernel, wrap)).unwrap();
                for (d, l) in p.levels().iter().enumerate() {
                    let TexelData::U8(s) = l.data() else { panic!() };
                    assert!(
                        s.chunks_exact(4).all(|t| t == rgba),
                        "{kernel:?} {wrap:?} {w}x{h} level {d}: {:?}",
                        &s[..4]
                    );
                }
                let f = Image::from_fn(w, h, 1, SampleFormat::F32, ColorSpace::Linear, |_, _| {
                    [0.3; 4]
                })
                .unwrap();
                let p = MipPyramid::build(f, &options(kernel, wrap)).unwrap();
                for l in p.levels() {
                    let TexelData::F32(s) = l.data() else {
                        panic!()
                    };
                    assert!(
                        s.iter().all(|&v| (v - 0.3).abs() < 1e-6),
                        "{kernel:?} {wrap:?}: {s:?}"
                    );
                }
            }
        }
    }
}

fn mean(img: &Image) -> f64 {
    let TexelData::F32(d) = img.data() else {
        panic!()
    };
    d.iter().map(|&v| v as f64).sum::<f64>() / d.len() as f64
}

#[test]
fn the_mean_is_kept_approximately() {
    // Windowed sincs are not exactly mean-preserving near the border or on
    // odd sizes; with repeat on a power of two they nearly are. Tolerance:
    // 1e-3 absolute on noise in [0, 1] (the box keeps it to 1e-6).
    for kernel in KERNELS {
        for (w, h, wrap, tol) in [
            (128, 64, Wrap::Repeat, 1e-4),
            (128, 64, Wrap::MirroredRepeat, 1e-3),
            (100, 60, Wrap::ClampToEdge, 1e-2),
        ] {
            let img = Image::from_fn(w, h, 1, SampleFormat::F32, ColorSpace::Linear, |x, y| {
                [hash01(x, y, 0); 4]
            })
            .unwrap();
            let m0 = mean(&img);
            let p = MipPyramid::build(img, &options(kernel, wrap)).unwrap();
            for (d, l) in p.levels().iter().enumerate().take(4) {
                assert!(
                    (mean(l) - m0).abs() < tol,
                    "{kernel:?} {wrap:?} {w}x{h} level {d}: {} vs {m0}",
                    mean(l)
                );
            }
        }
    }
}

#[test]
fn sinc_kernels_are_sharper_than_the_box_and_clamped() {
    // A 2-texel-wide bright line on black (columns 31, 32), 64x64: on level 1
    // the box gives 0.5 on output columns 15 and 16; the sincs keep more of
    // the peak, and their negative lobes are clamped (colour >= 0).
    let img = Image::from_fn(64, 64, 1, SampleFormat::F32, ColorSpace::Linear, |x, _| {
        [if x == 31 || x == 32 { 1.0 } else { 0.0 }; 4]
    })
    .unwrap();
    for kernel in KERNELS {
        let p = MipPyramid::build(img.clone(), &options(kernel, Wrap::Repeat)).unwrap();
        let TexelData::F32(l1) = p.levels()[1].data() else {
            panic!()
        };
        let row = &l1[..32];
        assert!(row.iter().all(|&v| v >= 0.0), "{kernel:?}: {row:?}");
        // Output texels 15 and 16 straddle the line: the sinc keeps more of it
        // there than the box's 0.5.
        assert!(row[15] > 0.5 && row[16] > 0.5, "{kernel:?}: {row:?}");
        assert_eq!(row[15], row[16], "symmetric");
    }
}

#[test]
fn wrap_mode_decides_what_the_border_taps_see() {
    // Left column white, the rest black: with repeat the right edge of level 1
    // sees the white column through the border, with clamp it does not.
    let img = Image::from_fn(32, 4, 1, SampleFormat::F32, ColorSpace::Linear, |x, _| {
        [if x == 0 { 1.0 } else { 0.0 }; 4]
    })
    .unwrap();
    let right = |wrap| {
        let p = MipPyramid::build(img.clone(), &options(MipKernel::Lanczos, wrap)).unwrap();
        let TexelData::F32(l1) = p.levels()[1].data() else {
            panic!()
        };
        l1[15]
    };
    assert!(right(Wrap::Repeat) > 1e-3, "{}", right(Wrap::Repeat));
    assert_eq!(right(Wrap::ClampToEdge), 0.0);
    assert_eq!(right(Wrap::MirroredRepeat), 0.0);
}
