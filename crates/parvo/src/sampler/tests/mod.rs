//! The sampler's tests: exact values on tiny images, agreement between the
//! paths, and properties of the filters.

use super::formats::U8;
use super::lod::fast_log2;
use super::*;
use crate::color::{srgb8_decode_table, ColorSpace};
use crate::image::{Image, TexelData};
use proptest::prelude::*;

mod simd_paths;

/// An f32 linear RGBA image from a function of the texel.
fn image_fn(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Image {
    let mut d = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            d.extend_from_slice(&f(x, y));
        }
    }
    Image::new(w, h, 4, ColorSpace::Linear, TexelData::F32(d)).unwrap()
}

/// An independent, plain 2x2 box pyramid for power-of-two f32 images.
fn box_pyramid(base: Image) -> MipPyramid {
    let mut levels = vec![base];
    loop {
        let prev = levels.last().unwrap();
        let (w, h) = (prev.width(), prev.height());
        if w == 1 && h == 1 {
            break;
        }
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let next = image_fn(nw, nh, |x, y| {
            let mut acc = [0.0f32; 4];
            let xs = if w > 1 { [2 * x, 2 * x + 1] } else { [0, 0] };
            let ys = if h > 1 { [2 * y, 2 * y + 1] } else { [0, 0] };
            for &yy in &ys {
                for &xx in &xs {
                    let t = prev.texel(xx, yy);
                    for k in 0..4 {
                        acc[k] += 0.25 * t[k];
                    }
                }
            }
            acc
        });
        levels.push(next);
    }
    MipPyramid::from_levels(levels).unwrap()
}

fn grey(v: f32) -> [f32; 4] {
    [v, v, v, 1.0]
}

/// 3x3 image whose texel (x, y) has red = x + 3 y (linear, exact in f32).
fn three_by_three() -> MipPyramid {
    MipPyramid::single(image_fn(3, 3, |x, y| [(x + 3 * y) as f32, 0.0, 0.0, 1.0]))
}

/// An sRGB8 pyramid (RGB or RGBA) and the same texels decoded to linear f32.
fn srgb8_and_f32_twins(channels: u8) -> (MipPyramid, MipPyramid) {
    let n = 64u32;
    let mut levels8 = Vec::new();
    let mut levels32 = Vec::new();
    let mut size = n;
    let mut seed = 7u32;
    loop {
        let mut d = Vec::new();
        for _ in 0..size * size * channels as u32 {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            d.push((seed >> 24) as u8);
        }
        let lut = srgb8_decode_table();
        let f: Vec<f32> = d
            .iter()
            .enumerate()
            .map(|(i, &b)| {
                if channels == 4 && i % 4 == 3 {
                    b as f32 / 255.0
                } else {
                    lut[b as usize]
                }
            })
            .collect();
        levels8.push(Image::new(size, size, channels, ColorSpace::Srgb, TexelData::U8(d)).unwrap());
        levels32
            .push(Image::new(size, size, channels, ColorSpace::Linear, TexelData::F32(f)).unwrap());
        if size == 1 {
            break;
        }
        size /= 2;
    }
    (
        MipPyramid::from_levels(levels8).unwrap(),
        MipPyramid::from_levels(levels32).unwrap(),
    )
}

#[test]
fn srgb8_textures_filter_like_their_decoded_f32_twins() {
    for channels in [3u8, 4] {
        let (t8, t32) = srgb8_and_f32_twins(channels);
        let coords: Vec<TexCoord2D> = (0..203)
            .map(|k| {
                let k = k as f32;
                let s = (0.37 * k).sin().abs() * 0.3 + 0.001;
                TexCoord2D {
                    u: 0.013 * k - 1.3,
                    v: 0.71 - 0.029 * k,
                    dudx: s * (0.1 * k).cos(),
                    dvdx: s * (0.1 * k).sin() * 0.2,
                    dudy: -0.05 * s * (0.3 * k).sin(),
                    dvdy: 0.08 * s,
                }
            })
            .collect();
        for f in [Filter::Trilinear, Filter::Fpa] {
            let sampler = Sampler::new(f);
            let mut fast = vec![Vec4::ZERO; coords.len()];
            let mut reference = vec![Vec4::ZERO; coords.len()];
            sampler.sample_batch(&t8, &coords, &mut fast);
            sampler.sample_batch(&t32, &coords, &mut reference);
            for (k, (a, b)) in fast.iter().zip(&reference).enumerate() {
                assert!(
                    (*a - *b).abs().max_element() < 2e-5,
                    "{f:?} C={channels} #{k}: {a} vs {b}"
                );
                // One-at-a-time agrees with the batch.
                let one = sampler.sample(&t8, coords[k]);
                assert!(
                    (one - *a).abs().max_element() < 2e-5,
                    "{f:?} single vs batch #{k}"
                );
            }
        }
    }
}

