//! What the renderer refuses before it starts: materials that ask for more
//! than the shading mode can do, and scenes built in code whose indices
//! point nowhere.

use crate::error::{Error, Result};
use crate::light::LightKind;
use crate::material::TextureMode;
use crate::scene::Scene;
use crate::shading::ShadingMode;

/// The texture modes a shading mode can honour (the lecture: with Gouraud
/// shading only the a-posteriori modulation works, unless the lighting terms
/// are interpolated separately; normal perturbation needs per-pixel lighting).
pub fn allowed_modes(shading: ShadingMode) -> &'static [TextureMode] {
    use TextureMode::*;
    match shading {
        ShadingMode::Gouraud => &[Replace, Modulate, Alpha, Displacement],
        ShadingMode::Flat | ShadingMode::GouraudSeparate => &[
            Replace,
            Modulate,
            Diffuse,
            Specular,
            Alpha,
            Emission,
            Occlusion,
            Displacement,
        ],
        ShadingMode::Phong => &TextureMode::ALL,
    }
}

/// Refuses materials that ask for more than the shading mode can do,
/// naming the material, the layer and the mode.
pub(super) fn check_shading_rules(scene: &Scene) -> Result<()> {
    let allowed = allowed_modes(scene.shading);
    for (mi, m) in scene.materials.iter().enumerate() {
        if m.unlit {
            continue;
        }
        for (li, l) in m.layers.iter().enumerate() {
            if allowed.contains(&l.mode) {
                continue;
            }
            let name = scene
                .material_names
                .get(mi)
                .cloned()
                .unwrap_or_else(|| format!("#{mi}"));
            let names: Vec<&str> = allowed.iter().map(|m| m.name()).collect();
            let why = match l.mode {
                TextureMode::Bump | TextureMode::Normal | TextureMode::Shininess => {
                    "needs per-pixel lighting"
                }
                _ => "needs the lighting terms interpolated separately",
            };
            let message = format!(
                "material `{name}`, layer {li} (mode `{}`) {why}; shading = \"{}\" allows only {} \
                 (use shading = \"{}\")",
                l.mode.name(),
                scene.shading.name(),
                names.join(", "),
                if matches!(
                    l.mode,
                    TextureMode::Bump | TextureMode::Normal | TextureMode::Shininess
                ) {
                    "phong"
                } else {
                    "gouraud-separate\" or \"phong"
                },
            );
            return Err(if scene.path.as_os_str().is_empty() {
                Error::Parameter(message)
            } else {
                Error::scene(&scene.path, Some("shading".into()), message)
            });
        }
    }
    Ok(())
}

/// Refuses scenes built in code whose indices point nowhere (files are
/// checked when loaded), so that rendering never panics.
pub(super) fn check_references(scene: &Scene) -> Result<()> {
    let nt = scene.textures.len();
    for (i, m) in scene.materials.iter().enumerate() {
        for l in &m.layers {
            if l.texture >= nt {
                return Err(Error::Parameter(format!(
                    "material {i}: layer texture {} of {nt}",
                    l.texture
                )));
            }
        }
    }
    for (i, l) in scene.lights.iter().enumerate() {
        if let Some(p) = &l.projector {
            if p.texture >= nt {
                return Err(Error::Parameter(format!(
                    "light {i}: projector texture {} of {nt}",
                    p.texture
                )));
            }
            if !matches!(l.kind, LightKind::Spot { .. }) {
                return Err(Error::Parameter(format!(
                    "light {i}: only spot lights can project a texture"
                )));
            }
        }
    }
    for o in &scene.objects {
        let mesh = &o.mesh;
        let n = mesh.positions.len();
        if o.material >= scene.materials.len() {
            return Err(Error::Parameter(format!(
                "object `{}`: material {} of {}",
                o.name,
                o.material,
                scene.materials.len()
            )));
        }
        if mesh.normals.len() != n || mesh.uvs.len() != n {
            return Err(Error::Parameter(format!(
                "object `{}`: {n} positions but {} normals and {} uvs",
                o.name,
                mesh.normals.len(),
                mesh.uvs.len()
            )));
        }
        if !mesh.tangents.is_empty() && mesh.tangents.len() != n {
            return Err(Error::Parameter(format!(
                "object `{}`: {n} positions but {} tangents",
                o.name,
                mesh.tangents.len()
            )));
        }
        if mesh.indices.iter().flatten().any(|&i| i as usize >= n) {
            return Err(Error::Parameter(format!(
                "object `{}`: a triangle index is out of range ({n} vertices)",
                o.name
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Checker, Material, Procedural, Texture, TextureLayer};

    #[test]
    fn allowed_modes_per_shading_mode() {
        use TextureMode::*;
        assert_eq!(
            allowed_modes(ShadingMode::Gouraud),
            [Replace, Modulate, Alpha, Displacement]
        );
        let separate = [
            Replace,
            Modulate,
            Diffuse,
            Specular,
            Alpha,
            Emission,
            Occlusion,
            Displacement,
        ];
        assert_eq!(allowed_modes(ShadingMode::Flat), separate);
        assert_eq!(allowed_modes(ShadingMode::GouraudSeparate), separate);
        assert_eq!(allowed_modes(ShadingMode::Phong), TextureMode::ALL);
    }

    /// A scene built in code with one checker texture and one material.
    fn scene(shading: ShadingMode, layer: TextureLayer) -> Scene {
        Scene {
            shading,
            textures: vec![Texture::Procedural(Procedural::Checker(Checker::default()))],
            materials: vec![Material {
                layers: vec![layer],
                ..Material::default()
            }],
            ..Scene::default()
        }
    }

    #[test]
    fn shading_rules_name_the_layer_and_the_way_out() {
        let bump = scene(
            ShadingMode::Gouraud,
            TextureLayer::new(0, TextureMode::Bump),
        );
        let err = check_shading_rules(&bump).unwrap_err().to_string();
        assert_eq!(
            err,
            "invalid parameter: material `#0`, layer 0 (mode `bump`) needs per-pixel \
             lighting; shading = \"gouraud\" allows only replace, modulate, alpha, \
             displacement (use shading = \"phong\")"
        );
        let diffuse = scene(
            ShadingMode::Gouraud,
            TextureLayer::new(0, TextureMode::Diffuse),
        );
        let err = check_shading_rules(&diffuse).unwrap_err().to_string();
        assert!(
            err.ends_with("(use shading = \"gouraud-separate\" or \"phong\")"),
            "{err}"
        );
        assert!(check_shading_rules(&scene(
            ShadingMode::GouraudSeparate,
            TextureLayer::new(0, TextureMode::Diffuse)
        ))
        .is_ok());
        // Unlit materials are not lit, so any layer goes.
        let mut unlit = bump;
        unlit.materials[0].unlit = true;
        assert!(check_shading_rules(&unlit).is_ok());
    }

    #[test]
    fn references_out_of_range_are_refused() {
        let ok = scene(
            ShadingMode::Phong,
            TextureLayer::new(0, TextureMode::Modulate),
        );
        assert!(check_references(&ok).is_ok());
        let bad = scene(
            ShadingMode::Phong,
            TextureLayer::new(1, TextureMode::Modulate),
        );
        assert_eq!(
            check_references(&bad).unwrap_err().to_string(),
            "invalid parameter: material 0: layer texture 1 of 1"
        );
    }
}
