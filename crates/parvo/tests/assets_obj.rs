//! OBJ/MTL assets: models of the kinds exporters write (a Meshlab-style
//! textured mesh, a Blender two-material box) and broken files of the kinds
//! found in the wild, written by the tests; the same checks on the shared
//! sample models and `shared/assets/bad/` where they exist (counts checked
//! against `tobj` and against the files' own statements); and small
//! hand-written files for each rule.

mod common;

use common::fixtures;
use common::shared::shared_assets;
use parvo::glam::{DVec3, Vec2, Vec3};
use parvo::{
    render, AlphaMode, Asset, AssetOptions, Channel, ColorSpace, Error, Image, RenderOptions,
    SampleFormat, StageOptions, Texture, TextureMode, Wrap,
};
use std::path::{Path, PathBuf};

fn load(path: &Path) -> Asset {
    Asset::load(path, &AssetOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("parvo-assets-obj-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

/// (positions, faces) by counting `v` and `f` lines.
fn statement_counts(text: &str) -> (usize, usize) {
    let v = text.lines().filter(|l| l.starts_with("v ")).count();
    let f = text.lines().filter(|l| l.starts_with("f ")).count();
    (v, f)
}

/// Triangles and (v, vt, vn)-welded vertices according to tobj.
fn tobj_counts(path: &Path) -> (usize, usize) {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(path, &opts).unwrap();
    let tris = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    let verts = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
    (tris, verts)
}

/// Renders the asset small; returns (coverage, luminance standard
/// deviation over covered pixels) with the background code known exactly.
fn render_stats(asset: &Asset) -> (f64, f64, Vec<u8>) {
    render_stats_from(asset, parvo::Orbit::ISO)
}

fn render_stats_from(asset: &Asset, orbit: parvo::Orbit) -> (f64, f64, Vec<u8>) {
    let opts = StageOptions {
        width: 96,
        height: 96,
        orbit,
        ..StageOptions::default()
    };
    let scene = asset.stage(&opts);
    let bg = parvo::linear_to_srgb8(opts.background.x);
    let r = render(&scene, &RenderOptions::default()).unwrap();
    let px = parvo::image_to_rgb8(&r.image);
    let mut lum = Vec::new();
    for p in px.chunks_exact(3) {
        if p != [bg, bg, bg] {
            lum.push(0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64);
        }
    }
    let n = lum.len() as f64;
    let mean = lum.iter().sum::<f64>() / n.max(1.0);
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / n.max(1.0);
    (n / (96.0 * 96.0), var.sqrt(), px)
}

/// Mean absolute difference (codes) between the render and the render with
/// every texture layer removed: how much the textures show.
fn texture_contribution(asset: &Asset) -> f64 {
    let (_, _, with) = render_stats(asset);
    let mut bare = asset.clone();
    for m in &mut bare.materials {
        m.layers.clear();
    }
    let (_, _, without) = render_stats(&bare);
    with.iter()
        .zip(&without)
        .map(|(a, b)| (*a as f64 - *b as f64).abs())
        .sum::<f64>()
        / with.len() as f64
}

#[test]
fn the_obj_folders_hold_the_expected_files() {
    let Some(assets) = shared_assets("nothing to list") else {
        return;
    };
    for (dir, want) in [
        (
            "obj",
            &[
                "fuze.obj",
                "fuze.obj.mtl",
                "fuze uv.jpg",
                "capsule.obj",
                "capsule.mtl",
                "capsule0.jpg",
                "box.obj",
                "box.mtl",
            ][..],
        ),
        (
            "bad",
            &[
                "empty.obj",
                "polygonfaces.obj",
                "notenoughindices.obj",
                "face_in_group_name.obj",
                "obj_with_no_face_in_chunk.obj",
            ][..],
        ),
    ] {
        let found: Vec<String> = std::fs::read_dir(assets.join(dir))
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        for w in want {
            assert!(found.iter().any(|f| f == w), "{dir}/{w} missing: {found:?}");
        }
    }
}

#[test]
fn fuze_meshlab_export_with_a_spaced_texture_name_and_tr_1() {
    let Some(assets) = shared_assets("a_meshlab_style_textured_mesh covers its rules") else {
        return;
    };
    let path = assets.join("obj/fuze.obj");
    let a = load(&path);
    let (v, f) = statement_counts(&std::fs::read_to_string(&path).unwrap());
    assert_eq!((v, f), (502, 1000));
    let (tris, verts) = tobj_counts(&path);
    assert_eq!(a.triangle_count(), 1000);
    assert_eq!(a.triangle_count(), tris);
    assert_eq!(a.vertex_count(), verts);
    assert_eq!(a.vertex_count(), 664);
    assert_eq!(a.materials.len(), 1);
    assert_eq!(a.material_names, ["a-super-duper-material"]);
    assert_eq!(a.texture_names, ["fuze uv.jpg"]);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    let m = &a.materials[0];
    // Tr 1 written by Meshlab means opaque; Ns 0 means no highlight.
    assert_eq!(m.opacity, 1.0);
    assert_eq!(m.alpha_mode, AlphaMode::Opaque);
    assert_eq!(m.m_spec, Vec3::ZERO);
    assert_eq!(m.m_amb, Vec3::splat(0.2));
    assert_eq!(m.layers.len(), 1);
    assert_eq!(m.layers[0].mode, TextureMode::Diffuse);
    // Normals are unit although Meshlab wrote them 2π long.
    for n in &a.parts[0].mesh.normals {
        assert!((n.length() - 1.0).abs() < 1e-9);
    }
    let (coverage, sd, _) = render_stats(&a);
    assert!(coverage > 0.05 && coverage < 0.9, "coverage {coverage}");
    assert!(sd > 10.0, "luminance sd {sd}");
    let t = texture_contribution(&a);
    assert!(t > 5.0, "the texture changes the image by {t} codes");
}

#[test]
fn capsule_with_a_photo_texture_and_illum_1() {
    let Some(assets) = shared_assets("illum_1_drops_the_highlight covers its rules") else {
        return;
    };
    let path = assets.join("obj/capsule.obj");
    let a = load(&path);
    let (v, f) = statement_counts(&std::fs::read_to_string(&path).unwrap());
    let (tris, verts) = tobj_counts(&path);
    assert_eq!(v, 5252);
    assert_eq!(a.triangle_count(), f);
    assert_eq!(a.triangle_count(), tris);
    assert_eq!(a.vertex_count(), verts);
    assert_eq!(a.materials.len(), 1);
    assert_eq!(a.texture_names, ["capsule0.jpg"]);
    // illum 1: no specular term.
    assert_eq!(a.materials[0].m_spec, Vec3::ZERO);
    assert_eq!(
        a.bounds().unwrap(),
        [DVec3::new(-1.0, -1.0, -1.5), DVec3::new(1.0, 1.0, 1.5)]
    );
    let (coverage, sd, _) = render_stats(&a);
    assert!(coverage > 0.1 && coverage < 0.9, "coverage {coverage}");
    assert!(sd > 10.0, "luminance sd {sd}");
    assert!(texture_contribution(&a) > 5.0);
}

#[test]
fn blender_box_with_two_materials_and_quads() {
    let Some(assets) = shared_assets("a_blender_style_box_with_two_materials covers it") else {
        return;
    };
    check_blender_box(&assets.join("obj/box.obj"));
}

#[test]
fn a_blender_style_box_with_two_materials() {
    let dir = temp_dir("blender-box");
    check_blender_box(&fixtures::two_material_box_obj(&dir));
}

/// The checks on a Blender box export: six quads, two materials.
fn check_blender_box(path: &Path) {
    let a = load(path);
    let (tris, verts) = tobj_counts(path);
    // Six quads: 12 triangles; flat faces: 4 vertices each.
    assert_eq!(a.triangle_count(), 12);
    assert_eq!(a.triangle_count(), tris);
    assert_eq!(a.vertex_count(), 24);
    assert_eq!(a.vertex_count(), verts);
    assert_eq!(a.material_names, ["Material", "SecondMaterial"]);
    assert!(a.textures.is_empty());
    let m = &a.materials[0];
    assert_eq!(m.m_amb, Vec3::ONE);
    assert_eq!(m.m_diff, Vec3::splat(0.8));
    assert_eq!(m.m_spec, Vec3::splat(0.5));
    assert!((m.m_shi - 324.0).abs() < 1e-3);
    assert_eq!(m.m_emi, Vec3::ZERO);
    assert_eq!(m.opacity, 1.0);
    // Two parts (one per material) of 4 and 2 quads.
    let tri_counts: Vec<usize> = a.parts.iter().map(|p| p.mesh.indices.len()).collect();
    assert_eq!(tri_counts, [8, 4]);
    let (coverage, _, _) = render_stats(&a);
    assert!(coverage > 0.1 && coverage < 0.9, "coverage {coverage}");
}

#[test]
fn a_meshlab_style_textured_mesh() {
    // A cube written like Meshlab's fuze.obj: `NAME.obj.mtl` through `./`,
    // a tab-delimited material name, `Tr 1`, `Ns 0`, a JPEG texture with a
    // space in its name, normals 2π long.
    let dir = temp_dir("meshlab");
    let path = fixtures::textured_cube_obj(&dir);
    let a = load(&path);
    let (v, f) = statement_counts(&std::fs::read_to_string(&path).unwrap());
    assert_eq!((v, f), (8, 12));
    let (tris, verts) = tobj_counts(&path);
    assert_eq!(a.triangle_count(), 12);
    assert_eq!(a.triangle_count(), tris);
    // Welded by (v, vt, vn): 4 corners a face.
    assert_eq!(a.vertex_count(), verts);
    assert_eq!(a.vertex_count(), 24);
    assert_eq!(a.material_names, ["a-textured-material"]);
    assert_eq!(a.texture_names, ["cube uv.jpg"]);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert!(a.input_files.contains(&dir.join("cube uv.jpg")));
    let m = &a.materials[0];
    // Tr 1 written by Meshlab means opaque; Ns 0 means no highlight.
    assert_eq!(m.opacity, 1.0);
    assert_eq!(m.alpha_mode, AlphaMode::Opaque);
    assert_eq!(m.m_spec, Vec3::ZERO);
    assert_eq!(m.m_amb, Vec3::splat(0.2));
    assert_eq!(m.layers.len(), 1);
    assert_eq!(m.layers[0].mode, TextureMode::Diffuse);
    for n in &a.parts[0].mesh.normals {
        assert!((n.length() - 1.0).abs() < 1e-9, "{n}");
    }
    assert_eq!(a.bounds().unwrap(), [DVec3::splat(-0.5), DVec3::splat(0.5)]);
    let (coverage, sd, _) = render_stats(&a);
    assert!(coverage > 0.05 && coverage < 0.9, "coverage {coverage}");
    assert!(sd > 10.0, "luminance sd {sd}");
    let t = texture_contribution(&a);
    assert!(t > 5.0, "the texture changes the image by {t} codes");
}

#[test]
fn illum_1_drops_the_highlight() {
    // The capsule's material is `illum 1` (no specular term) beside Ks 0:
    // here Ks 1 and Ns 50, so that only the `illum` removes the highlight.
    let dir = temp_dir("illum1");
    let path = fixtures::textured_cube_obj(&dir);
    let mtl = std::fs::read_to_string(dir.join("cube.obj.mtl")).unwrap();
    std::fs::write(
        dir.join("cube.obj.mtl"),
        mtl.replace("illum 2", "illum 1")
            .replace("Ns 0.000000", "Ns 50"),
    )
    .unwrap();
    let a = load(&path);
    assert_eq!(a.materials[0].m_spec, Vec3::ZERO);
    assert_eq!(a.texture_names, ["cube uv.jpg"]);
    assert!(texture_contribution(&a) > 5.0);
    // With illum 2 the same Ks 1, Ns 50 highlight is there.
    std::fs::write(
        dir.join("cube.obj.mtl"),
        mtl.replace("Ns 0.000000", "Ns 50"),
    )
    .unwrap();
    let a = load(&path);
    assert_eq!(a.materials[0].m_spec, Vec3::ONE);
}

#[test]
fn broken_files_give_errors_or_documented_handling() {
    check_broken_files(&fixtures::bad_objs(&temp_dir("bad")));
}

#[test]
fn the_shared_broken_files_give_errors_or_documented_handling() {
    let Some(assets) =
        shared_assets("broken_files_give_errors_or_documented_handling covers the same kinds")
    else {
        return;
    };
    check_broken_files(&assets.join("bad"));
}

/// The checks on a folder of broken OBJ files (see `fixtures::BAD_OBJS`).
fn check_broken_files(bad: &Path) {
    let load = |f: &str| load(&bad.join(f));
    // No geometry at all: an error naming the file.
    for f in ["empty.obj", "face_in_group_name.obj"] {
        let e = Asset::load(&bad.join(f), &AssetOptions::default()).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Scene { .. }), "{f}: {e:?}");
        assert!(msg.contains(f) && msg.contains("no faces"), "{msg}");
    }
    // A pentagon: triangulated into 3 triangles over its 5 corners; the
    // missing MTL library is a warning naming it.
    let a = load("polygonfaces.obj");
    assert_eq!((a.triangle_count(), a.vertex_count()), (3, 5));
    assert!(
        a.warnings.iter().any(|w| w.contains("surface.mtl")),
        "{:?}",
        a.warnings
    );
    assert_eq!(a.material_names, ["default"]);
    // A face with two corners is skipped with a warning naming its line;
    // the next face stays.
    let a = load("notenoughindices.obj");
    assert_eq!(a.triangle_count(), 1);
    assert!(
        a.warnings
            .iter()
            .any(|w| w.contains("fewer than 3") && w.contains("line 9")),
        "{:?}",
        a.warnings
    );
    // Vertices in one group, the face in another with an unknown material.
    let a = load("obj_with_no_face_in_chunk.obj");
    assert_eq!(a.triangle_count(), 1);
    assert_eq!(a.parts[0].name, "group2");
    assert!(
        a.warnings.iter().any(|w| w.contains("mat-1")),
        "{:?}",
        a.warnings
    );
    for f in [
        "polygonfaces.obj",
        "notenoughindices.obj",
        "obj_with_no_face_in_chunk.obj",
    ] {
        // (The iso view sees the last one's triangle edge-on.)
        let (coverage, _, _) = render_stats_from(&load(f), parvo::Orbit::FRONT);
        assert!(coverage > 0.01, "{f}: coverage {coverage}");
    }
}

#[test]
fn malformed_statements_name_file_and_line() {
    let dir = temp_dir("malformed");
    let cases = [
        (
            "nan.obj",
            "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n",
            "line 2",
        ),
        (
            "range.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n",
            "line 5",
        ),
        ("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4"),
        ("word.obj", "v 0 0 zero\n", "line 1"),
        ("neg.obj", "v 0 0 0\nf -1 -2 -3\n", "line 2"),
    ];
    for (name, text, place) in cases {
        let p = write(&dir, name, text);
        let e = Asset::load(&p, &AssetOptions::default()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(name) && msg.contains(place), "{name}: {msg}");
    }
    // An MTL error names the MTL file and its line.
    write(&dir, "bad.mtl", "newmtl m\nKd 1 0 0\nNs lots\n");
    let p = write(
        &dir,
        "uses_bad.obj",
        "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n",
    );
    let msg = Asset::load(&p, &AssetOptions::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("bad.mtl") && msg.contains("line 3"), "{msg}");
}

#[test]
fn negative_indices_polygons_groups_and_missing_uvs() {
    let dir = temp_dir("indices");
    let p = write(
        &dir,
        "quad.obj",
        "o first\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n\
         g second\nv 0 0 1\nv 1 0 1\nv 1 1 1\nf 5 6 7\n",
    );
    let a = Asset::load(&p, &AssetOptions::default()).unwrap();
    let names: Vec<&str> = a.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["first", "first/second"]);
    assert_eq!(a.parts[0].mesh.indices.len(), 2);
    assert_eq!(a.parts[1].mesh.indices.len(), 1);
    // No vt: zero uvs; no vn: flat normals of the quad facing +z.
    for p in &a.parts {
        assert!(p.mesh.uvs.iter().all(|uv| *uv == parvo::glam::DVec2::ZERO));
        for n in &p.mesh.normals {
            assert!((*n - DVec3::Z).length() < 1e-12, "{n}");
        }
    }
}

