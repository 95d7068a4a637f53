//! Assets: models written by other tools, OBJ/MTL and glTF 2.0 (`.gltf`
//! with `.bin` files or data URIs, and `.glb`), loaded into meshes, the
//! Blinn-Phong [`Material`](crate::Material)s of the renderer and decoded textures. The
//! mapping rules (what `Tr` means, how metallic-roughness becomes a specular
//! colour and a shininess, how glTF lights become `kc`, `kl`, `kq`) are in
//! `docs/assets.md`.
//!
//! Problems that leave a usable model (a missing texture, an unknown MTL
//! statement, a point primitive) are collected in [`Asset::warnings`], each
//! naming the file and the place; everything else is an [`Error`] naming
//! the file and the line, or the glTF element (`meshes[0].primitives[1]`).
//!
//! [`asset`] holds the types every loader fills; [`obj`] and [`gltf`] are
//! the two loaders, over [`files`] (size-limited reads) and [`texture`]
//! (decoded images made textures); [`place`] puts a loaded asset in the
//! world, and [`stage`] frames it with cameras and a light rig (the staged
//! scene itself is built by the scene module).

mod asset;
mod files;
mod gltf;
mod obj;
mod place;
mod stage;
mod texture;

pub use asset::{Asset, AssetFormat, AssetOptions, AssetPart, UpAxis};
pub use stage::{light_rig, orbit_cameras, Orbit, StageOptions};

pub(crate) use files::file_name;
pub(crate) use obj::load_geometry as load_obj_geometry;

use crate::error::{Error, Result};
use std::path::Path;

impl Asset {
    /// Loads an OBJ, glTF or GLB file (chosen by the extension).
    pub fn load(path: &Path, options: &AssetOptions) -> Result<Asset> {
        let format = AssetFormat::of(path).ok_or_else(|| {
            Error::Unsupported(format!(
                "{}: not a model file (expected .obj, .gltf or .glb)",
                path.display()
            ))
        })?;
        let mut asset = match format {
            AssetFormat::Obj => obj::load(path, options)?,
            AssetFormat::Gltf => gltf::load(path, options)?,
        };
        asset.path = path.to_path_buf();
        place::make_y_up(&mut asset, options.up);
        crate::material::ignore_unused_alpha(
            &mut asset.materials,
            &mut asset.textures,
            &mut asset.texture_names,
        )?;
        if asset.parts.iter().all(|p| p.mesh.indices.is_empty()) {
            // The warnings say why (points, lines, short primitives).
            let why = if asset.warnings.is_empty() {
                String::new()
            } else {
                format!("; {}", asset.warnings.join("; "))
            };
            return Err(Error::scene(
                path,
                None,
                format!("the model has no triangles (nothing to render){why}"),
            ));
        }
        for p in &asset.parts {
            p.mesh
                .validate()
                .map_err(|e| Error::scene(path, Some(p.name.clone()), e))?;
        }
        Ok(asset)
    }
}
