//! Patterns with closed-form filters (checker, stripes, dots), parameters,
//! deserialisation and validation.

use parvo::glam::{Vec3, Vec4};
use parvo::{Error, Procedural, TexCoord2D, TextureEvalContext};

fn uv_ctx(u: f32, v: f32, dudx: f32, dvdy: f32) -> TextureEvalContext {
    TextureEvalContext {
        uv: TexCoord2D {
            u,
            v,
            dudx,
            dvdx: 0.0,
            dudy: 0.0,
            dvdy,
        },
        ..Default::default()
    }
}

fn parse(s: &str) -> Procedural {
    let p: Procedural = toml::from_str(s).unwrap();
    p.validate().unwrap();
    p
}

/// A black-and-white checker with unit squares.
fn checker() -> Procedural {
    parse("kind = \"checker\"\nscale = 1.0\ncolor_a = [1.0, 1.0, 1.0]\ncolor_b = [0.0, 0.0, 0.0]")
}

/// Average of n x n point samples over the footprint box centred at (u, v).
fn supersample(p: &Procedural, u: f32, v: f32, du: f32, dv: f32, n: usize) -> Vec4 {
    let mut acc = Vec4::ZERO;
    for i in 0..n {
        for j in 0..n {
            let su = u + du * ((i as f32 + 0.5) / n as f32 - 0.5);
            let sv = v + dv * ((j as f32 + 0.5) / n as f32 - 0.5);
            acc += p.eval(&uv_ctx(su, sv, 0.0, 0.0));
        }
    }
    acc / (n * n) as f32
}

#[test]
fn deserialises_with_defaults_and_rejects_unknown_keys() {
    let p: Procedural = toml::from_str("kind = \"checker\"").unwrap();
    assert!(p.validate().is_ok());
    let e = toml::from_str::<Procedural>("kind = \"checker\"\nscael = 2.0").unwrap_err();
    assert!(e.to_string().contains("scael"), "{e}");
    for kind in Procedural::KINDS {
        let p = Procedural::from_settings(kind, &[]).unwrap();
        assert_eq!(p.kind(), kind);
        let c = p.eval(&uv_ctx(0.3, 0.6, 0.01, 0.01));
        assert!(c.is_finite() && c.w == 1.0, "{kind}: {c}");
    }
}

#[test]
fn settings_parse_as_toml_values_and_name_unknown_keys() {
    let p = Procedural::from_settings(
        "noise",
        &[
            ("fractal", "ridged"),
            ("octaves", "3"),
            (
                "ramp",
                "[{ at = 0, color = [1, 0, 0] }, { at = 1, color = [0, 0, 1] }]",
            ),
        ],
    )
    .unwrap();
    match &p {
        Procedural::Noise(n) => {
            assert_eq!(n.octaves, 3);
            assert_eq!(n.fractal, parvo::noise::Fractal::Ridged);
            assert_eq!(n.ramp.0.len(), 2);
        }
        other => panic!("{other:?}"),
    }
    let e = Procedural::from_settings("checker", &[("colour_a", "[1, 0, 0]")]).unwrap_err();
    assert!(e.to_string().contains("colour_a"), "{e}");
    let e = Procedural::from_settings("chequer", &[]).unwrap_err();
    assert!(e.to_string().contains("chequer"), "{e}");
}

#[test]
fn nan_and_infinite_parameters_are_rejected_naming_the_field() {
    let cases = [
        ("checker", "scale", "nan"),
        ("stripes", "width", "1.5"),
        ("dots", "radius", "inf"),
        ("noise", "lacunarity", "nan"),
        ("noise", "octaves", "0"),
        ("wood", "ring_frequency", "inf"),
        ("marble", "amplitude", "-inf"),
        ("lecture_wood", "light", "[1, nan, 0]"),
        ("cellular", "scale", "0"),
    ];
    for (kind, key, value) in cases {
        match Procedural::from_settings(kind, &[(key, value)]) {
            Err(Error::Parameter(m)) => {
                assert!(m.contains(key) && m.contains(kind), "{kind}.{key}: {m}")
            }
            other => panic!("{kind}.{key} = {value}: expected a parameter error, got {other:?}"),
        }
    }
    let e = Procedural::from_settings(
        "noise",
        &[(
            "ramp",
            "[{ at = 1, color = [1, 1, 1] }, { at = 0, color = [0, 0, 0] }]",
        )],
    )
    .unwrap_err();
    assert!(e.to_string().contains("ramp"), "{e}");
}

