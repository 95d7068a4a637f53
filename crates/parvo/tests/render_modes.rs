//! The texture modes with pixels computed by hand: modulate, diffuse,
//! specular, emission, alpha (blend and mask), bump and normal maps, the
//! projector light, transparency order and the Gouraud rules.

use parvo::glam::{Vec2, Vec3};
use parvo::{
    render, AlphaMode, ColorSpace, Filter, Image, Light, LightKind, Material, Mesh, MipOptions,
    MipPyramid, Projector, RenderOptions, Sampler, Scene, ShadingMode, TexelData, Texture,
    TextureLayer, TextureMode, Wrap,
};
use std::sync::Arc;

mod common;
use common::{bytes, square};

/// A quad through the plane z = slope·x, covering x, y in [−h, h].
fn tilted(slope: f32, h: f32) -> Mesh {
    let p = |x: f32, y: f32| Vec3::new(x, y, slope * x);
    let n = Vec3::new(-slope, 0.0, 1.0).normalize();
    Mesh {
        positions: vec![p(-h, -h), p(h, -h), p(h, h), p(-h, h)],
        normals: vec![n; 4],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    }
}

/// An `n x n` scene (see [`common::scene`]).
fn scene(n: u32, objects: Vec<(Mesh, Material)>, lights: Vec<Light>) -> Scene {
    common::scene(n, n, objects, lights)
}

/// Linear float RGB of every pixel.
fn floats(s: &Scene) -> Vec<Vec3> {
    common::floats(s)
        .chunks_exact(3)
        .map(Vec3::from_slice)
        .collect()
}

/// A linear float texture of `w x h` texels with `c` channels.
fn texture(w: u32, h: u32, c: u8, data: Vec<f32>, filter: Filter, wrap: Wrap) -> Texture {
    let img = Image::new(w, h, c, ColorSpace::Linear, TexelData::F32(data)).unwrap();
    let pyramid = MipPyramid::build(
        img,
        &MipOptions {
            wrap: [wrap; 2],
            ..MipOptions::default()
        },
    )
    .unwrap();
    Texture::Image {
        pyramid: Arc::new(pyramid),
        sampler: Sampler::new(filter).with_wrap(wrap),
    }
}

/// A constant RGB texture.
fn constant(v: f32) -> Texture {
    texture(4, 4, 3, vec![v; 48], Filter::Bilinear, Wrap::Repeat)
}

/// The point light of the hand-computed case: at (0, 0, 2) above the
/// centre, kc = 1, kl = 0.5, kq = 0.25, so d = 1/3 at the plane's centre.
fn point_light() -> Light {
    Light {
        kind: LightKind::Point {
            position: Vec3::new(0.0, 0.0, 2.0),
        },
        s_amb: Vec3::splat(0.1),
        kc: 1.0,
        kl: 0.5,
        kq: 0.25,
        ..Default::default()
    }
}

/// m_amb = 0.2, m_diff = 0.5, m_spec = 0.25: at the centre pixel
/// i = 0.2·0.2 + 0.1·0.2 + (0.5 + 0.25)/3 (render_analytic's case).
fn material(layers: Vec<TextureLayer>) -> Material {
    Material {
        m_amb: Vec3::splat(0.2),
        m_diff: Vec3::splat(0.5),
        m_spec: Vec3::splat(0.25),
        m_shi: 1.0,
        layers,
        ..Default::default()
    }
}

/// The centre pixel of a 5x5 render of the square with `m`, lit by the point light.
fn centre(m: Material, textures: Vec<Texture>) -> Vec3 {
    let mut s = scene(5, vec![(square(0.0, 10.0), m)], vec![point_light()]);
    s.textures = textures;
    floats(&s)[2 * 5 + 2]
}

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn modulate_by_half_halves_the_lit_value() {
    let plain = centre(material(vec![]), vec![]);
    let want = 0.2 * 0.2 + 0.1 * 0.2 + (0.5 + 0.25) / 3.0;
    assert!(close(plain.x, want, 1e-6), "{plain}");
    let m = material(vec![TextureLayer::new(0, TextureMode::Modulate)]);
    let half = centre(m, vec![constant(0.5)]);
    assert!(close(half.x, 0.5 * plain.x, 1e-6), "{half} vs {plain}");
}

