//! Materials of the extended Blinn-Phong model and their texture layers
//! (the lecture's "Möglichkeiten der Beeinflussung der Beleuchtungsrechnung").

use crate::error::Result;
use crate::image::{Image, TexelData};
use crate::mipmap::{MipOptions, MipPyramid};
use crate::sampler::{Sampler, TexCoord2D};
use crate::texture::Texture;
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::sync::Arc;

/// What a texture layer drives (the lecture's "Möglichkeiten der
/// Beeinflussung der Beleuchtungsrechnung", numbered as there). Mode 7,
/// modulating a light source, belongs to the light: see
/// [`crate::Projector`].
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
    /// 4. Modulate the specular colour: `m_spec ⊗= c_tex`.
    Specular,
    /// 4b. A shininess map: `m_shi *= t` (scalar).
    Shininess,
    /// 5. Modulate the opacity: `opacity *= t` (scalar); cut-outs with
    ///    [`AlphaMode::Mask`], blended transparency with [`AlphaMode::Blend`].
    Alpha,
    /// 6a. Perturb the normal by a height field (Blinn 1978): the scalar
    ///     is a height, `factor` its scale in world units per texture unit.
    Bump,
    /// 6b. Perturb the normal by a tangent-space normal map (MikkTSpace
    ///     tangents); `factor` is glTF's normal scale.
    Normal,
    /// 8. Displace the geometry: `f' = f + factor (t − midlevel) n`.
    Displacement,
    /// Modulate the emission: `m_emi ⊗= c_tex` (emission maps, as in glTF).
    Emission,
    /// Modulate the ambient term only: `m_amb ⊗= t` (glTF occlusion).
    Occlusion,
}

impl TextureMode {
    /// All modes.
    pub const ALL: [TextureMode; 11] = [
        TextureMode::Replace,
        TextureMode::Modulate,
        TextureMode::Diffuse,
        TextureMode::Specular,
        TextureMode::Shininess,
        TextureMode::Alpha,
        TextureMode::Bump,
        TextureMode::Normal,
        TextureMode::Displacement,
        TextureMode::Emission,
        TextureMode::Occlusion,
    ];

    /// The mode's name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            TextureMode::Replace => "replace",
            TextureMode::Modulate => "modulate",
            TextureMode::Diffuse => "diffuse",
            TextureMode::Specular => "specular",
            TextureMode::Shininess => "shininess",
            TextureMode::Alpha => "alpha",
            TextureMode::Bump => "bump",
            TextureMode::Normal => "normal",
            TextureMode::Displacement => "displacement",
            TextureMode::Emission => "emission",
            TextureMode::Occlusion => "occlusion",
        }
    }

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<TextureMode> {
        TextureMode::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether the layer's value is one number (picked by [`Channel`])
    /// rather than a colour.
    pub fn is_scalar(self) -> bool {
        matches!(
            self,
            TextureMode::Shininess
                | TextureMode::Alpha
                | TextureMode::Bump
                | TextureMode::Displacement
                | TextureMode::Occlusion
        )
    }
}

/// Which number of a texel a scalar layer uses. Texels are linear RGBA
/// with premultiplied alpha, as the sampler returns them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Channel {
    /// Alpha for `alpha` layers on textures with an alpha channel,
    /// otherwise the luminance.
    #[default]
    Auto,
    /// Red.
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// Alpha.
    A,
    /// Rec. 709 luminance `0.2126 r + 0.7152 g + 0.0722 b`.
    Luminance,
}

impl Channel {
    /// The channel's name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Auto => "auto",
            Channel::R => "r",
            Channel::G => "g",
            Channel::B => "b",
            Channel::A => "a",
            Channel::Luminance => "luminance",
        }
    }

    /// The number this channel picks from texel `c`; [`Channel::Auto`]
    /// counts as luminance (resolve it first with [`Channel::resolve`]).
    #[inline]
    pub fn pick(self, c: glam::Vec4) -> f32 {
        match self {
            Channel::R => c.x,
            Channel::G => c.y,
            Channel::B => c.z,
            Channel::A => c.w,
            Channel::Auto | Channel::Luminance => 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z,
        }
    }

    /// [`Channel::Auto`] made concrete for `mode` on a texture that has
    /// (`has_alpha`) or lacks an alpha channel.
    pub fn resolve(self, mode: TextureMode, has_alpha: bool) -> Channel {
        match self {
            Channel::Auto if mode == TextureMode::Alpha && has_alpha => Channel::A,
            Channel::Auto => Channel::Luminance,
            c => c,
        }
    }
}

