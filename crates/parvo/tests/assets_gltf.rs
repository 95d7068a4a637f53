//! glTF 2.0 assets: models written by the tests (a textured GLB with its
//! image in the binary chunk and a camera, the same as a `.gltf` with an
//! embedded buffer, every alpha mode and a fully textured material), the
//! shared sample models where they exist (counts checked against the
//! `gltf` crate's own reading of the JSON), hand-written files with data
//! URIs for each rule (hierarchy, strips and fans, materials, samplers,
//! KHR_texture_transform, lights, cameras), and broken files.

mod common;

use common::fixtures::{self, base64, FixtureMesh, GltfBuilder};
use common::shared::shared_assets;
use parvo::glam::{DVec3, Vec2, Vec3, Vec4};
use parvo::{
    render, AlphaMode, Asset, AssetOptions, Channel, ColorSpace, Error, Filter, Image, LightKind,
    RenderOptions, SampleFormat, StageOptions, Texture, TextureMode, Wrap,
};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("parvo-assets-gltf-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn load(p: &Path) -> Asset {
    Asset::load(p, &AssetOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64(bytes))
}

/// (coverage, mean absolute difference to the render without textures).
fn render_checks(a: &Asset) -> (f64, f64) {
    let opts = StageOptions {
        width: 96,
        height: 96,
        ..StageOptions::default()
    };
    let bg = parvo::linear_to_srgb8(opts.background.x);
    let px = |a: &Asset| {
        let r = render(&a.stage(&opts), &RenderOptions::default()).unwrap();
        parvo::image_to_rgb8(&r.image)
    };
    let with = px(a);
    let covered = with.chunks_exact(3).filter(|p| *p != [bg, bg, bg]).count();
    let mut bare = a.clone();
    for m in &mut bare.materials {
        m.layers.clear();
    }
    let without = px(&bare);
    let diff = with
        .iter()
        .zip(&without)
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .sum::<f64>()
        / with.len() as f64;
    (covered as f64 / (96.0 * 96.0), diff)
}

/// Vertices and triangles of every mesh primitive, as the `gltf` crate reads them.
fn gltf_counts(path: &Path) -> (usize, usize, usize) {
    let g = gltf::Gltf::open(path).unwrap();
    let (mut v, mut t) = (0, 0);
    for m in g.meshes() {
        for p in m.primitives() {
            v += p.get(&gltf::Semantic::Positions).unwrap().count();
            t += p.indices().unwrap().count() / 3;
        }
    }
    (v, t, g.materials().len())
}

