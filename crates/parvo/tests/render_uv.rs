//! Texture coordinates far from the origin keep their precision, and the
//! layers that share one set of coordinates each see it whole: a clamped
//! layer is not shifted, a transformed layer transforms the whole value.

use parvo::glam::{Vec2, Vec3};
use parvo::{
    ColorSpace, Filter, Image, Material, Mesh, MipOptions, MipPyramid, Sampler, TexelData, Texture,
    TextureLayer, TextureMode, UvTransform, Wrap,
};
use std::sync::Arc;

mod common;
use common::{bytes, floats, scene, square};

/// An `n x n` 8-bit sRGB RGB texture of random texels (a fixed seed).
fn noise_texture(n: u32, filter: Filter, wrap: Wrap) -> Texture {
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let data = (0..n * n * 3)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 56) as u8
        })
        .collect();
    let img = Image::new(n, n, 3, ColorSpace::Srgb, TexelData::U8(data)).unwrap();
    let opts = MipOptions {
        wrap: [wrap; 2],
        ..MipOptions::default()
    };
    Texture::Image {
        pyramid: Arc::new(MipPyramid::build(img, &opts).unwrap()),
        sampler: Sampler::new(filter).with_wrap(wrap),
    }
}

/// A quad receding from the camera (z = 0 at the bottom of the view, −12
/// at the top), its uvs `k + [0, span]` along both axes: magnified at the
/// bottom, minified at the top.
fn receding(k: f32, span: f32) -> Mesh {
    let uv = |a: f32, b: f32| Vec2::new(k + a * span, k + b * span);
    Mesh {
        positions: vec![
            Vec3::new(-5.0, -5.0, 0.0),
            Vec3::new(5.0, -5.0, 0.0),
            Vec3::new(5.0, 5.0, -12.0),
            Vec3::new(-5.0, 5.0, -12.0),
        ],
        normals: vec![Vec3::new(0.0, 12.0, 10.0).normalize(); 4],
        uvs: vec![uv(0.0, 0.0), uv(1.0, 0.0), uv(1.0, 1.0), uv(0.0, 1.0)],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    }
}

/// The texture through `replace` on [`receding`], 96 x 96, 8-bit sRGB.
fn render_at(k: f32, span: f32, texture: &Texture) -> Vec<u8> {
    let m = Material {
        unlit: true,
        layers: vec![TextureLayer::new(0, TextureMode::Replace)],
        ..Default::default()
    };
    let mut s = scene(96, 96, vec![(receding(k, span), m)], vec![]);
    s.image.encoding = parvo::Encoding::Srgb;
    s.textures = vec![texture.clone()];
    bytes(&s)
}

/// A texture repeated once at uv [0, 1] and the same texels at
/// [9999, 10000] (or [−10000, −9999], or [10000, 10001] for mirrored repeat,
/// where a shift by an even integer is the identity) land on the same
/// pixels: bilinear and trilinear, magnified and minified, within one code.
/// As single f32 values (2^-10 apart near 10 000) the far coordinates
/// quantise a 1024-texel texture to whole texels.
#[test]
fn far_texture_coordinates_sample_like_the_same_texels_near_the_origin() {
    let mut checked = 0;
    for filter in [Filter::Bilinear, Filter::Trilinear] {
        for (wrap, far) in [
            (Wrap::Repeat, 9999.0),
            (Wrap::Repeat, -10000.0),
            (Wrap::MirroredRepeat, 10000.0),
        ] {
            let tex = noise_texture(1024, filter, wrap);
            for span in [1.0, 1.0 / 16.0] {
                let near = render_at(0.0, span, &tex);
                let away = render_at(far, span, &tex);
                let worst = near
                    .iter()
                    .zip(&away)
                    .map(|(a, b)| a.abs_diff(*b))
                    .max()
                    .unwrap();
                assert!(
                    worst <= 1,
                    "{filter:?} {wrap:?} at {far}, span {span}: {worst} codes apart"
                );
                assert!(near.iter().any(|&b| b > 0) && near != vec![near[0]; near.len()]);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2 * 3 * 2);
}

/// A linear float grey texture of `w x 1` texels, nearest.
fn strip(values: &[f32], wrap: Wrap) -> Texture {
    let data = values.iter().flat_map(|&v| [v, v, v]).collect();
    let n = values.len() as u32;
    let img = Image::new(n, 1, 3, ColorSpace::Linear, TexelData::F32(data)).unwrap();
    let opts = MipOptions {
        wrap: [wrap; 2],
        ..MipOptions::default()
    };
    Texture::Image {
        pyramid: Arc::new(MipPyramid::build(img, &opts).unwrap()),
        sampler: Sampler::new(Filter::Nearest).with_wrap(wrap),
    }
}

/// Two layers read one set of uvs, u in [2, 3] (pixel i of 8 sees
/// u = 2 + (i + 1/2)/8): a repeating strip of four texels scaled by 1/4
/// reads u/4 in [0.5, 0.75), texel 2 (0.3), not the texel 0 of u − 2; a
/// clamped strip of two texels (0.5, 1) reads its last texel, not both.
/// Every pixel: 0.3 · 1.
#[test]
fn clamped_and_transformed_layers_see_the_whole_coordinate() {
    let mut mesh = square(0.0, 5.0);
    for t in &mut mesh.uvs {
        t.x += 2.0;
    }
    let quarter = TextureLayer {
        uv: UvTransform::new(Vec2::new(0.25, 1.0), Vec2::ZERO, 0.0),
        ..TextureLayer::new(0, TextureMode::Replace)
    };
    let clamped = TextureLayer::new(1, TextureMode::Modulate);
    let m = Material {
        unlit: true,
        layers: vec![quarter, clamped],
        ..Default::default()
    };
    let mut s = scene(8, 8, vec![(mesh, m)], vec![]);
    s.textures = vec![
        strip(&[0.1, 0.2, 0.3, 0.4], Wrap::Repeat),
        strip(&[0.5, 1.0], Wrap::ClampToEdge),
    ];
    let f = floats(&s);
    for (i, &c) in f.iter().enumerate() {
        assert!((c - 0.3).abs() < 1e-6, "sample {i}: {c}");
    }
}
