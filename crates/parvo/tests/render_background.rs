//! A transparent background: the alpha channel holds coverage, and equals
//! the analytic coverage of a known shape sample by sample.

use parvo::glam::{Vec2, Vec3};
use parvo::{
    render, sample_offsets, Material, Mesh, PixelFormat, RenderOptions, Scene, SceneLimits,
    TexelData,
};
use std::path::Path;

mod common;
use common::{scene, square};

const N: u32 = 40;

/// The triangle, in world units on the plane z = 0 (see [`common::camera`]:
/// the plane's x = −5..5 fills the image's width).
const TRI: [[f64; 2]; 3] = [[-3.1, -2.7], [3.3, -1.9], [0.4, 3.7]];

fn unlit(c: Vec3, opacity: f32) -> Material {
    Material {
        m_diff: c,
        unlit: true,
        opacity,
        ..Default::default()
    }
}

fn triangle() -> Mesh {
    let p = |v: [f64; 2]| Vec3::new(v[0] as f32, v[1] as f32, 0.0);
    Mesh {
        positions: TRI.iter().map(|&v| p(v)).collect(),
        normals: vec![Vec3::Z; 3],
        uvs: vec![Vec2::ZERO; 3],
        indices: vec![[0, 1, 2]],
        ..Default::default()
    }
}

/// Film position (pixels) of a point of the plane z = 0.
fn film(v: [f64; 2]) -> [f64; 2] {
    let n = N as f64;
    [(v[0] + 5.0) * n / 10.0, (5.0 - v[1]) * n / 10.0]
}

/// The signed distance (pixels) of film point `p` from the triangle's
/// edges: positive inside.
fn inside_distance(p: [f64; 2]) -> f64 {
    let v = TRI.map(film);
    let mut d = f64::INFINITY;
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let e = [b[0] - a[0], b[1] - a[1]];
        // Film y points down: the counter-clockwise world triangle is
        // clockwise on film, inside is to the right of each edge.
        let cross = e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]);
        d = d.min(-cross / (e[0] * e[0] + e[1] * e[1]).sqrt());
    }
    d
}