#[test]
fn the_gltf_folder_holds_the_expected_files() {
    let Some(assets) = shared_assets("nothing to list") else {
        return;
    };
    let found: Vec<String> = std::fs::read_dir(assets.join("gltf"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for w in ["Duck.glb", "BoxTextured.glb", "AlphaBlendModeTest.glb"] {
        assert!(found.iter().any(|f| f == w), "gltf/{w} missing: {found:?}");
    }
}

#[test]
fn duck_loads_and_renders_textured() {
    let Some(assets) = shared_assets("a_textured_glb_with_a_camera covers its rules") else {
        return;
    };
    let p = assets.join("gltf/Duck.glb");
    let a = load(&p);
    let (v, t, m) = gltf_counts(&p);
    assert_eq!((a.vertex_count(), a.triangle_count()), (v, t));
    assert_eq!((v, t, m), (2399, 4212, 1));
    assert_eq!(a.materials.len(), 1);
    assert_eq!(a.textures.len(), 1);
    assert_eq!(a.cameras.len(), 1);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert_eq!(a.materials[0].layers[0].mode, TextureMode::Diffuse);
    let (coverage, tex) = render_checks(&a);
    assert!(coverage > 0.1 && coverage < 0.9, "coverage {coverage}");
    assert!(tex > 5.0, "texture contribution {tex}");
}

#[test]
fn box_textured_loads_and_renders_textured() {
    let Some(assets) = shared_assets("a_textured_glb_with_a_camera covers its rules") else {
        return;
    };
    let p = assets.join("gltf/BoxTextured.glb");
    let a = load(&p);
    let (v, t, m) = gltf_counts(&p);
    assert_eq!(
        (a.vertex_count(), a.triangle_count(), a.materials.len()),
        (v, t, m)
    );
    assert_eq!((v, t), (24, 12));
    assert_eq!(a.texture_names, ["CesiumLogoFlat.png"]);
    let (coverage, tex) = render_checks(&a);
    assert!(coverage > 0.1 && coverage < 0.9, "coverage {coverage}");
    assert!(tex > 5.0, "texture contribution {tex}");
}

#[test]
fn alpha_blend_mode_test_maps_every_alpha_mode() {
    let Some(assets) =
        shared_assets("every_alpha_mode_and_a_fully_textured_material covers its rules")
    else {
        return;
    };
    let p = assets.join("gltf/AlphaBlendModeTest.glb");
    let a = load(&p);
    let (v, t, m) = gltf_counts(&p);
    assert_eq!(
        (a.vertex_count(), a.triangle_count(), a.materials.len()),
        (v, t, m)
    );
    assert_eq!((v, t, m), (137, 61, 6));
    // 8 images used, the two textures baked from the metallic-roughness
    // map, and the ramp without its alpha for MatOpaque.
    assert_eq!(a.textures.len(), 11, "{:?}", a.texture_names);
    let mode = |name: &str| {
        let k = a.material_names.iter().position(|n| n == name).unwrap();
        a.materials[k].alpha_mode
    };
    assert_eq!(mode("MatOpaque"), AlphaMode::Opaque);
    assert_eq!(mode("MatBlend"), AlphaMode::Blend);
    assert_eq!(mode("MatCutoff25"), AlphaMode::Mask { cutoff: 0.25 });
    assert_eq!(mode("MatCutoffDefault"), AlphaMode::Mask { cutoff: 0.5 });
    assert_eq!(mode("MatCutoff75"), AlphaMode::Mask { cutoff: 0.75 });
    // The OPAQUE row shows the green check mark that sits where the ramp's
    // alpha is 0: its layer samples the ramp without alpha, whose texels
    // there keep their colour (premultiplied, they would be black).
    let opaque = &a.materials[a
        .material_names
        .iter()
        .position(|n| n == "MatOpaque")
        .unwrap()];
    let Texture::Image { pyramid, .. } = &a.textures[opaque.layers[0].texture] else {
        panic!("image texture")
    };
    let name = a.texture_names[opaque.layers[0].texture]
        .strip_suffix(" (no alpha)")
        .unwrap();
    let Texture::Image {
        pyramid: with_alpha,
        ..
    } = &a.textures[a.texture_names.iter().position(|n| n == name).unwrap()]
    else {
        panic!("image texture")
    };
    let (flat, full) = (pyramid.base(), with_alpha.base());
    assert!(
        !flat.has_alpha() && full.has_alpha(),
        "{:?}",
        a.texture_names
    );
    let mut green_under_alpha_0 = 0;
    for y in 0..full.height() {
        for x in 0..full.width() {
            let (t, c) = (full.texel(x, y), flat.texel(x, y));
            if t.w == 0.0 && c.y > c.x + 0.2 && c.y > c.z + 0.2 {
                green_under_alpha_0 += 1;
            }
        }
    }
    assert!(
        green_under_alpha_0 > 100,
        "{green_under_alpha_0} green texels under alpha 0"
    );
    // The bed: base colour, baked specular and shininess, normal, occlusion.
    let bed = &a.materials[a.material_names.iter().position(|n| n == "MatBed").unwrap()];
    let modes: Vec<TextureMode> = bed.layers.iter().map(|l| l.mode).collect();
    use TextureMode::*;
    assert_eq!(modes, [Diffuse, Specular, Shininess, Normal, Occlusion]);
    let (coverage, tex) = render_checks(&a);
    assert!(coverage > 0.05 && coverage < 0.9, "coverage {coverage}");
    assert!(tex > 3.0, "texture contribution {tex}");
}

#[test]
fn a_textured_glb_with_a_camera() {
    // Like Duck.glb: the texture's PNG in the binary chunk, one material,
    // a perspective camera node.
    let dir = temp_dir("glb");
    let p = fixtures::textured_cube_gltf(&dir.join("cube.glb"), true);
    let a = load(&p);
    let (v, t, m) = gltf_counts(&p);
    assert_eq!((a.vertex_count(), a.triangle_count()), (v, t));
    assert_eq!((v, t, m), (24, 12, 1));
    assert_eq!(a.materials.len(), 1);
    assert_eq!(a.material_names, ["atlas"]);
    assert_eq!(a.texture_names, ["atlas.png"]);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert_eq!(a.materials[0].layers.len(), 1);
    assert_eq!(a.materials[0].layers[0].mode, TextureMode::Diffuse);
    let Texture::Image { pyramid, .. } = &a.textures[0] else {
        panic!("image texture")
    };
    assert_eq!((pyramid.base().width(), pyramid.base().height()), (32, 16));
    assert_eq!(pyramid.base().color_space(), ColorSpace::Srgb);
    assert_eq!(a.cameras.len(), 1);
    let c = a.cameras[0];
    assert!((c.eye - DVec3::new(0.0, 0.0, 4.0)).length() < 1e-12);
    assert!((c.fov_y_deg - 0.7f64.to_degrees()).abs() < 1e-5);
    assert_eq!(a.bounds().unwrap(), [DVec3::splat(-0.5), DVec3::splat(0.5)]);
    let (coverage, tex) = render_checks(&a);
    assert!(coverage > 0.1 && coverage < 0.9, "coverage {coverage}");
    assert!(tex > 5.0, "texture contribution {tex}");
}

#[test]
fn a_gltf_with_an_embedded_buffer_is_the_same_model_as_the_glb() {
    // Like BoxTextured.gltf: the buffer (geometry and image) as a base64
    // data URI in the JSON file.
    let dir = temp_dir("embedded");
    let gltf = fixtures::textured_cube_gltf(&dir.join("cube.gltf"), false);
    let glb = fixtures::textured_cube_gltf(&dir.join("cube.glb"), false);
    let text = std::fs::read_to_string(&gltf).unwrap();
    assert!(text.contains("data:application/octet-stream;base64,"));
    let a = load(&gltf);
    let (v, t, m) = gltf_counts(&gltf);
    assert_eq!(
        (a.vertex_count(), a.triangle_count(), a.materials.len()),
        (v, t, m)
    );
    assert_eq!((v, t), (24, 12));
    assert_eq!(a.texture_names, ["atlas.png"]);
    assert!(a.cameras.is_empty());
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert_eq!(a.input_files, std::slice::from_ref(&gltf));
    let (coverage, tex) = render_checks(&a);
    assert!(coverage > 0.1 && coverage < 0.9, "coverage {coverage}");
    assert!(tex > 5.0, "texture contribution {tex}");
    // The same document in a GLB renders the same picture.
    let opts = StageOptions {
        width: 48,
        height: 48,
        ..StageOptions::default()
    };
    let px = |a: &Asset| {
        parvo::image_to_rgb8(
            &render(&a.stage(&opts), &RenderOptions::default())
                .unwrap()
                .image,
        )
    };
    assert_eq!(px(&a), px(&load(&glb)));
}

/// A quad of half size `h` in the plane z = 0 facing +z, uvs over the
/// whole image.
fn quad(h: f32) -> FixtureMesh {
    FixtureMesh {
        positions: vec![[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        indices: vec![[0, 1, 2], [0, 2, 3]],
    }
}

#[test]
fn every_alpha_mode_and_a_fully_textured_material() {
    // Like AlphaBlendModeTest.glb: five quads sharing one RGBA texture
    // whose alpha ramps from 0 to 1, one per alpha mode, above a "bed"
    // with base colour, metallic-roughness, normal and occlusion maps.
    let dir = temp_dir("alpha-modes");
    let mut g = GltfBuilder::default();
    let small = g.primitive(&quad(0.4));
    let bed = g.primitive(&quad(1.0));
    let ramp = image::RgbaImage::from_fn(8, 8, |x, y| {
        image::Rgba([
            40 + 25 * x as u8,
            200,
            40 + 25 * y as u8,
            (x * 255 / 7) as u8,
        ])
    });
    let mr = image::RgbaImage::from_fn(4, 4, |x, _| {
        image::Rgba([0, 64 * x as u8, 255 - 64 * x as u8, 255])
    });
    let normal = image::RgbaImage::from_pixel(4, 4, image::Rgba([128, 128, 255, 255]));
    let occlusion = image::RgbaImage::from_fn(4, 4, |x, y| {
        image::Rgba([150 + 30 * ((x + y) % 2) as u8; 4])
    });
    let images = [
        g.png_image(&fixtures::png(&ramp), "ramp.png"),
        g.png_image(&fixtures::png(&fixtures::atlas(4)), "atlas.png"),
        g.png_image(&fixtures::png(&mr), "mr.png"),
        g.png_image(&fixtures::png(&normal), "normal.png"),
        g.png_image(&fixtures::png(&occlusion), "occlusion.png"),
    ]
    .join(",\n ");
    let alpha = |name: &str, mode: &str| {
        format!(
            r#"{{"name": "{name}", {mode} "pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}, "metallicFactor": 0}}}}"#
        )
    };
    let materials = [
        alpha("MatOpaque", ""),
        alpha("MatBlend", r#""alphaMode": "BLEND","#),
        alpha("MatCutoff25", r#""alphaMode": "MASK", "alphaCutoff": 0.25,"#),
        alpha("MatCutoffDefault", r#""alphaMode": "MASK","#),
        alpha("MatCutoff75", r#""alphaMode": "MASK", "alphaCutoff": 0.75,"#),
        r#"{"name": "MatBed", "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}, "metallicRoughnessTexture": {"index": 2}},
          "normalTexture": {"index": 3}, "occlusionTexture": {"index": 4}}"#
            .to_string(),
    ]
    .join(",\n ");
    let nodes: Vec<String> = (0..5)
        .map(|k| {
            format!(
                r#"{{"mesh": {k}, "translation": [{}, 0.6, 0.1]}}"#,
                k as f32 - 2.0
            )
        })
        .chain([r#"{"mesh": 5, "scale": [2.5, 1, 1], "translation": [0, -0.5, 0]}"#.to_string()])
        .collect();
    let meshes: Vec<String> = (0..6)
        .map(|k| {
            format!(
                r#"{{"primitives": [{{{}, "material": {k}}}]}}"#,
                if k < 5 { &small } else { &bed }
            )
        })
        .collect();
    let members = format!(
        r#""scenes": [{{"nodes": [0, 1, 2, 3, 4, 5]}}],
"nodes": [{}],
"meshes": [{}],
"materials": [{materials}],
"textures": [{{"source": 0}}, {{"source": 1}}, {{"source": 2}}, {{"source": 3}}, {{"source": 4}}],
"images": [{images}]"#,
        nodes.join(",\n "),
        meshes.join(",\n ")
    );
    let p = g.write(&dir.join("alpha.gltf"), &members);
    let a = load(&p);
    let (v, t, m) = gltf_counts(&p);
    assert_eq!(
        (a.vertex_count(), a.triangle_count(), a.materials.len()),
        (v, t, m)
    );
    assert_eq!((v, t, m), (24, 12, 6));
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    let mode = |name: &str| {
        let k = a.material_names.iter().position(|n| n == name).unwrap();
        a.materials[k].alpha_mode
    };
    assert_eq!(mode("MatOpaque"), AlphaMode::Opaque);
    assert_eq!(mode("MatBlend"), AlphaMode::Blend);
    assert_eq!(mode("MatCutoff25"), AlphaMode::Mask { cutoff: 0.25 });
    assert_eq!(mode("MatCutoffDefault"), AlphaMode::Mask { cutoff: 0.5 });
    assert_eq!(mode("MatCutoff75"), AlphaMode::Mask { cutoff: 0.75 });
    // One texture per image, colour space and mask cutoff (a cutoff keeps
    // its coverage through the mip levels): the ramp for opaque and blend,
    // three masked ramps, the bed's base, normal and occlusion maps, and
    // the two baked from its metallic-roughness map; then the ramp without
    // its alpha for the opaque material, and the occlusion map without its
    // alpha (its red channel is used, and alpha 0 would have erased it).
    assert_eq!(a.textures.len(), 11, "{:?}", a.texture_names);
    let bed = &a.materials[a.material_names.iter().position(|n| n == "MatBed").unwrap()];
    let modes: Vec<TextureMode> = bed.layers.iter().map(|l| l.mode).collect();
    use TextureMode::*;
    assert_eq!(modes, [Diffuse, Specular, Shininess, Normal, Occlusion]);
    let (coverage, tex) = render_checks(&a);
    assert!(coverage > 0.05 && coverage < 0.9, "coverage {coverage}");
    assert!(tex > 3.0, "texture contribution {tex}");
}

/// Triangle positions, normals (+z) and uvs, then strip/fan positions.
fn geometry_buffer() -> Vec<u8> {
    let mut b = f32s(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]); // 0..36
    b.extend(f32s(&[
        0., 0., 0., 1., 0., 0., 0., 1., 0., 1., 1., 0., 0., 2., 0.,
    ])); // 36..96
    b.extend([0u8, 1, 2, 0]); // 96..100 (u8 indices + pad)
    b.extend(f32s(&[0., 0., 1., 0., 0., 1., 0., 0., 1.])); // 100..136
    b.extend(f32s(&[0., 0., 1., 0., 0., 1.])); // 136..160 uvs
    b
}

const GEOMETRY_VIEWS: &str = r#"
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
    {"bufferView": 1, "componentType": 5126, "count": 5, "type": "VEC3", "min": [0,0,0], "max": [1,2,0]},
    {"bufferView": 2, "componentType": 5121, "count": 3, "type": "SCALAR"},
    {"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC3"},
    {"bufferView": 4, "componentType": 5126, "count": 3, "type": "VEC2"}
  ],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 36},
    {"buffer": 0, "byteOffset": 36, "byteLength": 60},
    {"buffer": 0, "byteOffset": 96, "byteLength": 3},
    {"buffer": 0, "byteOffset": 100, "byteLength": 36},
    {"buffer": 0, "byteOffset": 136, "byteLength": 24}
  ],"#;

#[test]
fn hierarchy_strips_fans_mirrors_and_skipped_points() {
    let dir = temp_dir("hierarchy");
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 3, 4, 5, 6]}}],
  "nodes": [
    {{"name": "parent", "translation": [10, 0, 0], "scale": [2, 2, 2], "children": [1]}},
    {{"name": "child", "translation": [0, 1, 0], "mesh": 0}},
    {{"name": "not-in-the-scene", "mesh": 0}},
    {{"name": "strip", "mesh": 1}},
    {{"name": "fan", "mesh": 2}},
    {{"name": "mirror", "scale": [-1, 1, 1], "mesh": 0}},
    {{"name": "points", "mesh": 3}}
  ],
  "meshes": [
    {{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 3}}, "indices": 2}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 1}}, "mode": 5}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 1}}, "mode": 6}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 1}}, "mode": 0}}]}}
  ],
  {GEOMETRY_VIEWS}
  "buffers": [{{"byteLength": 160, "uri": "{}"}}]
}}"#,
        data_uri(&geometry_buffer())
    );
    let p = dir.join("h.gltf");
    std::fs::write(&p, json).unwrap();
    let a = load(&p);
    let names: Vec<&str> = a.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["child", "strip", "fan", "mirror"]);
    // world = T(10,0,0) · S(2) · T(0,1,0): p → 2 (p + (0,1,0)) + (10,0,0).
    let child = &a.parts[0].mesh;
    assert_eq!(
        child.positions,
        [
            DVec3::new(10.0, 2.0, 0.0),
            DVec3::new(12.0, 2.0, 0.0),
            DVec3::new(10.0, 4.0, 0.0)
        ]
    );
    assert_eq!(child.normals, [DVec3::Z; 3]);
    assert_eq!(child.indices, [[0, 1, 2]]);
    // Strip: (0,1,2), (1,3,2), (2,3,4); no normals: flat, unwelded.
    let strip = &a.parts[1].mesh;
    assert_eq!(strip.positions.len(), 9);
    let p = |m: &parvo::MeshData, t: usize| m.indices[t].map(|i| m.positions[i as usize]);
    let v = [
        DVec3::ZERO,
        DVec3::X,
        DVec3::Y,
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 2.0, 0.0),
    ];
    assert_eq!(p(strip, 0), [v[0], v[1], v[2]]);
    assert_eq!(p(strip, 1), [v[1], v[3], v[2]]);
    assert_eq!(p(strip, 2), [v[2], v[3], v[4]]);
    assert!(strip.normals.iter().all(|n| *n == DVec3::Z));
    // Fan: (1,2,0), (2,3,0), (3,4,0).
    let fan = &a.parts[2].mesh;
    assert_eq!(p(fan, 0), [v[1], v[2], v[0]]);
    assert_eq!(p(fan, 2), [v[3], v[4], v[0]]);
    // Mirror: x negated and the winding reversed, so the triangle still
    // faces its normal.
    let m = &a.parts[3].mesh;
    assert_eq!(m.indices, [[0, 2, 1]]);
    let [a0, a1, a2] = p(m, 0);
    assert!((a1 - a0).cross(a2 - a0).dot(m.normals[0]) > 0.0);
    assert_eq!(m.positions[1], DVec3::new(-1.0, 0.0, 0.0));
    assert!(
        a.warnings
            .iter()
            .any(|w| w.contains("Points") && w.contains("meshes[3]")),
        "{:?}",
        a.warnings
    );
    // No uvs: zeros.
    assert!(child.uvs.iter().all(|u| *u == parvo::glam::DVec2::ZERO));
}

