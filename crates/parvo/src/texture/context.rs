//! The lookup's value type: where a texture is evaluated, with the
//! derivatives that filtering needs (after pbrt's `TextureEvalContext`).

use crate::sampler::TexCoord2D;
use glam::Vec3;

/// Everything a texture lookup may need, with derivatives for filtering
/// (after pbrt's `TextureEvalContext`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TextureEvalContext {
    /// Point in the texture's 3D space (for solid textures).
    pub p: Vec3,
    /// dp/dx in that space, per pixel.
    pub dpdx: Vec3,
    /// dp/dy in that space, per pixel.
    pub dpdy: Vec3,
    /// Surface normal in that space (may be zero when unknown).
    pub n: Vec3,
    /// (u, v) after the layer's uv transform, with its screen derivatives.
    pub uv: TexCoord2D,
}

impl TextureEvalContext {
    /// The centre of texel (`i`, `j`) of an `n x n` image covering [0, 1]^2
    /// (the z = 0 slice for solid textures), with the texel as its
    /// footprint: what baking a procedural texture into an image evaluates.
    pub fn texel_centre(i: usize, j: usize, n: u32) -> TextureEvalContext {
        let d = 1.0 / n as f32;
        let (u, v) = ((i as f32 + 0.5) * d, (j as f32 + 0.5) * d);
        TextureEvalContext {
            p: Vec3::new(u, v, 0.0),
            dpdx: Vec3::new(d, 0.0, 0.0),
            dpdy: Vec3::new(0.0, d, 0.0),
            n: Vec3::Z,
            uv: TexCoord2D {
                u,
                v,
                dudx: d,
                dvdx: 0.0,
                dudy: 0.0,
                dvdy: d,
            },
        }
    }
}