#[test]
fn diffuse_halves_ambient_and_diffuse_but_not_the_highlight() {
    let m = material(vec![TextureLayer::new(0, TextureMode::Diffuse)]);
    let c = centre(m, vec![constant(0.5)]);
    let want = 0.5 * (0.2 * 0.2 + 0.1 * 0.2) + (0.5 * 0.5 + 0.25) / 3.0;
    assert!(close(c.x, want, 1e-6), "{c} vs {want}");
}

#[test]
fn specular_and_emission_maps_scale_only_their_term() {
    let m = material(vec![TextureLayer::new(0, TextureMode::Specular)]);
    let c = centre(m, vec![constant(0.5)]);
    let want = 0.2 * 0.2 + 0.1 * 0.2 + (0.5 + 0.5 * 0.25) / 3.0;
    assert!(close(c.x, want, 1e-6), "specular: {c} vs {want}");

    let mut m = material(vec![TextureLayer::new(0, TextureMode::Emission)]);
    m.m_emi = Vec3::splat(0.4);
    let c = centre(m, vec![constant(0.5)]);
    let want = 0.2 + 0.2 * 0.2 + 0.1 * 0.2 + (0.5 + 0.25) / 3.0;
    assert!(close(c.x, want, 1e-6), "emission: {c} vs {want}");

    // A factor of 0.5 blends halfway: x ⊗= mix(1, 0.5, 0.5) = 0.75.
    let mut l = TextureLayer::new(0, TextureMode::Modulate);
    l.factor = 0.5;
    let c = centre(material(vec![l]), vec![constant(0.5)]);
    let want = 0.75 * (0.2 * 0.2 + 0.1 * 0.2 + (0.5 + 0.25) / 3.0);
    assert!(close(c.x, want, 1e-6), "factor: {c} vs {want}");
}

#[test]
fn shininess_map_scales_the_exponent() {
    // Light and eye both on the axis above a plane point off-centre: n·h < 1,
    // so the exponent matters. A constant map 0.5 on m_shi = 8 equals m_shi = 4.
    let mk = |shi: f32, layers| Material {
        m_amb: Vec3::ZERO,
        m_diff: Vec3::ZERO,
        m_spec: Vec3::ONE,
        m_shi: shi,
        layers,
        ..Default::default()
    };
    let at = |m: Material, t: Vec<Texture>| {
        let mut s = scene(5, vec![(square(0.0, 10.0), m)], vec![point_light()]);
        s.a_glob = Vec3::ZERO;
        s.textures = t;
        floats(&s)[5 + 1]
    };
    let mapped = at(
        mk(8.0, vec![TextureLayer::new(0, TextureMode::Shininess)]),
        vec![constant(0.5)],
    );
    let plain = at(mk(4.0, vec![]), vec![]);
    let eight = at(mk(8.0, vec![]), vec![]);
    assert!(close(mapped.x, plain.x, 1e-5), "{mapped} vs {plain}");
    assert!(eight.x < plain.x - 1e-3);
}

/// A surface whose light is `i_tot = m_emi = 3` (no lights, no ambient
/// material), covering x < 0 of the plane z = 0; `layers` on it.
fn overbright(opacity: f32, layers: Vec<TextureLayer>) -> (Mesh, Material) {
    let mesh = Mesh {
        positions: vec![
            Vec3::new(-10.0, -10.0, 0.0),
            Vec3::new(0.0, -10.0, 0.0),
            Vec3::new(0.0, 10.0, 0.0),
            Vec3::new(-10.0, 10.0, 0.0),
        ],
        normals: vec![Vec3::Z; 4],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    };
    let m = Material {
        m_amb: Vec3::ZERO,
        m_diff: Vec3::ZERO,
        m_emi: Vec3::splat(3.0),
        opacity,
        layers,
        ..Default::default()
    };
    (mesh, m)
}