/// A roof: two faces meeting along the x axis at the ridge, each tilted by
/// `deg` from horizontal; returns the normals at the ridge vertices.
fn roof_normals(smoothing: &str, deg: f64, options: &AssetOptions) -> Vec<DVec3> {
    let (s, c) = deg.to_radians().sin_cos();
    let dir = temp_dir("roof");
    let text = format!(
        "v 0 0 0\nv 1 0 0\nv 1 {y} {z}\nv 0 {y} {z}\nv 1 {y} {nz}\nv 0 {y} {nz}\n{smoothing}\
         f 4 3 2 1\nf 1 2 5 6\n",
        y = -s,
        z = c,
        nz = -c
    );
    let p = write(&dir, &format!("roof{}.obj", smoothing.len()), &text);
    let a = Asset::load(&p, options).unwrap();
    let m = &a.parts[0].mesh;
    m.positions
        .iter()
        .zip(&m.normals)
        .filter(|(p, _)| p.y == 0.0 && p.z == 0.0)
        .map(|(_, n)| *n)
        .collect()
}

#[test]
fn smooth_normals_follow_smoothing_groups_or_the_angle() {
    let o = AssetOptions::default();
    // Faces tilted 45°: they meet at 90°. Same smoothing group: one normal
    // (0, 1, 0) per ridge vertex, the bisector.
    let n = roof_normals("s 1\n", 45.0, &o);
    assert_eq!(n.len(), 2);
    for v in &n {
        assert!((*v - DVec3::Y).length() < 1e-12, "{v}");
    }
    // Smoothing off: each face keeps its flat normal, (0, cos 45, ±sin 45).
    let n = roof_normals("s off\n", 45.0, &o);
    assert_eq!(n.len(), 4);
    let h = 0.5f64.sqrt();
    for v in &n {
        assert!(
            (v.y - h).abs() < 1e-12 && (v.z.abs() - h).abs() < 1e-12,
            "{v}"
        );
    }
    // No `s` at all: the 60° threshold keeps the 90° crease ...
    assert_eq!(roof_normals("", 45.0, &o).len(), 4);
    // ... and smooths a gentle fold (faces 10° off horizontal, 20° apart).
    let n = roof_normals("", 10.0, &o);
    assert_eq!(n.len(), 2);
    assert!((n[0] - DVec3::Y).length() < 1e-12);
    // A larger threshold smooths the crease too.
    let wide = AssetOptions {
        smooth_angle_deg: 100.0,
        ..o
    };
    assert_eq!(roof_normals("", 45.0, &wide).len(), 2);
}