fn render_rgba(s: &Scene, format: PixelFormat) -> TexelData {
    let r = render(
        s,
        &RenderOptions {
            format,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.image.channels(), 4);
    r.image.into_data()
}

#[test]
fn alpha_equals_the_analytic_coverage_of_a_triangle() {
    let spp = 16;
    let mut s = scene(
        N,
        N,
        vec![(triangle(), unlit(Vec3::new(0.25, 0.75, 1.0), 1.0))],
        vec![],
    );
    s.image.transparent = true;
    s.image.background = Vec3::ONE; // ignored
    s.image.spp = spp;
    let TexelData::U8(d) = render_rgba(&s, PixelFormat::U8) else {
        panic!("8-bit output")
    };
    let offsets = sample_offsets(spp);
    let (mut area_px, mut alpha_sum, mut edge_px) = (0.0, 0.0, 0);
    for j in 0..N {
        for i in 0..N {
            // Samples clearly inside, and those within 0.01 px of an edge
            // (fixed-point vertex snapping may put them either side).
            let (mut sure, mut near) = (0u32, 0u32);
            for o in &offsets {
                let p = [
                    i as f64 + o[0] as f64 / 256.0,
                    j as f64 + o[1] as f64 / 256.0,
                ];
                let dist = inside_distance(p);
                if dist > 0.01 {
                    sure += 1;
                } else if dist > -0.01 {
                    near += 1;
                }
            }
            let px = &d[((j * N + i) * 4) as usize..][..4];
            let a = px[3] as u32;
            let lo = (255 * sure + spp / 2) / spp;
            let hi = (255 * (sure + near) + spp / 2) / spp;
            assert!(
                (lo..=hi).contains(&a),
                "pixel ({i}, {j}): alpha {a}, {sure} (+{near}) of {spp} samples inside"
            );
            if a > 0 {
                // Straight colour: the material's, at edge pixels too.
                assert_eq!(px[..3], [64, 191, 255], "pixel ({i}, {j})");
            } else {
                assert_eq!(px[..3], [0, 0, 0], "pixel ({i}, {j})");
            }
            if a > 0 && a < 255 {
                edge_px += 1;
            }
            alpha_sum += a as f64 / 255.0;
            area_px += sure as f64 / spp as f64;
        }
    }
    // The analytic area (shoelace, in pixels) matches the sum of alphas.
    let v = TRI.map(film);
    let area = 0.5
        * ((v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) - (v[2][0] - v[0][0]) * (v[1][1] - v[0][1]))
            .abs();
    assert!(edge_px > 20, "{edge_px} partly covered pixels");
    assert!(
        (alpha_sum - area).abs() < 0.02 * area,
        "sum of alpha {alpha_sum}, area {area} px ({area_px} from the samples)"
    );
}

#[test]
fn float_output_is_premultiplied_and_translucent_surfaces_count_by_opacity() {
    // A half-size square at opacity 0.4 over the transparent background,
    // in front of an opaque square covering the left half of the image.
    let mut s = scene(
        4,
        4,
        vec![
            (square(0.5, 2.5), unlit(Vec3::new(1.0, 0.5, 0.0), 0.4)),
            (
                Mesh {
                    positions: vec![
                        Vec3::new(-5.0, -5.0, 0.0),
                        Vec3::new(0.0, -5.0, 0.0),
                        Vec3::new(0.0, 5.0, 0.0),
                        Vec3::new(-5.0, 5.0, 0.0),
                    ],
                    ..square(0.0, 5.0)
                },
                unlit(Vec3::new(0.0, 0.0, 1.0), 1.0),
            ),
        ],
        vec![],
    );
    s.image.transparent = true;
    let TexelData::F32(f) = render_rgba(&s, PixelFormat::F32) else {
        panic!("float output")
    };
    let px = |i: usize, j: usize| -> [f32; 4] { f[(j * 4 + i) * 4..][..4].try_into().unwrap() };
    // Corner (3, 0): nothing.
    assert_eq!(px(3, 0), [0.0; 4]);
    // (2, 1): the translucent square alone: premultiplied 0.4 · colour.
    let c = px(2, 1);
    for (got, want) in c.iter().zip([0.4, 0.2, 0.0, 0.4]) {
        assert!((got - want).abs() < 1e-6, "{c:?}");
    }
    // (1, 1): over the opaque blue: coverage 1.
    let c = px(1, 1);
    for (got, want) in c.iter().zip([0.4, 0.2, 0.6, 1.0]) {
        assert!((got - want).abs() < 1e-6, "{c:?}");
    }
    // (0, 0): the opaque square alone.
    assert_eq!(px(0, 0), [0.0, 0.0, 1.0, 1.0]);
}

#[test]
fn opaque_backgrounds_keep_three_channels() {
    let s = scene(
        4,
        4,
        vec![(square(0.0, 1.0), unlit(Vec3::ONE, 1.0))],
        vec![],
    );
    let r = render(&s, &RenderOptions::default()).unwrap();
    assert_eq!(r.image.channels(), 3);
}

#[test]
fn scene_files_say_transparent_or_give_a_colour() {
    let load = |bg: &str| {
        Scene::from_toml(
            &format!("[image]\nwidth = 4\nheight = 4\nbackground = {bg}\n"),
            Path::new("bg.toml"),
            Path::new("."),
            &SceneLimits::default(),
        )
    };
    let s = load("\"transparent\"").unwrap();
    assert!(s.image.transparent);
    let s = load("[0.5, 0.25, 1.0]").unwrap();
    assert!(!s.image.transparent);
    assert_eq!(s.image.background, Vec3::new(0.5, 0.25, 1.0));
    let e = load("\"clear\"").unwrap_err().to_string();
    assert!(
        e.contains("bg.toml") && e.contains("transparent") && e.contains("clear"),
        "{e}"
    );
    assert!(load("[0.5, 0.25]").is_err());
}