/// The lecture's `colour = clamp(i_tot, 0, 1)` holds per sample: a lit
/// value of 3 is 1 before `modulate` scales it, before transparency
/// composites it and before the box filter averages it with other samples.
/// On a 5x5 image pixel 2 spans x in [−1, 1]; with 2 or 4 samples half of
/// them (at x = −0.5) see the surface and half (x = +0.5) the black
/// background: (1 + 0)/2 = 0.5, not min((3 + 0)/2, 1) = 1.
#[test]
fn lit_colour_is_clamped_per_sample_before_modulate_compositing_and_the_box_filter() {
    for spp in [2, 4] {
        let mut s = scene(5, vec![overbright(1.0, vec![])], vec![]);
        s.image.spp = spp;
        let f = floats(&s);
        assert_eq!(f[2 * 5].x, 1.0, "spp {spp}: fully covered");
        assert_eq!(f[2 * 5 + 2].x, 0.5, "spp {spp}: half covered");
        // 8 bit: linear codes floor(255 · 0.5 + 0.5) = 128; sRGB 188.
        assert_eq!(bytes(&s)[(2 * 5 + 2) * 3], 128, "spp {spp}");
        s.image.encoding = parvo::Encoding::Srgb;
        assert_eq!(bytes(&s)[(2 * 5 + 2) * 3], 188, "spp {spp}");
    }
    // Modulate (a posteriori): clamp(3) · 0.5, at one sample per pixel.
    let layer = TextureLayer::new(0, TextureMode::Modulate);
    let mut s = scene(5, vec![overbright(1.0, vec![layer])], vec![]);
    s.textures = vec![constant(0.5)];
    assert_eq!(floats(&s)[2 * 5].x, 0.5);
    assert_eq!(bytes(&s)[2 * 5 * 3], 128);
    // Transparency: opacity 1/2 over black, 0.5 · clamp(3).
    let s = scene(5, vec![overbright(0.5, vec![])], vec![]);
    assert_eq!(floats(&s)[2 * 5].x, 0.5);
    // The HDR path keeps the light: 3, and (3 + 0)/2 with two samples.
    let mut s = scene(5, vec![overbright(1.0, vec![])], vec![]);
    s.image.spp = 2;
    let hdr = render(
        &s,
        &RenderOptions {
            format: parvo::PixelFormat::F32,
            unclamped_light: true,
            ..Default::default()
        },
    )
    .unwrap();
    let TexelData::F32(hdr) = hdr.image.into_data() else {
        panic!("expected float output")
    };
    assert_eq!(hdr[2 * 5 * 3], 3.0);
    assert_eq!(hdr[(2 * 5 + 2) * 3], 1.5);
}

/// Two interpenetrating half-transparent quads (z = 0.1 x and z = −0.1 x):
/// on the left the second is in front, on the right the first. Unlit red
/// and blue at opacity 1/2 over black: front·1/2 + back·1/4.
#[test]
fn interpenetrating_transparent_quads_composite_in_depth_order() {
    let m = |c: Vec3| Material {
        m_diff: c,
        unlit: true,
        opacity: 0.5,
        ..Default::default()
    };
    let red = Vec3::X;
    let blue = Vec3::Z;
    let a = (tilted(0.1, 4.0), m(red));
    let b = (tilted(-0.1, 4.0), m(blue));
    let s1 = scene(10, vec![a.clone(), b.clone()], vec![]);
    let s2 = scene(10, vec![b, a], vec![]);
    let img = floats(&s1);
    // Pixel (2, 5): x = −2.5, quad b (z = +0.25) in front.
    let left = img[5 * 10 + 2];
    assert!((left - (0.5 * blue + 0.25 * red)).length() < 1e-6, "{left}");
    let right = img[5 * 10 + 7];
    assert!(
        (right - (0.5 * red + 0.25 * blue)).length() < 1e-6,
        "{right}"
    );
    // Whatever order the triangles come in.
    assert_eq!(bytes(&s1), bytes(&s2));
}

#[test]
fn transparent_surface_over_an_opaque_one() {
    let glass = Material {
        m_diff: Vec3::new(0.0, 1.0, 0.0),
        unlit: true,
        opacity: 0.25,
        ..Default::default()
    };
    let wall = Material {
        m_diff: Vec3::new(0.8, 0.0, 0.0),
        unlit: true,
        ..Default::default()
    };
    // The glass is in front (z = 1), the wall behind (z = 0); a part of the
    // glass hangs over the background.
    let s = scene(
        10,
        vec![(square(1.0, 3.0), glass), (square(0.0, 2.0), wall)],
        vec![],
    );
    let img = floats(&s);
    let over_wall = img[5 * 10 + 5];
    assert!(
        (over_wall - Vec3::new(0.75 * 0.8, 0.25, 0.0)).length() < 1e-6,
        "{over_wall}"
    );
    // Pixel (2, 5): its ray meets the glass (z = 1) at x = −2, inside, and
    // the wall's plane (z = 0) at x = −2.5, outside: the glass over black.
    let over_black = img[5 * 10 + 2];
    assert!(
        (over_black - Vec3::new(0.0, 0.25, 0.0)).length() < 1e-6,
        "{over_black}"
    );
}