#[test]
fn checker_point_samples_are_exact() {
    let p = checker();
    assert_eq!(p.eval(&uv_ctx(0.5, 0.5, 0.0, 0.0)), Vec4::ONE);
    assert_eq!(
        p.eval(&uv_ctx(1.5, 0.5, 0.0, 0.0)),
        Vec4::new(0.0, 0.0, 0.0, 1.0)
    );
    assert_eq!(
        p.eval(&uv_ctx(-0.5, 0.5, 0.0, 0.0)),
        Vec4::new(0.0, 0.0, 0.0, 1.0)
    );
    assert_eq!(p.eval(&uv_ctx(1.5, 1.5, 0.0, 0.0)), Vec4::ONE);
}

#[test]
fn checker_footprint_straddling_an_edge_is_the_analytic_average() {
    let p = checker();
    // Half the footprint on white (u in [0.75, 1)), half on black: 0.5.
    let c = p.eval(&uv_ctx(1.0, 0.5, 0.5, 0.1));
    assert!((c.x - 0.5).abs() < 1e-6 && c.w == 1.0, "{c}");
    // A quarter on black: 0.75.
    let c = p.eval(&uv_ctx(0.875, 0.5, 0.5, 0.1));
    assert!((c.x - 0.75).abs() < 1e-6, "{c}");
    // Centred on a corner: two white quarters, two black: 0.5.
    let c = p.eval(&uv_ctx(1.0, 1.0, 0.6, 0.2));
    assert!((c.x - 0.5).abs() < 1e-6, "{c}");
    // A box of exactly 2 x 2 squares averages to 0.5 anywhere.
    let c = p.eval(&uv_ctx(0.37, 0.81, 2.0, 2.0));
    assert!((c.x - 0.5).abs() < 1e-5, "{c}");
}

#[test]
fn checker_and_stripes_match_supersampling_over_many_footprints() {
    let stripes = parse(
        "kind = \"stripes\"\nscale = 3.0\nangle = 90\nwidth = 0.3\ncolor_a = [1, 1, 1]\ncolor_b = [0, 0, 0]",
    );
    let mut seed = 1u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        (seed >> 40) as f32 / (1u64 << 24) as f32
    };
    let rotated = parse(
        "kind = \"stripes\"\nscale = 2.0\nangle = 30\nwidth = 0.5\ncolor_a = [1, 1, 1]\ncolor_b = [0, 0, 0]",
    );
    for p in [checker(), stripes, rotated] {
        for _ in 0..300 {
            let (u, v) = (rnd() * 4.0 - 2.0, rnd() * 4.0 - 2.0);
            let (du, dv) = (rnd() * 1.5, rnd() * 1.5);
            let f = p.eval(&uv_ctx(u, v, du, dv));
            let s = supersample(&p, u, v, du, dv, 256);
            assert!(
                (f - s).abs().max_element() < 0.01,
                "{p:?} at ({u}, {v}) box {du} x {dv}: {f} vs {s}"
            );
        }
    }
}

#[test]
fn solid_checker_uses_p_and_its_footprint() {
    let p = parse("kind = \"checker\"\nspace = \"solid\"\nscale = 1.0\ncolor_a = [1, 1, 1]\ncolor_b = [0, 0, 0]");
    let ctx = |p: Vec3, w: f32| TextureEvalContext {
        p,
        dpdx: Vec3::new(w, 0.0, 0.0),
        dpdy: Vec3::new(0.0, 0.0, w),
        ..Default::default()
    };
    assert_eq!(p.eval(&ctx(Vec3::new(0.5, 0.5, 0.5), 0.0)).x, 1.0);
    assert_eq!(p.eval(&ctx(Vec3::new(0.5, 0.5, 1.5), 0.0)).x, 0.0);
    // Straddling the z = 1 face: half and half.
    assert!((p.eval(&ctx(Vec3::new(0.5, 0.5, 1.0), 0.5)).x - 0.5).abs() < 1e-6);
}

