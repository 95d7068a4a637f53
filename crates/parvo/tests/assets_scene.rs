//! Scene files that include assets: `file = "model.glb"` with a transform,
//! the asset's own materials and textures or one material for all, and the
//! errors of the `file` field; on models the tests write, and on the shared
//! sample models where they exist.

mod common;

use common::fixtures;
use common::shared::shared_assets;
use parvo::glam::DVec3;
use parvo::{render, Asset, AssetOptions, Error, RenderOptions, Scene, SceneLimits};
use std::path::{Path, PathBuf};

/// A folder of models laid out like `shared/assets`: a textured GLB,
/// a two-material OBJ box, the broken OBJ files; their paths relative to it.
struct Models {
    base: PathBuf,
    glb: &'static str,
    obj: &'static str,
    empty_obj: &'static str,
}

/// The fixture models, written into a fresh temporary folder.
fn fixture_models(name: &str) -> Models {
    let base =
        std::env::temp_dir().join(format!("parvo-assets-scene-{name}-{}", std::process::id()));
    fixtures::textured_cube_gltf(&base.join("gltf/cube.glb"), true);
    fixtures::two_material_box_obj(&base.join("obj"));
    fixtures::bad_objs(&base.join("bad"));
    Models {
        base,
        glb: "gltf/cube.glb",
        obj: "obj/box.obj",
        empty_obj: "bad/empty.obj",
    }
}

/// The shared sample models, or `None` (saying so) on a bare clone.
fn shared_models() -> Option<Models> {
    Some(Models {
        base: shared_assets("the same checks run on models the test writes")?,
        glb: "gltf/Duck.glb",
        obj: "obj/box.obj",
        empty_obj: "bad/empty.obj",
    })
}

fn scene(text: &str, base: &Path) -> parvo::Result<Scene> {
    Scene::from_toml(text, Path::new("t.toml"), base, &SceneLimits::default())
}

const SCENE: &str = r#"
[camera]
eye = [0, 2, 9]
target = [0, 1, 0]
[image]
width = 96
height = 96
[materials.red]
diffuse = [1, 0, 0]
[[objects]]
name = "duck"
file = "GLB"
translate = [1, 0, 0]
scale = 2
[[objects]]
file = "OBJ"
material = "red"
translate = [-2, 0, 0]
rotate = [0, 90, 0]
[[lights]]
type = "directional"
direction = [0, 1, 1]
"#;

#[test]
fn assets_are_placed_with_their_materials_and_textures() {
    check_placement(&fixture_models("placed"));
}

#[test]
fn the_shared_assets_are_placed_with_their_materials_and_textures() {
    if let Some(m) = shared_models() {
        check_placement(&m);
    }
}

fn check_placement(m: &Models) {
    let text = SCENE.replace("GLB", m.glb).replace("OBJ", m.obj);
    let s = scene(&text, &m.base).unwrap();
    let duck = Asset::load(&m.base.join(m.glb), &AssetOptions::default()).unwrap();
    let boxy = Asset::load(&m.base.join(m.obj), &AssetOptions::default()).unwrap();
    assert_eq!(s.objects.len(), duck.parts.len() + boxy.parts.len());
    // The duck keeps its material and texture, appended after `red`.
    assert_eq!(s.material_names[0], "red");
    assert_eq!(s.materials.len(), 1 + duck.materials.len());
    assert_eq!(s.textures.len(), duck.textures.len());
    let glb_name = Path::new(m.glb).file_name().unwrap().to_string_lossy();
    assert_eq!(
        s.texture_names[0],
        format!("duck/{glb_name}/{}", duck.texture_names[0])
    );
    let d = &s.objects[0];
    assert!(d.name.starts_with("duck/"), "{}", d.name);
    assert_eq!(d.material, 1);
    assert_eq!(s.materials[1].layers[0].texture, 0);
    // world = T(1, 0, 0) · S(2).
    for (w, a) in d.mesh.positions.iter().zip(&duck.parts[0].mesh.positions) {
        let want = *a * 2.0 + DVec3::X;
        assert!((w.as_dvec3() - want).length() < 1e-5, "{w} vs {want}");
    }
    // The box: every part in `red`; rotated 90° about y then moved.
    for o in &s.objects[1..] {
        assert_eq!(o.material, 0);
        assert!(o.name.starts_with("objects[1]/"), "{}", o.name);
        for p in &o.mesh.positions {
            assert!((p.x + 2.0).abs() <= 1.0 + 1e-6 && p.y.abs() <= 1.0 + 1e-6);
        }
    }
    assert!(s.input_files.contains(&m.base.join(m.glb)));
    assert!(s.input_files.contains(&m.base.join("obj/box.mtl")));
    // Renders, and not blank.
    let r = render(&s, &RenderOptions::default()).unwrap();
    let px = parvo::image_to_rgb8(&r.image);
    let covered = px
        .chunks_exact(3)
        .filter(|p| p.iter().any(|&b| b > 0))
        .count();
    assert!(covered > 96 * 96 / 20, "{covered} pixels covered");
}

#[test]
fn file_objects_report_their_errors_in_the_scene() {
    check_file_errors(&fixture_models("errors"));
}

#[test]
fn file_objects_of_the_shared_assets_report_their_errors_in_the_scene() {
    if let Some(m) = shared_models() {
        check_file_errors(&m);
    }
}

fn check_file_errors(m: &Models) {
    let (obj, empty) = (m.obj, m.empty_obj);
    let empty_file = format!("[[objects]]\nfile = \"{empty}\"\n");
    let two_shapes =
        format!("[materials.m]\n[[objects]]\nfile = \"{obj}\"\nsphere = {{}}\nmaterial = \"m\"\n");
    let no_material = format!("[[objects]]\nfile = \"{obj}\"\nmaterial = \"nope\"\n");
    let cases = [
        (
            "[[objects]]\nsphere = {}\n",
            "objects[0].material",
            "every shape but `file`",
        ),
        (
            "[[objects]]\nfile = \"gltf/Nope.glb\"\n",
            "objects[0].file",
            "Nope.glb",
        ),
        (empty_file.as_str(), "objects[0].file", "no faces"),
        (two_shapes.as_str(), "objects[0]", "exactly one shape"),
        (
            no_material.as_str(),
            "objects[0].material",
            "no material named `nope`",
        ),
    ];
    for (text, place, what) in cases {
        let e = scene(text, &m.base).unwrap_err();
        let Error::Scene {
            path,
            location,
            message,
        } = &e
        else {
            panic!("{text}: {e:?}")
        };
        assert_eq!(path, Path::new("t.toml"));
        let loc = location.clone().unwrap_or_default();
        assert!(loc.contains(place), "{text}: location {loc}");
        assert!(message.contains(what), "{text}: {message}");
    }
}

#[test]
fn asset_warnings_reach_the_scene() {
    let dir = std::env::temp_dir().join(format!("parvo-assets-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("m.mtl"), "newmtl m\nmap_Kd lost.png\n").unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n",
    )
    .unwrap();
    let s = scene("[[objects]]\nfile = \"m.obj\"\n", &dir).unwrap();
    assert_eq!(s.objects.len(), 1);
    assert!(
        s.warnings.iter().any(|w| w.contains("lost.png")),
        "{:?}",
        s.warnings
    );
}
