//! The SIMD paths against the portable one: bit for bit on 8-bit RGB(A)
//! pyramids (their 16-bit copy) and on textures read through the texture
//! cache, for every SIMD filter, wrap pair and level setting.

use super::*;
use crate::math::xorshift::XorShift;

/// Samples `coords` with the SIMD path and without; asserts the same bits
/// (`what` names the case) and returns the portable results.
fn assert_same_bits(
    s: &Sampler,
    tex: &MipPyramid,
    coords: &[TexCoord2D],
    what: &dyn Fn() -> String,
) -> Vec<Vec4> {
    let mut fast = vec![Vec4::ZERO; coords.len()];
    let mut slow = vec![Vec4::ZERO; coords.len()];
    s.sample_batch(tex, coords, &mut fast);
    s.sample_batch_with(tex, coords, &mut slow, false, None);
    for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
        let (a, b) = (
            a.to_array().map(f32::to_bits),
            b.to_array().map(f32::to_bits),
        );
        assert_eq!(a, b, "{} #{k} {:?}", what(), coords[k]);
    }
    slow
}

/// Says so where the CPU has no AVX2 (the SIMD-path tests then compare the
/// portable path with itself).
fn note_without_avx2(test: &str) {
    #[cfg(target_arch = "x86_64")]
    let avx2 = simd::enabled();
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    if !avx2 {
        eprintln!("{test}: no AVX2 here: the portable path is compared with itself");
    }
}

