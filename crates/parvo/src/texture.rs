//! Textures as the shader sees them: an image pyramid with its sampler, or a
//! procedural function, evaluated with the lookup's footprint.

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

/// A texture of the scene: an image pyramid with its sampler, or a
/// procedural pattern.
#[derive(Clone, Debug)]
pub enum Texture {
    /// A decoded image and its mip levels, sampled with `sampler`.
    Image {
        /// The pyramid (shared between scenes and layers).
        pyramid: std::sync::Arc<crate::mipmap::MipPyramid>,
        /// The texture's default sampler (layers may override it).
        sampler: crate::sampler::Sampler,
    },
    /// A procedural pattern, filtered by the lookup's footprint.
    Procedural(crate::procedural::Procedural),
}

impl Texture {
    /// Evaluates the texture at `ctx` with `sampler` (for image textures;
    /// `None` = the texture's own). Linear RGBA, premultiplied alpha.
    pub fn eval(
        &self,
        sampler: Option<&crate::sampler::Sampler>,
        ctx: &TextureEvalContext,
    ) -> glam::Vec4 {
        match self {
            Texture::Image {
                pyramid,
                sampler: own,
            } => sampler.unwrap_or(own).sample(pyramid, ctx.uv),
            Texture::Procedural(p) => p.eval(ctx),
        }
    }

    /// Whether lookups need the full [`TextureEvalContext`] (position,
    /// normal) rather than only the texture coordinates.
    pub fn needs_context(&self) -> bool {
        matches!(self, Texture::Procedural(_))
    }

    /// Whether texels carry an alpha channel (2 or 4 channel images).
    pub fn has_alpha(&self) -> bool {
        match self {
            Texture::Image { pyramid, .. } => pyramid.base().channels() % 2 == 0,
            Texture::Procedural(_) => false,
        }
    }

    /// The image sampler, if this is an image texture.
    pub fn sampler_mut(&mut self) -> Option<&mut crate::sampler::Sampler> {
        match self {
            Texture::Image { sampler, .. } => Some(sampler),
            Texture::Procedural(_) => None,
        }
    }
}
