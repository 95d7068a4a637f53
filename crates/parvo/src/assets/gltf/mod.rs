//! glTF 2.0: `.gltf` (JSON with `.bin` files or data URIs) and `.glb`.
//!
//! The `gltf` crate parses and validates the JSON; the GLB container,
//! buffers, data URIs, accessors and images are read here, so every length
//! and offset is checked against the data actually present (a truncated or
//! lying file is an error naming the element, never a panic) and images are
//! decoded by parvo's own loader. The material rule is in docs/assets.md.
//!
//! The files follow the load: [`buffers`] (the GLB container, buffers and
//! data URIs), [`nodes`] (the node hierarchy), [`mesh`] (primitives) over
//! [`accessor`] (typed, strided, sparse data), [`material`] (the
//! Blinn-Phong material of a glTF material) with [`pbr`] (the
//! metallic-roughness conversion) and [`texture`] (images and samplers),
//! [`camera`] and [`light`] (KHR_lights_punctual); [`loader`] holds the
//! state they share.

mod accessor;
mod buffers;
mod camera;
mod light;
mod loader;
mod material;
mod mesh;
mod nodes;
mod pbr;
mod texture;

use super::asset::{Asset, AssetOptions};
use super::files::read_file;
use crate::error::{Error, Result};
use ::gltf as gl;
use buffers::split_glb;
use loader::Loader;
use std::path::Path;

/// Extensions whose meaning parvo implements (or, for quantization, whose
/// accessor types it reads).
const SUPPORTED: [&str; 5] = [
    "KHR_texture_transform",
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_mesh_quantization",
];

pub(super) fn load(path: &Path, options: &AssetOptions) -> Result<Asset> {
    let bytes = read_file(path, options.max_file_bytes)?;
    let (json, blob) = if bytes.starts_with(b"glTF") {
        split_glb(path, &bytes)?
    } else {
        (&bytes[..], None)
    };
    let invalid = |e: gl::Error| match e {
        gl::Error::Validation(errs) => {
            let list: Vec<String> = errs
                .iter()
                .take(4)
                .map(|(p, e)| format!("{}: {e}", p.as_str()))
                .collect();
            Error::scene(path, None, format!("invalid glTF: {}", list.join("; ")))
        }
        other => Error::scene(path, None, format!("invalid glTF: {other}")),
    };
    let unchecked = gl::Gltf::from_slice_without_validation(json).map_err(invalid)?;
    for e in unchecked.extensions_required() {
        if !SUPPORTED.contains(&e) {
            return Err(Error::Unsupported(format!(
                "{}: the model requires the glTF extension `{e}`, which parvo does not implement",
                path.display()
            )));
        }
    }
    // gltf-json's own validation indexes accessors without checking them:
    // refuse dangling accessor references first.
    let root = unchecked.document.into_json();
    let n_acc = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let dangling = prim
                .attributes
                .values()
                .map(|a| a.value())
                .chain(prim.indices.map(|i| i.value()))
                .find(|&i| i >= n_acc);
            if let Some(i) = dangling {
                return Err(Error::scene(
                    path,
                    Some(format!("meshes[{m}].primitives[{p}]")),
                    format!("accessor {i} does not exist ({n_acc} accessors)"),
                ));
            }
        }
    }
    let document = gl::Document::from_json(root).map_err(invalid)?;
    let doc = &document;
    let mut loader = Loader::new(path, options, doc);
    for e in doc.extensions_used() {
        if !SUPPORTED.contains(&e) {
            loader.warn(format!(
                "{}: extension `{e}` is not implemented; the model renders without it",
                path.display()
            ));
        }
    }
    loader.read_buffers(blob)?;
    loader.nodes()?;
    if doc.skins().next().is_some() || doc.animations().next().is_some() {
        loader.warn(format!(
            "{}: skins and animations are ignored; meshes are drawn in their rest pose",
            path.display()
        ));
    }
    Ok(loader.asset)
}