#[test]
fn cutouts_switch_the_surface_on_and_off() {
    // A 2x1 RGBA texture: left texel opaque white, right texel alpha 0.
    let tex = texture(
        2,
        1,
        4,
        vec![1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        Filter::Nearest,
        Wrap::ClampToEdge,
    );
    let mut l = TextureLayer::new(0, TextureMode::Alpha);
    l.channel = parvo::Channel::Auto;
    let fence = Material {
        m_diff: Vec3::ONE,
        unlit: true,
        alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
        layers: vec![l],
        ..Default::default()
    };
    let back = Material {
        m_diff: Vec3::new(0.0, 0.0, 0.5),
        unlit: true,
        ..Default::default()
    };
    let mut s = scene(
        10,
        vec![(square(1.0, 4.0), fence), (square(0.0, 10.0), back)],
        vec![],
    );
    s.textures = vec![tex];
    let img = floats(&s);
    // Left half: the fence (white, fully opaque); right half: the wall behind.
    assert_eq!(img[5 * 10 + 3], Vec3::ONE);
    assert_eq!(img[5 * 10 + 6], Vec3::new(0.0, 0.0, 0.5));
}

/// A projector at (0, 0, 2) looking down −z with a 90° square frustum covers
/// x, y in [−2, 2] on the plane z = 0. Its 2x2 slide (nearest filtering):
/// red top-left, green top-right, blue bottom-left, white bottom-right.
#[test]
fn projector_maps_a_known_texel_to_a_known_pixel() {
    let slide = texture(
        2,
        2,
        3,
        vec![
            1.0, 0.0, 0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 1.0, 1.0, 1.0, 1.0,
        ],
        Filter::Nearest,
        Wrap::ClampToBorder,
    );
    let light = Light {
        kind: LightKind::Spot {
            position: Vec3::new(0.0, 0.0, 2.0),
            direction: Vec3::NEG_Z,
            cutoff_deg: 180.0,
            exponent: 0.0,
        },
        s_amb: Vec3::ZERO,
        s_spec: Vec3::ZERO,
        projector: Some(Projector {
            texture: 0,
            fov_y_deg: 90.0,
            aspect: 1.0,
            up: Vec3::Y,
            sampler: Some(Sampler::new(Filter::Nearest).with_wrap(Wrap::ClampToBorder)),
        }),
        ..Default::default()
    };
    let m = Material {
        m_amb: Vec3::ZERO,
        m_diff: Vec3::ONE,
        ..Default::default()
    };
    let mut s = scene(10, vec![(square(0.0, 10.0), m)], vec![light]);
    s.a_glob = Vec3::ZERO;
    s.textures = vec![slide];
    let img = floats(&s);
    let px = |i: usize, j: usize| img[j * 10 + i];
    // Pixel (3, 3) sees (−1.5, 1.5): the red texel; n·l = 2/√(2·1.5² + 4).
    let ndl = 2.0 / (2.0f32 * 1.5 * 1.5 + 4.0).sqrt();
    let r = px(3, 3);
    assert!(close(r.x, ndl, 1e-5) && r.y == 0.0 && r.z == 0.0, "{r}");
    let g = px(6, 3);
    assert!(g.x == 0.0 && close(g.y, ndl, 1e-5) && g.z == 0.0, "{g}");
    let b = px(3, 6);
    assert!(b.x == 0.0 && b.y == 0.0 && close(b.z, ndl, 1e-5), "{b}");
    let w = px(6, 6);
    assert!(close(w.x, ndl, 1e-5) && close(w.y, ndl, 1e-5), "{w}");
    // Pixel (0, 0) sees (−4.5, 4.5), outside the frustum: the light is off.
    assert_eq!(px(0, 0), Vec3::ZERO);
}

/// Lit by a directional light along +z with diffuse only, a pixel shows
/// n'·z: the z component of the perturbed normal.
fn normal_z(m: Material, textures: Vec<Texture>) -> Vec<f32> {
    let light = Light {
        kind: LightKind::Directional { direction: Vec3::Z },
        s_amb: Vec3::ZERO,
        s_spec: Vec3::ZERO,
        ..Default::default()
    };
    let m = Material {
        m_amb: Vec3::ZERO,
        m_diff: Vec3::ONE,
        m_spec: Vec3::ZERO,
        ..m
    };
    let mut s = scene(10, vec![(square(0.0, 4.0), m)], vec![light]);
    s.a_glob = Vec3::ZERO;
    s.textures = textures;
    floats(&s).iter().map(|c| c.x).collect()
}

#[test]
fn bump_with_a_linear_ramp_tilts_the_normal_as_computed_by_hand() {
    // h(u) = a · value(u): a 256-texel ramp i/255, bilinear, so
    // value(u) = (256 u − 1/2)/255 inside, dh/du = a · 256/255. On the square
    // of half-size 4, P_u = (8, 0, 0), P_v = (0, 8, 0): the surface slope is
    // dz/dx = (dh/du)/8, and n' = (−dz/dx, 0, 1)/|…|, so n'_z = 1/√(1 + slope²).
    let ramp: Vec<f32> = (0..256).map(|i| i as f32 / 255.0).collect();
    let tex = texture(256, 1, 1, ramp, Filter::Bilinear, Wrap::ClampToEdge);
    let a = 4.0;
    let mut l = TextureLayer::new(0, TextureMode::Bump);
    l.factor = a;
    let got = normal_z(
        Material {
            layers: vec![l],
            ..Default::default()
        },
        vec![tex],
    );
    let slope = a * 256.0 / 255.0 / 8.0;
    let want = 1.0 / (1.0 + slope * slope).sqrt();
    // Pixels well inside the square (x in [−2.5, 2.5]).
    for j in 3..7 {
        for i in 3..7 {
            let v = got[j * 10 + i];
            assert!(close(v, want, 1e-4), "pixel ({i}, {j}): {v} vs {want}");
        }
    }
}

#[test]
fn zero_bump_and_a_flat_normal_map_leave_normals_unchanged() {
    let mut l = TextureLayer::new(0, TextureMode::Bump);
    l.factor = 3.0;
    let flat = normal_z(
        Material {
            layers: vec![l],
            ..Default::default()
        },
        vec![constant(0.7)],
    );
    let flat_map = normal_z(
        Material {
            layers: vec![TextureLayer::new(0, TextureMode::Normal)],
            ..Default::default()
        },
        vec![texture(
            2,
            2,
            3,
            [0.5, 0.5, 1.0].repeat(4),
            Filter::Bilinear,
            Wrap::Repeat,
        )],
    );
    for j in 2..8 {
        for i in 2..8 {
            assert!(close(flat[j * 10 + i], 1.0, 1e-6), "bump ({i}, {j})");
            assert!(
                close(flat_map[j * 10 + i], 1.0, 1e-6),
                "normal map ({i}, {j})"
            );
        }
    }
}

#[test]
fn tilted_normal_map_texel_gives_its_normal() {
    // Texel (0.5 + 0.3, 0.5, 0.5 + 0.4) = tangent-space (0.6, 0, 0.8): with
    // t = +x on the square, n' = (0.6, 0, 0.8), n'·z = 0.8.
    let tex = texture(
        2,
        2,
        3,
        [0.8, 0.5, 0.9].repeat(4),
        Filter::Bilinear,
        Wrap::Repeat,
    );
    let got = normal_z(
        Material {
            layers: vec![TextureLayer::new(0, TextureMode::Normal)],
            ..Default::default()
        },
        vec![tex],
    );
    for j in 3..7 {
        for i in 3..7 {
            assert!(
                close(got[j * 10 + i], 0.8, 1e-4),
                "({i}, {j}): {}",
                got[j * 10 + i]
            );
        }
    }
}

#[test]
fn gouraud_refuses_what_it_cannot_do() {
    let with = |shading: ShadingMode, mode: TextureMode| {
        let mut s = scene(
            4,
            vec![(
                square(0.0, 10.0),
                material(vec![TextureLayer::new(0, mode)]),
            )],
            vec![point_light()],
        );
        s.textures = vec![constant(0.5)];
        s.shading = shading;
        render(&s, &RenderOptions::default()).map(|_| ())
    };
    // Gouraud: only a-posteriori modulation (and replace, alpha, displacement).
    assert!(with(ShadingMode::Gouraud, TextureMode::Modulate).is_ok());
    for mode in [
        TextureMode::Diffuse,
        TextureMode::Specular,
        TextureMode::Bump,
    ] {
        let e = with(ShadingMode::Gouraud, mode).unwrap_err().to_string();
        assert!(
            e.contains("material `m0`")
                && e.contains("layer 0")
                && e.contains(mode.name())
                && e.contains("gouraud"),
            "{e}"
        );
    }
    // Separately interpolated terms allow modes 3 and 4, not bumps.
    assert!(with(ShadingMode::GouraudSeparate, TextureMode::Diffuse).is_ok());
    assert!(with(ShadingMode::GouraudSeparate, TextureMode::Specular).is_ok());
    let e = with(ShadingMode::GouraudSeparate, TextureMode::Bump)
        .unwrap_err()
        .to_string();
    assert!(e.contains("per-pixel") && e.contains("phong"), "{e}");
    for mode in TextureMode::ALL {
        assert!(with(ShadingMode::Phong, mode).is_ok(), "{}", mode.name());
    }
}

#[test]
fn gouraud_separate_diffuse_keeps_the_highlight() {
    // With the terms interpolated separately, a diffuse map of 1/2 halves
    // ambient + diffuse and leaves the specular term: with (a) the map,
    // (b) no map, (c) no map and no specular colour, a = c/2 + (b − c).
    let run = |layers: Vec<TextureLayer>, m_spec: f32| {
        let mut m = material(layers);
        m.m_spec = Vec3::splat(m_spec);
        m.m_shi = 4.0;
        let mut s = scene(5, vec![(square(0.0, 3.0), m)], vec![point_light()]);
        s.textures = vec![constant(0.5)];
        s.shading = ShadingMode::GouraudSeparate;
        floats(&s)
    };
    let a = run(vec![TextureLayer::new(0, TextureMode::Diffuse)], 0.25);
    let b = run(vec![], 0.25);
    let c = run(vec![], 0.0);
    let mut some_highlight = false;
    for k in 0..a.len() {
        let want = 0.5 * c[k] + (b[k] - c[k]);
        assert!(
            (a[k] - want).length() < 1e-6,
            "pixel {k}: {} vs {want}",
            a[k]
        );
        some_highlight |= (b[k] - c[k]).x > 1e-3;
    }
    assert!(some_highlight);
}

#[test]
fn cutout_textures_get_coverage_preserving_mips() {
    // A 64x64 RGBA texture, 30 % of its texels opaque at random (an LCG),
    // the rest empty: box mips average towards alpha 0.3, which fails a 0.5
    // cutoff almost everywhere; the coverage-preserving rebuild keeps about
    // 30 % of texels passing.
    let mut data = Vec::new();
    let mut state = 12345u32;
    for _ in 0..64 * 64 {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let a = if (state >> 8) % 100 < 30 { 1.0 } else { 0.0 };
        data.extend_from_slice(&[a, a, a, a]);
    }
    let tex = texture(64, 64, 4, data, Filter::Trilinear, Wrap::Repeat);
    let passing = |t: &Texture, level: usize| {
        let Texture::Image { pyramid, .. } = t else {
            unreachable!()
        };
        let l = &pyramid.levels()[level];
        let n = (l.width() * l.height()) as usize;
        let pass = (0..n)
            .filter(|&i| l.texel(i as u32 % l.width(), i as u32 / l.width()).w >= 0.5)
            .count();
        pass as f64 / n as f64
    };
    let before = passing(&tex, 3);
    let mut s = scene(
        4,
        vec![(
            square(0.0, 1.0),
            Material {
                alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
                layers: vec![TextureLayer::new(0, TextureMode::Alpha)],
                ..Default::default()
            },
        )],
        vec![],
    );
    s.textures = vec![tex];
    s.preserve_alpha_coverage().unwrap();
    let after = passing(&s.textures[0], 3);
    assert!(before < 0.05, "box mips: {before}");
    assert!(
        (after - 0.3).abs() < 0.1,
        "coverage-preserving mips: {after}"
    );
}
