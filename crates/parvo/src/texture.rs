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