/// A pyramid of random 8-bit texels with GL's level sizes for `w x h`.
pub(super) fn random_u8_pyramid(
    w: u32,
    h: u32,
    channels: u8,
    cs: ColorSpace,
    seed: u64,
) -> MipPyramid {
    let mut rng = crate::math::xorshift::XorShift::new(seed);
    let levels = MipPyramid::level_sizes(w, h)
        .into_iter()
        .map(|(lw, lh)| {
            let d = (0..lw * lh * channels as u32)
                .map(|_| (rng.next_u64() >> 56) as u8)
                .collect();
            Image::new(lw, lh, channels, cs, TexelData::U8(d)).unwrap()
        })
        .collect();
    MipPyramid::from_levels(levels).unwrap()
}

#[test]
fn fast_log2_is_close_exact_at_powers_of_two_and_monotonic() {
    let mut prev = f32::NEG_INFINITY;
    for i in 0..200_000 {
        let x = (i as f32 * 1e-4 - 10.0).exp2();
        let (a, b) = (fast_log2(x), x.log2());
        assert!((a - b).abs() < 5e-5, "{x}: {a} vs {b}");
        assert!(a >= prev, "not monotonic at {x}");
        prev = a;
    }
    for k in -20..20 {
        assert_eq!(fast_log2((k as f32).exp2()), k as f32);
    }
    assert_eq!(fast_log2(0.0), f32::NEG_INFINITY);
}

#[test]
fn each_wrap_mode_at_the_edges_of_a_3x3_image() {
    let tex = three_by_three();
    let red = |s: Sampler, u: f32, v: f32| s.sample(&tex, TexCoord2D::point(u, v)).x;
    let bil = Sampler::new(Filter::Bilinear);
    // u = 0 lies halfway between texel column -1 and column 0; v at row 1's centre.
    let v = 1.5 / 3.0;
    // Repeat: column -1 is column 2: (5 + 3) / 2.
    assert_eq!(red(bil.with_wrap(Wrap::Repeat), 0.0, v), 4.0);
    // Mirror: column -1 is column 0.
    assert_eq!(red(bil.with_wrap(Wrap::MirroredRepeat), 0.0, v), 3.0);
    // Clamp: column 0.
    assert_eq!(red(bil.with_wrap(Wrap::ClampToEdge), 0.0, v), 3.0);
    // Border (red 10, alpha 1): (10 + 3) / 2.
    let mut b = bil.with_wrap(Wrap::ClampToBorder);
    b.border = Vec4::new(10.0, 0.0, 0.0, 1.0);
    assert_eq!(red(b, 0.0, v), 6.5);
    // The far edge u = 1: between column 2 and column 3.
    assert_eq!(red(bil.with_wrap(Wrap::Repeat), 1.0, v), 4.0); // (5 + 3) / 2
    assert_eq!(red(bil.with_wrap(Wrap::MirroredRepeat), 1.0, v), 5.0);
    assert_eq!(red(bil.with_wrap(Wrap::ClampToEdge), 1.0, v), 5.0);
    assert_eq!(red(b, 1.0, v), 7.5);
    // Corners: u = v = 0 with repeat averages texels (2,2), (0,2), (2,0), (0,0).
    assert_eq!(red(bil, 0.0, 0.0), (8.0 + 6.0 + 2.0 + 0.0) / 4.0);
    // Nearest picks floor(u * 3) after wrapping.
    let near = Sampler::new(Filter::Nearest);
    assert_eq!(red(near, -0.1, 0.0), 2.0);
    assert_eq!(red(near.with_wrap(Wrap::MirroredRepeat), -0.1, 0.0), 0.0);
    assert_eq!(red(near.with_wrap(Wrap::ClampToEdge), 1.7, 0.9), 8.0);
    let mut nb = near.with_wrap(Wrap::ClampToBorder);
    nb.border = Vec4::new(0.25, 0.0, 0.0, 0.5);
    // Border is premultiplied on output.
    assert_eq!(
        nb.sample(&tex, TexCoord2D::point(1.2, 0.5)),
        Vec4::new(0.125, 0.0, 0.0, 0.5)
    );
}

