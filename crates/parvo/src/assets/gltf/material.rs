//! The Blinn-Phong material of a glTF material (docs/assets.md): base
//! colour, metallic-roughness (converted in [`super::pbr`]), normal,
//! occlusion and emissive textures as layers, each with its
//! KHR_texture_transform.

use super::loader::Loader;
use super::pbr::{shininess_of_roughness, specular_of, split_specular};
use crate::error::Result;
use crate::material::{AlphaMode, Channel, Material, TextureLayer, TextureMode, UvTransform};
use ::gltf as gl;
use glam::{Vec2, Vec3};

/// KHR_texture_transform as read: offset, rotation, scale, texCoord override.
type KhrTransform = (Vec2, f32, Vec2, Option<u32>);

/// A material's texture reference: the texture, the TEXCOORD set it reads
/// (KHR_texture_transform may override the info's) and its uv transform.
struct TextureRef<'a> {
    texture: gl::Texture<'a>,
    set: u32,
    uv: Option<UvTransform>,
}

impl<'a> TextureRef<'a> {
    fn new(texture: gl::Texture<'a>, tex_coord: u32, transform: Option<KhrTransform>) -> Self {
        TextureRef {
            texture,
            set: transform.and_then(|t| t.3).unwrap_or(tex_coord),
            uv: transform
                .map(|(offset, rotation, scale, _)| gltf_uv_transform(offset, rotation, scale)),
        }
    }

    /// A texture info's reference (base colour, metallic-roughness, emission).
    fn of_info(info: &gl::texture::Info<'a>) -> Self {
        TextureRef::new(info.texture(), info.tex_coord(), info_transform(info))
    }

    /// A normal or occlusion texture's reference, its transform read from
    /// the extension's raw JSON.
    fn of_value(texture: gl::Texture<'a>, tex_coord: u32, ext: Option<&gl::json::Value>) -> Self {
        TextureRef::new(texture, tex_coord, value_transform(ext))
    }
}

impl Loader<'_> {
    fn tex_coord_check(&mut self, set: u32, what: &str, mat: &str) {
        if set != 0 {
            self.warn(format!(
                "{}: {mat}.{what}: TEXCOORD_{set} is not supported; TEXCOORD_0 is used",
                self.path.display()
            ));
        }
    }

    /// A layer for `r` in `mode` with its KHR_texture_transform.
    fn layer(
        &mut self,
        r: &TextureRef,
        mode: TextureMode,
        linear: bool,
        coverage: Option<f32>,
        what: &str,
        mat: &str,
    ) -> Option<TextureLayer> {
        let t = self.texture(&r.texture, linear, coverage)?;
        let mut layer = TextureLayer::new(t, mode);
        if let Some(uv) = r.uv {
            layer.uv = uv;
        }
        self.tex_coord_check(r.set, what, mat);
        Some(layer)
    }

    /// The Blinn-Phong material of glTF material `m` (docs/assets.md).
    pub(super) fn material(&mut self, m: gl::Material) -> Result<usize> {
        if let Some(&k) = self.materials.get(&m.index()) {
            return Ok(k);
        }
        let Some(index) = m.index() else {
            let k = self.asset.materials.len();
            self.asset.materials.push(Material {
                m_amb: Vec3::splat(0.8),
                m_diff: Vec3::splat(0.8),
                m_spec: Vec3::ZERO,
                alpha_mode: AlphaMode::Opaque,
                // The glTF default material is single-sided.
                cull_backfaces: true,
                ..Material::default()
            });
            self.asset.material_names.push("default".into());
            self.materials.insert(None, k);
            return Ok(k);
        };
        let loc = format!("materials[{index}]");
        let pbr = m.pbr_metallic_roughness();
        let bc = pbr.base_color_factor();
        let base = Vec3::new(bc[0], bc[1], bc[2]);
        let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
        let roughness = pbr.roughness_factor().clamp(0.0, 1.0);
        let alpha_mode = match m.alpha_mode() {
            gl::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gl::material::AlphaMode::Mask => AlphaMode::Mask {
                cutoff: m.alpha_cutoff().unwrap_or(0.5).clamp(0.0, 1.0),
            },
            gl::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        let coverage = match alpha_mode {
            AlphaMode::Mask { cutoff } => Some(cutoff),
            _ => None,
        };
        let n = shininess_of_roughness(roughness);
        let (to_diffuse, spec) = split_specular(specular_of(base, metallic, n), n);
        let mut mat = Material {
            m_amb: base,
            m_diff: base * (1.0 - metallic) + to_diffuse,
            m_spec: spec,
            m_shi: n,
            m_emi: Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0),
            opacity: bc[3].clamp(0.0, 1.0),
            alpha_mode,
            double_sided: m.double_sided(),
            // glTF: a single-sided material's back faces are culled.
            cull_backfaces: !m.double_sided(),
            unlit: m.unlit(),
            ..Material::default()
        };
        if mat.unlit {
            mat.m_diff = base;
        }
        if let Some(info) = pbr.base_color_texture() {
            let r = TextureRef::of_info(&info);
            if let Some(l) = self.layer(
                &r,
                TextureMode::Diffuse,
                false,
                coverage,
                "baseColorTexture",
                &loc,
            ) {
                if alpha_mode != AlphaMode::Opaque && self.asset.textures[l.texture].has_alpha() {
                    let mut a = l.clone();
                    a.mode = TextureMode::Alpha;
                    a.channel = Channel::A;
                    mat.layers.push(l);
                    mat.layers.push(a);
                } else {
                    mat.layers.push(l);
                }
            }
        }
        if !mat.unlit {
            if let Some(info) = pbr.metallic_roughness_texture() {
                let r = TextureRef::of_info(&info);
                self.tex_coord_check(r.set, "metallicRoughnessTexture", &loc);
                if let Some(b) = self.bake_metallic_roughness(&r.texture, base, metallic, roughness)
                {
                    let uv = r.uv.unwrap_or_default();
                    mat.m_diff = base * (1.0 - b.mean_metallic) + b.mean_diffuse_share;
                    mat.m_spec = Vec3::ONE;
                    mat.m_shi = b.max_shininess;
                    let mut s = TextureLayer::new(b.specular, TextureMode::Specular);
                    s.uv = uv;
                    let mut h = TextureLayer::new(b.shininess, TextureMode::Shininess);
                    h.uv = uv;
                    h.channel = Channel::R;
                    mat.layers.push(s);
                    mat.layers.push(h);
                }
            }
            if let Some(nt) = m.normal_texture() {
                let ext = nt.extension_value("KHR_texture_transform");
                let r = TextureRef::of_value(nt.texture(), nt.tex_coord(), ext);
                let what = "normalTexture";
                if let Some(mut l) = self.layer(&r, TextureMode::Normal, true, None, what, &loc) {
                    l.factor = nt.scale();
                    mat.layers.push(l);
                }
            }
            if let Some(ot) = m.occlusion_texture() {
                let ext = ot.extension_value("KHR_texture_transform");
                let r = TextureRef::of_value(ot.texture(), ot.tex_coord(), ext);
                let what = "occlusionTexture";
                if let Some(mut l) = self.layer(&r, TextureMode::Occlusion, true, None, what, &loc)
                {
                    l.factor = ot.strength().clamp(0.0, 1.0);
                    l.channel = Channel::R;
                    mat.layers.push(l);
                }
            }
        }
        if let Some(info) = m.emissive_texture() {
            if mat.m_emi != Vec3::ZERO {
                let r = TextureRef::of_info(&info);
                let what = "emissiveTexture";
                if let Some(l) = self.layer(&r, TextureMode::Emission, false, None, what, &loc) {
                    mat.layers.push(l);
                }
            }
        }
        let k = self.asset.materials.len();
        self.asset.materials.push(mat);
        self.asset
            .material_names
            .push(m.name().map_or(loc, str::to_string));
        self.materials.insert(Some(index), k);
        Ok(k)
    }
}