/// The green axis of a tangent-space normal map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum GreenAxis {
    /// +Y up (OpenGL, glTF, Blender).
    #[default]
    Gl,
    /// −Y (DirectX, Unreal): green is flipped.
    Dx,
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

    /// The transform applied to a coordinate and its screen derivatives.
    #[inline]
    pub fn apply(&self, c: TexCoord2D) -> TexCoord2D {
        let [a, b, cc, d] = self.m;
        TexCoord2D {
            u: a * c.u + b * c.v + self.offset.x,
            v: cc * c.u + d * c.v + self.offset.y,
            dudx: a * c.dudx + b * c.dvdx,
            dvdx: cc * c.dudx + d * c.dvdx,
            dudy: a * c.dudy + b * c.dvdy,
            dvdy: cc * c.dudy + d * c.dvdy,
        }
    }
}

/// One texture applied to a material.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureLayer {
    /// Index into the scene's textures.
    pub texture: usize,
    /// What the texture drives.
    pub mode: TextureMode,
    /// Texture-coordinate transform.
    pub uv: UvTransform,
    /// Sampler replacing the texture's own (filter / wrap overrides).
    pub sampler: Option<Sampler>,
    /// Strength. Colour and scalar targets blend towards the texture,
    /// `x ⊗= mix(1, t, factor)` (1 = the texture as it is); `bump`: height
    /// scale in world units; `normal`: glTF's normal scale;
    /// `displacement`: world units per texture unit.
    pub factor: f32,
    /// Which number of the texel scalar targets use.
    pub channel: Channel,
    /// Green convention of normal maps.
    pub green: GreenAxis,
    /// Displacement and bump heights are `factor · (t − midlevel)`.
    pub midlevel: f32,
}

impl TextureLayer {
    /// A layer with texture `texture` in `mode` and defaults otherwise.
    pub fn new(texture: usize, mode: TextureMode) -> TextureLayer {
        TextureLayer {
            texture,
            mode,
            uv: UvTransform::default(),
            sampler: None,
            factor: 1.0,
            channel: Channel::Auto,
            green: GreenAxis::Gl,
            midlevel: 0.0,
        }
    }
}

/// How opacity is used.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum AlphaMode {
    /// Opacity and `alpha` layers are ignored (glTF OPAQUE).
    Opaque,
    /// Alpha test: the surface is there where `opacity >= cutoff`, and
    /// fully opaque there (cut-outs; glTF MASK).
    Mask {
        /// Threshold.
        cutoff: f32,
    },
    /// Blended transparency, composited in depth order per sample. A
    /// material whose opacity is 1 with no `alpha` layer renders as opaque.
    #[default]
    Blend,
}

/// Where displacement tessellation measures edge lengths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum LengthSpace {
    /// Pixels on screen.
    #[default]
    Screen,
    /// World units.
    World,
}

/// How a displaced surface is tessellated before displacement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tessellation {
    /// Target edge length after subdivision.
    pub edge_length: f32,
    /// In pixels or in world units.
    pub space: LengthSpace,
    /// Cap on the triangles generated for one object.
    pub max_triangles: usize,
}

impl Default for Tessellation {
    fn default() -> Self {
        Tessellation {
            edge_length: 4.0,
            space: LengthSpace::Screen,
            max_triangles: 4_000_000,
        }
    }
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
    /// Opacity `alpha_obj` (1 = opaque; the lecture's transparency is 1 − opacity).
    pub opacity: f32,
    /// How opacity is used.
    pub alpha_mode: AlphaMode,
    /// Lit from both sides: back faces use the flipped normal.
    pub double_sided: bool,
    /// Back faces (clockwise on screen) are not drawn: glTF's
    /// `doubleSided: false`. The scene's own
    /// [`cull_backfaces`](crate::Scene::cull_backfaces) culls every material.
    pub cull_backfaces: bool,
    /// No lighting: the colour is the (texture-modulated) `m_diff`, or the
    /// texture itself in `replace` mode.
    pub unlit: bool,
    /// Texture layers, applied in order.
    pub layers: Vec<TextureLayer>,
    /// Tessellation for `displacement` layers.
    pub tessellation: Tessellation,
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
            alpha_mode: AlphaMode::Blend,
            double_sided: false,
            cull_backfaces: false,
            unlit: false,
            layers: Vec::new(),
            tessellation: Tessellation::default(),
        }
    }
}