#[test]
fn bilinear_uses_gl_texel_centres() {
    let tex = three_by_three();
    let s = Sampler::new(Filter::Bilinear);
    // Texel centre (1,1) -> exactly texel value 4.
    assert_eq!(
        s.sample(&tex, TexCoord2D::point(1.5 / 3.0, 1.5 / 3.0)).x,
        4.0
    );
    // A quarter of the way from centre (0,0) to centre (1,0) -> 0.25.
    let r = s.sample(&tex, TexCoord2D::point(0.75 / 3.0, 0.5 / 3.0)).x;
    assert!((r - 0.25).abs() < 1e-6, "{r}");
}

#[test]
fn alpha_is_premultiplied_before_filtering() {
    // Transparent red next to opaque green: halfway, colour is half green, no red.
    let tex = MipPyramid::single(image_fn(2, 1, |x, _| {
        if x == 0 {
            [1.0, 0.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0, 1.0]
        }
    }));
    let s = Sampler::new(Filter::Bilinear).with_wrap(Wrap::ClampToEdge);
    let c = s.sample(&tex, TexCoord2D::point(0.5, 0.5));
    assert_eq!(c, Vec4::new(0.0, 0.5, 0.0, 0.5));
}

#[test]
fn srgb8_textures_are_decoded_before_filtering() {
    // Codes 0 and 255 average to linear 0.5, not to code 128 (0.2158 linear).
    let img = Image::new(
        2,
        1,
        3,
        ColorSpace::Srgb,
        TexelData::U8(vec![0, 0, 0, 255, 255, 255]),
    )
    .unwrap();
    let tex = MipPyramid::single(img);
    let s = Sampler::new(Filter::Bilinear).with_wrap(Wrap::ClampToEdge);
    let c = s.sample(&tex, TexCoord2D::point(0.5, 0.5));
    assert_eq!(c, Vec4::new(0.5, 0.5, 0.5, 1.0));
    // Same bytes declared linear: 0.5 too, by a different route (255/255 / 2).
    let img = Image::new(2, 1, 1, ColorSpace::Linear, TexelData::U8(vec![0, 51])).unwrap();
    let c = Sampler::new(Filter::Bilinear)
        .with_wrap(Wrap::ClampToEdge)
        .sample(&MipPyramid::single(img), TexCoord2D::point(0.5, 0.5));
    assert!((c.x - 0.1).abs() < 1e-7 && c.w == 1.0);
}

#[test]
fn sixteen_bit_textures_are_normalised_and_decoded() {
    let s = Sampler::new(Filter::Bilinear).with_wrap(Wrap::ClampToEdge);
    let at = TexCoord2D::point(0.5, 0.5);
    let lin = Image::new(2, 1, 1, ColorSpace::Linear, TexelData::U16(vec![0, 65535])).unwrap();
    assert_eq!(
        s.sample(&MipPyramid::single(lin), at),
        Vec4::new(0.5, 0.5, 0.5, 1.0)
    );
    // sRGB 16-bit: code 65535 decodes to 1, 0 to 0; grey + alpha premultiplies.
    let la = Image::new(
        1,
        1,
        2,
        ColorSpace::Srgb,
        TexelData::U16(vec![32768, 32768]),
    )
    .unwrap();
    let c = s.sample(&MipPyramid::single(la), at);
    let g = crate::color::srgb_to_linear(32768.0 / 65535.0) * (32768.0 / 65535.0);
    assert!(
        (c - Vec4::new(g, g, g, 32768.0 / 65535.0))
            .abs()
            .max_element()
            < 1e-6,
        "{c}"
    );
}

fn checker(n: u32, check: u32) -> MipPyramid {
    box_pyramid(image_fn(n, n, |x, y| {
        grey((x / check + y / check).is_multiple_of(2) as u32 as f32)
    }))
}

