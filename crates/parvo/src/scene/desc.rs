//! The TOML scene file as serde types (`deny_unknown_fields` everywhere),
//! with the defaults documented in `docs/scene-format.md`, and the
//! conversions of its vectors and names that several sections share.

use crate::sampling::{Filter, Wrap};
use crate::texture::procedural::Procedural;
use glam::{DVec3, Vec2, Vec3};
use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;
use toml::Spanned;

/// A finite number (NaN and infinities are refused with the value's line).
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct F(pub f64);

impl<'de> Deserialize<'de> for F {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<F, D::Error> {
        let v = f64::deserialize(d)?;
        if v.is_finite() {
            Ok(F(v))
        } else {
            Err(serde::de::Error::custom(format!(
                "expected a finite number, found {v}"
            )))
        }
    }
}

/// `[image] background`: a linear RGB colour, or the word `"transparent"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BackgroundDesc {
    Color(V3),
    Transparent,
}

impl<'de> Deserialize<'de> for BackgroundDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<BackgroundDesc, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = BackgroundDesc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a linear RGB colour [r, g, b] or \"transparent\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<BackgroundDesc, E> {
                match v {
                    "transparent" => Ok(BackgroundDesc::Transparent),
                    other => Err(E::custom(format!(
                        "expected a linear RGB colour [r, g, b] or \"transparent\", found \"{other}\""
                    ))),
                }
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                a: A,
            ) -> Result<BackgroundDesc, A::Error> {
                V3::deserialize(serde::de::value::SeqAccessDeserializer::new(a))
                    .map(BackgroundDesc::Color)
            }
        }
        d.deserialize_any(Visit)
    }
}

pub type V2 = [F; 2];
pub type V3 = [F; 3];

pub fn v3(a: f64, b: f64, c: f64) -> V3 {
    [F(a), F(b), F(c)]
}

fn f<const N: usize>(v: f64) -> [F; N] {
    [F(v); N]
}

/// A vector of the file in f64.
pub fn dv3(v: &V3) -> DVec3 {
    DVec3::new(v[0].0, v[1].0, v[2].0)
}

/// A vector of the file in f32 (rounded once from f64).
pub fn fv3(v: &V3) -> Vec3 {
    dv3(v).as_vec3()
}

/// A 2-vector of the file in f32.
pub fn fv2(v: &V2) -> Vec2 {
    Vec2::new(v[0].0 as f32, v[1].0 as f32)
}

/// The sampler filter of a filter name.
pub fn filter_of(f: FilterName) -> Filter {
    match f {
        FilterName::Nearest => Filter::Nearest,
        FilterName::Bilinear => Filter::Bilinear,
        FilterName::Trilinear => Filter::Trilinear,
        FilterName::Fpa => Filter::Fpa,
        FilterName::Ewa => Filter::Ewa,
        FilterName::Area => Filter::Area,
    }
}

/// The wrap mode of a wrap name.
pub fn wrap_of(w: WrapName) -> Wrap {
    match w {
        WrapName::Repeat => Wrap::Repeat,
        WrapName::Mirror => Wrap::MirroredRepeat,
        WrapName::Clamp => Wrap::ClampToEdge,
        WrapName::Border => Wrap::ClampToBorder,
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default)]
    pub camera: CameraDesc,
    #[serde(default)]
    pub image: ImageDesc,
    #[serde(default)]
    pub ambient: AmbientDesc,
    #[serde(default)]
    pub shading: ShadingName,
    #[serde(default)]
    pub cull_backfaces: bool,
    #[serde(default)]
    pub texture_cache: Option<Spanned<TextureCacheDesc>>,
    #[serde(default)]
    pub textures: BTreeMap<String, Spanned<TextureDesc>>,
    #[serde(default)]
    pub materials: BTreeMap<String, Spanned<MaterialDesc>>,
    #[serde(default)]
    pub objects: Vec<Spanned<ObjectDesc>>,
    #[serde(default)]
    pub lights: Vec<Spanned<LightDesc>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct CameraDesc {
    pub eye: V3,
    pub target: V3,
    pub up: V3,
    pub fov_y: F,
    pub near: F,
    pub far: F,
}