/// KHR_texture_transform: `uv' = T(offset) · R(rotation) · S(scale) · uv`
/// with glTF's rotation matrix `[cos sin; −sin cos]`.
fn gltf_uv_transform(offset: Vec2, rotation: f32, scale: Vec2) -> UvTransform {
    let (s, c) = (rotation as f64).sin_cos();
    let (s, c) = (s as f32, c as f32);
    UvTransform {
        m: [c * scale.x, s * scale.y, -s * scale.x, c * scale.y],
        offset,
    }
}

fn info_transform(info: &gl::texture::Info) -> Option<KhrTransform> {
    info.texture_transform().map(|t| {
        (
            Vec2::from(t.offset()),
            t.rotation(),
            Vec2::from(t.scale()),
            t.tex_coord(),
        )
    })
}

/// KHR_texture_transform of normal and occlusion textures, from the raw JSON.
fn value_transform(v: Option<&gl::json::Value>) -> Option<KhrTransform> {
    let v = v?;
    let pair = |key: &str, default: f32| -> Vec2 {
        v.get(key)
            .and_then(|a| a.as_array())
            .filter(|a| a.len() == 2)
            .map_or(Vec2::splat(default), |a| {
                Vec2::new(
                    a[0].as_f64().unwrap_or(default as f64) as f32,
                    a[1].as_f64().unwrap_or(default as f64) as f32,
                )
            })
    };
    Some((
        pair("offset", 0.0),
        v.get("rotation").and_then(|r| r.as_f64()).unwrap_or(0.0) as f32,
        pair("scale", 1.0),
        v.get("texCoord").and_then(|t| t.as_u64()).map(|t| t as u32),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_transform_follows_the_khr_matrix() {
        // Rotation 90°: u' = v·sy, v' = −u·sx (then the offset).
        let t = gltf_uv_transform(
            Vec2::new(0.5, 0.0),
            std::f32::consts::FRAC_PI_2,
            Vec2::new(2.0, 3.0),
        );
        let c = t.apply(crate::sampler::TexCoord2D {
            u: 1.0,
            v: 1.0,
            ..Default::default()
        });
        assert!(
            (c.u - 3.5).abs() < 1e-6 && (c.v + 2.0).abs() < 1e-6,
            "{c:?}"
        );
    }
}
