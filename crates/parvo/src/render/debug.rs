//! False-colour views of the texture pipeline ([`DebugView`]): the mip
//! level and the footprint's anisotropy of the first image layer, texture
//! coordinates and shading normals, as linear colours that display as the
//! intended sRGB colours.

use crate::color::{heat_ramp, srgb8_to_linear, srgb_to_linear};
use crate::material::TextureLayer;
use crate::sampler::TexCoord2D;
use crate::texture::Texture;
use glam::Vec3;

/// False-colour views of the texture pipeline, instead of the shaded image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum DebugView {
    /// The shaded image.
    #[default]
    Off,
    /// The mip level the first image layer sampled, as a colour ramp.
    MipLevel,
    /// The footprint's anisotropy (probe count) of the first image layer.
    Anisotropy,
    /// Texture coordinates: (fract u, fract v, 0).
    Uv,
    /// The shading normal (after bump or normal mapping), `n/2 + 1/2`.
    Normals,
}

impl DebugView {
    /// All views.
    pub const ALL: [DebugView; 5] = [
        DebugView::Off,
        DebugView::MipLevel,
        DebugView::Anisotropy,
        DebugView::Uv,
        DebugView::Normals,
    ];

    /// The view's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DebugView::Off => "off",
            DebugView::MipLevel => "mip-level",
            DebugView::Anisotropy => "anisotropy",
            DebugView::Uv => "uv",
            DebugView::Normals => "normals",
        }
    }

    /// The view called `name`.
    pub fn from_name(name: &str) -> Option<DebugView> {
        DebugView::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// Linear colour that displays as sRGB colour `c`.
fn srgb_color(c: Vec3) -> Vec3 {
    Vec3::new(
        srgb_to_linear(c.x.clamp(0.0, 1.0)),
        srgb_to_linear(c.y.clamp(0.0, 1.0)),
        srgb_to_linear(c.z.clamp(0.0, 1.0)),
    )
}

/// The uv view: (fract u, fract v, 0).
pub(super) fn uv_color(c: TexCoord2D) -> Vec3 {
    Vec3::new(c.u.rem_euclid(1.0), c.v.rem_euclid(1.0), 0.0)
}

/// The normals view: `n/2 + 1/2` of the unit normal, as sRGB.
pub(super) fn normal_color(n: Vec3) -> Vec3 {
    let n = n.normalize_or_zero();
    srgb_color(n * 0.5 + Vec3::splat(0.5))
}

/// Colours of mip levels 0, 1, 2, ... in the mip-level view (sRGB).
const LEVEL_COLORS: [[f32; 3]; 8] = [
    [0.85, 0.85, 0.85],
    [0.20, 0.40, 0.95],
    [0.10, 0.75, 0.85],
    [0.20, 0.80, 0.25],
    [0.95, 0.85, 0.15],
    [0.95, 0.50, 0.10],
    [0.90, 0.15, 0.15],
    [0.70, 0.20, 0.80],
];

/// The mip-level or anisotropy view of `layer` (the material's first image
/// layer, if any) at `tc`; grey without an image layer.
pub(super) fn footprint_color(
    textures: &[Texture],
    layer: Option<&TextureLayer>,
    view: DebugView,
    tc: TexCoord2D,
) -> Vec3 {
    let Some(layer) = layer else {
        return srgb_color(Vec3::splat(0.35));
    };
    let Texture::Image { pyramid, sampler } = &textures[layer.texture] else {
        return srgb_color(Vec3::splat(0.35));
    };
    let sampler = layer.sampler.as_ref().unwrap_or(sampler);
    let tc = layer.uv.apply(tc);
    if view == DebugView::MipLevel {
        let (_, info) = sampler.sample_with_info(pyramid, tc);
        level_color(info.lod)
    } else {
        anisotropy_color(tc, pyramid.width() as f32, pyramid.height() as f32)
    }
}

/// The mip-level view's colour of level of detail `lod`: the level colours
/// blended linearly between integer levels, clamped to the last colour.
fn level_color(lod: f32) -> Vec3 {
    let lod = lod.clamp(0.0, (LEVEL_COLORS.len() - 1) as f32);
    let i = (lod as usize).min(LEVEL_COLORS.len() - 2);
    let f = lod - i as f32;
    let (a, c) = (Vec3::from(LEVEL_COLORS[i]), Vec3::from(LEVEL_COLORS[i + 1]));
    srgb_color(a + f * (c - a))
}

/// The anisotropy view's colour of footprint `tc` on a `wd x ht` texture:
/// the heat ramp over `log2(ratio) / 4` (ratios 1 to 16).
fn anisotropy_color(tc: TexCoord2D, wd: f32, ht: f32) -> Vec3 {
    // The footprint's axis ratio in texels: singular values of the
    // Jacobian [[du/dx, du/dy], [dv/dx, dv/dy]] scaled to texels.
    let (a, bb, c, d) = (tc.dudx * wd, tc.dudy * wd, tc.dvdx * ht, tc.dvdy * ht);
    let (p, q) = (a * a + bb * bb, c * c + d * d);
    let r = a * c + bb * d;
    let mean = 0.5 * (p + q);
    let disc = (0.25 * (p - q) * (p - q) + r * r).sqrt();
    let (l1, l2) = (mean + disc, (mean - disc).max(0.0));
    let ratio = if l2 > 0.0 { (l1 / l2).sqrt() } else { 64.0 };
    let t = (ratio.max(1.0).log2() / 4.0).clamp(0.0, 1.0);
    let [r8, g8, b8] = heat_ramp(t);
    Vec3::new(
        srgb8_to_linear(r8),
        srgb8_to_linear(g8),
        srgb8_to_linear(b8),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `srgb_to_linear` of the sRGB values below, from
    /// `((c + 0.055) / 1.055)^2.4` (and `c / 255` first for bytes).
    fn close(got: Vec3, want: [f32; 3]) {
        let d = (got - Vec3::from(want)).abs().max_element();
        assert!(d < 1e-6, "{got} vs {want:?}");
    }

    #[test]
    fn names_round_trip() {
        for v in DebugView::ALL {
            assert_eq!(DebugView::from_name(v.name()), Some(v));
        }
        assert_eq!(DebugView::from_name("mip"), None);
    }

    #[test]
    fn mip_level_colors() {
        // Level 0: sRGB 0.85 grey; below 0 clamps to it.
        close(level_color(0.0), [0.692_071_1; 3]);
        close(level_color(-1.0), [0.692_071_1; 3]);
        // Level 3: sRGB (0.20, 0.80, 0.25).
        close(level_color(3.0), [0.033_104_77, 0.603_827_3, 0.050_876_09]);
        // Half-way between levels 0 and 1: sRGB (0.525, 0.625, 0.9).
        close(level_color(0.5), [0.237_914_7, 0.348_510_2, 0.787_412_3]);
        // Beyond the last colour: level 7, sRGB (0.70, 0.20, 0.80).
        close(level_color(9.0), [0.447_988_4, 0.033_104_77, 0.603_827_3]);
    }

    #[test]
    fn anisotropy_colors() {
        let tc = |dudx: f32, dvdy: f32| TexCoord2D {
            u: 0.5,
            v: 0.5,
            dudx,
            dvdx: 0.0,
            dudy: 0.0,
            dvdy,
        };
        // Ratio 1: the ramp's start, bytes (0, 0, 4).
        close(
            anisotropy_color(tc(1.0 / 256.0, 1.0 / 256.0), 256.0, 256.0),
            [0.0, 0.0, 0.001_214_108],
        );
        // 4 x 1 texels: ratio 4, t = 1/2, bytes (186, 54, 85).
        close(
            anisotropy_color(tc(4.0 / 256.0, 1.0 / 256.0), 256.0, 256.0),
            [0.491_020_85, 0.036_889_45, 0.090_841_71],
        );
        // A degenerate footprint counts as ratio 64: the ramp's end, bytes
        // (252, 255, 164).
        close(
            anisotropy_color(tc(0.0, 0.0), 256.0, 256.0),
            [0.973_445_3, 1.0, 0.371_237_7],
        );
    }

    #[test]
    fn uv_and_normal_colors() {
        let c = TexCoord2D {
            u: 1.25,
            v: -0.25,
            ..TexCoord2D::default()
        };
        assert_eq!(uv_color(c), Vec3::new(0.25, 0.75, 0.0));
        // (0, 0, 2) -> unit +z -> sRGB (0.5, 0.5, 1).
        close(
            normal_color(Vec3::new(0.0, 0.0, 2.0)),
            [0.214_041_14, 0.214_041_14, 1.0],
        );
        close(
            footprint_color(&[], None, DebugView::MipLevel, c),
            [0.100_481_51; 3],
        );
    }
}