impl Material {
    /// Whether any layer has `mode`.
    pub fn has_layer(&self, mode: TextureMode) -> bool {
        self.layers.iter().any(|l| l.mode == mode)
    }
}
/// Whether layer `l` of material `m` reads its texture's alpha: an `alpha`
/// layer (unless the material is opaque, which ignores opacity), or any
/// layer told to read channel `a`.
fn reads_alpha(m: &Material, l: &TextureLayer) -> bool {
    l.channel.resolve(l.mode, true) == Channel::A
        && !(l.mode == TextureMode::Alpha && m.alpha_mode == AlphaMode::Opaque)
}

/// Whether layer `l` of `m` samples its texture with alpha: it reads the
/// alpha, or it is a colour layer of a transparent or cut-out material
/// whose alpha comes from the same texture (then its colour is filtered
/// premultiplied, so that the colour of invisible texels does not bleed
/// into the visible edge).
fn keeps_alpha(m: &Material, l: &TextureLayer) -> bool {
    reads_alpha(m, l)
        || (!l.mode.is_scalar()
            && m.layers.iter().any(|o| {
                o.texture == l.texture && o.mode == TextureMode::Alpha && reads_alpha(m, o)
            }))
}

/// Whether every alpha sample of `image` is 1 (or it has no alpha).
fn alpha_is_one(image: &Image) -> bool {
    if !image.has_alpha() {
        return true;
    }
    let c = image.channels() as usize;
    match image.data() {
        TexelData::U8(v) => v.iter().skip(c - 1).step_by(c).all(|&a| a == u8::MAX),
        TexelData::U16(v) => v.iter().skip(c - 1).step_by(c).all(|&a| a == u16::MAX),
        TexelData::F32(v) => v.iter().skip(c - 1).step_by(c).all(|&a| a >= 1.0),
    }
}

/// Gives every layer that does not use its texture's alpha a copy of that
/// texture without the alpha channel.
///
/// Textures are filtered and sampled with premultiplied alpha, so a texel
/// of alpha 0 has lost its colour: a colour layer divides it back
/// ("straightens" it) and gets black. Files often leave alpha at 0 where it
/// is unused (an opaque glTF material, an OBJ `map_Kd` without `map_d`, a
/// scene layer that is not an `alpha` layer), and there the colour must
/// come out as if alpha were 1. Such layers are pointed at a new texture
/// made from the same level-0 image with the alpha channel dropped (same
/// sampler, pyramid rebuilt with its wrap modes), named `"NAME (no
/// alpha)"`. Textures whose alpha is 1 everywhere are left alone (the
/// division changes nothing), as are the layers that need the alpha (see
/// `keeps_alpha`). `names` runs parallel to `textures`.
pub(crate) fn ignore_unused_alpha(
    materials: &mut [Material],
    textures: &mut Vec<Texture>,
    names: &mut Vec<String>,
) -> Result<()> {
    let mut variant: HashMap<usize, usize> = HashMap::new();
    for m in materials.iter_mut() {
        let moves: Vec<usize> = (0..m.layers.len())
            .filter(|&i| {
                let l = &m.layers[i];
                textures.get(l.texture).is_some_and(Texture::has_alpha) && !keeps_alpha(m, l)
            })
            .collect();
        for i in moves {
            let t = m.layers[i].texture;
            let new = match variant.get(&t) {
                Some(&k) => k,
                None => {
                    let Texture::Image { pyramid, sampler } = &textures[t] else {
                        continue;
                    };
                    if alpha_is_one(pyramid.base()) {
                        continue;
                    }
                    let options = MipOptions {
                        wrap: [sampler.wrap_u, sampler.wrap_v],
                        ..MipOptions::default()
                    };
                    let levels = if pyramid.level_count() == 1 {
                        MipPyramid::single(pyramid.base().without_alpha())
                    } else {
                        MipPyramid::build(pyramid.base().without_alpha(), &options)?
                    };
                    levels.prepare_sampling();
                    let opaque = Texture::Image {
                        pyramid: Arc::new(levels),
                        sampler: *sampler,
                    };
                    let name = format!(
                        "{} (no alpha)",
                        names.get(t).map_or("texture", String::as_str)
                    );
                    textures.push(opaque);
                    names.resize(textures.len() - 1, String::new());
                    names.push(name);
                    variant.insert(t, textures.len() - 1);
                    textures.len() - 1
                }
            };
            m.layers[i].texture = new;
        }
    }
    Ok(())
}
