//! MTL materials as Blinn-Phong materials (the rule of docs/assets.md):
//! colours, shininess and opacity mapped, each map loaded once as a texture
//! layer, and a default material for parts without a known `usemtl`.

use super::mtl::MtlMaterial;
use super::parse::ObjFile;
use crate::assets::asset::{Asset, AssetOptions};
use crate::assets::files::file_name;
use crate::assets::texture::{file_texture, texture_load_options};
use crate::material::{AlphaMode, Channel, Material, TextureLayer, TextureMode, UvTransform};
use crate::sampler::{Filter, Wrap};
use crate::texture::Texture;
use glam::{DVec3, Vec2, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The materials of the parts of `obj` (indices into `asset.materials`):
/// every material of the libraries, in order, then a default for parts
/// without a (known) material. Their textures, the files read and the
/// warnings go to `asset`.
pub(super) fn assign_materials(
    path: &Path,
    obj: &ObjFile,
    options: &AssetOptions,
    with_materials: bool,
    asset: &mut Asset,
) -> Vec<usize> {
    let mut mat_index: HashMap<String, usize> = HashMap::new();
    let mut textures = TextureLoader::default();
    let diag = bbox_diagonal(&obj.positions);
    for m in &obj.mtls {
        if mat_index.contains_key(&m.name) {
            continue;
        }
        let mat = material_of(m, diag, &mut textures, options, &mut asset.warnings);
        mat_index.insert(m.name.clone(), asset.materials.len());
        asset.materials.push(mat);
        asset.material_names.push(m.name.clone());
    }
    let mut default_material = None;
    let mut part_material = Vec::with_capacity(obj.parts.len());
    for (name, mat) in &obj.parts {
        let known = mat.as_ref().and_then(|m| mat_index.get(m)).copied();
        if let (Some(m), None, true) = (mat, known, with_materials) {
            asset.warnings.push(format!(
                "{}: part `{name}` uses material `{m}`, which no MTL library defines; it gets the default material",
                path.display()
            ));
        }
        part_material.push(known.unwrap_or_else(|| {
            *default_material.get_or_insert_with(|| {
                asset.materials.push(default_obj_material());
                asset.material_names.push("default".into());
                asset.materials.len() - 1
            })
        }));
    }
    asset.textures = textures.textures;
    asset.texture_names = textures.names;
    asset.input_files.extend(textures.files);
    asset.warnings.extend(textures.warnings);
    part_material
}

/// The diagonal of the box around `positions` (1 for an empty or flat
/// point set): the model's size, the unit of bump heights.
fn bbox_diagonal(positions: &[DVec3]) -> f64 {
    let lo = positions
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |a, &b| a.min(b));
    let hi = positions
        .iter()
        .fold(DVec3::splat(f64::NEG_INFINITY), |a, &b| a.max(b));
    let d = (hi - lo).length();
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1.0
    }
}

/// The material of faces without a known `usemtl`: MTL's defaults, a light
/// grey diffuse surface.
fn default_obj_material() -> Material {
    Material {
        m_amb: Vec3::splat(0.8),
        m_diff: Vec3::splat(0.8),
        m_spec: Vec3::ZERO,
        m_shi: 1.0,
        alpha_mode: AlphaMode::Opaque,
        double_sided: true,
        ..Material::default()
    }
}

/// Loads each (file, colour space, wrap) once.
#[derive(Default)]
struct TextureLoader {
    textures: Vec<Texture>,
    names: Vec<String>,
    files: Vec<PathBuf>,
    warnings: Vec<String>,
    index: HashMap<(PathBuf, bool, bool), Option<usize>>,
}

impl TextureLoader {
    /// The texture index, or `None` (with a warning) if it cannot be loaded.
    fn get(
        &mut self,
        file: &Path,
        linear: bool,
        clamp: bool,
        options: &AssetOptions,
        place: &str,
    ) -> Option<usize> {
        let key = (file.to_path_buf(), linear, clamp);
        if let Some(&k) = self.index.get(&key) {
            return k;
        }
        let result = if !file.is_file() {
            Err(format!("texture `{}` not found", file.display()))
        } else {
            self.files.push(file.to_path_buf());
            let opts = texture_load_options(linear, options.max_texture_bytes);
            let wrap = if clamp {
                Wrap::ClampToEdge
            } else {
                Wrap::Repeat
            };
            file_texture(file, &opts, [wrap; 2], Filter::Trilinear)
                .map_err(|e| format!("texture `{}` cannot be loaded: {e}", file.display()))
        };
        let out = match result {
            Ok(t) => {
                self.textures.push(t);
                self.names.push(file_name(file));
                Some(self.textures.len() - 1)
            }
            Err(msg) => {
                self.warnings
                    .push(format!("{place}: {msg}; the material renders without it"));
                None
            }
        };
        self.index.insert(key, out);
        out
    }
}