#[test]
fn trilinear_at_an_integer_lod_equals_bilinear_on_that_level() {
    let tex = box_pyramid(image_fn(64, 64, |x, y| {
        grey(((x * 7 + y * 13) % 17) as f32 / 16.0)
    }));
    for d in 0..6u32 {
        let scale = (1u32 << d) as f32 / 64.0; // rho = 2^d texels
        for k in 0..20 {
            let u = 0.013 + 0.047 * k as f32;
            let v = 0.71 - 0.031 * k as f32;
            let tc = TexCoord2D {
                u,
                v,
                dudx: scale,
                dvdy: scale,
                ..Default::default()
            };
            let tri = Sampler::new(Filter::Trilinear).sample(&tex, tc);
            let level = MipPyramid::single(tex.levels()[d as usize].clone());
            let bil = Sampler::new(Filter::Bilinear).sample(&level, TexCoord2D::point(u, v));
            assert!(
                (tri - bil).abs().max_element() < 1e-6,
                "level {d}: {tri} vs {bil}"
            );
        }
    }
}

#[test]
fn fpa_with_an_isotropic_footprint_equals_trilinear() {
    let tex = checker(128, 4);
    for k in 0..50 {
        let s = 0.5 + 0.37 * k as f32; // texels
        let (c, sn) = ((k as f32 * 0.3).cos(), (k as f32 * 0.3).sin());
        let tc = TexCoord2D {
            u: 0.1 + 0.017 * k as f32,
            v: 0.3 + 0.011 * k as f32,
            dudx: s * c / 128.0,
            dvdx: s * sn / 128.0,
            dudy: -s * sn / 128.0,
            dvdy: s * c / 128.0,
        };
        let fpa = Sampler::new(Filter::Fpa).sample(&tex, tc);
        let tri = Sampler::new(Filter::Trilinear).sample(&tex, tc);
        assert!(
            (fpa - tri).abs().max_element() < 1e-5,
            "k {k}: {fpa} vs {tri}"
        );
    }
}

/// Box average of the bilinear level-0 texture over the pixel's
/// parallelogram, by a dense stratified sum.
fn box_truth(tex: &MipPyramid, tc: &TexCoord2D) -> f32 {
    let n = 48;
    let bil = Sampler::new(Filter::Bilinear);
    let mut acc = 0.0;
    for i in 0..n {
        for j in 0..n {
            let sx = (i as f32 + 0.5) / n as f32 - 0.5;
            let sy = (j as f32 + 0.5) / n as f32 - 0.5;
            let p = TexCoord2D::point(
                tc.u + sx * tc.dudx + sy * tc.dudy,
                tc.v + sx * tc.dvdx + sy * tc.dvdy,
            );
            acc += bil.sample(tex, p).x;
        }
    }
    acc / (n * n) as f32
}

#[test]
fn fpa_and_ewa_approach_the_box_average_of_a_long_footprint_better_than_trilinear() {
    let n = 256u32;
    let tex = checker(n, 4);
    let texel = 1.0 / n as f32;
    let mut err = [0.0f64; 3];
    let filters = [Filter::Trilinear, Filter::Fpa, Filter::Ewa];
    for k in 0..200 {
        let angle = 0.2 + 0.013 * k as f32;
        let (c, s) = (angle.cos(), angle.sin());
        // 12 texels along the major axis, 1.5 across: aniso 8.
        let tc = TexCoord2D {
            u: 0.123 + 0.0371 * k as f32,
            v: 0.437 + 0.0173 * k as f32,
            dudx: 12.0 * c * texel,
            dvdx: 12.0 * s * texel,
            dudy: -1.5 * s * texel,
            dvdy: 1.5 * c * texel,
        };
        let truth = box_truth(&tex, &tc);
        for (e, f) in err.iter_mut().zip(filters) {
            let got = Sampler::new(f).sample(&tex, tc).x;
            *e += ((got - truth) as f64).powi(2);
        }
    }
    let [tri, fpa, ewa] = err.map(|e| (e / 200.0).sqrt());
    assert!(fpa < 0.6 * tri, "fpa rms {fpa} vs trilinear {tri}");
    assert!(ewa < 0.6 * tri, "ewa rms {ewa} vs trilinear {tri}");
}

#[test]
fn lookup_info_reports_levels_and_probes() {
    let tex = checker(256, 4);
    let t = 1.0 / 256.0;
    let tc = TexCoord2D {
        u: 0.3,
        v: 0.3,
        dudx: 32.0 * t,
        dvdy: 4.0 * t,
        ..Default::default()
    };
    let (_, tri) = Sampler::new(Filter::Trilinear).sample_with_info(&tex, tc);
    assert_eq!(tri.lod, 5.0);
    let (_, fpa) = Sampler::new(Filter::Fpa).sample_with_info(&tex, tc);
    assert_eq!((fpa.lod, fpa.probes), (2.0, 8.0));
    let mut capped = Sampler::new(Filter::Fpa);
    capped.max_aniso = 4.0;
    let (_, fpa4) = capped.sample_with_info(&tex, tc);
    assert_eq!((fpa4.lod, fpa4.probes), (3.0, 4.0));
}

