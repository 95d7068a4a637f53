//! Tests of the tessellation and the displacement.

use super::measure::Measure;
use super::tessellate::{counts, tessellate};
use super::*;
use crate::color::ColorSpace;
use crate::geometry::{icosphere, plane};
use crate::image::{Image, SampleFormat};
use crate::material::{Channel, LengthSpace, Tessellation};
use crate::math::{look_at, perspective, Transform};
use crate::mipmap::{MipOptions, MipPyramid};
use crate::sampler::Sampler;
use crate::texture::procedural::Procedural;
use glam::{DMat4, DVec2, DVec3, Vec2, Vec3};
use std::collections::HashMap;
use std::sync::Arc;

/// A 1x1 image texture of value `v` (red channel).
fn constant(v: f32) -> Texture {
    let img = Image::from_fn(1, 1, 1, SampleFormat::F32, ColorSpace::Linear, |_, _| {
        [v; 4]
    })
    .unwrap();
    Texture::Image {
        pyramid: Arc::new(MipPyramid::build(img, &MipOptions::default()).unwrap()),
        sampler: Sampler::default(),
    }
}

fn material(factor: f32, midlevel: f32, tess: Tessellation) -> Material {
    let mut layer = TextureLayer::new(0, TextureMode::Displacement);
    layer.factor = factor;
    layer.midlevel = midlevel;
    layer.channel = Channel::R;
    Material {
        layers: vec![layer],
        tessellation: tess,
        ..Material::default()
    }
}

fn world(edge_length: f32) -> Tessellation {
    Tessellation {
        edge_length,
        space: LengthSpace::World,
        max_triangles: 1_000_000,
    }
}

fn no_view() -> View {
    View {
        clip_from_world: DMat4::IDENTITY,
        width: 0,
        height: 0,
    }
}

fn camera_view(eye: DVec3, target: DVec3, w: u32, h: u32) -> View {
    View {
        clip_from_world: perspective(45.0, w as f64 / h as f64, 0.1, 100.0)
            * look_at(eye, target, DVec3::Y),
        width: w,
        height: h,
    }
}

/// Undirected edge -> number of triangles using it, and whether every
/// edge is used once in each direction.
fn edge_use(m: &Mesh) -> (HashMap<(u32, u32), u32>, bool) {
    let mut count = HashMap::new();
    let mut directed = HashMap::new();
    for t in &m.indices {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            *directed.entry((a, b)).or_insert(0u32) += 1;
        }
    }
    let oriented = directed
        .iter()
        .all(|(&(a, b), &c)| c == 1 && directed.get(&(b, a)) == Some(&1));
    (count, oriented)
}

#[test]
fn counts_match_the_generated_triangles() {
    // One triangle, every combination of edge factors up to 6.
    let m = Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        normals: vec![Vec3::Z; 3],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
        indices: vec![[0, 1, 2]],
        tangents: vec![],
    };
    assert_eq!(counts([1, 1, 1]), (1, 0));
    assert_eq!(counts([4, 4, 4]), (16, 3));
    assert_eq!(counts([2, 1, 1]), (4, 1));
    // Vary the edge lengths so that the factors differ, and check the
    // triangle count, the area and the orientation.
    for sx in 1..=6 {
        for sy in 1..=6 {
            let mut m = m.clone();
            m.positions = vec![Vec3::ZERO, Vec3::X * sx as f32, Vec3::Y * sy as f32];
            let t = tessellate(&m, &world(1.0), &no_view()).unwrap();
            let hyp = ((sx * sx + sy * sy) as f32).sqrt().ceil() as u32;
            assert_eq!(
                t.mesh.indices.len() as u64,
                counts([sx, hyp, sy]).0,
                "{sx} x {sy}"
            );
            let mut area = 0.0;
            for tri in &t.mesh.indices {
                let [a, b, c] = tri.map(|i| t.mesh.positions[i as usize]);
                let z = (b - a).cross(c - a).z;
                assert!(z > 0.0, "{sx} x {sy}: triangle {tri:?} inverted or flat");
                area += z as f64 / 2.0;
            }
            let expected = (sx * sy) as f64 / 2.0;
            assert!(
                (area - expected).abs() < 1e-4 * expected,
                "{sx} x {sy}: area {area}"
            );
            // The boundary: each outer edge has exactly its factor of segments.
            let (use_, _) = edge_use(&t.mesh);
            let boundary = use_.values().filter(|&&c| c == 1).count() as u32;
            assert_eq!(boundary, sx + sy + hyp);
            assert!(use_.values().all(|&c| c <= 2));
        }
    }
}

