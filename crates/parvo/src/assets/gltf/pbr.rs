//! Metallic-roughness to Blinn-Phong: the shininess of a roughness, the
//! specular colour of a base colour and a metalness, and the bake of a
//! metallic-roughness texture into specular and shininess textures.

use super::loader::Loader;
use crate::assets::texture::image_texture;
use crate::color::ColorSpace;
use crate::image::{Image, TexelData};
use ::gltf as gl;
use glam::Vec3;

/// Largest side of the textures baked from a metallic-roughness map.
const MAX_BAKE_SIDE: u32 = 1024;

/// Blinn-Phong exponent for a glTF roughness: `2/α² − 2` with `α = r²`
/// (the exponent whose lobe matches GGX's near the peak), within [0, 1024].
/// Roughness 1 gives 0, a constant lobe, as GGX's distribution is at α = 1.
pub(super) fn shininess_of_roughness(r: f32) -> f32 {
    let a = (r.clamp(0.0, 1.0) as f64).powi(2).max(1e-4);
    (2.0 / (a * a) - 2.0).clamp(0.0, 1024.0) as f32
}

/// The specular colour of a glTF surface for the lecture's Blinn-Phong term
/// `m_spec (n·h)^n` (no cosine factor; diffuse `m_diff (n·l)`, so a
/// physical BRDF `f` is `π f` here): Fresnel at normal incidence,
/// `F0 = mix(0.04, base, metallic)`, times `(n + 2) / 8`. That factor makes
/// the highlight's peak equal to GGX's: lit and seen head-on, GGX gives
/// `π F0 D G / 4 = F0 / (4 α²)` (D = 1 / (π α²), G = 1), and
/// `α² = 2 / (n + 2)` by [`shininess_of_roughness`]. A rough metal
/// (roughness 1, n = 0) has a quarter of its base colour as a flat
/// highlight: the earlier `(n + 8) / 8` (the energy normalisation of a lobe
/// with a cosine factor) made it 4.5 times brighter, white under the studio
/// rig. docs/assets.md shows the mapping.
pub(super) fn specular_of(base: Vec3, metallic: f32, n: f32) -> Vec3 {
    let m = metallic.clamp(0.0, 1.0);
    (Vec3::splat(0.04) * (1.0 - m) + base * m) * ((n + 2.0) / 8.0)
}

/// The share of a highlight of exponent `n` that goes to the diffuse term,
/// `exp(−n/4)`: all of it at `n = 0` (roughness 1), 77 % at `n = 1`
/// (roughness 0.9), 49 % at `n = 2.9` (0.8), 3.5 % at `n = 13` (0.6), none
/// to speak of for smoother surfaces (a slower decay, such as `1/(1 + n)`,
/// would give every smooth metal a diffuse glow of `F0/8`).
///
/// The lecture's specular term has no cosine factor, so a nearly flat lobe
/// (a rough metal) keeps its full value up to where `n·l` reaches 0 and
/// then stops: a hard crescent at every light's terminator, where GGX
/// (whose shadowing and `n·l` take it smoothly to 0) has none. Head-on a
/// flat lobe and a diffuse term of the same value are equal, so moving the
/// flat part into `m_diff` (which carries `n·l`) keeps the peak GGX's and
/// makes the terminator smooth. docs/assets.md shows both beside GGX.
pub(super) fn diffuse_share(n: f32) -> f32 {
    (-n.max(0.0) / 4.0).exp()
}

/// `(to the diffuse term, left in the specular term)` of the highlight
/// `spec` of exponent `n` ([`diffuse_share`]).
pub(super) fn split_specular(spec: Vec3, n: f32) -> (Vec3, Vec3) {
    let w = diffuse_share(n);
    (spec * w, spec * (1.0 - w))
}