impl Default for CameraDesc {
    fn default() -> Self {
        CameraDesc {
            eye: v3(0.0, 0.0, 5.0),
            target: f(0.0),
            up: v3(0.0, 1.0, 0.0),
            fov_y: F(45.0),
            near: F(0.1),
            far: F(100.0),
        }
    }
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EncodingName {
    #[default]
    Srgb,
    Linear,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub background: BackgroundDesc,
    pub encoding: EncodingName,
    pub spp: u32,
}

impl Default for ImageDesc {
    fn default() -> Self {
        ImageDesc {
            width: 640,
            height: 360,
            background: BackgroundDesc::Color(f(0.0)),
            encoding: EncodingName::Srgb,
            spp: 1,
        }
    }
}

/// `[texture_cache]`: the memory cap of the texture cache the scene's
/// tiled textures are read through.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct TextureCacheDesc {
    pub max_mib: u64,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct AmbientDesc {
    pub a_glob: V3,
}

impl Default for AmbientDesc {
    fn default() -> Self {
        AmbientDesc { a_glob: f(0.2) }
    }
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingName {
    Flat,
    Gouraud,
    GouraudSeparate,
    #[default]
    Phong,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ColorSpaceName {
    #[default]
    Srgb,
    Linear,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FilterName {
    Nearest,
    Bilinear,
    #[default]
    Trilinear,
    Fpa,
    Ewa,
    Area,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WrapName {
    #[default]
    Repeat,
    Mirror,
    Clamp,
    Border,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct TextureDesc {
    pub file: Option<String>,
    #[serde(default)]
    pub color_space: ColorSpaceName,
    pub procedural: Option<Procedural>,
    pub pattern: Option<PatternDesc>,
    #[serde(default)]
    pub filter: FilterName,
    pub wrap: Option<WrapName>,
    pub wrap_u: Option<WrapName>,
    pub wrap_v: Option<WrapName>,
    pub max_aniso: Option<F>,
    pub lod_bias: Option<F>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PatternKind {
    Checker,
    Grid,
    Bricks,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct PatternDesc {
    pub kind: PatternKind,
    #[serde(default = "default_pattern_size")]
    pub size: u32,
    #[serde(default = "default_pattern_cells")]
    pub cells: u32,
    #[serde(default = "default_pattern_line")]
    pub line: u32,
    #[serde(default = "default_color_a")]
    pub color_a: V3,
    #[serde(default = "default_color_b")]
    pub color_b: V3,
    #[serde(default = "default_line_color")]
    pub line_color: V3,
}

fn default_pattern_size() -> u32 {
    256
}
fn default_pattern_cells() -> u32 {
    8
}
fn default_pattern_line() -> u32 {
    2
}
fn default_color_a() -> V3 {
    f(0.8)
}
fn default_color_b() -> V3 {
    f(0.1)
}
fn default_line_color() -> V3 {
    f(1.0)
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ModeName {
    Replace,
    Modulate,
    #[default]
    Diffuse,
    Specular,
    Shininess,
    Alpha,
    Bump,
    Normal,
    Displacement,
    Emission,
    Occlusion,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ChannelName {
    #[default]
    Auto,
    R,
    G,
    B,
    A,
    Luminance,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GreenName {
    #[default]
    Gl,
    Dx,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum AlphaModeName {
    Opaque,
    Mask,
    Blend,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SpaceName {
    #[default]
    Screen,
    World,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct TessellationDesc {
    pub edge_length: F,
    pub space: SpaceName,
    pub max_triangles: u64,
}

impl Default for TessellationDesc {
    fn default() -> Self {
        TessellationDesc {
            edge_length: F(4.0),
            space: SpaceName::Screen,
            max_triangles: 4_000_000,
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct LayerDesc {
    pub texture: String,
    #[serde(default)]
    pub mode: ModeName,
    #[serde(default = "one2")]
    pub scale: V2,
    #[serde(default = "zero2")]
    pub offset: V2,
    #[serde(default = "zero1")]
    pub rotation: F,
    pub filter: Option<FilterName>,
    pub wrap: Option<WrapName>,
    #[serde(alias = "strength", alias = "scale_factor")]
    pub factor: Option<F>,
    #[serde(default)]
    pub channel: ChannelName,
    #[serde(default)]
    pub green: GreenName,
    #[serde(default = "zero1")]
    pub midlevel: F,
}

fn one2() -> V2 {
    f(1.0)
}
fn zero2() -> V2 {
    f(0.0)
}
fn zero1() -> F {
    F(0.0)
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    #[serde(alias = "ambient")]
    pub m_amb: Option<V3>,
    #[serde(alias = "diffuse")]
    pub m_diff: Option<V3>,
    #[serde(alias = "specular")]
    pub m_spec: Option<V3>,
    #[serde(alias = "shininess")]
    pub m_shi: Option<F>,
    #[serde(alias = "emission")]
    pub m_emi: Option<V3>,
    pub opacity: Option<F>,
    pub alpha_mode: Option<AlphaModeName>,
    pub alpha_cutoff: Option<F>,
    #[serde(default)]
    pub double_sided: bool,
    #[serde(default)]
    pub cull_backfaces: bool,
    pub tessellation: Option<TessellationDesc>,
    #[serde(default)]
    pub unlit: bool,
    #[serde(default)]
    pub layers: Vec<LayerDesc>,
}

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(untagged)]
pub enum ScaleDesc {
    Uniform(F),
    PerAxis(V3),
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    pub name: Option<String>,
    /// Required for every shape but `file` (whose model brings its own).
    pub material: Option<String>,
    pub translate: Option<V3>,
    pub rotate: Option<V3>,
    pub scale: Option<ScaleDesc>,
    #[serde(alias = "quad")]
    pub plane: Option<PlaneDesc>,
    #[serde(rename = "box")]
    pub cuboid: Option<BoxDesc>,
    pub sphere: Option<SphereDesc>,
    pub cylinder: Option<CylinderDesc>,
    pub torus: Option<TorusDesc>,
    pub mesh: Option<MeshDesc>,
    /// An asset (OBJ, glTF, GLB) with its own materials.
    pub file: Option<String>,
    /// The up axis of `file`'s model (default y).
    pub up: Option<UpName>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum UpName {
    Y,
    Z,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneDesc {
    pub size: V2,
    pub uv_repeat: V2,
}

impl Default for PlaneDesc {
    fn default() -> Self {
        PlaneDesc {
            size: f(2.0),
            uv_repeat: f(1.0),
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct BoxDesc {
    pub size: V3,
}

impl Default for BoxDesc {
    fn default() -> Self {
        BoxDesc { size: f(1.0) }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct SphereDesc {
    pub center: V3,
    pub radius: F,
    pub slices: u32,
    pub stacks: u32,
}

impl Default for SphereDesc {
    fn default() -> Self {
        SphereDesc {
            center: f(0.0),
            radius: F(1.0),
            slices: 64,
            stacks: 32,
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct CylinderDesc {
    pub radius: F,
    pub height: F,
    pub slices: u32,
    pub caps: bool,
}

impl Default for CylinderDesc {
    fn default() -> Self {
        CylinderDesc {
            radius: F(1.0),
            height: F(2.0),
            slices: 48,
            caps: true,
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct TorusDesc {
    pub major_radius: F,
    pub minor_radius: F,
    pub slices: u32,
    pub sides: u32,
}

impl Default for TorusDesc {
    fn default() -> Self {
        TorusDesc {
            major_radius: F(1.0),
            minor_radius: F(0.25),
            slices: 64,
            sides: 32,
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields, default)]
pub struct MeshDesc {
    pub file: Option<String>,
    pub positions: Vec<V3>,
    pub normals: Vec<V3>,
    pub uvs: Vec<V2>,
    pub indices: Vec<[u32; 3]>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum LightType {
    Point,
    Directional,
    Spot,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    #[serde(rename = "type")]
    pub kind: LightType,
    pub position: Option<V3>,
    pub direction: Option<V3>,
    pub spot_direction: Option<V3>,
    #[serde(default = "zero3")]
    pub s_amb: V3,
    #[serde(default = "one3")]
    pub s_diff: V3,
    #[serde(default = "one3")]
    pub s_spec: V3,
    #[serde(default = "one1")]
    pub kc: F,
    #[serde(default = "zero1")]
    pub kl: F,
    #[serde(default = "zero1")]
    pub kq: F,
    #[serde(default = "cutoff180")]
    pub cutoff: F,
    #[serde(default = "zero1")]
    pub exponent: F,
    pub projector: Option<ProjectorDesc>,
    /// Shadow mapping (default false) and its settings.
    #[serde(default)]
    pub shadows: bool,
    pub shadow_map_size: Option<u32>,
    pub shadow_bias: Option<F>,
    pub shadow_slope_bias: Option<F>,
    pub shadow_pcf: Option<F>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct ProjectorDesc {
    pub texture: String,
    #[serde(default = "fov30")]
    pub fov_y: F,
    #[serde(default = "one1")]
    pub aspect: F,
    #[serde(default = "up_y")]
    pub up: V3,
    pub filter: Option<FilterName>,
    pub wrap: Option<WrapName>,
}

fn fov30() -> F {
    F(30.0)
}
fn up_y() -> V3 {
    v3(0.0, 1.0, 0.0)
}

fn zero3() -> V3 {
    f(0.0)
}
fn one3() -> V3 {
    f(1.0)
}
fn one1() -> F {
    F(1.0)
}
fn cutoff180() -> F {
    F(180.0)
}
