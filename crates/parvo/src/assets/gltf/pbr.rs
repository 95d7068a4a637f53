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
/// (the exponent whose lobe matches GGX's near the peak), within [1, 1024].
pub(super) fn shininess_of_roughness(r: f32) -> f32 {
    let a = (r.clamp(0.0, 1.0) as f64).powi(2).max(1e-4);
    (2.0 / (a * a) - 2.0).clamp(1.0, 1024.0) as f32
}

/// The specular colour of a glTF surface: Fresnel at normal incidence,
/// `F0 = mix(0.04, base, metallic)`, times the Blinn-Phong normalisation
/// relative to the lecture's unnormalised diffuse term, `(n + 8) / 8`.
pub(super) fn specular_of(base: Vec3, metallic: f32, n: f32) -> Vec3 {
    let m = metallic.clamp(0.0, 1.0);
    (Vec3::splat(0.04) * (1.0 - m) + base * m) * ((n + 8.0) / 8.0)
}

/// The textures baked from a metallic-roughness map, and what the material
/// needs of them.
pub(super) struct Baked {
    pub(super) specular: usize,
    pub(super) shininess: usize,
    pub(super) mean_metallic: f32,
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
        for y in 0..h {
            let sy = (y as u64 * h0 as u64 / h as u64) as u32;
            for x in 0..w {
                let sx = (x as u64 * w0 as u64 / w as u64) as u32;
                let t = img.texel(sx, sy);
                let m = (metallic * t.z).clamp(0.0, 1.0);
                let n = shininess_of_roughness(roughness * t.y);
                spec.extend_from_slice(&specular_of(base, m, n).to_array());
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
            max_shininess: n_max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roughness_and_metal_map_to_blinn_phong() {
        // r = 0.5: α = 0.25, n = 2/0.0625 − 2 = 30.
        assert_eq!(shininess_of_roughness(0.5), 30.0);
        assert_eq!(shininess_of_roughness(1.0), 1.0);
        assert_eq!(shininess_of_roughness(0.0), 1024.0);
        // Dielectric: 0.04 · (30 + 8)/8 = 0.19.
        let s = specular_of(Vec3::new(1.0, 0.0, 0.0), 0.0, 30.0);
        assert!((s - Vec3::splat(0.19)).abs().max_element() < 1e-6, "{s}");
        // Metal: the base colour.
        let s = specular_of(Vec3::new(1.0, 0.5, 0.0), 1.0, 8.0);
        assert!(
            (s - Vec3::new(2.0, 1.0, 0.0)).abs().max_element() < 1e-6,
            "{s}"
        );
    }
}