#[test]
fn constant_height_moves_a_plane_by_h_along_n() {
    // h = factor (t - midlevel) = 2 (0.75 - 0.25) = 1.
    let tex = [constant(0.75)];
    let mat = material(2.0, 0.25, world(0.3));
    let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
    let out = displace(&flat, &mat, &tex, &no_view()).unwrap();
    assert!(out.triangle_count() > 50, "{}", out.triangle_count());
    for (p, n) in out.positions.iter().zip(&out.normals) {
        assert!((p.y - 1.0).abs() < 1e-6, "{p:?}");
        assert!(p.x.abs() <= 1.0 && p.z.abs() <= 1.0);
        assert!((*n - Vec3::Y).length() < 1e-6, "{n:?}");
    }
    // A tilted plane: every vertex is at distance h from the original plane.
    let t = Transform {
        rotate_deg: DVec3::new(30.0, 10.0, 50.0),
        translate: DVec3::new(1.0, 2.0, 3.0),
        ..Transform::default()
    };
    let tilted = plane(DVec2::splat(2.0), DVec2::ONE).place(&t);
    let n0 = tilted.normals[0];
    let p0 = tilted.positions[0];
    let out = displace(&tilted, &mat, &tex, &no_view()).unwrap();
    for (p, n) in out.positions.iter().zip(&out.normals) {
        assert!(((*p - p0).dot(n0) - 1.0).abs() < 1e-5, "{p:?}");
        assert!(n.dot(n0) > 1.0 - 1e-5);
    }
}

#[test]
fn zero_displacement_stays_on_the_original_surface() {
    // Flat faces (each face its own vertices, normals = face normals):
    // Phong tessellation is the flat triangle, so an octahedron
    // tessellated 100-fold and displaced by 0.5 - 0.5 = 0 stays on
    // |x| + |y| + |z| = 1.
    let mut flat = Mesh::default();
    for sx in [-1.0f32, 1.0] {
        for sy in [-1.0f32, 1.0] {
            for sz in [-1.0f32, 1.0] {
                let (a, b, c) = (Vec3::X * sx, Vec3::Y * sy, Vec3::Z * sz);
                let n = Vec3::new(sx, sy, sz).normalize();
                let base = flat.positions.len() as u32;
                let ccw = (b - a).cross(c - a).dot(n) > 0.0;
                flat.positions.extend([a, b, c]);
                flat.normals.extend([n; 3]);
                flat.uvs.extend([Vec2::ZERO; 3]);
                flat.indices.push(if ccw {
                    [base, base + 1, base + 2]
                } else {
                    [base, base + 2, base + 1]
                });
            }
        }
    }
    let zero = material(3.0, 0.5, world(0.1));
    let out = displace(&flat, &zero, &[constant(0.5)], &no_view()).unwrap();
    assert!(out.triangle_count() > 8 * 100);
    for p in &out.positions {
        assert!((p.abs().element_sum() - 1.0).abs() < 1e-6, "{p:?}");
    }
    // Smooth normals (shared vertices): the Phong surface through the
    // vertices, much closer to the sphere the normals describe than the
    // flat facets, and still closed.
    let sphere = icosphere(DVec3::ZERO, 1.0, 1).place(&Transform::default());
    let flat_dev = sphere
        .indices
        .iter()
        .map(|t| {
            1.0 - (t.map(|i| sphere.positions[i as usize]).iter().sum::<Vec3>() / 3.0).length()
        })
        .fold(0.0f32, f32::max);
    let out = displace(&sphere, &zero, &[constant(0.5)], &no_view()).unwrap();
    assert_eq!(
        &out.positions[..sphere.positions.len()],
        &sphere.positions[..]
    );
    let dev = out
        .positions
        .iter()
        .map(|p| (p.length() - 1.0).abs())
        .fold(0.0f32, f32::max);
    assert!(
        flat_dev > 0.05 && dev < 0.5 * flat_dev,
        "Phong {dev}, flat {flat_dev}"
    );
    let (use_, oriented) = edge_use(&out);
    assert!(oriented && use_.values().all(|&c| c == 2));
}

