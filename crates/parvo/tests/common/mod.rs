//! Scene builders shared by the analytic render tests; the fixtures (model
//! files the tests write) and the lookup of the shared real-world assets.
// Each test crate uses a different subset.
#![allow(dead_code)]

pub mod fixtures;
pub mod shared;

use parvo::glam::{DVec3, Vec2, Vec3};
use parvo::{
    render, Camera, Encoding, ImageSettings, Light, Material, Mesh, Object, PixelFormat,
    RenderOptions, Scene, ShadingMode, TexelData,
};

/// A camera at (0, 0, 5) looking down −z, 90° vertical field of view: on a
/// `n x n` image, pixel (i, j) sees the plane z = 0 at
/// x = 10 (i + 1/2)/n − 5, y = 5 − 10 (j + 1/2)/n.
pub fn camera() -> Camera {
    Camera {
        eye: DVec3::new(0.0, 0.0, 5.0),
        target: DVec3::ZERO,
        up: DVec3::Y,
        fov_y_deg: 90.0,
        near: 0.1,
        far: 100.0,
    }
}

/// A square in the plane z = `z`, half-size `h`, facing +z, two triangles;
/// u along +x and v along +y, so dP/du = (2h, 0, 0) and dP/dv = (0, 2h, 0).
pub fn square(z: f32, h: f32) -> Mesh {
    Mesh {
        positions: vec![
            Vec3::new(-h, -h, z),
            Vec3::new(h, -h, z),
            Vec3::new(h, h, z),
            Vec3::new(-h, h, z),
        ],
        normals: vec![Vec3::Z; 4],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    }
}

/// A `w x h` scene seen by [`camera`], linear 8-bit encoding, a_glob 0.2,
/// Phong shading; object k has material k, named `m{k}`.
pub fn scene(w: u32, h: u32, objects: Vec<(Mesh, Material)>, lights: Vec<Light>) -> Scene {
    let mut s = Scene {
        camera: camera(),
        image: ImageSettings {
            width: w,
            height: h,
            background: Vec3::ZERO,
            encoding: Encoding::Linear,
            spp: 1,
            ..Default::default()
        },
        a_glob: Vec3::splat(0.2),
        shading: ShadingMode::Phong,
        lights,
        ..Default::default()
    };
    for (k, (mesh, m)) in objects.into_iter().enumerate() {
        s.materials.push(m);
        s.material_names.push(format!("m{k}"));
        s.objects.push(Object {
            name: format!("o{k}"),
            mesh,
            material: k,
        });
    }
    s
}

/// The linear float RGB samples of a render.
pub fn floats(s: &Scene) -> Vec<f32> {
    let r = render(
        s,
        &RenderOptions {
            format: PixelFormat::F32,
            ..Default::default()
        },
    )
    .unwrap();
    match r.image.into_data() {
        TexelData::F32(d) => d,
        _ => panic!("expected float output"),
    }
}

/// The 8-bit RGB samples of a render.
pub fn bytes(s: &Scene) -> Vec<u8> {
    match render(s, &RenderOptions::default())
        .unwrap()
        .image
        .into_data()
    {
        TexelData::U8(d) => d,
        _ => panic!("expected 8-bit output"),
    }
}
