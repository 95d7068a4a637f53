//! Z-up models: `AssetOptions::up` (the CLI's `--up z`, a scene object's
//! `up = "z"`) turns them to parvo's Y-up world, so the staged view frames
//! them upright.

use parvo::glam::DVec3;
use parvo::{
    render, Asset, AssetOptions, Orbit, RenderOptions, Scene, SceneLimits, StageOptions, TexelData,
    UpAxis,
};
use std::path::{Path, PathBuf};

mod common;
use common::fixtures::{box_mesh, obj_text, ObjStyle};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("parvo-assets-up-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A box 1 wide (x), 1 deep (y) and 3 tall along +z, as a Z-up exporter
/// writes a tower.
fn tower(dir: &Path) -> PathBuf {
    let text = obj_text(
        &box_mesh([0.5, 0.5, 1.5]),
        &ObjStyle {
            header: "",
            materials: &[],
            quads: false,
            normal_scale: 1.0,
        },
    );
    let p = dir.join("tower.obj");
    std::fs::write(&p, text).unwrap();
    p
}

/// Width and height (pixels) of the box around the drawn pixels (those
/// other than the background).
fn drawn_extent(scene: &Scene) -> (u32, u32) {
    let r = render(scene, &RenderOptions::default()).unwrap();
    let (w, h) = (r.image.width(), r.image.height());
    let TexelData::U8(d) = r.image.into_data() else {
        panic!("8-bit output")
    };
    let bg = &d[..3].to_vec();
    let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
    for y in 0..h {
        for x in 0..w {
            let i = ((y * w + x) * 3) as usize;
            if &d[i..i + 3] != bg.as_slice() {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x + 1), y0.min(y), y1.max(y + 1));
            }
        }
    }
    assert!(x1 > x0 && y1 > y0, "nothing drawn");
    (x1 - x0, y1 - y0)
}

fn front(width: u32, height: u32) -> StageOptions {
    StageOptions {
        orbit: Orbit::FRONT,
        width,
        height,
        ..StageOptions::default()
    }
}

#[test]
fn a_z_up_tower_stands_upright_with_up_z() {
    let dir = temp_dir("tower");
    let path = tower(&dir);
    let load = |up| {
        Asset::load(
            &path,
            &AssetOptions {
                up,
                ..AssetOptions::default()
            },
        )
        .unwrap()
    };
    let z = load(UpAxis::Z);
    // +z became +y: the box is 3 tall in y, 1 deep in z.
    let [lo, hi] = z.bounds().unwrap();
    assert_eq!(hi - lo, DVec3::new(1.0, 3.0, 1.0));
    // Its normals turned with it: the top face (+z in the file) faces +y.
    let up_facing = z.parts[0]
        .mesh
        .positions
        .iter()
        .zip(&z.parts[0].mesh.normals)
        .filter(|(_, n)| **n == DVec3::Y)
        .map(|(p, _)| p.y)
        .collect::<Vec<_>>();
    assert!(
        !up_facing.is_empty() && up_facing.iter().all(|&y| y == 1.5),
        "{up_facing:?}"
    );

    // From the front it is three times as tall as wide, upright.
    let (w, h) = drawn_extent(&z.stage(&front(96, 96)));
    assert!(h > 2 * w, "up z: {w} x {h} pixels");
    // Read as Y-up (the default, glTF's convention) it lies on its side:
    // seen from the front, its 1 x 1 end.
    let y = load(UpAxis::Y);
    let (w, h) = drawn_extent(&y.stage(&front(96, 96)));
    assert!(w.abs_diff(h) <= 1, "up y: {w} x {h} pixels");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn scene_objects_with_a_file_take_up() {
    let dir = temp_dir("scene");
    tower(&dir);
    let load = |up: &str, shape: &str| {
        Scene::from_toml(
            &format!("[[objects]]\n{shape}\n{up}\n"),
            &dir.join("s.toml"),
            &dir,
            &SceneLimits::default(),
        )
    };
    let bounds = |s: &Scene| {
        let mut hi = parvo::glam::Vec3::splat(f32::NEG_INFINITY);
        for o in &s.objects {
            for p in &o.mesh.positions {
                hi = hi.max(*p);
            }
        }
        hi
    };
    let z = load("up = \"z\"", "file = \"tower.obj\"").unwrap();
    assert_eq!(bounds(&z).y, 1.5);
    let y = load("", "file = \"tower.obj\"").unwrap();
    assert_eq!(bounds(&y).y, 0.5);
    // Bad values and `up` without a file name the field.
    let e = load("up = \"x\"", "file = \"tower.obj\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.toml") && e.contains("up"), "{e}");
    let e = load("up = \"z\"", "sphere = {}\nmaterial = \"m\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("objects[0].up"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
