//! The material plan: what the shader needs of each material, decided once
//! per render — which texture layers are looked up per sample and which
//! target each drives (replace, modulate, diffuse, specular, shininess,
//! alpha, emission, occlusion, bump and normal perturbation), and how their
//! texels are read (channel, straightened or plain colour).

use super::debug::DebugView;
use crate::light::Exponent;
use crate::material::{AlphaMode, Channel, Material, TextureMode};
use crate::texture::Texture;

/// What the shader needs of a material, decided once per render.
///
/// Layers of one target combine in order by multiplication, each blended
/// towards the texture by its factor: `x ⊗= mix(1, t, factor)`.
pub(super) struct MaterialPlan {
    pub(super) m: Material,
    pub(super) shininess: Exponent,
    /// Layers looked up once per sample (index into `m.layers`).
    pub(super) sampled: Vec<usize>,
    /// The last `replace` layer: lighting is skipped.
    pub(super) replace: Option<usize>,
    /// `modulate` layers after the last replace (or all, without one).
    pub(super) modulate: Vec<usize>,
    pub(super) diffuse: Vec<usize>,
    pub(super) specular: Vec<usize>,
    pub(super) shininess_maps: Vec<usize>,
    pub(super) alpha: Vec<usize>,
    pub(super) emission: Vec<usize>,
    pub(super) occlusion: Vec<usize>,
    /// Normal perturbations (bump and normal layers), in order.
    pub(super) perturb: Vec<usize>,
    pub(super) has_bump: bool,
    pub(super) has_normal_map: bool,
    pub(super) displace: bool,
    /// Per layer: the channel scalar targets read.
    pub(super) channels: Vec<Channel>,
    /// Per layer: colour from premultiplied texels (divide by alpha).
    pub(super) straight: Vec<bool>,
    /// Per layer: the texel's colour is used as it is (not straightened,
    /// factor 1).
    pub(super) plain: Vec<bool>,
    /// Whether lookups need world positions (procedural textures, bump on
    /// solid textures, projector lights).
    pub(super) needs_context: bool,
    /// Composited per sample in depth order (blend or mask), not in the
    /// opaque pass.
    pub(super) transparent: bool,
    /// Alpha test threshold (mask), if any.
    pub(super) cutoff: Option<f32>,
    /// The first image layer, for the mip-level and anisotropy views.
    pub(super) debug_layer: Option<usize>,
}

impl MaterialPlan {
    pub(super) fn new(m: &Material, textures: &[Texture], projectors: bool) -> MaterialPlan {
        let of = |mode: TextureMode| -> Vec<usize> {
            (0..m.layers.len())
                .filter(|&i| m.layers[i].mode == mode)
                .collect()
        };
        let replace = m
            .layers
            .iter()
            .rposition(|l| l.mode == TextureMode::Replace);
        let start = replace.map_or(0, |r| r + 1);
        let modulate: Vec<usize> = (start..m.layers.len())
            .filter(|&i| m.layers[i].mode == TextureMode::Modulate)
            .collect();
        let lit = replace.is_none();
        let keep = |v: Vec<usize>| if lit { v } else { Vec::new() };
        let diffuse = keep(of(TextureMode::Diffuse));
        let specular = keep(of(TextureMode::Specular));
        let shininess_maps = keep(of(TextureMode::Shininess));
        let emission = keep(of(TextureMode::Emission));
        let occlusion = keep(of(TextureMode::Occlusion));
        let perturb: Vec<usize> = keep(
            (0..m.layers.len())
                .filter(|&i| matches!(m.layers[i].mode, TextureMode::Bump | TextureMode::Normal))
                .collect(),
        );
        let (cutoff, alpha, transparent) = match m.alpha_mode {
            AlphaMode::Opaque => (None, Vec::new(), false),
            AlphaMode::Mask { cutoff } => (Some(cutoff), of(TextureMode::Alpha), true),
            AlphaMode::Blend => {
                let alpha = of(TextureMode::Alpha);
                let t = m.opacity < 1.0 || !alpha.is_empty();
                (None, alpha, t)
            }
        };
        let mut sampled: Vec<usize> = replace
            .into_iter()
            .chain(modulate.iter().copied())
            .chain(diffuse.iter().copied())
            .chain(specular.iter().copied())
            .chain(shininess_maps.iter().copied())
            .chain(alpha.iter().copied())
            .chain(emission.iter().copied())
            .chain(occlusion.iter().copied())
            .chain(
                perturb
                    .iter()
                    .copied()
                    .filter(|&i| m.layers[i].mode == TextureMode::Normal),
            )
            .collect();
        sampled.sort_unstable();
        let has_bump = perturb
            .iter()
            .any(|&i| m.layers[i].mode == TextureMode::Bump);
        let has_normal_map = perturb
            .iter()
            .any(|&i| m.layers[i].mode == TextureMode::Normal);
        let needs_context = projectors
            || sampled
                .iter()
                .chain(perturb.iter())
                .any(|&i| textures[m.layers[i].texture].needs_context());
        let channels = m
            .layers
            .iter()
            .map(|l| l.channel.resolve(l.mode, textures[l.texture].has_alpha()))
            .collect();
        let straight: Vec<bool> = m
            .layers
            .iter()
            .map(|l| !l.mode.is_scalar() && textures[l.texture].has_alpha())
            .collect();
        let plain = m
            .layers
            .iter()
            .zip(&straight)
            .map(|(l, &st)| !st && l.factor == 1.0)
            .collect();
        let debug_layer = sampled
            .iter()
            .chain(perturb.iter())
            .copied()
            .find(|&i| matches!(textures[m.layers[i].texture], Texture::Image { .. }));
        MaterialPlan {
            m: m.clone(),
            shininess: Exponent::new(m.m_shi),
            sampled,
            replace,
            modulate,
            diffuse,
            specular,
            shininess_maps,
            alpha,
            emission,
            occlusion,
            perturb,
            has_bump,
            has_normal_map,
            displace: m.has_layer(TextureMode::Displacement),
            channels,
            straight,
            plain,
            needs_context,
            transparent,
            cutoff,
            debug_layer,
        }
    }