fn png_bytes(dir: &Path, name: &str, w: u32, h: u32, px: &[[u8; 4]]) -> Vec<u8> {
    let img = Image::from_fn(w, h, 4, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
        px[(y * w + x) as usize].map(|b| b as f32 / 255.0)
    })
    .unwrap();
    let p = dir.join(name);
    img.save(&p).unwrap();
    std::fs::read(&p).unwrap()
}

#[test]
fn materials_samplers_transforms_lights_and_cameras() {
    let dir = temp_dir("materials");
    let base_png = png_bytes(&dir, "base.png", 2, 2, &[[255, 255, 255, 128]; 4]);
    // Texel 0: rough dielectric (G = 1, B = 0); texel 1: smooth metal.
    let mr_png = png_bytes(&dir, "mr.png", 2, 1, &[[0, 255, 0, 255], [0, 0, 255, 255]]);
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_texture_transform", "KHR_materials_emissive_strength", "KHR_lights_punctual"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [
    {{"type": "point", "color": [1, 0.5, 0], "intensity": 5}},
    {{"type": "spot", "intensity": 2, "spot": {{"innerConeAngle": 0, "outerConeAngle": 0.5}}}},
    {{"type": "directional"}}
  ]}}}},
  "scenes": [{{"nodes": [0, 1, 2, 3, 4, 5]}}],
  "nodes": [
    {{"mesh": 0}},
    {{"mesh": 1}},
    {{"translation": [0, 2, 0], "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}},
    {{"translation": [1, 0, 0], "extensions": {{"KHR_lights_punctual": {{"light": 1}}}}}},
    {{"rotation": [-0.70710678, 0, 0, 0.70710678], "extensions": {{"KHR_lights_punctual": {{"light": 2}}}}}},
    {{"translation": [0, 0, 5], "camera": 0}}
  ],
  "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.8, "znear": 0.1, "zfar": 100}}}}],
  "meshes": [
    {{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 3, "TEXCOORD_0": 4}}, "indices": 2, "material": 0}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 3, "TEXCOORD_0": 4}}, "material": 1}}]}}
  ],
  "materials": [
    {{"name": "masked", "pbrMetallicRoughness": {{"baseColorFactor": [0.5, 0.25, 1, 0.5], "metallicFactor": 0, "roughnessFactor": 0.5,
       "baseColorTexture": {{"index": 0, "extensions": {{"KHR_texture_transform": {{"offset": [0.5, 0], "rotation": 1.5707963268, "scale": [2, 3]}}}}}}}},
     "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": true, "emissiveFactor": [1, 0, 0],
     "extensions": {{"KHR_materials_emissive_strength": {{"emissiveStrength": 2}}}}}},
    {{"name": "metal", "pbrMetallicRoughness": {{"baseColorFactor": [1, 0.5, 0.25, 1], "metallicFactor": 1, "roughnessFactor": 1,
       "metallicRoughnessTexture": {{"index": 1}}}}, "normalTexture": {{"index": 2, "scale": 0.5}}}}
  ],
  "samplers": [{{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33648}}],
  "textures": [{{"source": 0, "sampler": 0}}, {{"source": 1}}, {{"source": 2}}],
  "images": [{{"uri": "data:image/png;base64,{}"}}, {{"uri": "data:image/png;base64,{}"}}, {{"uri": "missing%20normals.png"}}],
  {GEOMETRY_VIEWS}
  "buffers": [{{"byteLength": 160, "uri": "{}"}}]
}}"#,
        base64(&base_png),
        base64(&mr_png),
        data_uri(&geometry_buffer())
    );
    let p = dir.join("m.gltf");
    std::fs::write(&p, json).unwrap();
    let a = load(&p);
    assert_eq!(a.material_names, ["masked", "metal"]);

    // Base colour to ambient and diffuse; roughness 0.5 → n = 2/0.25² − 2 = 30;
    // dielectric specular 0.04 · (30 + 2)/8 = 0.16, of which exp(−30/4)
    // goes to the diffuse term.
    let m = &a.materials[0];
    let base = Vec3::new(0.5, 0.25, 1.0);
    let share = 0.16 * (-7.5f32).exp();
    assert_eq!(m.m_amb, base);
    assert!(
        (m.m_diff - (base + Vec3::splat(share))).abs().max_element() < 1e-6,
        "{}",
        m.m_diff
    );
    assert!(
        (m.m_spec - Vec3::splat(0.16 - share)).abs().max_element() < 1e-6,
        "{}",
        m.m_spec
    );
    assert_eq!(m.m_shi, 30.0);
    assert_eq!(m.m_emi, Vec3::new(2.0, 0.0, 0.0));
    assert_eq!(m.opacity, 0.5);
    assert_eq!(m.alpha_mode, AlphaMode::Mask { cutoff: 0.3 });
    assert!(m.double_sided);
    let modes: Vec<TextureMode> = m.layers.iter().map(|l| l.mode).collect();
    assert_eq!(modes, [TextureMode::Diffuse, TextureMode::Alpha]);
    assert_eq!(m.layers[1].channel, Channel::A);
    // KHR_texture_transform, rotation 90°: [cos·sx, sin·sy; −sin·sx, cos·sy].
    let uv = m.layers[0].uv;
    let want = [0.0, 3.0, -2.0, 0.0];
    for (got, want) in uv.m.iter().zip(want) {
        assert!((got - want).abs() < 1e-6, "{:?}", uv.m);
    }
    assert_eq!(uv.offset, Vec2::new(0.5, 0.0));
    // Sampler: NEAREST, CLAMP_TO_EDGE × MIRRORED_REPEAT.
    let Texture::Image { sampler, pyramid } = &a.textures[m.layers[0].texture] else {
        panic!()
    };
    assert_eq!(sampler.filter, Filter::Nearest);
    assert_eq!(
        (sampler.wrap_u, sampler.wrap_v),
        (Wrap::ClampToEdge, Wrap::MirroredRepeat)
    );
    assert_eq!(pyramid.base().color_space(), ColorSpace::Srgb);

    // Metallic-roughness baked: texel 0 (r = 1, m = 0): n = 0, highlight
    // 0.04 · 2/8 = 0.01, all of it moved to the diffuse term (a flat lobe),
    // so its specular texel is 0; texel 1 (r = 0, m = 1): n = 1024,
    // specular base · 1026/8 = base · 128.25. Shininess scale n / 1024; the
    // mean metalness 1/2 scales the diffuse term, plus the mean moved
    // highlight (0.01 + 0)/2.
    let m = &a.materials[1];
    let base = Vec3::new(1.0, 0.5, 0.25);
    assert!(
        (m.m_diff - (base * 0.5 + Vec3::splat(0.005)))
            .abs()
            .max_element()
            < 1e-6
    );
    assert_eq!(m.m_amb, base);
    assert_eq!((m.m_spec, m.m_shi), (Vec3::ONE, 1024.0));
    let modes: Vec<TextureMode> = m.layers.iter().map(|l| l.mode).collect();
    assert_eq!(modes, [TextureMode::Specular, TextureMode::Shininess]);
    let texel = |layer: usize, x: u32| {
        let Texture::Image { pyramid, .. } = &a.textures[m.layers[layer].texture] else {
            panic!()
        };
        pyramid.base().texel(x, 0)
    };
    assert!(
        (texel(0, 0) - Vec4::new(0.0, 0.0, 0.0, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );
    assert!(
        (texel(0, 1) - (base * 128.25).extend(1.0))
            .abs()
            .max_element()
            < 1e-4
    );
    assert_eq!(texel(1, 0).x, 0.0);
    assert_eq!(texel(1, 1).x, 1.0);
    // The missing normal map: a warning naming it, the material without it.
    assert!(
        a.warnings.iter().any(|w| w.contains("missing normals.png")),
        "{:?}",
        a.warnings
    );

    // Lights: colour × intensity, inverse-square falloff (kq = 1).
    assert_eq!(a.lights.len(), 3);
    let l = &a.lights[0];
    assert_eq!(
        l.kind,
        LightKind::Point {
            position: Vec3::new(0.0, 2.0, 0.0)
        }
    );
    assert_eq!(l.s_diff, Vec3::new(5.0, 2.5, 0.0));
    assert_eq!((l.kc, l.kl, l.kq), (0.0, 0.0, 1.0));
    let LightKind::Spot {
        position,
        direction,
        cutoff_deg,
        exponent,
    } = a.lights[1].kind
    else {
        panic!("{:?}", a.lights[1])
    };
    assert_eq!(position, Vec3::X);
    assert_eq!(direction, Vec3::NEG_Z);
    assert!((cutoff_deg - 0.5f32.to_degrees()).abs() < 1e-4);
    // cos(mid)^e = 1/2 at the middle angle 0.25.
    assert!((0.25f64.cos().powf(exponent as f64) - 0.5).abs() < 1e-4);
    let LightKind::Directional { direction } = a.lights[2].kind else {
        panic!()
    };
    // Rotated −90° about x, the light shines down: towards it is +y.
    assert!((direction - Vec3::Y).length() < 1e-6, "{direction}");

    // The camera at (0, 0, 5) looking down −z, yfov 0.8 rad.
    assert_eq!(a.cameras.len(), 1);
    let c = a.cameras[0];
    assert!((c.eye - DVec3::new(0.0, 0.0, 5.0)).length() < 1e-12);
    assert!((c.target - DVec3::new(0.0, 0.0, 4.0)).length() < 1e-12);
    assert!((c.fov_y_deg - 0.8f64.to_degrees()).abs() < 1e-5);
    assert!((c.near - 0.1).abs() < 1e-7 && (c.far - 100.0).abs() < 1e-5);
}

fn write_gltf(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, format!(r#"{{"asset": {{"version": "2.0"}}, {body}}}"#)).unwrap();
    p
}

const ONE_TRIANGLE: &str = r#""scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": COUNT, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],"#;

#[test]
fn external_buffers_with_percent_encoded_names() {
    let dir = temp_dir("external");
    std::fs::write(
        dir.join("my data.bin"),
        f32s(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]),
    )
    .unwrap();
    let body = ONE_TRIANGLE.replace("COUNT", "3")
        + r#""buffers": [{"byteLength": 36, "uri": "my%20data.bin"}]"#;
    let p = write_gltf(&dir, "ext.gltf", &body);
    let a = load(&p);
    assert_eq!(a.triangle_count(), 1);
    assert!(a.input_files.contains(&dir.join("my data.bin")));
    // Truncated: the file holds 36 bytes, the buffer claims 72.
    let body = ONE_TRIANGLE.replace("COUNT", "3")
        + r#""buffers": [{"byteLength": 72, "uri": "my%20data.bin"}]"#;
    let p = write_gltf(&dir, "short.gltf", &body);
    let msg = Asset::load(&p, &AssetOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("short.gltf") && msg.contains("buffers[0]") && msg.contains("truncated"),
        "{msg}"
    );
    // A missing .bin: an error naming it.
    let body = ONE_TRIANGLE.replace("COUNT", "3")
        + r#""buffers": [{"byteLength": 36, "uri": "gone.bin"}]"#;
    let msg = Asset::load(
        &write_gltf(&dir, "gone.gltf", &body),
        &AssetOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(msg.contains("gone.bin"), "{msg}");
}

#[test]
fn broken_gltf_files_are_errors_naming_the_element() {
    let dir = temp_dir("broken");
    let tri = f32s(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]);
    let buffer = format!(
        r#""buffers": [{{"byteLength": 36, "uri": "{}"}}]"#,
        data_uri(&tri)
    );
    // An accessor that reads past its buffer view.
    let p = write_gltf(
        &dir,
        "count.gltf",
        &(ONE_TRIANGLE.replace("COUNT", "30") + &buffer),
    );
    let msg = Asset::load(&p, &AssetOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("count.gltf") && msg.contains("accessors[0]") && msg.contains("POSITION"),
        "{msg}"
    );
    // An index past the vertices.
    let mut idx = tri.clone();
    idx.extend([0u8, 1, 7, 0]);
    let body = r#""scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                    {"bufferView": 1, "componentType": 5121, "count": 3, "type": "SCALAR"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 3}],"#
        .to_string()
        + &format!(r#""buffers": [{{"byteLength": 40, "uri": "{}"}}]"#, data_uri(&idx));
    let msg = Asset::load(
        &write_gltf(&dir, "index.gltf", &body),
        &AssetOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(msg.contains("indices") && msg.contains('7'), "{msg}");
    // A required extension parvo does not implement.
    let body = r#""extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"], "#
        .to_string()
        + &ONE_TRIANGLE.replace("COUNT", "3")
        + &buffer;
    let e = Asset::load(
        &write_gltf(&dir, "draco.gltf", &body),
        &AssetOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)), "{e:?}");
    assert!(e.to_string().contains("KHR_draco_mesh_compression"));
    // Broken JSON: the file and the parser's place.
    let p = dir.join("json.gltf");
    std::fs::write(&p, "{\"asset\": {\"version\": \"2.0\"},\n \"nodes\": [}").unwrap();
    let msg = Asset::load(&p, &AssetOptions::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("json.gltf") && msg.contains("line 2"), "{msg}");
    // A truncated GLB.
    let glb = std::fs::read(fixtures::textured_cube_gltf(&dir.join("whole.glb"), true)).unwrap();
    let p = dir.join("half.glb");
    std::fs::write(&p, &glb[..glb.len() / 2]).unwrap();
    let msg = Asset::load(&p, &AssetOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("half.glb") && msg.contains("truncated"),
        "{msg}"
    );
}

/// A 2 x 2 quad in z = 0 facing +z as a .glb: `mode` 4 (TRIANGLES, two
/// triangles), 5 (TRIANGLE_STRIP) or 6 (TRIANGLE_FAN), every triangle
/// counter-clockwise seen from +z; `material` members (e.g.
/// `"doubleSided": true`).
fn quad_glb(path: &Path, mode: u32, material: &str) -> PathBuf {
    let mut g = GltfBuilder::default();
    // Strip order zig-zags; fan and triangles go round.
    let (pos, idx): (Vec<f32>, Vec<u16>) = match mode {
        5 => (
            vec![-1., -1., 0., 1., -1., 0., -1., 1., 0., 1., 1., 0.],
            vec![0, 1, 2, 3],
        ),
        6 => (
            vec![-1., -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.],
            vec![0, 1, 2, 3],
        ),
        _ => (
            vec![-1., -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.],
            vec![0, 1, 2, 0, 2, 3],
        ),
    };
    let p = g.floats(&pos, 3, true);
    let n = g.floats(&[0., 0., 1.].repeat(4), 3, false);
    let i = g.indices(&idx);
    let members = format!(
        r#""scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [{{"attributes": {{"POSITION": {p}, "NORMAL": {n}}}, "indices": {i}, "mode": {mode}, "material": 0}}]}}],
"materials": [{{"pbrMetallicRoughness": {{"metallicFactor": 0}}{material}}}]"#
    );
    g.write(path, &members)
}

/// The fraction of samples covered when the asset is seen from azimuth
/// `deg` (0 = from +z, 180 = from −z), and the rendered bytes.
fn coverage_from(a: &Asset, deg: f64) -> (f64, Vec<u8>) {
    let scene = a.stage(&StageOptions {
        orbit: parvo::Orbit {
            azimuth_deg: deg,
            elevation_deg: 10.0,
        },
        width: 48,
        height: 36,
        background: Vec3::ZERO,
        ..StageOptions::default()
    });
    let r = parvo::render(&scene, &parvo::RenderOptions::default()).unwrap();
    let parvo::TexelData::U8(bytes) = r.image.into_data() else {
        panic!("8-bit output")
    };
    (r.stats.coverage, bytes)
}

#[test]
fn single_sided_materials_cull_back_faces_with_the_winding_of_strips_and_fans() {
    let dir = temp_dir("culling");
    let (front_tris, _) = coverage_from(&load(&quad_glb(&dir.join("tris.glb"), 4, "")), 0.0);
    assert!(front_tris > 0.2, "front {front_tris}");
    for mode in [4, 5, 6] {
        let a = load(&quad_glb(&dir.join(format!("single{mode}.glb")), mode, ""));
        assert!(a.materials[0].cull_backfaces && !a.materials[0].double_sided);
        assert_eq!(a.triangle_count(), 2, "mode {mode}");
        // From the front the whole quad (every strip triangle alternates
        // its order, and both must face the front); from behind, nothing.
        let (front, _) = coverage_from(&a, 0.0);
        assert!(
            (front - front_tris).abs() < 1e-9,
            "mode {mode}: {front} vs {front_tris}"
        );
        let (back, _) = coverage_from(&a, 180.0);
        assert_eq!(back, 0.0, "mode {mode}: back faces drawn");
        // Double-sided: seen from both sides.
        let a = load(&quad_glb(
            &dir.join(format!("double{mode}.glb")),
            mode,
            r#", "doubleSided": true"#,
        ));
        assert!(!a.materials[0].cull_backfaces);
        let (back, _) = coverage_from(&a, 180.0);
        assert!((back - front_tris).abs() < 1e-9, "mode {mode}: {back}");
    }
    // A scene that includes the model culls as the model view does; the
    // scene's own plane (two-sided) stays visible from behind.
    let scene = |z: f64| {
        format!(
            "[image]\nwidth = 48\nheight = 36\n[camera]\neye = [0.0, 0.0, {z}]\n\
             [materials.m]\nm_diff = [0.8, 0.8, 0.8]\n\
             [[objects]]\nfile = \"single5.glb\"\n\
             [[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, {z}]\n"
        )
    };
    let cover = |z: f64| {
        let s = parvo::Scene::from_toml(&scene(z), &dir.join("s.toml"), &dir, &Default::default())
            .unwrap_or_else(|e| panic!("{e}"));
        parvo::render(&s, &parvo::RenderOptions::default())
            .unwrap()
            .stats
            .coverage
    };
    assert!(cover(4.0) > 0.1);
    assert_eq!(cover(-4.0), 0.0);
}

#[test]
fn an_emissive_only_material_is_the_emission_over_a_rough_white_metal() {
    // No pbrMetallicRoughness block: base 1, metallic 1, roughness 1. A
    // reference viewer shows it pale green; it was pure white when a rough
    // metal's highlight was 1.125 a light (now 0.25, GGX's peak).
    let dir = temp_dir("emissive");
    let mut g = GltfBuilder::default();
    let prim = g.primitive(&fixtures::box_mesh([0.5; 3]));
    let members = format!(
        r#""scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [{{{prim}, "material": 0}}]}}],
"materials": [{{"emissiveFactor": [0.1, 0.6, 0.2]}}]"#
    );
    let a = load(&g.write(&dir.join("emissive.glb"), &members));
    let m = &a.materials[0];
    // The flat highlight, 0.25 (GGX's head-on value), all in the diffuse
    // term, so that it fades at each light's terminator.
    assert_eq!(m.m_diff, Vec3::splat(0.25));
    assert_eq!((m.m_shi, m.m_spec), (0.0, Vec3::ZERO));
    let (coverage, bytes) = coverage_from(&a, 30.0);
    assert!(coverage > 0.2);
    // Mean colour of the box's pixels (those not the background).
    let bg = [0u8; 3];
    let px: Vec<[f64; 3]> = bytes
        .chunks_exact(3)
        .filter(|p| **p != bg)
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();
    let mean = |c: usize| px.iter().map(|p| p[c]).sum::<f64>() / px.len() as f64;
    let (r, g, b) = (mean(0), mean(1), mean(2));
    assert!(
        g > r + 25.0 && g > b + 20.0,
        "not green: {r:.0} {g:.0} {b:.0}"
    );
    assert!(
        r < 235.0 && b < 240.0,
        "washed out to white: {r:.0} {g:.0} {b:.0}"
    );
}

#[test]
fn malformed_and_skipped_primitives_are_warnings_naming_them() {
    let dir = temp_dir("prims");
    let mut g = GltfBuilder::default();
    let p = g.floats(
        &[-1., -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.],
        3,
        true,
    );
    let seven = g.indices(&[0, 1, 2, 0, 2, 3, 1]);
    let two = g.indices(&[0, 1]);
    let members = format!(
        r#""scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [
  {{"attributes": {{"POSITION": {p}}}, "indices": {seven}}},
  {{"attributes": {{"POSITION": {p}}}, "indices": {two}, "mode": 5}},
  {{"attributes": {{"POSITION": {p}}}, "mode": 1}}]}}]"#
    );
    let a = load(&g.write(&dir.join("prims.gltf"), &members));
    assert_eq!(a.triangle_count(), 2);
    let has = |needles: &[&str]| {
        a.warnings
            .iter()
            .any(|w| needles.iter().all(|n| w.contains(n)))
    };
    assert!(
        has(&[
            "prims.gltf",
            "primitives[0]",
            "TRIANGLES with 7 indices",
            "last 1"
        ]),
        "{:?}",
        a.warnings
    );
    assert!(
        has(&["primitives[1]", "TriangleStrip with 2 indices"]),
        "{:?}",
        a.warnings
    );
    assert!(
        has(&["primitives[2]", "Lines primitives are skipped"]),
        "{:?}",
        a.warnings
    );
    // Nothing but points: the error says why.
    let mut g = GltfBuilder::default();
    let p = g.floats(&[0., 0., 0., 1., 0., 0.], 3, true);
    let members = format!(
        r#""scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [{{"attributes": {{"POSITION": {p}}}, "mode": 0}}]}}]"#
    );
    let e = Asset::load(
        &g.write(&dir.join("points.glb"), &members),
        &AssetOptions::default(),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("points.glb")
            && msg.contains("no triangles")
            && msg.contains("Points primitives are skipped"),
        "{msg}"
    );
}
