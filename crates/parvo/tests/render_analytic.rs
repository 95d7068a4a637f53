//! Analytic render tests: tiny scenes built in code whose pixels can be
//! computed by hand.

use parvo::glam::{Vec2, Vec3};
use parvo::{render, Light, LightKind, Material, Mesh, RenderOptions, Scene, ShadingMode};

mod common;
use common::{bytes, floats, scene, square};

fn unlit(c: Vec3) -> Material {
    Material {
        m_diff: c,
        unlit: true,
        ..Default::default()
    }
}

/// The plane z = 0 lit head-on by a point light at (0, 0, 2): at the centre
/// pixel p = 0, dist = 2, d = 1/(1 + 0.5·2 + 0.25·4) = 1/3, n·l = n·h = 1:
/// i = a_glob·m_amb + s_amb·m_amb + d (m_diff + m_spec)
///   = 0.2·0.2 + 0.1·0.2 + (0.5 + 0.25)/3 = 0.31  → byte floor(255·0.31 + 0.5) = 79.
#[test]
fn head_on_point_light_gives_the_hand_computed_value() {
    let m = Material {
        m_amb: Vec3::splat(0.2),
        m_diff: Vec3::splat(0.5),
        m_spec: Vec3::splat(0.25),
        m_shi: 1.0,
        ..Default::default()
    };
    let light = Light {
        kind: LightKind::Point {
            position: Vec3::new(0.0, 0.0, 2.0),
        },
        s_amb: Vec3::splat(0.1),
        s_diff: Vec3::ONE,
        s_spec: Vec3::ONE,
        kc: 1.0,
        kl: 0.5,
        kq: 0.25,
        projector: None,
        shadow: None,
    };
    let s = scene(5, 5, vec![(square(0.0, 10.0), m)], vec![light]);
    // Pixel (2, 2) has its centre at NDC (0, 0): the ray hits (0, 0, 0).
    let f = floats(&s);
    let c = &f[(2 * 5 + 2) * 3..(2 * 5 + 2) * 3 + 3];
    for &v in c {
        assert!((v - 0.31).abs() < 1e-5, "centre pixel {c:?}, want 0.31");
    }
    let b = bytes(&s);
    assert_eq!(&b[(2 * 5 + 2) * 3..(2 * 5 + 2) * 3 + 3], &[79, 79, 79]);
    // Off-centre pixels are darker (farther from the light, oblique).
    assert!(f[0] < 0.31);
}

#[test]
fn spot_light_lights_inside_its_cone_only() {
    let m = Material {
        m_amb: Vec3::ZERO,
        m_diff: Vec3::ONE,
        ..Default::default()
    };
    let spot = Light {
        kind: LightKind::Spot {
            position: Vec3::new(0.0, 0.0, 2.0),
            direction: Vec3::NEG_Z,
            cutoff_deg: 20.0,
            exponent: 1.0,
        },
        ..Default::default()
    };
    let mut s = scene(21, 21, vec![(square(0.0, 10.0), m)], vec![spot]);
    s.a_glob = Vec3::ZERO;
    let f = floats(&s);
    let px = |x: usize, y: usize| f[(y * 21 + x) * 3];
    // Centre: c = 1, n·l = 1, d = 1.
    assert!((px(10, 10) - 1.0).abs() < 1e-4, "centre {}", px(10, 10));
    // Pixel 4 to the right: the ray hits x = 4/10.5·5 ≈ 1.9, 44° off the
    // spot axis, outside the 20° cone.
    assert_eq!(px(14, 10), 0.0);
    // Pixel 1 to the right: x ≈ 0.476, 13.4° off-axis, inside.
    assert!(px(11, 10) > 0.5);
}

#[test]
fn gouraud_misses_a_highlight_between_vertices_that_phong_shows() {
    let m = Material {
        m_amb: Vec3::ZERO,
        m_diff: Vec3::ZERO,
        m_spec: Vec3::ONE,
        m_shi: 64.0,
        ..Default::default()
    };
    let light = Light {
        kind: LightKind::Point {
            position: Vec3::new(0.0, 0.0, 1.0),
        },
        ..Default::default()
    };
    let mut s = scene(9, 9, vec![(square(0.0, 8.0), m)], vec![light]);
    s.a_glob = Vec3::ZERO;
    let centre = |s: &Scene| floats(s)[(4 * 9 + 4) * 3];
    s.shading = ShadingMode::Phong;
    let phong = centre(&s);
    s.shading = ShadingMode::Gouraud;
    let gouraud = centre(&s);
    s.shading = ShadingMode::GouraudSeparate;
    let separate = centre(&s);
    assert!(phong > 0.5, "phong highlight {phong}");
    assert!(gouraud < 0.01, "gouraud {gouraud}");
    assert!((separate - gouraud).abs() < 1e-6);
    // Flat: one value per triangle (the face lit at its centroid).
    s.shading = ShadingMode::Flat;
    let f = floats(&s);
    assert_eq!(f[(9 + 7) * 3], f[(2 * 9 + 7) * 3]);
}