    /// Whether samples need (u, v) and its derivatives.
    pub(super) fn needs_uv(&self, debug: DebugView) -> bool {
        !self.sampled.is_empty() || !self.perturb.is_empty() || debug != DebugView::Off
    }
}

/// Test textures: 0 is a procedural checker, 1 a 1x1 RGBA image.
#[cfg(test)]
pub(super) fn test_textures() -> Vec<Texture> {
    use crate::{Checker, ColorSpace, Image, MipPyramid, Procedural, Sampler, TexelData};
    let rgba = Image::new(1, 1, 4, ColorSpace::Linear, TexelData::U8(vec![255; 4])).unwrap();
    vec![
        Texture::Procedural(Procedural::Checker(Checker::default())),
        Texture::Image {
            pyramid: std::sync::Arc::new(MipPyramid::single(rgba)),
            sampler: Sampler::default(),
        },
    ]
}

/// A test material with default reflectances and a layer of texture `t`
/// in mode `mode` for every pair.
#[cfg(test)]
pub(super) fn test_material(layers: &[(usize, TextureMode)]) -> Material {
    Material {
        layers: layers
            .iter()
            .map(|&(t, mode)| crate::TextureLayer::new(t, mode))
            .collect(),
        ..Material::default()
    }
}

#[cfg(test)]
mod tests {
    use super::{test_material as material, test_textures as textures, *};

    #[test]
    fn untextured_needs_uv_only_for_debug_views() {
        let plan = MaterialPlan::new(&Material::default(), &textures(), false);
        assert!(plan.sampled.is_empty() && plan.perturb.is_empty());
        assert!(!plan.needs_uv(DebugView::Off));
        for view in [
            DebugView::MipLevel,
            DebugView::Anisotropy,
            DebugView::Uv,
            DebugView::Normals,
        ] {
            assert!(plan.needs_uv(view));
        }
        assert!(!plan.needs_context && !plan.transparent);
        assert_eq!(plan.debug_layer, None);
        // Projector lights need world positions even without layers.
        assert!(MaterialPlan::new(&Material::default(), &textures(), true).needs_context);
    }

    #[test]
    fn replace_drops_the_lighting_layers() {
        use TextureMode::*;
        let m = material(&[(0, Diffuse), (0, Replace), (0, Modulate), (0, Specular)]);
        let plan = MaterialPlan::new(&m, &textures(), false);
        assert_eq!(plan.replace, Some(1));
        assert_eq!(plan.modulate, [2]);
        assert!(plan.diffuse.is_empty() && plan.specular.is_empty());
        assert_eq!(plan.sampled, [1, 2]);
        assert!(plan.needs_uv(DebugView::Off));
        assert!(plan.needs_context, "the checker is procedural");
        assert_eq!(plan.debug_layer, None, "no image layer");
        assert_eq!(plan.plain, [true; 4]);
    }

    #[test]
    fn layer_targets_channels_and_coverage() {
        use TextureMode::*;
        let mut m = material(&[(1, Modulate), (0, Bump), (1, Normal), (1, Alpha)]);
        m.alpha_mode = AlphaMode::Mask { cutoff: 0.5 };
        let plan = MaterialPlan::new(&m, &textures(), false);
        assert_eq!(plan.modulate, [0]);
        assert_eq!(plan.perturb, [1, 2]);
        assert!(plan.has_bump && plan.has_normal_map);
        // Bump heights are looked up by the bump pass, not per sample.
        assert_eq!(plan.sampled, [0, 2, 3]);
        assert_eq!(plan.alpha, [3]);
        assert!(plan.transparent);
        assert_eq!(plan.cutoff, Some(0.5));
        assert_eq!(
            plan.channels,
            [
                Channel::Luminance,
                Channel::Luminance,
                Channel::Luminance,
                Channel::A
            ]
        );
        // Colour layers of a texture with alpha are straightened.
        assert_eq!(plan.straight, [true, false, true, false]);
        assert_eq!(plan.plain, [false, true, false, true]);
        assert_eq!(plan.debug_layer, Some(0));
        assert!(plan.needs_context, "the bump layer's texture is procedural");
        assert!(!plan.displace);
    }

    #[test]
    fn opacity_and_alpha_modes() {
        let alpha = material(&[(1, TextureMode::Alpha)]);
        let opaque = Material {
            alpha_mode: AlphaMode::Opaque,
            ..alpha.clone()
        };
        let plan = MaterialPlan::new(&opaque, &textures(), false);
        assert!(!plan.transparent && plan.alpha.is_empty() && plan.sampled.is_empty());
        // Blend: transparent with an alpha layer or an opacity below 1.
        assert!(MaterialPlan::new(&alpha, &textures(), false).transparent);
        let half = Material {
            opacity: 0.5,
            ..Material::default()
        };
        assert!(MaterialPlan::new(&half, &textures(), false).transparent);
        assert!(!MaterialPlan::new(&Material::default(), &textures(), false).transparent);
    }
}