fn tiny_png(path: &Path, rgba: [[u8; 4]; 4]) {
    let img = Image::from_fn(2, 2, 4, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
        rgba[(y * 2 + x) as usize].map(|b| b as f32 / 255.0)
    })
    .unwrap();
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    img.save(path).unwrap();
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";

#[test]
fn mtl_statements_map_onto_the_material_model() {
    let dir = temp_dir("mtl");
    let red = [[255, 0, 0, 255]; 4];
    tiny_png(&dir.join("tex/my map.png"), red);
    tiny_png(&dir.join("tex/height.png"), [[128, 128, 128, 255]; 4]);
    tiny_png(&dir.join("tex/glow.png"), red);
    tiny_png(&dir.join("tex/ao.png"), red);
    write(
        &dir,
        "m.mtl",
        "newmtl all\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.7 0.7\nNs 50\nKe 0 0 0.5\n\
         Tr 0.25\nillum 2\n\
         map_Kd -s 2 3 1 -o 0.5 0.25 -clamp on tex\\my map.png\n\
         map_Ka tex/ao.png\nmap_Ks tex/my map.png\nmap_Ns -imfchan r tex/height.png\n\
         map_d tex/height.png\nmap_bump -bm 2 tex/height.png\nbump tex/height.png\n\
         disp tex/height.png\nnorm tex/height.png\nmap_Ke tex/glow.png\n\
         newmtl opaque_tr\nTr 1\n\
         newmtl d_wins\nd 0.5\nTr 1\n\
         newmtl flat\nillum 0\nKd 1 0 0\n",
    );
    let p = write(
        &dir,
        "m.obj",
        &format!("mtllib m.mtl\n{TRI}usemtl all\nf 1/1 2/2 3/3\nusemtl flat\nf 1 2 3\n"),
    );
    let a = Asset::load(&p, &AssetOptions::default()).unwrap();
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert_eq!(a.material_names, ["all", "opaque_tr", "d_wins", "flat"]);
    let m = &a.materials[0];
    assert_eq!(m.m_amb, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(m.m_diff, Vec3::new(0.4, 0.5, 0.6));
    assert_eq!(m.m_spec, Vec3::splat(0.7));
    assert_eq!(m.m_shi, 50.0);
    assert_eq!(m.m_emi, Vec3::new(0.0, 0.0, 0.5));
    // Tr 0.25 is a transparency: opacity 0.75, blended.
    assert_eq!(m.opacity, 0.75);
    assert_eq!(m.alpha_mode, AlphaMode::Blend);
    let modes: Vec<TextureMode> = m.layers.iter().map(|l| l.mode).collect();
    use TextureMode::*;
    assert_eq!(
        modes,
        [
            Diffuse,
            Occlusion,
            Specular,
            Shininess,
            Alpha,
            Bump,
            Bump,
            Displacement,
            Normal,
            Emission
        ]
    );
    // map_Kd: -s 2 3, -o 0.5 0.25 on OBJ's upward v, seen through the flip
    // v' = 1 − v: offset (0.5, 1 − 3 − 0.25).
    let kd = &m.layers[0];
    assert_eq!(kd.uv.m, [2.0, 0.0, 0.0, 3.0]);
    assert_eq!(kd.uv.offset, Vec2::new(0.5, -2.25));
    let Texture::Image { sampler, pyramid } = &a.textures[kd.texture] else {
        panic!("image texture")
    };
    assert_eq!(
        (sampler.wrap_u, sampler.wrap_v),
        (Wrap::ClampToEdge, Wrap::ClampToEdge)
    );
    assert_eq!(pyramid.base().color_space(), ColorSpace::Srgb);
    // The same file without -clamp is a second texture (repeat), still sRGB.
    let ks = &m.layers[2];
    assert_ne!(ks.texture, kd.texture);
    // Data maps are linear; one texture for all the height uses.
    let h = &m.layers[3];
    assert_eq!(h.channel, Channel::R);
    let Texture::Image { pyramid, .. } = &a.textures[h.texture] else {
        panic!()
    };
    assert_eq!(pyramid.base().color_space(), ColorSpace::Linear);
    assert!(m.layers[4..9].iter().all(|l| l.texture == h.texture));
    // Bump heights: -bm times 1% of the model's diagonal (√2 here).
    let diag = 2f32.sqrt();
    assert!((m.layers[5].factor - 2.0 * 0.01 * diag).abs() < 1e-6);
    assert!((m.layers[6].factor - 0.01 * diag).abs() < 1e-6);
    assert_eq!(a.texture_names.len(), 5);
    assert!(a.texture_names.iter().any(|n| n == "my map.png"));
    // Tr 1 alone is opaque (Meshlab); d wins over Tr.
    assert_eq!(a.materials[1].opacity, 1.0);
    assert_eq!(a.materials[1].alpha_mode, AlphaMode::Opaque);
    assert_eq!(a.materials[2].opacity, 0.5);
    // illum 0: constant colour.
    assert!(a.materials[3].unlit);
    // The asset renders (opacity, layers and all).
    let (coverage, _, _) = render_stats(&a);
    assert!(coverage > 0.05, "coverage {coverage}");
}

#[test]
fn a_missing_texture_renders_with_a_warning_naming_it() {
    let dir = temp_dir("missing");
    write(
        &dir,
        "m.mtl",
        "newmtl m\nKd 1 1 1\nmap_Kd textures/gone.png\n",
    );
    let p = write(
        &dir,
        "m.obj",
        &format!("mtllib m.mtl\n{TRI}usemtl m\nf 1/1 2/2 3/3\n"),
    );
    let a = Asset::load(&p, &AssetOptions::default()).unwrap();
    assert_eq!(a.warnings.len(), 1, "{:?}", a.warnings);
    let w = &a.warnings[0];
    assert!(
        w.contains("gone.png") && w.contains("m.mtl") && w.contains("line 3"),
        "{w}"
    );
    assert!(a.materials[0].layers.is_empty());
    let (coverage, _, _) = render_stats(&a);
    assert!(coverage > 0.05, "coverage {coverage}");
}

#[test]
fn an_index_past_the_end_drops_that_attribute_with_one_warning() {
    let dir = temp_dir("attr-range");
    // Four corners refer to vt 3 and vn 5 of a file with two of each (an
    // exporter bug seen in the wild); the positions are fine.
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 1\nvn 0 0 1\nvn 0 0 1\n\
                f 1/1/1 2/2/2 3/3/5\nf 1/1/1 3/2/2 4/1/1\n";
    let a = load(&write(&dir, "past.obj", text));
    assert_eq!(a.triangle_count(), 2);
    let uv: Vec<&String> = a
        .warnings
        .iter()
        .filter(|w| w.contains("texture coordinate"))
        .collect();
    let vn: Vec<&String> = a.warnings.iter().filter(|w| w.contains("normal")).collect();
    assert_eq!(uv.len(), 1, "{:?}", a.warnings);
    assert!(
        uv[0].contains("past.obj")
            && uv[0].contains("line 9")
            && uv[0].contains("texture coordinate 3"),
        "{}",
        uv[0]
    );
    assert_eq!(vn.len(), 1, "{:?}", a.warnings);
    assert!(
        vn[0].contains("line 9") && vn[0].contains("normal 5"),
        "{}",
        vn[0]
    );
    // Dropped for the whole file: every uv is (0, 0), normals are computed
    // (the quad faces +z).
    let m = &a.parts[0].mesh;
    assert!(m.uvs.iter().all(|uv| *uv == parvo::glam::DVec2::ZERO));
    assert!(m.normals.iter().all(|n| (*n - DVec3::Z).length() < 1e-12));
    // Only the uvs: the good normals stay.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0.6 0 0.8\nf 1/1/1 2/-4/1 3/1/1\n";
    let a = load(&write(&dir, "before_first.obj", text));
    assert_eq!(a.warnings.len(), 1, "{:?}", a.warnings);
    assert!(a.warnings[0].contains("line 6") && a.warnings[0].contains("before the first"));
    assert!(a.parts[0]
        .mesh
        .normals
        .iter()
        .all(|n| (*n - DVec3::new(0.6, 0.0, 0.8)).length() < 1e-12));
    // A position past the end stays an error naming the line.
    let e = Asset::load(
        &write(&dir, "v_past.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
        &AssetOptions::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("v_past.obj:line 4") && e.to_string().contains("vertex 4"),
        "{e}"
    );
}

#[test]
fn nan_in_a_vertex_colour_is_a_warning_nan_in_a_position_an_error() {
    let dir = temp_dir("vcolour");
    let text = "v 0 0 0 1 0 0\nv 1 0 0 nan 0 0\nv 0 1 0 0 0 xyz\nf 1 2 3\n";
    let a = load(&write(&dir, "colours.obj", text));
    assert_eq!(a.triangle_count(), 1);
    assert_eq!(a.warnings.len(), 1, "{:?}", a.warnings);
    assert!(
        a.warnings[0].contains("colours.obj: line 2") && a.warnings[0].contains("`nan`"),
        "{}",
        a.warnings[0]
    );
    for (name, text, place) in [
        (
            "nan_x.obj",
            "v nan 0 0 1 1 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "line 1",
        ),
        ("short.obj", "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1"),
    ] {
        let e = Asset::load(&write(&dir, name, text), &AssetOptions::default()).unwrap_err();
        assert!(
            e.to_string().contains(name) && e.to_string().contains(place),
            "{e}"
        );
    }
}
