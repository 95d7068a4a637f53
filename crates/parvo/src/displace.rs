//! Displacement mapping: tessellation, then `f' = f + g n`.
// PLACEHOLDER: replaced by the full implementation (helper B).

use crate::error::Result;
use crate::geometry::Mesh;
use crate::material::Material;
use crate::texture::Texture;
use glam::DMat4;

/// The view, for screen-space edge lengths.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// `clip_from_world`.
    pub clip_from_world: DMat4,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// Tessellates `mesh` (world space) and displaces it by `material`'s
/// displacement layers.
pub fn displace(mesh: &Mesh, _material: &Material, _textures: &[Texture], _view: &View) -> Result<Mesh> {
    Ok(mesh.clone())
}
