//! Scene objects with `file`: a model (OBJ, glTF, GLB) loaded as an asset,
//! its parts, materials, textures and lights added to the scene under the
//! object's transform.

use super::desc::{ObjectDesc, UpName};
use super::object::object_transform;
use super::resolved::{Object, Scene};
use super::resolver::Resolver;
use crate::assets::{file_name, Asset, AssetOptions, UpAxis};
use crate::error::{Error, Result};
use std::collections::BTreeMap;

impl Resolver<'_> {
    /// An object with `file`: the asset's parts become objects placed by
    /// the object's transform, its materials and textures are appended to
    /// the scene's (unless `material` replaces them all), its lights too.
    pub(super) fn asset_object(
        &self,
        k: usize,
        o: &ObjectDesc,
        at: usize,
        mat_index: &BTreeMap<String, usize>,
        scene: &mut Scene,
    ) -> Result<()> {
        let field = format!("objects[{k}]");
        self.check_one_shape(&field, at, o)?;
        let file = o.file.as_deref().expect("called for file objects");
        let override_material = match &o.material {
            Some(m) => Some(self.named_index(&field, at, "material", m, mat_index)?),
            None => None,
        };
        let path = self.base.join(file);
        let options = AssetOptions {
            max_texture_bytes: self.limits.max_texture_bytes,
            up: match o.up {
                Some(UpName::Z) => UpAxis::Z,
                Some(UpName::Y) | None => UpAxis::Y,
            },
            ..AssetOptions::default()
        };
        let asset = Asset::load(&path, &options).map_err(|e| match e {
            Error::Limits(m) => Error::Limits(format!("{field}.file: {m}")),
            e => self.err(
                Some(at),
                &format!("{field}.file"),
                format!("cannot load model `{}`: {e}", path.display()),
            ),
        })?;
        scene.input_files.extend(asset.input_files.iter().cloned());
        scene.warnings.extend(asset.warnings.iter().cloned());
        let name = o.name.clone().unwrap_or_else(|| field.clone());
        let tex_base = scene.textures.len();
        let mat_base = scene.materials.len();
        if override_material.is_none() {
            let stem = file_name(&path);
            for (t, n) in asset.textures.iter().zip(&asset.texture_names) {
                scene.textures.push(t.clone());
                scene.texture_names.push(format!("{name}/{stem}/{n}"));
            }
            for (m, n) in asset.materials.iter().zip(&asset.material_names) {
                let mut m = m.clone();
                for l in &mut m.layers {
                    l.texture += tex_base;
                }
                scene.materials.push(m);
                scene.material_names.push(format!("{name}/{stem}/{n}"));
            }
        }
        let transform = object_transform(o);
        let m = transform.world_from_object();
        for (part, mesh, material) in asset.place(&m) {
            scene.objects.push(Object {
                name: format!("{name}/{part}"),
                mesh,
                material: override_material.unwrap_or(mat_base + material),
            });
        }
        scene
            .lights
            .extend(asset.lights.iter().map(|l| l.transformed(&m)));
        Ok(())
    }
}
