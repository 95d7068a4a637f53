//! Baking height maps into tangent-space normal maps: exact codes computed
//! by hand from `n = normalize(−s dh/dx, +s dh/dy, 1)`, `rgb = n/2 + 1/2`.

use parvo::{bake_normal_map, ColorSpace, Error, GreenAxis, Image, SampleFormat, TexelData, Wrap};

fn codes(img: &Image) -> &[u8] {
    match img.data() {
        TexelData::U8(d) => d,
        other => panic!("expected 8-bit samples, got {:?}", other.format()),
    }
}

fn encode(c: f64) -> u8 {
    (255.0 * (0.5 * c + 0.5) + 0.5).floor() as u8
}

fn grey(w: u32, h: u32, f: impl Fn(u32, u32) -> f32) -> Image {
    Image::from_fn(w, h, 1, SampleFormat::F32, ColorSpace::Linear, |x, y| {
        [f(x, y); 4]
    })
    .unwrap()
}

#[test]
fn flat_height_gives_the_flat_normal() {
    for (format, channels) in [
        (SampleFormat::U8, 1),
        (SampleFormat::U16, 3),
        (SampleFormat::F32, 4),
    ] {
        let img =
            Image::from_fn(7, 5, channels, format, ColorSpace::Linear, |_, _| [0.4; 4]).unwrap();
        for wrap in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
            let n = bake_normal_map(&img, 8.0, GreenAxis::Gl, [wrap; 2]).unwrap();
            assert_eq!((n.width(), n.height(), n.channels()), (7, 5, 3));
            assert_eq!(n.color_space(), ColorSpace::Linear);
            // (0, 0, 1) / 2 + 1/2 = (0.5, 0.5, 1) -> (128, 128, 255).
            assert!(
                codes(&n).chunks(3).all(|c| c == [128, 128, 255]),
                "{format:?} {wrap:?}"
            );
            // Decoded back: (0.5, 0.5, 1) to 8-bit precision.
            let t = n.texel(3, 2);
            assert!((t.x - 0.5).abs() <= 0.6 / 255.0 && t.z == 1.0, "{t:?}");
        }
    }
}

#[test]
fn a_linear_ramp_gives_a_constant_tilted_normal() {
    // h = 0.1 x + 0.05 y: dh/dx = 0.1, dh/dy = 0.05 per texel. Strength 3:
    // n = normalize(-0.3, +0.15, 1) (+Y is up the image, against the rows).
    let img = grey(9, 6, |x, y| 0.1 * x as f32 + 0.05 * y as f32);
    let len = (0.3f64 * 0.3 + 0.15 * 0.15 + 1.0).sqrt();
    let expected = [encode(-0.3 / len), encode(0.15 / len), encode(1.0 / len)];
    assert_eq!(expected, [91, 146, 248]);
    let n = bake_normal_map(&img, 3.0, GreenAxis::Gl, [Wrap::ClampToEdge; 2]).unwrap();
    for (i, c) in codes(&n).chunks(3).enumerate() {
        assert_eq!(c, expected, "texel {i}");
    }
    // With repeat the ramp jumps at the border; inside it is the same.
    let n = bake_normal_map(&img, 3.0, GreenAxis::Gl, [Wrap::Repeat; 2]).unwrap();
    for y in 1..5 {
        for x in 1..8 {
            let i = (y * 9 + x) * 3;
            assert_eq!(&codes(&n)[i..i + 3], expected, "({x}, {y})");
        }
    }
}

#[test]
fn directx_flips_green_only() {
    let img = grey(9, 6, |x, y| 0.1 * x as f32 + 0.05 * y as f32);
    let gl = bake_normal_map(&img, 3.0, GreenAxis::Gl, [Wrap::ClampToEdge; 2]).unwrap();
    let dx = bake_normal_map(&img, 3.0, GreenAxis::Dx, [Wrap::ClampToEdge; 2]).unwrap();
    let len = (0.3f64 * 0.3 + 0.15 * 0.15 + 1.0).sqrt();
    for (a, b) in codes(&gl).chunks(3).zip(codes(&dx).chunks(3)) {
        assert_eq!(a[0], b[0]);
        assert_eq!(a[2], b[2]);
        assert_eq!(b[1], encode(-0.15 / len));
        assert_eq!(a[1], 146);
        assert_eq!(b[1], 109);
    }
}

#[test]
fn a_dome_tilts_away_from_its_centre() {
    // A bump in the middle: the right flank falls to the right, so its
    // normal leans right (red > 0.5); the top flank falls upwards, so its
    // normal leans up (green > 0.5 in GL).
    let img = grey(17, 17, |x, y| {
        let (dx, dy) = (x as f32 - 8.0, y as f32 - 8.0);
        (-(dx * dx + dy * dy) / 20.0).exp()
    });
    let n = bake_normal_map(&img, 4.0, GreenAxis::Gl, [Wrap::ClampToEdge; 2]).unwrap();
    let at = |x: usize, y: usize| {
        let i = (y * 17 + x) * 3;
        [codes(&n)[i], codes(&n)[i + 1], codes(&n)[i + 2]]
    };
    assert!(
        at(11, 8)[0] > 128 && at(11, 8)[1] == 128,
        "right flank {:?}",
        at(11, 8)
    );
    assert!(at(5, 8)[0] < 128, "left flank {:?}", at(5, 8));
    assert!(
        at(8, 5)[1] > 128 && at(8, 5)[0] == 128,
        "top flank {:?}",
        at(8, 5)
    );
    assert!(at(8, 11)[1] < 128, "bottom flank {:?}", at(8, 11));
    assert_eq!(at(8, 8), [128, 128, 255], "the summit is flat");
}

#[test]
fn repeat_wraps_across_the_border() {
    // A tileable sine: with repeat the border texels see their neighbours
    // on the other side, so column 0 matches the analytic slope.
    let w = 16u32;
    let f = |x: u32| (std::f64::consts::TAU * x as f64 / w as f64).sin() * 0.25;
    let img = grey(w, 2, |x, _| f(x) as f32);
    let n = bake_normal_map(&img, 2.0, GreenAxis::Gl, [Wrap::Repeat; 2]).unwrap();
    for x in 0..w {
        let d = (f((x + 1) % w) - f((x + w - 1) % w)) / 2.0;
        let len = (4.0 * d * d + 1.0).sqrt();
        let i = x as usize * 3;
        assert_eq!(codes(&n)[i], encode(-2.0 * d / len), "column {x}");
        assert_eq!(codes(&n)[i + 1], 128);
    }
}

#[test]
fn bad_input_is_refused() {
    let img = grey(4, 4, |_, _| 0.5);
    for s in [f32::NAN, f32::INFINITY] {
        let e = bake_normal_map(&img, s, GreenAxis::Gl, [Wrap::Repeat; 2]).unwrap_err();
        assert!(matches!(e, Error::Parameter(_)), "{e}");
    }
    let e = bake_normal_map(
        &img,
        1.0,
        GreenAxis::Gl,
        [Wrap::ClampToBorder, Wrap::Repeat],
    )
    .unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)), "{e}");
    let nan = grey(4, 4, |x, y| if (x, y) == (2, 1) { f32::NAN } else { 0.0 });
    let e = bake_normal_map(&nan, 1.0, GreenAxis::Gl, [Wrap::Repeat; 2]).unwrap_err();
    assert!(e.to_string().contains("(2, 1)"), "{e}");
}
