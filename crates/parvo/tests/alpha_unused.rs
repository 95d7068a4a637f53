//! Texels of alpha 0 on materials that do not use alpha (issue 16): an
//! opaque glTF material, an OBJ material whose `d`/`Tr`/`map_d` do not make
//! it transparent, a scene layer that is not an `alpha` layer. Each renders
//! exactly like the same texture with alpha 255; the materials that do use
//! alpha still cut or blend. Every file is written here.

mod common;

use common::fixtures::{self, box_mesh, GltfBuilder};
use parvo::{Asset, AssetOptions, Orbit, Scene, StageOptions};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("parvo-alpha-unused-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The atlas with alpha `a` on its left half (the right half keeps 255):
/// alpha 0 there is what exporters write when alpha is unused.
fn atlas_with_alpha(a: u8) -> image::RgbaImage {
    let mut img = fixtures::atlas(8);
    let w = img.width();
    for (x, _, p) in img.enumerate_pixels_mut() {
        if x < w / 2 {
            p.0[3] = a;
        }
    }
    img
}

/// The model at `path` on stage, seen from the front-right, 64 x 48 pixels.
fn model_bytes(path: &Path) -> Vec<u8> {
    let asset = Asset::load(path, &AssetOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let scene = asset.stage(&StageOptions {
        orbit: Orbit {
            azimuth_deg: 30.0,
            elevation_deg: 20.0,
        },
        width: 64,
        height: 48,
        ..StageOptions::default()
    });
    common::bytes(&scene)
}

/// A textured box as a .glb whose material has `alpha` members (e.g.
/// `"alphaMode": "MASK"`, or nothing for the default OPAQUE).
fn box_glb(path: &Path, png: &[u8], alpha: &str) -> PathBuf {
    let mut g = GltfBuilder::default();
    let prim = g.primitive(&box_mesh([0.5; 3]));
    let image = g.png_image(png, "atlas.png");
    let members = format!(
        r#""scene": 0,
"scenes": [{{"nodes": [0]}}],
"nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [{{{prim}, "material": 0}}]}}],
"materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}, "metallicFactor": 0}}{alpha}}}],
"textures": [{{"source": 0}}],
"images": [{image}]"#
    );
    g.write(path, &members)
}

#[test]
fn an_opaque_gltf_material_ignores_the_texture_alpha() {
    let dir = temp_dir("gltf");
    let zero = fixtures::png(&atlas_with_alpha(0));
    let full = fixtures::png(&atlas_with_alpha(255));
    let opaque = model_bytes(&box_glb(&dir.join("zero.glb"), &zero, ""));
    assert!(
        opaque == model_bytes(&box_glb(&dir.join("full.glb"), &full, "")),
        "images differ"
    );
    // Stated explicitly, the same.
    let explicit = r#", "alphaMode": "OPAQUE""#;
    assert!(
        opaque == model_bytes(&box_glb(&dir.join("explicit.glb"), &zero, explicit)),
        "images differ"
    );
    // MASK and BLEND do use it: the alpha-0 half is cut away or see-through.
    for mode in [r#", "alphaMode": "MASK""#, r#", "alphaMode": "BLEND""#] {
        let cut = model_bytes(&box_glb(&dir.join("cut.glb"), &zero, mode));
        assert!(cut != opaque, "{mode}");
        // ... and with alpha 255 everywhere they are opaque again.
        assert!(
            model_bytes(&box_glb(&dir.join("cut_full.glb"), &full, mode)) == opaque,
            "{mode}"
        );
    }
}

#[test]
fn an_obj_material_without_d_tr_or_map_d_ignores_the_texture_alpha() {
    let dir = temp_dir("obj");
    let obj = fixtures::obj_text(
        &box_mesh([0.5; 3]),
        &fixtures::ObjStyle {
            header: "mtllib box.mtl\n",
            materials: &[(0, "m")],
            quads: false,
            normal_scale: 1.0,
        },
    );
    let render_with = |png: &image::RgbaImage, mtl_extra: &str| {
        fixtures::write_file(&dir, "t.png", fixtures::png(png));
        fixtures::write_file(
            &dir,
            "box.mtl",
            format!("newmtl m\nKd 1 1 1\nmap_Kd t.png\n{mtl_extra}"),
        );
        model_bytes(&fixtures::write_file(&dir, "box.obj", &obj))
    };
    let full = render_with(&atlas_with_alpha(255), "");
    assert!(
        render_with(&atlas_with_alpha(0), "") == full,
        "images differ"
    );
    // `d 1` and `Tr 0` are opaque too.
    assert!(
        render_with(&atlas_with_alpha(0), "d 1\nTr 0\n") == full,
        "images differ"
    );
    // `map_d` on the same texture makes the alpha-0 half transparent.
    assert!(
        render_with(&atlas_with_alpha(0), "map_d t.png\n") != full,
        "images are the same"
    );
}

#[test]
fn a_scene_layer_that_is_not_an_alpha_layer_ignores_the_texture_alpha() {
    let dir = temp_dir("scene");
    let scene = |layers: &str, alpha_mode: &str| {
        format!(
            "[image]\nwidth = 48\nheight = 32\n\n[camera]\neye = [0.0, 3.0, 1.0]\n\n\
             [textures.t]\nfile = \"t.png\"\nfilter = \"trilinear\"\n\n\
             [textures.h]\nfile = \"t.png\"\ncolor_space = \"linear\"\n\n\
             [materials.m]\nm_diff = [1.0, 1.0, 1.0]\nm_spec = [0.3, 0.3, 0.3]\nm_shi = 16\n{alpha_mode}\
             layers = [{layers}]\n\n\
             [[objects]]\nplane = {{ size = [2.0, 1.0] }}\nmaterial = \"m\"\n\n\
             [[lights]]\ntype = \"point\"\nposition = [0.5, 2.0, 0.5]\n"
        )
    };
    let bytes = |png: &image::RgbaImage, layers: &str, alpha_mode: &str| {
        fixtures::write_file(&dir, "t.png", fixtures::png(png));
        let s = Scene::from_toml(
            &scene(layers, alpha_mode),
            &dir.join("s.toml"),
            &dir,
            &Default::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        common::bytes(&s)
    };
    // Colour layers of every mode, a bump layer on the red channel, a
    // specular map: none reads alpha.
    let layers =
        "{ texture = \"t\", mode = \"diffuse\" }, { texture = \"t\", mode = \"specular\" }, \
                  { texture = \"h\", mode = \"bump\", channel = \"r\", factor = 0.02 }, \
                  { texture = \"t\", mode = \"modulate\" }";
    let full = bytes(&atlas_with_alpha(255), layers, "");
    assert!(
        bytes(&atlas_with_alpha(0), layers, "") == full,
        "images differ"
    );
    // An opaque material ignores its alpha layer as well.
    let with_alpha = format!("{layers}, {{ texture = \"t\", mode = \"alpha\" }}");
    assert!(
        bytes(
            &atlas_with_alpha(0),
            &with_alpha,
            "alpha_mode = \"opaque\"\n"
        ) == full,
        "images differ"
    );
    // A blended one shows it (the background through the alpha-0 half).
    assert!(
        bytes(&atlas_with_alpha(0), &with_alpha, "") != full,
        "images are the same"
    );
}

#[test]
fn the_copies_without_alpha_are_made_once_and_only_where_needed() {
    let dir = temp_dir("copies");
    let zero = fixtures::png(&atlas_with_alpha(0));
    let full = fixtures::png(&atlas_with_alpha(255));
    // Opaque with alpha 0: one copy without alpha beside the original.
    let a = Asset::load(
        &box_glb(&dir.join("zero.glb"), &zero, ""),
        &AssetOptions::default(),
    )
    .unwrap();
    let l = &a.materials[0].layers[0];
    assert!(!a.textures[l.texture].has_alpha());
    assert!(
        a.texture_names[l.texture].ends_with("(no alpha)"),
        "{:?}",
        a.texture_names
    );
    // Alpha 255 everywhere: nothing to do.
    let a = Asset::load(
        &box_glb(&dir.join("full.glb"), &full, ""),
        &AssetOptions::default(),
    )
    .unwrap();
    assert_eq!(a.textures.len(), 1);
    assert!(a.textures[0].has_alpha());
    // MASK: the colour layer keeps the alpha (premultiplied filtering).
    let a = Asset::load(
        &box_glb(&dir.join("mask.glb"), &zero, r#", "alphaMode": "MASK""#),
        &AssetOptions::default(),
    )
    .unwrap();
    assert!(a.materials[0]
        .layers
        .iter()
        .all(|l| a.textures[l.texture].has_alpha()));
}