#[test]
fn dots_are_exact_at_a_point_and_fade_to_their_coverage() {
    let p = parse(
        "kind = \"dots\"\nscale = 1.0\nradius = 0.25\ncolor = [1, 1, 1]\nbackground = [0, 0, 0]",
    );
    assert_eq!(p.eval(&uv_ctx(0.5, 0.5, 0.0, 0.0)).x, 1.0);
    assert_eq!(p.eval(&uv_ctx(0.5, 0.76, 0.0, 0.0)).x, 0.0);
    assert_eq!(p.eval(&uv_ctx(0.05, 0.05, 0.0, 0.0)).x, 0.0);
    let far = p.eval(&uv_ctx(0.13, 0.71, 3.0, 3.0)).x;
    assert!((far - std::f32::consts::PI * 0.0625).abs() < 1e-5, "{far}");
    // Between, the filtered value follows supersampling to a few percent.
    let f = p.eval(&uv_ctx(0.5, 0.5, 0.5, 0.5)).x;
    let s = supersample(&p, 0.5, 0.5, 0.5, 0.5, 128).x;
    assert!((f - s).abs() < 0.05, "{f} vs {s}");
}

#[test]
fn every_kind_is_finite_for_any_footprint_and_position() {
    let sizes = [0.0f32, 1e-30, 1e-6, 0.3, 7.0, 1e4, 1e30, f32::INFINITY];
    let positions = [0.0f32, 0.5, -3.25, 1e3, -1e6, 3e9];
    for kind in Procedural::KINDS {
        for space in ["uv", "solid"] {
            let p = Procedural::from_settings(kind, &[("space", space)]).unwrap();
            for &w in &sizes {
                for &x in &positions {
                    let ctx = TextureEvalContext {
                        p: Vec3::new(x, -0.7 * x, 0.3 * x),
                        dpdx: Vec3::new(w, 0.0, 0.0),
                        dpdy: Vec3::new(0.0, 0.5 * w, w),
                        uv: TexCoord2D {
                            u: x,
                            v: 0.3 * x,
                            dudx: w,
                            dvdx: 0.0,
                            dudy: -0.5 * w,
                            dvdy: w,
                        },
                        ..Default::default()
                    };
                    let c = p.eval(&ctx);
                    assert!(
                        c.is_finite() && c.w == 1.0,
                        "{kind} {space} at {x} footprint {w}: {c}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_constant_pattern_is_its_constant_at_any_footprint() {
    let c = [0.25, 0.5, 0.75];
    let sets = format!("{c:?}");
    for (kind, keys) in [
        ("checker", ["color_a", "color_b"]),
        ("stripes", ["color_a", "color_b"]),
        ("dots", ["color", "background"]),
        ("lecture_wood", ["light", "dark"]),
    ] {
        let p = Procedural::from_settings(kind, &[(keys[0], &sets), (keys[1], &sets)]).unwrap();
        for w in [0.0f32, 0.01, 0.5, 3.0, 1e3] {
            let v = p.eval(&uv_ctx(0.37, 0.61, w, w));
            assert!(
                (v.truncate() - Vec3::from(c)).abs().max_element() < 1e-5,
                "{kind} at {w}: {v}"
            );
        }
    }
}

#[test]
fn stripes_far_from_the_origin_keep_their_filtered_value() {
    // The same stripe phase near 0 and 10^4 periods away, rotated footprint.
    let p = parse(
        "kind = \"stripes\"\nscale = 1.0\nwidth = 0.5\ncolor_a = [1, 1, 1]\ncolor_b = [0, 0, 0]",
    );
    let ctx = |u: f32| TextureEvalContext {
        uv: TexCoord2D {
            u,
            v: 0.0,
            dudx: 0.3,
            dvdx: 0.0,
            dudy: 0.2,
            dvdy: 0.3,
        },
        ..Default::default()
    };
    let near = p.eval(&ctx(0.45)).x;
    let far = p.eval(&ctx(10_000.45)).x;
    assert!((near - far).abs() < 2e-3, "{near} vs {far}");
}