#[test]
fn nearer_triangle_wins_in_either_order() {
    let near = (square(1.0, 1.0), unlit(Vec3::new(1.0, 0.0, 0.0)));
    let far = (square(0.0, 6.0), unlit(Vec3::new(0.0, 1.0, 0.0)));
    let a = scene(8, 8, vec![near.clone(), far.clone()], vec![]);
    let b = scene(8, 8, vec![far, near], vec![]);
    for s in [&a, &b] {
        let px = bytes(s);
        let c = &px[(4 * 8 + 4) * 3..(4 * 8 + 4) * 3 + 3];
        assert_eq!(c, &[255, 0, 0], "centre must show the nearer (red) square");
        // A corner pixel shows only the far square.
        assert_eq!(&px[(8 + 1) * 3..(8 + 1) * 3 + 3], &[0, 255, 0]);
    }
}

#[test]
fn triangle_crossing_the_near_plane_renders_without_garbage() {
    // One vertex far behind the camera (z = 20 > eye z = 5).
    let mesh = Mesh {
        positions: vec![
            Vec3::new(-2.0, -1.0, 0.0),
            Vec3::new(2.0, -1.0, 0.0),
            Vec3::new(0.0, -1.0, 20.0),
        ],
        normals: vec![Vec3::Y; 3],
        uvs: vec![Vec2::ZERO; 3],
        indices: vec![[0, 1, 2]],
        ..Default::default()
    };
    let s = scene(
        32,
        32,
        vec![(mesh, unlit(Vec3::new(0.25, 0.5, 0.75)))],
        vec![],
    );
    let f = floats(&s);
    let mut covered = 0;
    for px in f.chunks_exact(3) {
        assert!(px.iter().all(|v| v.is_finite()), "NaN or infinity: {px:?}");
        if px != [0.0, 0.0, 0.0] {
            assert!(
                (px[0] - 0.25).abs() < 1e-6
                    && (px[1] - 0.5).abs() < 1e-6
                    && (px[2] - 0.75).abs() < 1e-6
            );
            covered += 1;
        }
    }
    // The floor strip fills the lower part of the image up to the bottom row.
    assert!(covered > 32 * 8, "covered {covered}");
    let bottom = &f[(31 * 32 + 16) * 3..(31 * 32 + 16) * 3 + 3];
    assert!(bottom[0] > 0.0);
}

#[test]
fn degenerate_triangles_are_skipped() {
    let mut mesh = square(0.0, 1.0);
    mesh.positions.push(Vec3::new(0.5, 0.5, 0.0));
    mesh.normals.push(Vec3::Z);
    mesh.uvs.push(Vec2::ZERO);
    // Repeated vertex, collinear vertices.
    mesh.indices.push([0, 0, 1]);
    mesh.indices.push([0, 4, 2]);
    let s = scene(8, 8, vec![(mesh, unlit(Vec3::ONE))], vec![]);
    let r = render(&s, &RenderOptions::default()).unwrap();
    assert_eq!(r.stats.triangles, 2);
}

#[test]
fn output_is_identical_for_any_thread_count() {
    let m = Material {
        m_spec: Vec3::splat(0.5),
        m_shi: 20.0,
        ..Default::default()
    };
    let light = Light {
        kind: LightKind::Point {
            position: Vec3::new(1.0, 2.0, 3.0),
        },
        kl: 0.1,
        ..Default::default()
    };
    let mut objects = Vec::new();
    for k in 0..12 {
        let mut sq = square(-(k as f32) * 0.3, 0.4 + 0.2 * k as f32);
        for p in &mut sq.positions {
            p.x += 0.37 * k as f32 - 2.0;
        }
        objects.push((sq, m.clone()));
    }
    let s = scene(200, 150, objects, vec![light]);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| bytes(&s))
    };
    let one = run(1);
    assert_eq!(one, run(3));
    assert!(one.iter().any(|&b| b > 0));
}

#[test]
fn supersampling_averages_coverage_in_linear_space() {
    // A white square covering exactly the left half of a 4x4 image's centre
    // column boundary: with 16 spp, a pixel cut in half averages to 0.5.
    let mesh = Mesh {
        positions: vec![
            Vec3::new(-10.0, -10.0, 0.0),
            Vec3::new(0.0, -10.0, 0.0),
            Vec3::new(0.0, 10.0, 0.0),
            Vec3::new(-10.0, 10.0, 0.0),
        ],
        normals: vec![Vec3::Z; 4],
        uvs: vec![Vec2::ZERO; 4],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    };
    // 5 pixels wide: the middle pixel (2) straddles x = 0.
    let mut s = scene(5, 5, vec![(mesh, unlit(Vec3::ONE))], vec![]);
    s.image.spp = 16;
    let f = floats(&s);
    let px = |x: usize| f[(2 * 5 + x) * 3];
    assert_eq!(px(0), 1.0);
    assert_eq!(px(4), 0.0);
    assert!((px(2) - 0.5).abs() < 1e-6, "half-covered pixel {}", px(2));
}

#[test]
fn scenes_built_in_code_with_bad_indices_are_refused() {
    let mut s = scene(8, 8, vec![(square(0.0, 1.0), unlit(Vec3::ONE))], vec![]);
    s.objects[0].mesh.indices.push([0, 1, 9]);
    assert!(matches!(
        render(&s, &RenderOptions::default()),
        Err(parvo::Error::Parameter(_))
    ));
    let mut s = scene(8, 8, vec![(square(0.0, 1.0), unlit(Vec3::ONE))], vec![]);
    s.objects[0].material = 5;
    assert!(render(&s, &RenderOptions::default()).is_err());
}
