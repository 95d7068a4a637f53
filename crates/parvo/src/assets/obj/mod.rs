//! Wavefront OBJ and MTL, parsed here rather than with `tobj` because the
//! renderer needs what `tobj` drops: smoothing groups (`s`) for computed
//! normals, the texture options of MTL maps (`-s`, `-o`, `-clamp`, `-bm`,
//! `-imfchan`), and line numbers in every error. (The tests check the
//! counts against `tobj`.)
//!
//! Geometry: `v`, `vt`, `vn`, `f` (any number of corners, triangulated by
//! ear clipping; negative indices count back from the last vertex),
//! `o`/`g` (part names), `s` (smoothing groups), `usemtl`, `mtllib`. Lines,
//! points and free-form geometry are skipped with a warning. Texture `v` is
//! flipped (`v' = 1 − v`): OBJ's v runs up from the bottom row, parvo's
//! texel row 0 is v = 0.
//!
//! The files follow the load: [`lex`] (the line grammar of OBJ and MTL),
//! [`parse`](mod@parse) (the OBJ statements), [`mtl`] and [`map`] (MTL
//! libraries and their texture maps), [`material`] (MTL to Blinn-Phong),
//! then [`triangulate`] and [`build`] (polygons to triangles, normals and
//! smoothing groups, welded vertices).

mod build;
mod lex;
mod map;
mod material;
mod mtl;
mod parse;
mod triangulate;

use super::asset::{Asset, AssetOptions, AssetPart};
use super::files::read_file;
use crate::error::Result;
use crate::geometry::MeshData;
use build::build_meshes;
use material::assign_materials;
use parse::parse;
use std::collections::HashMap;
use std::path::Path;

/// Loads an OBJ file with its MTL libraries and their textures.
pub(super) fn load(path: &Path, options: &AssetOptions) -> Result<Asset> {
    load_with(path, options, true)
}

/// The geometry of an OBJ file as one mesh (every part merged), without
/// reading its MTL libraries: `mesh = { file = "x.obj" }` in scene files.
pub(crate) fn load_geometry(path: &Path, options: &AssetOptions) -> Result<MeshData> {
    let asset = load_with(path, options, false)?;
    let mut out = MeshData::default();
    for p in asset.parts {
        let base = out.positions.len() as u32;
        out.positions.extend(p.mesh.positions);
        out.normals.extend(p.mesh.normals);
        out.uvs.extend(p.mesh.uvs);
        out.indices
            .extend(p.mesh.indices.iter().map(|t| t.map(|i| i + base)));
    }
    Ok(out)
}

/// Loads an OBJ file; its materials (MTL libraries, textures) only
/// `with_materials`.
fn load_with(path: &Path, options: &AssetOptions, with_materials: bool) -> Result<Asset> {
    let bytes = read_file(path, options.max_file_bytes)?;
    let text = String::from_utf8_lossy(&bytes);
    let mut asset = Asset {
        input_files: vec![path.to_path_buf()],
        ..Asset::default()
    };
    let obj = parse(path, &text, options, with_materials, &mut asset)?;
    let part_material = assign_materials(path, &obj, options, with_materials, &mut asset);
    // Triangulate, compute missing normals, weld vertices per part.
    let meshes = build_meshes(path, &obj, options)?;
    for (k, ((name, _), mesh)) in obj.parts.iter().zip(meshes).enumerate() {
        asset.parts.push(AssetPart {
            name: name.clone(),
            mesh,
            tangents: Vec::new(),
            material: part_material[k],
        });
    }
    // Part names unique: (name, material) pairs may share a name.
    let mut seen: HashMap<String, usize> = HashMap::new();
    for p in &mut asset.parts {
        let n = seen.entry(p.name.clone()).or_insert(0);
        *n += 1;
        if *n > 1 {
            p.name = format!("{}#{}", p.name, *n - 1);
        }
    }
    Ok(asset)
}