/// Checks that `tex` samples the same with the SIMD path as without, for
/// every SIMD filter, wrap pair and a few level settings; returns the cases.
fn agree_with_and_without_simd(tex: &MipPyramid, coords: &[TexCoord2D], what: &str) -> usize {
    let mut checked = 0;
    for f in [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Fpa,
    ] {
        for wu in Wrap::ALL {
            for (j, wv) in Wrap::ALL.into_iter().enumerate() {
                let mut s = Sampler::new(f);
                s.wrap_u = wu;
                s.wrap_v = wv;
                s.border = Vec4::new(0.25, 0.5, 1.0, 0.75);
                s.max_aniso = [16.0, 4.5, 64.0, 1.0][j];
                s.lod_bias = [0.0, 0.0, -0.7, 1.3][j];
                s.min_lod = [0.0, 0.5, -1.0, 0.0][j];
                s.max_lod = [1000.0, 3.25, 1000.0, 2.0][j];
                let slow =
                    assert_same_bits(&s, tex, coords, &|| format!("{what} {f:?} {wu:?}/{wv:?}"));
                // Batches of every length agree too (padding, flushes).
                for len in [1usize, 7, 9, 64] {
                    let mut part = vec![Vec4::ZERO; len];
                    s.sample_batch(tex, &coords[100..100 + len], &mut part);
                    let bits = |v: &[Vec4]| {
                        v.iter()
                            .map(|c| c.to_array().map(f32::to_bits))
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(bits(&part), bits(&slow[100..100 + len]));
                }
                checked += 1;
            }
        }
    }
    checked
}

/// Lookups for the agreement of the SIMD and scalar paths: every size,
/// anisotropy and angle, texel centres and edges, non-finite values.
fn simd_coords() -> Vec<TexCoord2D> {
    let mut rng = XorShift::new(0x2545_f491_4f6c_dd1d);
    let mut rnd = move || rng.unit_f32();
    let specials = [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1e30,
        -1e30,
        0.0,
        1e-40,
    ];
    let mut coords = Vec::new();
    for k in 0..1500 {
        let size = (rnd() * 16.0 - 12.0).exp2();
        let aniso = 1.0 + 20.0 * rnd() * rnd();
        let a = rnd() * std::f32::consts::TAU;
        let (c, s) = (a.cos(), a.sin());
        let mut tc = TexCoord2D {
            u: rnd() * 8.0 - 4.0,
            v: rnd() * 8.0 - 4.0,
            dudx: size * aniso * c,
            dvdx: size * aniso * s * (0.5 + rnd()),
            dudy: -size * s,
            dvdy: size * c,
        };
        match k % 10 {
            // Texel centres, edges and exact powers of two.
            0 => {
                tc.u = (rnd() * 64.0).floor() / 64.0;
                tc.dudx = 2f32.powi(-((k % 12) as i32));
                tc.dvdx = 0.0;
                tc.dudy = 0.0;
                tc.dvdy = 0.0;
            }
            1 => {
                tc.u = specials[k / 10 % specials.len()];
                tc.dvdy = specials[k / 70 % specials.len()];
            }
            2 => tc = TexCoord2D::point(tc.u * 1e6, tc.v * 1e-6),
            _ => {}
        }
        coords.push(tc);
    }
    coords
}

#[test]
fn simd_and_scalar_paths_agree_bit_for_bit() {
    note_without_avx2("simd_and_scalar_paths_agree_bit_for_bit");
    let coords = simd_coords();
    let textures = [
        (64, 64, 3, ColorSpace::Srgb),
        (64, 64, 4, ColorSpace::Srgb),
        (37, 23, 3, ColorSpace::Srgb),
        (23, 37, 4, ColorSpace::Linear),
        (100, 3, 3, ColorSpace::Linear),
        (1, 1, 3, ColorSpace::Srgb),
        (3, 1, 4, ColorSpace::Srgb),
    ];
    let mut checked = 0;
    for (i, &(w, h, ch, cs)) in textures.iter().enumerate() {
        let tex = random_u8_pyramid(w, h, ch, cs, 11 + i as u64);
        checked += agree_with_and_without_simd(&tex, &coords, &format!("{w}x{h}x{ch}"));
    }
    assert_eq!(checked, textures.len() * 4 * 16);
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_simd_path_runs_where_avx2_is_available() {
    let tex = random_u8_pyramid(64, 32, 3, ColorSpace::Srgb, 5);
    let s = Sampler::new(Filter::Trilinear).sanitized();
    let mut out = [Vec4::ZERO; 4];
    let coords = [TexCoord2D::point(0.3, 0.7); 4];
    let pyr = Pyramid::from_linear16(tex.linear16().expect("8-bit RGB has a copy"));
    let ran = pyr.sample_batch_simd(&s, &coords, &mut out);
    assert_eq!(ran, simd::enabled());
    assert_eq!(simd::enabled(), is_x86_feature_detected!("avx2"));
    // Formats it does not handle fall back.
    let grey = random_u8_pyramid(8, 8, 1, ColorSpace::Srgb, 5);
    assert!(grey.linear16().is_none());
    let pyr = Pyramid::new(&grey, U8::<1, true>::new());
    assert!(!pyr.sample_batch_simd(&s, &coords, &mut out));
    // EWA takes it with repeat on both axes only.
    let mut ewa = s;
    ewa.filter = Filter::Ewa;
    let pyr = Pyramid::from_linear16(tex.linear16().expect("8-bit RGB has a copy"));
    assert_eq!(
        pyr.sample_batch_simd(&ewa, &coords, &mut out),
        simd::enabled()
    );
    ewa.wrap_v = Wrap::ClampToEdge;
    assert!(!pyr.sample_batch_simd(&ewa, &coords, &mut out));
}

/// EWA's AVX2 sums (ewa_simd.rs) against the portable ones, bit for bit:
/// power-of-two levels (the AVX2 sums) and others (the portable sums
/// inside the AVX2 batch), every size, anisotropy and angle, a pyramid cut
/// short (ellipses of thousands of texels: the buffer's flushes), lookups
/// far from the origin (the scalar span bounds), every wrap pair.
#[test]
fn ewa_simd_and_scalar_paths_agree_bit_for_bit() {
    note_without_avx2("ewa_simd_and_scalar_paths_agree_bit_for_bit");
    let mut coords = simd_coords();
    // Long footprints in every direction, some far from the origin.
    for k in 0..400 {
        let a = k as f32 * 0.0157;
        let (c, s) = (a.cos(), a.sin());
        let size = [0.002f32, 0.01, 0.05][k % 3];
        let far = [0.0f32, 3.0e3, -7.5e5, 2.0e7][k % 4];
        coords.push(TexCoord2D {
            u: far + 0.37 + 0.001 * k as f32,
            v: 0.61 - 0.002 * k as f32,
            dudx: size * 12.0 * c,
            dvdx: size * 12.0 * s,
            dudy: -size * s,
            dvdy: size * c,
        });
    }
    let mut checked = 0;
    for (i, &(w, h, ch)) in [(128, 64, 4), (64, 256, 3), (37, 23, 3), (1, 1, 4)]
        .iter()
        .enumerate()
    {
        let tex = random_u8_pyramid(w, h, ch, ColorSpace::Srgb, 31 + i as u64);
        for wu in Wrap::ALL {
            for wv in Wrap::ALL {
                for (aniso, bias, max_lod) in [
                    (16.0, 0.0, 1000.0),
                    (64.0, -0.7, 1000.0),
                    (1.0, 0.0, 1000.0),
                    (16.0, 0.0, 0.0),
                    (64.0, 1.3, 1.5),
                ] {
                    let mut s = Sampler::new(Filter::Ewa);
                    s.wrap_u = wu;
                    s.wrap_v = wv;
                    s.border = Vec4::new(0.25, 0.5, 1.0, 0.75);
                    s.max_aniso = aniso;
                    s.lod_bias = bias;
                    s.max_lod = max_lod;
                    let slow = assert_same_bits(&s, &tex, &coords, &|| {
                        format!("{w}x{h} {wu:?}/{wv:?} {aniso} {bias} {max_lod}")
                    });
                    // Single lookups (the portable path) agree too.
                    for k in (0..coords.len()).step_by(97) {
                        assert_eq!(s.sample(&tex, coords[k]), slow[k]);
                    }
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 4 * 16 * 5);
}

/// A texture read through the texture cache takes the AVX2 path too, with
/// the scalar path's results bit for bit, for every tile layout (tiles
/// smaller than a level, levels smaller than a tile, tiles cut at the
/// right and bottom edges) and with a cache that keeps a single tile.
#[cfg(target_arch = "x86_64")]
#[test]
fn simd_and_scalar_paths_agree_through_the_texture_cache() {
    use crate::mipmap::MipOptions;
    use crate::tiled::{TextureCache, TxFormat, TxOptions};
    let dir = std::env::temp_dir().join(format!("parvo-sampler-tiles-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let coords = simd_coords();
    let mut checked = 0;
    // Halves without alpha are kept as halves (converted by F16C in the
    // AVX2 path), the others as floats.
    for (i, &(w, h, ch, tile, format)) in [
        (64u32, 64u32, 3u8, 16u32, TxFormat::Half),
        (64, 64, 3, 16, TxFormat::Float),
        (37, 23, 4, 8, TxFormat::Half),
        (100, 3, 1, 32, TxFormat::Half),
        (23, 37, 2, 64, TxFormat::Float),
    ]
    .iter()
    .enumerate()
    {
        let p = random_u8_pyramid(w, h, ch, ColorSpace::Srgb, 40 + i as u64);
        let path = dir.join(format!("t{i}.exr"));
        let options = TxOptions {
            tile,
            format,
            mip: MipOptions::default(),
        };
        p.write_tx(&path, &options).unwrap();
        for cache in [TextureCache::new(1), TextureCache::new(1 << 30)] {
            let load = crate::io::LoadOptions::default();
            let tex =
                MipPyramid::open_cached(&path, &load, &MipOptions::default(), &cache).unwrap();
            assert!(tex.is_cached());
            checked +=
                agree_with_and_without_simd(&tex, &coords, &format!("tiled {w}x{h}x{ch}/{tile}"));
            assert!(tex.take_error().is_none());
            // The tiled view's AVX2 path runs where the CPU has AVX2.
            let source = tex.external().unwrap().as_any();
            let source = source.downcast_ref::<crate::tiled::TiledSource>().unwrap();
            let cursor = tiles::TileCursor::new(&source.file);
            let pyr = Pyramid::tiled(formats::Tiles(&cursor));
            let s = Sampler::new(Filter::Trilinear).sanitized();
            let mut out = [Vec4::ZERO; 4];
            let ran = pyr.sample_batch_simd(&s, &[TexCoord2D::point(0.3, 0.7); 4], &mut out);
            assert_eq!(ran, simd::enabled());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(checked, 5 * 2 * 4 * 16);
}

#[test]
fn area_simd_and_scalar_paths_agree_bit_for_bit() {
    note_without_avx2("area_simd_and_scalar_paths_agree_bit_for_bit");
    // The area filter's AVX2 passes (positions eight nodes at a time, two
    // lines or two ends a register, prefetches) against the portable ones,
    // on exact cells with repeat (the sides powers of two or not) and in
    // the other wrap modes (which share none of it), and on the same
    // coordinates scaled up so that footprints are long and sheared.
    let mut coords = simd_coords();
    let long: Vec<TexCoord2D> = coords
        .iter()
        .map(|tc| TexCoord2D {
            dudx: tc.dudx * 40.0,
            dvdx: tc.dvdx * 40.0 + tc.dudx * 7.0,
            ..*tc
        })
        .collect();
    coords.extend(long);
    let mut checked = 0;
    for (i, &(w, h, ch)) in [(64, 64, 3), (256, 32, 4), (37, 23, 3), (1, 1, 4)]
        .iter()
        .enumerate()
    {
        let tex = random_u8_pyramid(w, h, ch, ColorSpace::Srgb, 31 + i as u64);
        for (wu, wv) in [
            (Wrap::Repeat, Wrap::Repeat),
            (Wrap::Repeat, Wrap::ClampToEdge),
        ] {
            for max_aniso in [16.0, 64.0] {
                let mut s = Sampler::new(Filter::Area);
                s.wrap_u = wu;
                s.wrap_v = wv;
                s.max_aniso = max_aniso;
                assert_same_bits(&s, &tex, &coords, &|| format!("{w}x{h} {wu:?}/{wv:?}"));
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 16);
}

#[cfg(target_arch = "x86_64")]
#[test]
fn area_simd_positions_agree_bit_for_bit() {
    use super::area_rep::{ends_scalar, Ends, Geometry, Nodes, CHUNK};
    if !simd::enabled() {
        eprintln!("area_simd_positions_agree_bit_for_bit: skipped, no AVX2 here");
        return;
    }
    let mut rng = XorShift::new(0x9e37_79b9_7f4a_7c15);
    let mut rnd = move || rng.unit_f32();
    let specials = [f32::NAN, f32::INFINITY, -0.0, 0.0, 1e30, -3e9, 1e-40];
    let cells = vec![[0u32; 4]; 1 << 12];
    for k in 0..400 {
        let n = 1 << (k % 6);
        let count = 1 << (k / 6 % 6);
        let mut g = Geometry {
            lo_x: rnd() * 200.0 - 100.0,
            lo_y: rnd() * 200.0 - 100.0,
            ha: rnd() * 9.0,
            hb: rnd() * 3.0,
            ra: rnd() * 40.0 - 20.0,
            rb: rnd() * 4.0 - 2.0,
            xa: rnd() * 50.0 - 25.0,
            xb: rnd() * 6.0 - 3.0,
            n,
            count,
        };
        if k % 7 == 0 {
            g.ra = specials[k / 7 % specials.len()];
            g.lo_x = specials[k / 11 % specials.len()];
        }
        let mut nodes = Nodes {
            yr: [0.0; CHUNK],
            line: [0; CHUNK],
            on: [0; CHUNK],
            len: 1 + k % CHUNK,
        };
        for i in 0..CHUNK {
            nodes.yr[i] = if i % 13 == 5 {
                specials[(i + k) % specials.len()]
            } else {
                rnd() * (g.ha + g.hb)
            };
            nodes.line[i] = (rnd() * 100.0) as i32 - 50;
            nodes.on[i] = (rnd() < 0.5) as i32;
        }
        let (mut a, mut b) = (Box::new(Ends::new()), Box::new(Ends::new()));
        // SAFETY: AVX2 is there (checked above).
        let done = unsafe { super::area_simd::ends_avx2(&g, &nodes, &mut a, &cells) };
        assert_eq!(done, nodes.len);
        ends_scalar(&g, &nodes, 0, &mut b);
        // Bits, but one NaN for all (Rust leaves a NaN's sign and payload
        // to the compiler: the bits of a NaN of either path may vary).
        let f = |v: &[f32]| {
            v[..nodes.len]
                .iter()
                .map(|x| if x.is_nan() { u32::MAX } else { x.to_bits() })
                .collect::<Vec<_>>()
        };
        let u = |v: &[u32]| v[..nodes.len].to_vec();
        assert_eq!(u(&a.la), u(&b.la), "{k}");
        assert_eq!(u(&a.lb), u(&b.lb), "{k}");
        assert_eq!(f(&a.bf), f(&b.bf), "{k}");
        assert_eq!(f(&a.len), f(&b.len), "{k}");
        assert_eq!(u(&a.a0), u(&b.a0), "{k}");
        assert_eq!(u(&a.b0), u(&b.b0), "{k}");
        assert_eq!(f(&a.f0), f(&b.f0), "{k}");
        assert_eq!(f(&a.g0), f(&b.g0), "{k}");
        assert_eq!(u(&a.a1), u(&b.a1), "{k}");
        assert_eq!(u(&a.b1), u(&b.b1), "{k}");
        assert_eq!(f(&a.f1), f(&b.f1), "{k}");
        assert_eq!(f(&a.g1), f(&b.g1), "{k}");
        assert_eq!(a.periods2[..nodes.len], b.periods2[..nodes.len], "{k}");
    }
}
