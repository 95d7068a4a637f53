//! Textures as the shader sees them: an image pyramid with its sampler, or a
//! procedural function, evaluated with the lookup's footprint.
//!
//! The lookup's value type, [`TextureEvalContext`], is the leaf `context`
//! that both this module and the [`procedural`] patterns import.

pub mod context;
pub mod procedural;

pub use context::TextureEvalContext;
use procedural::Procedural;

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
    Procedural(Procedural),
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
            Texture::Image { pyramid, .. } => pyramid.channels() % 2 == 0,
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