/// The textures baked from a metallic-roughness map, and what the material
/// needs of them.
pub(super) struct Baked {
    pub(super) specular: usize,
    pub(super) shininess: usize,
    pub(super) mean_metallic: f32,
    /// The mean of the parts of the texels' highlights moved to the
    /// diffuse term ([`split_specular`]).
    pub(super) mean_diffuse_share: Vec3,
    pub(super) max_shininess: f32,
}

impl Loader<'_> {
    /// Bakes a metallic-roughness texture (roughness in G, metalness in B)
    /// into a specular-colour texture `specular_of(base, m, n)` and a
    /// shininess-scale texture `n / n_max` (linear float, at most
    /// [`MAX_BAKE_SIDE`] texels a side, sampled nearest).
    pub(super) fn bake_metallic_roughness(
        &mut self,
        tex: &gl::Texture,
        base: Vec3,
        metallic: f32,
        roughness: f32,
    ) -> Option<Baked> {
        let (wrap, filter) = Self::sampler_of(tex);
        let index = tex.source().index();
        let img = self.image(index, true)?;
        let (w0, h0) = (img.width(), img.height());
        let (w, h) = (w0.min(MAX_BAKE_SIDE), h0.min(MAX_BAKE_SIDE));
        let mut spec = Vec::with_capacity(w as usize * h as usize * 3);
        let mut shin = Vec::with_capacity(w as usize * h as usize);
        let mut metal_sum = 0.0f64;
        let mut share_sum = glam::DVec3::ZERO;
        for y in 0..h {
            let sy = (y as u64 * h0 as u64 / h as u64) as u32;
            for x in 0..w {
                let sx = (x as u64 * w0 as u64 / w as u64) as u32;
                let t = img.texel(sx, sy);
                let m = (metallic * t.z).clamp(0.0, 1.0);
                let n = shininess_of_roughness(roughness * t.y);
                let (to_diffuse, left) = split_specular(specular_of(base, m, n), n);
                spec.extend_from_slice(&left.to_array());
                share_sum += to_diffuse.as_dvec3();
                shin.push(n);
                metal_sum += m as f64;
            }
        }
        let n_max = shin.iter().fold(1.0f32, |a, &b| a.max(b));
        for s in &mut shin {
            *s /= n_max;
        }
        let spec_img = Image::new(w, h, 3, ColorSpace::Linear, TexelData::F32(spec)).ok()?;
        let shin_img = Image::new(w, h, 1, ColorSpace::Linear, TexelData::F32(shin)).ok()?;
        let name = format!("images[{index}]");
        let mut push = |img: Image, what: &str| -> Option<usize> {
            let t = image_texture(img, wrap, filter, None).ok()?;
            self.asset.textures.push(t);
            self.asset.texture_names.push(format!("{name} ({what})"));
            Some(self.asset.textures.len() - 1)
        };
        let specular = push(spec_img, "baked specular")?;
        let shininess = push(shin_img, "baked shininess")?;
        Some(Baked {
            specular,
            shininess,
            mean_metallic: (metal_sum / (w as f64 * h as f64)) as f32,
            mean_diffuse_share: (share_sum / (w as f64 * h as f64)).as_vec3(),
            max_shininess: n_max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_lobe_goes_to_the_diffuse_term() {
        assert_eq!(diffuse_share(0.0), 1.0);
        assert!((diffuse_share(4.0) - (-1.0f32).exp()).abs() < 1e-7);
        assert!(diffuse_share(30.0) < 1e-3);
        let (d, s) = split_specular(Vec3::new(0.25, 0.5, 1.0), 4.0);
        let w = (-1.0f32).exp();
        assert!((d - Vec3::new(0.25, 0.5, 1.0) * w).abs().max_element() < 1e-7);
        assert!((d + s - Vec3::new(0.25, 0.5, 1.0)).abs().max_element() < 1e-7);
    }

    #[test]
    fn roughness_and_metal_map_to_blinn_phong() {
        // r = 0.5: α = 0.25, n = 2/0.0625 − 2 = 30.
        assert_eq!(shininess_of_roughness(0.5), 30.0);
        assert_eq!(shininess_of_roughness(1.0), 0.0);
        assert_eq!(shininess_of_roughness(0.0), 1024.0);
        // Dielectric: 0.04 · (30 + 2)/8 = 0.16.
        let s = specular_of(Vec3::new(1.0, 0.0, 0.0), 0.0, 30.0);
        assert!((s - Vec3::splat(0.16)).abs().max_element() < 1e-6, "{s}");
        // Metal: the base colour times (6 + 2)/8 = 1.
        let s = specular_of(Vec3::new(1.0, 0.5, 0.0), 1.0, 6.0);
        assert!(
            (s - Vec3::new(1.0, 0.5, 0.0)).abs().max_element() < 1e-6,
            "{s}"
        );
    }

    /// GGX (Trowbridge-Reitz) with Smith's G, written out independently.
    fn ggx_radiance(f0: f64, alpha: f64, n_l: f64, n_v: f64, n_h: f64) -> f64 {
        let a2 = alpha * alpha;
        let d = a2 / (std::f64::consts::PI * (n_h * n_h * (a2 - 1.0) + 1.0).powi(2));
        let g1 = |c: f64| 2.0 * c / (c + (a2 + (1.0 - a2) * c * c).sqrt());
        let f = f0 * d * g1(n_l) * g1(n_v) / (4.0 * n_l * n_v);
        // Radiance for unit irradiance, in the lecture's units (× π).
        std::f64::consts::PI * f * n_l
    }

    #[test]
    fn the_highlight_peak_matches_ggx_head_on() {
        for r in [0.3f32, 0.5, 0.7, 0.9, 1.0] {
            let n = shininess_of_roughness(r);
            let alpha = (r as f64).powi(2);
            // Head-on n·l = n·h = 1: the diffuse share and the rest add up.
            let (d, s) = split_specular(specular_of(Vec3::ONE, 1.0, n), n);
            let ours = (d + s).x as f64;
            let ggx = ggx_radiance(1.0, alpha, 1.0, 1.0, 1.0);
            assert!(
                (ours - ggx).abs() < 1e-3 * ggx.max(1.0),
                "r {r}: {ours} vs GGX {ggx}"
            );
        }
        // Off the peak (light 30° off, viewer head-on) within a factor of 2
        // of GGX; near the terminator (80° and 87°) the flat part of a
        // rough lobe, moved to the diffuse term, fades with n·l as GGX
        // does, instead of staying at its peak value up to n·l = 0.
        let ours = |r: f32, deg: f64| {
            let (n_l, n_h) = (deg.to_radians().cos(), (deg / 2.0).to_radians().cos());
            let n = shininess_of_roughness(r);
            let (d, s) = split_specular(specular_of(Vec3::ONE, 1.0, n), n);
            let ggx = ggx_radiance(1.0, (r as f64).powi(2), n_l, 1.0, n_h);
            (d.x as f64 * n_l + s.x as f64 * n_h.powf(n as f64)) / ggx
        };
        for r in [0.6f32, 0.7, 0.8, 0.9, 1.0] {
            let q = ours(r, 30.0);
            assert!(q > 0.5 && q < 2.0, "r {r}, 30°: {q} times GGX");
        }
        for r in [0.9f32, 1.0] {
            for deg in [80.0, 87.0] {
                let q = ours(r, deg);
                assert!(q > 0.4 && q < 2.7, "r {r}, {deg}°: {q} times GGX");
            }
        }
        // The flat lobe alone (all of it in the specular term) would be
        // 10 times GGX's at 87° for roughness 1.
        let n_l = 87f64.to_radians().cos();
        let flat = specular_of(Vec3::ONE, 1.0, 0.0).x as f64;
        assert!(flat / ggx_radiance(1.0, 1.0, n_l, 1.0, 43.5f64.to_radians().cos()) > 9.0);
    }
}