/// The MTL → Blinn-Phong rule of docs/assets.md.
fn material_of(
    m: &MtlMaterial,
    diag: f64,
    textures: &mut TextureLoader,
    options: &AssetOptions,
    warnings: &mut Vec<String>,
) -> Material {
    let kd = m.kd.unwrap_or(Vec3::splat(0.8));
    let mut mat = Material {
        m_amb: m.ka.unwrap_or(kd),
        m_diff: kd,
        m_spec: m.ks.unwrap_or(Vec3::ZERO),
        m_shi: m.ns.unwrap_or(0.0).max(0.0),
        m_emi: m.ke.unwrap_or(Vec3::ZERO),
        opacity: 1.0,
        alpha_mode: AlphaMode::Opaque,
        double_sided: true,
        ..Material::default()
    };
    // A Blinn exponent of 0 is no highlight but a constant Ks everywhere:
    // never what `Ns 0` means (Meshlab writes Ks 1, Ns 0).
    if mat.m_shi < 1.0 {
        mat.m_spec = Vec3::ZERO;
        mat.m_shi = 1.0;
    }
    // Opacity: `d` wins; `Tr` is a transparency (1 − d) except Tr = 1,
    // which exporters such as Meshlab write for opaque materials.
    let opacity = match (m.d, m.tr) {
        (Some(d), _) => d,
        (None, Some(tr)) if tr >= 1.0 => 1.0,
        (None, Some(tr)) => 1.0 - tr,
        (None, None) => 1.0,
    };
    if !(0.0..=1.0).contains(&opacity) {
        warnings.push(format!(
            "{}: material `{}`: opacity {opacity} clamped to [0, 1]",
            m.place, m.name
        ));
    }
    mat.opacity = opacity.clamp(0.0, 1.0);
    match m.illum {
        Some(0) => mat.unlit = true,
        Some(1) => mat.m_spec = Vec3::ZERO,
        _ => {}
    }
    let kd_file = m
        .maps
        .iter()
        .find(|x| x.mode == TextureMode::Diffuse)
        .map(|x| x.file.clone());
    for map in &m.maps {
        let mode = map.mode;
        // map_Ka equal to map_Kd is already covered by the diffuse layer
        // (which modulates ambient and diffuse).
        if mode == TextureMode::Occlusion && Some(&map.file) == kd_file.as_ref() {
            continue;
        }
        let linear = !matches!(
            mode,
            TextureMode::Diffuse | TextureMode::Specular | TextureMode::Emission
        );
        let file = m.dir.join(&map.file);
        let Some(t) = textures.get(&file, linear, map.clamp, options, &map.place) else {
            continue;
        };
        let mut layer = TextureLayer::new(t, mode);
        // OBJ's transform acts on the unflipped v: t = s·uv + o, v' = 1 − t_v.
        layer.uv = UvTransform::new(
            map.scale,
            Vec2::new(map.offset.x, 1.0 - map.scale.y - map.offset.y),
            0.0,
        );
        layer.channel = map.channel;
        match mode {
            TextureMode::Bump | TextureMode::Displacement => {
                // Heights in texture units scaled to 1% of the model's size, times -bm.
                layer.factor = map.bm * (0.01 * diag) as f32;
            }
            TextureMode::Normal => layer.factor = map.bm,
            TextureMode::Occlusion => {
                layer.channel = if map.channel == Channel::Auto {
                    Channel::Luminance
                } else {
                    map.channel
                };
            }
            TextureMode::Emission if mat.m_emi == Vec3::ZERO && m.ke.is_none() => {
                mat.m_emi = Vec3::ONE;
            }
            TextureMode::Alpha if mat.alpha_mode == AlphaMode::Opaque => {
                mat.alpha_mode = AlphaMode::Blend;
            }
            _ => {}
        }
        mat.layers.push(layer);
    }
    if mat.opacity < 1.0 {
        mat.alpha_mode = AlphaMode::Blend;
    }
    mat
}
