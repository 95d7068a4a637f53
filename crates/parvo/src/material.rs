//! Materials of the extended Blinn-Phong model and their texture layers
//! (the lecture's "Möglichkeiten der Beeinflussung der Beleuchtungsrechnung").

use crate::sampler::Sampler;
use glam::{Vec2, Vec3};

/// How a texture layer's colour `c_tex` enters the lighting computation
/// (numbered as in the lecture).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TextureMode {
    /// 1. Replace the object colour: `c_out = c_tex`, no lighting.
    Replace,
    /// 2. A-posteriori scaling of the lit colour: `c_out = i_tot ⊗ c_tex`.
    Modulate,
    /// 3. Modulate the surface colour: `m_amb ⊗= c_tex`, `m_diff ⊗= c_tex`;
    ///    specular and emission are untouched.
    Diffuse,
}

impl TextureMode {
    /// All modes.
    pub const ALL: [TextureMode; 3] = [
        TextureMode::Replace,
        TextureMode::Modulate,
        TextureMode::Diffuse,
    ];

    /// The mode's name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            TextureMode::Replace => "replace",
            TextureMode::Modulate => "modulate",
            TextureMode::Diffuse => "diffuse",
        }
    }

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<TextureMode> {
        TextureMode::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// An affine map of texture coordinates: `uv' = R(rotation) (scale ⊗ uv) + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Row-major 2x2 linear part `[a, b, c, d]`: u' = a u + b v, v' = c u + d v.
    pub m: [f32; 4],
    /// Translation.
    pub offset: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform {
            m: [1.0, 0.0, 0.0, 1.0],
            offset: Vec2::ZERO,
        }
    }
}

impl UvTransform {
    /// Scale first, then rotate counter-clockwise by `rotation_deg`, then offset.
    pub fn new(scale: Vec2, offset: Vec2, rotation_deg: f32) -> UvTransform {
        let (s, c) = (rotation_deg as f64).to_radians().sin_cos();
        let (s, c) = (s as f32, c as f32);
        UvTransform {
            m: [c * scale.x, -s * scale.y, s * scale.x, c * scale.y],
            offset,
        }
    }

    /// Whether this is the identity.
    pub fn is_identity(&self) -> bool {
        *self == UvTransform::default()
    }
}

/// One texture applied to a material.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureLayer {
    /// Index into the scene's textures.
    pub texture: usize,
    /// How the texture enters the lighting.
    pub mode: TextureMode,
    /// Texture-coordinate transform.
    pub uv: UvTransform,
    /// Sampler replacing the texture's own (filter / wrap overrides).
    pub sampler: Option<Sampler>,
}

/// A Blinn-Phong material with its texture layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Ambient reflectance `m_amb`.
    pub m_amb: Vec3,
    /// Diffuse reflectance `m_diff`.
    pub m_diff: Vec3,
    /// Specular reflectance `m_spec`.
    pub m_spec: Vec3,
    /// Shininess `m_shi` (Blinn exponent).
    pub m_shi: f32,
    /// Emission `m_emi`.
    pub m_emi: Vec3,
    /// Opacity (1 = opaque). Carried for the transparency mode; not blended yet.
    pub opacity: f32,
    /// No lighting: the colour is the (texture-modulated) `m_diff`, or the
    /// texture itself in `replace` mode.
    pub unlit: bool,
    /// Texture layers, applied in order.
    pub layers: Vec<TextureLayer>,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            m_amb: Vec3::splat(0.8),
            m_diff: Vec3::splat(0.8),
            m_spec: Vec3::ZERO,
            m_shi: 1.0,
            m_emi: Vec3::ZERO,
            opacity: 1.0,
            unlit: false,
            layers: Vec::new(),
        }
    }
}