#[test]
fn a_displaced_closed_sphere_stays_watertight() {
    let sphere = icosphere(DVec3::ZERO, 1.0, 2).place(&Transform::default());
    for t in &sphere.indices {
        let [a, b, c] = t.map(|i| sphere.positions[i as usize]);
        assert!(
            (b - a).cross(c - a).dot(a + b + c) > 0.0,
            "icosphere faces outwards"
        );
    }
    let (use_, oriented) = edge_use(&sphere);
    assert!(oriented && use_.values().all(|&c| c == 2));
    // Solid noise: a height that depends on the position only.
    let noise = Procedural::from_settings("noise", &[("space", "solid"), ("scale", "3")]).unwrap();
    let mut mat = material(
        0.3,
        0.5,
        Tessellation {
            edge_length: 6.0,
            space: LengthSpace::Screen,
            max_triangles: 2_000_000,
        },
    );
    mat.layers[0].channel = Channel::Luminance;
    // Seen from close by: the front edges get many more segments than
    // the back ones, so neighbouring triangles are split differently.
    let view = camera_view(DVec3::new(0.3, 0.4, 2.2), DVec3::ZERO, 320, 240);
    let t = tessellate(&sphere, &mat.tessellation, &view).unwrap();
    let sizes: std::collections::BTreeSet<usize> = {
        let measure = Measure::new(&mat.tessellation, &view).unwrap();
        sphere
            .indices
            .iter()
            .flat_map(|t| (0..3).map(move |e| (t[e], t[(e + 1) % 3])))
            .map(|(a, b)| {
                let l = measure.length(sphere.positions[a as usize], sphere.positions[b as usize]);
                (l / 6.0).ceil() as usize
            })
            .collect()
    };
    assert!(sizes.len() > 5, "edge factors vary: {sizes:?}");
    assert!(t.mesh.triangle_count() > 20 * sphere.triangle_count());
    let out = displace(&sphere, &mat, &[Texture::Procedural(noise)], &view).unwrap();
    let (use_, oriented) = edge_use(&out);
    assert!(
        use_.values().all(|&c| c == 2),
        "{} edges not shared by two triangles",
        use_.values().filter(|&&c| c != 2).count()
    );
    assert!(oriented, "consistently oriented");
    // Displaced indeed: radii vary by a good fraction of the factor.
    let radii: Vec<f32> = out.positions.iter().map(|p| p.length()).collect();
    let (lo, hi) = radii
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &r| (a.min(r), b.max(r)));
    assert!(hi - lo > 0.05, "radii {lo}..{hi}");
    assert!(out.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
    // The recomputed normals point outwards overall.
    let outward = out
        .positions
        .iter()
        .zip(&out.normals)
        .filter(|(p, n)| p.dot(**n) > 0.0)
        .count();
    assert!(outward as f64 > 0.95 * out.positions.len() as f64);
}

#[test]
fn recomputed_normals_follow_the_displaced_surface() {
    // A plane displaced by a ramp h = u (0..1 over x in -1..1): the
    // surface y = (x + 1)/2 has normal (-1/2, 1, 0)/|.|.
    let ramp = Image::from_fn(256, 1, 1, SampleFormat::F32, ColorSpace::Linear, |x, _| {
        [(x as f32 + 0.5) / 256.0; 4]
    })
    .unwrap();
    let tex = Texture::Image {
        pyramid: Arc::new(MipPyramid::build(ramp, &MipOptions::default()).unwrap()),
        sampler: Sampler::new(crate::sampler::Filter::Bilinear)
            .with_wrap(crate::sampler::Wrap::ClampToEdge),
    };
    let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
    let out = displace(&flat, &material(1.0, 0.0, world(0.25)), &[tex], &no_view()).unwrap();
    let expected = Vec3::new(-0.5, 1.0, 0.0).normalize();
    let mut checked = 0;
    for (p, n) in out.positions.iter().zip(&out.normals) {
        // Away from the clamped texels at the ends.
        if p.x.abs() < 0.9 {
            assert!((p.y - (p.x + 1.0) / 2.0).abs() < 1e-3, "{p:?}");
            assert!(n.dot(expected) > 0.9999, "{n:?}");
            checked += 1;
        }
    }
    assert!(checked > 30);
}