#[test]
fn garbage_coordinates_do_not_panic() {
    let tex = checker(16, 2);
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, 0.0];
    for f in Filter::ALL {
        for w in Wrap::ALL {
            let mut s = Sampler::new(f).with_wrap(w);
            s.max_aniso = f32::NAN;
            for &a in &bad {
                for &b in &bad {
                    let tc = TexCoord2D {
                        u: a,
                        v: 0.5,
                        dudx: b,
                        dvdx: a,
                        dudy: 0.01,
                        dvdy: b,
                    };
                    let c = s.sample(&tex, tc);
                    assert!(c.is_finite(), "{f:?} {w:?} {tc:?} -> {c}");
                }
            }
        }
    }
}

/// Every filter treats a NaN or infinite derivative as 0: the lookup equals
/// the one with that component zeroed (all four zeroed: magnification), on
/// the portable path (f32 texels) and the AVX2 path (8-bit RGB), one
/// lookup at a time and in batches.
#[test]
fn non_finite_derivatives_count_as_zero_for_every_filter() {
    let textures = [
        box_pyramid(image_fn(64, 32, |x, y| {
            grey(((x * 7 + y * 13) % 17) as f32 / 16.0)
        })),
        random_u8_pyramid(64, 32, 3, ColorSpace::Srgb, 3),
    ];
    // An anisotropic footprint, major axis along x (both orders of major
    // and minor below, via the masks).
    let base = [0.11f32, 0.02, -0.004, 0.013];
    let bits = |v: Vec4| v.to_array().map(f32::to_bits);
    let mut checked = 0;
    for tex in &textures {
        for f in Filter::ALL {
            for w in [Wrap::Repeat, Wrap::ClampToEdge] {
                let s = Sampler::new(f).with_wrap(w);
                let mut bad = Vec::new();
                let mut clean = Vec::new();
                for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                    for mask in 1..16u32 {
                        let pick = |i: usize, z: f32| {
                            if mask & (1 << i) != 0 {
                                z
                            } else {
                                base[i]
                            }
                        };
                        let tc = |z: f32| TexCoord2D {
                            u: 0.37,
                            v: 0.61,
                            dudx: pick(0, z),
                            dvdx: pick(1, z),
                            dudy: pick(2, z),
                            dvdy: pick(3, z),
                        };
                        bad.push(tc(x));
                        clean.push(tc(0.0));
                    }
                }
                let mut got = vec![Vec4::ZERO; bad.len()];
                let mut want = vec![Vec4::ZERO; bad.len()];
                s.sample_batch(tex, &bad, &mut got);
                s.sample_batch(tex, &clean, &mut want);
                for k in 0..bad.len() {
                    let one = s.sample(tex, bad[k]);
                    assert!(one.is_finite(), "{f:?} {w:?} {:?} -> {one}", bad[k]);
                    assert_eq!(bits(one), bits(want[k]), "{f:?} {w:?} {:?}", bad[k]);
                    assert_eq!(
                        bits(got[k]),
                        bits(want[k]),
                        "{f:?} {w:?} batch {:?}",
                        bad[k]
                    );
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 2 * Filter::ALL.len() * 2 * 3 * 15);
}

fn arb_footprint() -> impl Strategy<Value = TexCoord2D> {
    (
        -3.0f32..3.0,
        -3.0f32..3.0,
        prop::array::uniform4(-0.5f32..0.5),
        -12.0f32..0.0,
    )
        .prop_map(|(u, v, d, e)| {
            let s = e.exp2();
            TexCoord2D {
                u,
                v,
                dudx: d[0] * s,
                dvdx: d[1] * s,
                dudy: d[2] * s,
                dvdy: d[3] * s,
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn a_constant_texture_samples_to_its_constant(tc in arb_footprint(), c in 0.0f32..1.0) {
        let tex = box_pyramid(image_fn(32, 16, |_, _| [c, 0.5 * c, 1.0 - c, 1.0]));
        let want = Vec4::new(c, 0.5 * c, 1.0 - c, 1.0);
        for f in Filter::ALL {
            for w in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge] {
                let got = Sampler::new(f).with_wrap(w).sample(&tex, tc);
                prop_assert!((got - want).abs().max_element() < 2e-5, "{:?} {:?}: {} vs {}", f, w, got, want);
            }
        }
    }

    #[test]
    fn the_level_never_decreases_as_the_footprint_grows(tc in arb_footprint(), k in 1.0f32..8.0) {
        let tex = checker(64, 2);
        let bigger = TexCoord2D { dudx: tc.dudx * k, dvdx: tc.dvdx * k, dudy: tc.dudy * k, dvdy: tc.dvdy * k, ..tc };
        for f in [Filter::Trilinear, Filter::Fpa, Filter::Ewa] {
            let s = Sampler::new(f);
            let (_, a) = s.sample_with_info(&tex, tc);
            let (_, b) = s.sample_with_info(&tex, bigger);
            prop_assert!(b.lod >= a.lod - 1e-5, "{:?}: {} then {}", f, a.lod, b.lod);
        }
    }
}

/// The box average of the bilinear level-0 texture under `s`'s wrap modes
/// over the pixel's parallelogram, by an n x n stratified sum (all four channels).
fn box_truth_rgba(tex: &MipPyramid, s: &Sampler, tc: &TexCoord2D, n: usize) -> Vec4 {
    let bil = Sampler {
        filter: Filter::Bilinear,
        ..*s
    };
    let mut acc = glam::DVec4::ZERO;
    for i in 0..n {
        for j in 0..n {
            let sx = (i as f32 + 0.5) / n as f32 - 0.5;
            let sy = (j as f32 + 0.5) / n as f32 - 0.5;
            let p = TexCoord2D::point(
                tc.u + sx * tc.dudx + sy * tc.dudy,
                tc.v + sx * tc.dvdx + sy * tc.dvdy,
            );
            acc += bil.sample(tex, p).as_dvec4();
        }
    }
    (acc / (n * n) as f64).as_vec4()
}

/// A footprint of `len` x `wide` texels of an `n`-texel square texture at
/// `angle`, sheared by `shear` (the y column tilted towards the x column).
fn footprint_at(u: f32, v: f32, n: u32, len: f32, wide: f32, angle: f32, shear: f32) -> TexCoord2D {
    let t = 1.0 / n as f32;
    let (c, s) = (angle.cos(), angle.sin());
    TexCoord2D {
        u,
        v,
        dudx: len * c * t,
        dvdx: len * s * t,
        dudy: (-wide * s + shear * len * c) * t,
        dvdy: (wide * c + shear * len * s) * t,
    }
}

fn random_f32_pyramid(n: u32, seed: u32) -> MipPyramid {
    let h = |x: u32, y: u32, k: u32| {
        let mut z = seed
            ^ x.wrapping_mul(0x9E37_79B1)
            ^ y.wrapping_mul(0x85EB_CA77)
            ^ k.wrapping_mul(0xC2B2_AE3D);
        z ^= z >> 15;
        z = z.wrapping_mul(0x2C1B_3C6D);
        z ^= z >> 12;
        (z >> 8) as f32 / (1u32 << 24) as f32
    };
    let img = image_fn(n, n, |x, y| {
        [h(x, y, 0), h(x, y, 1), h(x, y, 2), 0.5 + 0.5 * h(x, y, 3)]
    });
    box_pyramid(img)
}

#[test]
fn area_on_level_0_is_the_box_integral_in_every_wrap_mode() {
    // Footprints thin enough that the filter reads level 0 (its thickness
    // at most AREA_TEXELS): there it is exact up to the quadrature across
    // lines. Centres near the edges, so that footprints cross them.
    let tex = random_f32_pyramid(16, 3);
    let mut worst = 0.0f32;
    for w in Wrap::ALL {
        let mut s = Sampler::new(Filter::Area).with_wrap(w);
        s.border = Vec4::new(0.2, 0.9, 0.4, 0.7);
        for k in 0..40 {
            let kf = k as f32;
            let tc = footprint_at(
                (0.9 + 0.37 * kf) % 1.2 - 0.1,
                (0.05 + 0.61 * kf) % 1.2 - 0.1,
                16,
                1.0 + (kf * 0.7) % 9.0,
                0.5 + (kf * 0.3) % 1.4,
                0.1 + 0.41 * kf,
                ((kf * 0.17) % 0.6) - 0.3,
            );
            let (got, info) = s.sample_with_info(&tex, tc);
            assert_eq!(info.lod, 0.0, "{tc:?}");
            let want = box_truth_rgba(&tex, &s, &tc, 200);
            let e = (got - want).abs().max_element();
            worst = worst.max(e);
            // The quadrature across lines is exact but where a slanted
            // side's end crosses texel centres between breaks: on a
            // texture of random texels, errors of about 1 % of the range.
            assert!(e < 0.02, "{w:?} {tc:?}: {got} vs {want}");
        }
    }
    assert!(worst > 0.0);
}

#[test]
fn area_of_a_rectangle_on_level_0_is_exact_in_every_wrap_mode() {
    // Axis-aligned footprints: every chord has the same ends, and the
    // integral is exact up to rounding (and the truth's own error).
    let tex = random_f32_pyramid(16, 5);
    for w in Wrap::ALL {
        let mut s = Sampler::new(Filter::Area).with_wrap(w);
        s.border = Vec4::new(0.2, 0.9, 0.4, 0.7);
        for k in 0..24 {
            let kf = k as f32;
            let angle = if k % 2 == 0 {
                0.0
            } else {
                std::f32::consts::FRAC_PI_2
            };
            let tc = footprint_at(
                (0.93 + 0.37 * kf) % 1.3 - 0.15,
                (0.05 + 0.61 * kf) % 1.3 - 0.15,
                16,
                1.0 + (kf * 0.7) % 9.0,
                0.5 + (kf * 0.3) % 1.5,
                angle,
                0.0,
            );
            let got = s.sample(&tex, tc);
            let want = box_truth_rgba(&tex, &s, &tc, 400);
            let e = (got - want).abs().max_element();
            assert!(e < 2e-4, "{w:?} {tc:?}: {got} vs {want} ({e})");
        }
    }
}

#[test]
fn area_tables_of_8_bit_and_f32_twins_agree() {
    // Exact integer prefix sums (the 16-bit copy) and f64 ones (f32 texels).
    for channels in [3u8, 4] {
        let (t8, t32) = srgb8_and_f32_twins(channels);
        let s = Sampler::new(Filter::Area);
        for k in 0..60 {
            let kf = k as f32;
            let tc = footprint_at(
                0.1 + 0.173 * kf,
                0.7 - 0.0931 * kf,
                64,
                1.0 + (kf * 3.7) % 60.0,
                0.5 + (kf * 0.9) % 5.0,
                0.3 * kf,
                ((kf * 0.13) % 0.8) - 0.4,
            );
            let a = s.sample(&t8, tc);
            let b = s.sample(&t32, tc);
            assert!((a - b).abs().max_element() < 2e-4, "{tc:?}: {a} vs {b}");
        }
        assert!(t8.area_tables_made_byte_size() > 0);
        assert_eq!(t8.area_tables_made_byte_size(), t8.area_tables_byte_size());
        assert_eq!(
            t32.area_tables_made_byte_size(),
            t32.area_tables_byte_size()
        );
        // Half the bytes: exact 32-bit cells against f64 ones.
        assert_eq!(2 * t8.area_tables_byte_size(), t32.area_tables_byte_size());
    }
}

#[test]
fn area_tables_are_made_only_for_the_area_filter() {
    let tex = checker(64, 4);
    let tc = footprint_at(0.3, 0.4, 64, 20.0, 2.0, 0.3, 0.0);
    for f in [Filter::Trilinear, Filter::Fpa, Filter::Ewa] {
        Sampler::new(f).sample(&tex, tc);
    }
    assert_eq!(tex.area_tables_made_byte_size(), 0);
    Sampler::new(Filter::Area).sample(&tex, tc);
    assert_eq!(
        tex.area_tables_made_byte_size(),
        tex.area_tables_byte_size()
    );
}

#[test]
fn area_integrates_long_and_sheared_footprints_far_better_than_fpa_and_ewa() {
    let n = 256u32;
    let tex = checker(n, 4);
    let filters = [Filter::Fpa, Filter::Ewa, Filter::Area];
    let mut err = [0.0f64; 3];
    for k in 0..120 {
        let kf = k as f32;
        let tc = footprint_at(
            0.123 + 0.0371 * kf,
            0.437 + 0.0173 * kf,
            n,
            12.0 + (kf * 7.3) % 40.0,
            1.5 + (kf * 0.37) % 3.0,
            0.2 + 0.013 * kf,
            ((kf * 0.11) % 0.8) - 0.4,
        );
        let s = Sampler::new(Filter::Bilinear);
        let truth = box_truth_rgba(&tex, &s, &tc, 96).x;
        for (e, f) in err.iter_mut().zip(filters) {
            let got = Sampler::new(f).sample(&tex, tc).x;
            *e += ((got - truth) as f64).powi(2);
        }
    }
    let [fpa, ewa, area] = err.map(|e| (e / 120.0).sqrt());
    assert!(
        area < 0.5 * fpa.min(ewa),
        "rms: area {area}, fpa {fpa}, ewa {ewa}"
    );
}

#[test]
fn fpa_is_continuous_as_the_footprint_grows_through_integer_levels() {
    // A footprint of aniso 8 whose probe level passes 2.0 and 3.0: the
    // colour must change smoothly (with half the probes on the coarser
    // level, it jumped at each integer level).
    let tex = checker(256, 16);
    let s = Sampler::new(Filter::Fpa);
    let steps = 400;
    let mut prev: Option<Vec4> = None;
    let mut worst = 0.0f32;
    for i in 0..=steps {
        let lod = 1.8 + 1.4 * i as f32 / steps as f32;
        let minor = lod.exp2();
        let tc = footprint_at(0.37, 0.61, 256, 8.0 * minor, minor, 0.4, 0.0);
        let c = s.sample(&tex, tc);
        if let Some(p) = prev {
            worst = worst.max((c - p).abs().max_element());
        }
        prev = Some(c);
    }
    eprintln!("largest step {worst}");
    assert!(
        worst < 0.01,
        "largest step between neighbouring footprints: {worst}"
    );
}

#[test]
fn fpa_covers_a_sheared_footprint_along_its_principal_axis() {
    // a ~ b (a rolled, oblique view): the parallelogram's extent along its
    // principal axis is about |a| + |b|, twice the longer column.
    let n = 256u32;
    let tex = checker(n, 4);
    let mut err = 0.0f64;
    let mut err_tri = 0.0f64;
    for k in 0..80 {
        let kf = k as f32;
        let t = 1.0 / n as f32;
        let angle = 0.3 + 0.07 * kf;
        let (c, s) = (angle.cos(), angle.sin());
        let (p, q) = (-s, c);
        // a and b both ~12 texels along (c, s), 1 texel apart across.
        let tc = TexCoord2D {
            u: 0.21 + 0.031 * kf,
            v: 0.57 + 0.017 * kf,
            dudx: (12.0 * c + 0.75 * p) * t,
            dvdx: (12.0 * s + 0.75 * q) * t,
            dudy: (12.0 * c - 0.75 * p) * t,
            dvdy: (12.0 * s - 0.75 * q) * t,
        };
        let truth = box_truth_rgba(&tex, &Sampler::new(Filter::Bilinear), &tc, 96).x;
        let got = Sampler::new(Filter::Fpa).sample(&tex, tc).x;
        let tri = Sampler::new(Filter::Trilinear).sample(&tex, tc).x;
        err += ((got - truth) as f64).powi(2);
        err_tri += ((tri - truth) as f64).powi(2);
    }
    let (fpa, tri) = ((err / 80.0).sqrt(), (err_tri / 80.0).sqrt());
    eprintln!("rms fpa {fpa}, trilinear {tri}");
    assert!(
        fpa < 0.05 && fpa < 0.5 * tri,
        "rms fpa {fpa}, trilinear {tri}"
    );
}

// ---------------------------------------------------------------------------
// EWA's fast weights (issue 17): the table against the exact evaluation.
// ---------------------------------------------------------------------------

#[test]
fn ewa_weight_table_matches_the_exact_truncated_gaussian() {
    use super::ewa::{ewa_exact_weight, ewa_weight};
    let mut worst = 0.0f32;
    for k in 0..=40_000 {
        let q = k as f32 * 1e-4; // 0..4 = R2, in steps finer than the table's
        worst = worst.max((ewa_weight(q) - ewa_exact_weight(q)).abs());
    }
    assert!(worst < 1e-5, "table error {worst}");
    // At and beyond the cut-off, and for garbage, the weight is 0, never negative.
    for q in [4.0, 4.5, 1e9, f32::INFINITY] {
        assert_eq!(ewa_weight(q), 0.0, "q = {q}");
    }
    assert!(ewa_weight(f32::NAN).is_finite());
    assert!((ewa_weight(0.0) - (1.0 - (-2.0f32).exp())).abs() < 1e-6);
}
