//! Scene materials: the Blinn-Phong coefficients, alpha mode, tessellation
//! and texture layers (each naming a texture, with its mode, uv transform
//! and sampler overrides), checked field by field.

use super::desc::{
    filter_of, fv2, fv3, wrap_of, AlphaModeName, ChannelName, GreenName, MaterialDesc, ModeName,
    SpaceName,
};
use super::resolver::Resolver;
use crate::error::{Error, Result};
use crate::material::{
    AlphaMode, Channel, GreenAxis, LengthSpace, Material, Tessellation, TextureLayer, TextureMode,
    UvTransform,
};
use crate::texture::Texture;
use std::collections::BTreeMap;

impl Resolver<'_> {
    /// The material `materials.{name}`; layers name textures of `tex_index`.
    pub(super) fn material(
        &self,
        name: &str,
        m: &MaterialDesc,
        at: usize,
        tex_index: &BTreeMap<String, usize>,
        textures: &[Texture],
    ) -> Result<Material> {
        let field = format!("materials.{name}");
        let d = Material::default();
        let m_diff = m.m_diff.as_ref().map_or(d.m_diff, fv3);
        let mut mat = Material {
            m_amb: m.m_amb.as_ref().map_or(m_diff, fv3),
            m_diff,
            m_spec: m.m_spec.as_ref().map_or(d.m_spec, fv3),
            m_shi: m.m_shi.map_or(d.m_shi, |v| v.0 as f32),
            m_emi: m.m_emi.as_ref().map_or(d.m_emi, fv3),
            opacity: m.opacity.map_or(1.0, |v| v.0 as f32),
            alpha_mode: match m.alpha_mode {
                Some(AlphaModeName::Opaque) => AlphaMode::Opaque,
                Some(AlphaModeName::Mask) => AlphaMode::Mask {
                    cutoff: m.alpha_cutoff.map_or(0.5, |v| v.0 as f32),
                },
                Some(AlphaModeName::Blend) | None if m.alpha_cutoff.is_some() => AlphaMode::Mask {
                    cutoff: m.alpha_cutoff.map_or(0.5, |v| v.0 as f32),
                },
                Some(AlphaModeName::Blend) | None => AlphaMode::Blend,
            },
            double_sided: m.double_sided,
            cull_backfaces: m.cull_backfaces,
            unlit: m.unlit,
            layers: Vec::new(),
            tessellation: Tessellation::default(),
        };
        if m.alpha_mode == Some(AlphaModeName::Blend) && m.alpha_cutoff.is_some() {
            return Err(self.err(
                Some(at),
                &format!("{field}.alpha_cutoff"),
                "a cutoff needs alpha_mode = \"mask\" (blend has none)",
            ));
        }
        if let AlphaMode::Mask { cutoff } = mat.alpha_mode {
            if !(0.0..=1.0).contains(&cutoff) {
                return Err(self.err(
                    Some(at),
                    &format!("{field}.alpha_cutoff"),
                    "expected 0 to 1",
                ));
            }
        }
        if let Some(t) = &m.tessellation {
            let max = self.limits.max_displaced_triangles;
            if t.edge_length.0 <= 0.0 {
                return Err(self.err(
                    Some(at),
                    &format!("{field}.tessellation.edge_length"),
                    "expected a length > 0",
                ));
            }
            if t.max_triangles == 0 || t.max_triangles > max as u64 {
                return Err(Error::Limits(format!(
                    "{}: {field}.tessellation.max_triangles = {}: expected 1 to {max} (SceneLimits::max_displaced_triangles)",
                    self.path.display(),
                    t.max_triangles
                )));
            }
            mat.tessellation = Tessellation {
                edge_length: t.edge_length.0 as f32,
                space: match t.space {
                    SpaceName::Screen => LengthSpace::Screen,
                    SpaceName::World => LengthSpace::World,
                },
                max_triangles: t.max_triangles as usize,
            };
        }
        if mat.m_shi < 0.0 {
            return Err(self.err(
                Some(at),
                &format!("{field}.m_shi"),
                "expected a shininess ≥ 0",
            ));
        }
        if !(0.0..=1.0).contains(&mat.opacity) {
            return Err(self.err(Some(at), &format!("{field}.opacity"), "expected 0 to 1"));
        }
        for (k, l) in m.layers.iter().enumerate() {
            let lf = format!("{field}.layers[{k}]");
            let ti = self.named_index(&lf, at, "texture", &l.texture, tex_index)?;
            let sampler = if l.filter.is_some() || l.wrap.is_some() {
                textures[ti].clone().sampler_mut().map(|s| {
                    let mut s = *s;
                    if let Some(f) = l.filter {
                        s.filter = filter_of(f);
                    }
                    if let Some(w) = l.wrap {
                        s.wrap_u = wrap_of(w);
                        s.wrap_v = wrap_of(w);
                    }
                    s
                })
            } else {
                None
            };
            let mode = match l.mode {
                ModeName::Replace => TextureMode::Replace,
                ModeName::Modulate => TextureMode::Modulate,
                ModeName::Diffuse => TextureMode::Diffuse,
                ModeName::Specular => TextureMode::Specular,
                ModeName::Shininess => TextureMode::Shininess,
                ModeName::Alpha => TextureMode::Alpha,
                ModeName::Bump => TextureMode::Bump,
                ModeName::Normal => TextureMode::Normal,
                ModeName::Displacement => TextureMode::Displacement,
                ModeName::Emission => TextureMode::Emission,
                ModeName::Occlusion => TextureMode::Occlusion,
            };
            mat.layers.push(TextureLayer {
                texture: ti,
                mode,
                uv: UvTransform::new(fv2(&l.scale), fv2(&l.offset), l.rotation.0 as f32),
                sampler,
                factor: l.factor.map_or(1.0, |v| v.0 as f32),
                channel: match l.channel {
                    ChannelName::Auto => Channel::Auto,
                    ChannelName::R => Channel::R,
                    ChannelName::G => Channel::G,
                    ChannelName::B => Channel::B,
                    ChannelName::A => Channel::A,
                    ChannelName::Luminance => Channel::Luminance,
                },
                green: match l.green {
                    GreenName::Gl => GreenAxis::Gl,
                    GreenName::Dx => GreenAxis::Dx,
                },
                midlevel: l.midlevel.0 as f32,
            });
        }
        Ok(mat)
    }
}