#[test]
fn screen_space_edges_are_no_longer_than_the_target() {
    let flat = plane(DVec2::splat(4.0), DVec2::ONE).place(&Transform::default());
    // Looking down at the plane, slightly tilted.
    let view = camera_view(DVec3::new(0.0, 5.0, 1.5), DVec3::ZERO, 400, 300);
    let tess = Tessellation {
        edge_length: 8.0,
        space: LengthSpace::Screen,
        max_triangles: 1_000_000,
    };
    let t = tessellate(&flat, &tess, &view).unwrap();
    // Pixel distance of the two projected ends (independent of Measure).
    let projected = |a: Vec3, b: Vec3| {
        let px = |p: Vec3| {
            let c = view.clip_from_world * p.as_dvec3().extend(1.0);
            assert!(c.w > 0.0);
            glam::DVec2::new(c.x / c.w * 200.0, c.y / c.w * 150.0)
        };
        (px(b) - px(a)).length()
    };
    let before = projected(flat.positions[0], flat.positions[2]);
    assert!(before > 20.0 * 8.0, "{before}");
    let mut max_outer: f64 = 0.0;
    let mut longest: f64 = 0.0;
    let mut sum = 0.0;
    let mut n = 0;
    for tri in &t.mesh.indices {
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            let (pa, pb) = (t.mesh.positions[a as usize], t.mesh.positions[b as usize]);
            let l = projected(pa, pb);
            longest = longest.max(l);
            // On the plane's border (|x| or |z| = 2 at both ends).
            let on =
                |f: fn(Vec3) -> f32| f(pa).abs() == 2.0 && f(pb).abs() == 2.0 && f(pa) == f(pb);
            if on(|p| p.x) || on(|p| p.z) {
                max_outer = max_outer.max(l);
            }
            sum += l;
            n += 1;
        }
    }
    // Outer segments are within the target by construction; grid and
    // ring edges a little longer: the diagonal from an acute corner to
    // the inner triangle's corner is |e1 + e2| / N, up to ~1.6 x the
    // target on this plane's halves (45° corners).
    assert!(
        max_outer <= 8.0 + 1e-6,
        "longest boundary segment {max_outer} px"
    );
    assert!(longest <= 1.6 * 8.0, "longest edge {longest} px");
    assert!(
        sum / n as f64 > 3.0,
        "not over-tessellated: mean {}",
        sum / n as f64
    );
}

#[test]
fn edges_behind_the_camera_stay_bounded() {
    // A big plane under the eye, half of it behind the camera.
    let flat = plane(DVec2::splat(40.0), DVec2::ONE).place(&Transform {
        translate: DVec3::new(0.0, -1.0, 0.0),
        ..Transform::default()
    });
    let view = camera_view(
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(0.0, -0.2, -1.0),
        320,
        240,
    );
    let tess = Tessellation {
        edge_length: 4.0,
        space: LengthSpace::Screen,
        max_triangles: 4_000_000,
    };
    let t = tessellate(&flat, &tess, &view).unwrap();
    assert!(t.mesh.triangle_count() > 100);
    assert!(t.mesh.positions.iter().all(|p| p.is_finite()));
}

#[test]
fn the_triangle_cap_says_what_to_change() {
    let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
    // Displacing the plane with `tess` fails: the error.
    let refused = |tess: Tessellation| {
        displace(
            &flat,
            &material(1.0, 0.0, tess),
            &[constant(0.0)],
            &no_view(),
        )
        .unwrap_err()
    };
    let mut tess = world(0.01); // 200 segments per side: ~80 000 triangles.
    tess.max_triangles = 10_000;
    let err = refused(tess);
    let msg = err.to_string();
    assert!(matches!(err, Error::Limits(_)), "{msg}");
    assert!(
        msg.contains("edge_length") && msg.contains("max_triangles"),
        "{msg}"
    );
    // An absurd length: refused, not allocated.
    let err = refused(world(1e-30));
    assert!(matches!(err, Error::Limits(_)), "{err}");
    // Invalid settings.
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let err = refused(world(bad));
        assert!(matches!(err, Error::Parameter(_)), "{bad}: {err}");
    }
    let err = displace(&flat, &material(1.0, 0.0, world(0.5)), &[], &no_view()).unwrap_err();
    assert!(err.to_string().contains("texture 0"), "{err}");
    let err = refused(Tessellation::default());
    assert!(matches!(err, Error::Parameter(_)), "{err}");
}

#[test]
fn without_displacement_layers_the_mesh_is_unchanged() {
    let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
    let out = displace(&flat, &Material::default(), &[], &no_view()).unwrap();
    assert_eq!(out, flat);
}

#[test]
fn output_is_deterministic() {
    let sphere = icosphere(DVec3::ZERO, 1.0, 1).place(&Transform::default());
    let noise = Procedural::from_settings("noise", &[("space", "solid")]).unwrap();
    let tex = [Texture::Procedural(noise)];
    let mat = material(0.2, 0.5, world(0.1));
    let a = displace(&sphere, &mat, &tex, &no_view()).unwrap();
    let b = displace(&sphere, &mat, &tex, &no_view()).unwrap();
    assert_eq!(a, b);
}
