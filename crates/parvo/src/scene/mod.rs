//! Scenes: the TOML scene format (see `docs/scene-format.md`), resolved
//! into meshes in world space, materials, lights and decoded textures.
//!
//! Every error is an [`Error::Scene`] naming the file, the line and the
//! field (unknown fields, wrong types, NaN, unknown names, missing files),
//! or an [`Error::Limits`] for sizes that would exceed a memory limit.

mod desc;

use crate::assets::{Asset, AssetOptions};
use crate::camera::Camera;
use crate::color::{linear_to_srgb8, ColorSpace};
use crate::error::{Error, Result};
use crate::geometry::{self, Mesh, MeshData};
use crate::image::{Image, TexelData};
use crate::io::LoadOptions;
use crate::light::{Light, LightKind, Projector};
use crate::material::{
    AlphaMode, Channel, GreenAxis, LengthSpace, Material, Tessellation, TextureLayer, TextureMode,
    UvTransform,
};
use crate::math::Transform;
use crate::mipmap::{MipOptions, MipPyramid};
use crate::output::{Encoding, ImageSettings, RenderLimits};
use crate::sampler::{Filter, Sampler, Wrap};
use crate::shading::ShadingMode;
use crate::texture::Texture;
use desc::*;
use glam::{DVec2, DVec3, Vec2, Vec3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One object of a scene: a world-space mesh and its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// Name (from the file, or `objects[i]`).
    pub name: String,
    /// The mesh in world space.
    pub mesh: Mesh,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A scene ready to render: everything resolved and decoded.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// The scene file (empty for scenes built in code).
    pub path: PathBuf,
    /// The camera.
    pub camera: Camera,
    /// Image size, background, encoding, samples per pixel.
    pub image: ImageSettings,
    /// Global ambient `a_glob`.
    pub a_glob: Vec3,
    /// Where lighting is evaluated.
    pub shading: ShadingMode,
    /// Skip triangles facing away from the camera.
    pub cull_backfaces: bool,
    /// Textures, referenced by index.
    pub textures: Vec<Texture>,
    /// Texture names, parallel to `textures`.
    pub texture_names: Vec<String>,
    /// Materials, referenced by index.
    pub materials: Vec<Material>,
    /// Material names, parallel to `materials`.
    pub material_names: Vec<String>,
    /// Objects.
    pub objects: Vec<Object>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Files read while loading (the scene, textures, meshes).
    pub input_files: Vec<PathBuf>,
    /// Problems that did not stop loading (a missing texture of an asset),
    /// each naming the file and the place.
    pub warnings: Vec<String>,
}

/// Limits on what a scene file may ask for, checked before allocating.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SceneLimits {
    /// Image and frame limits.
    pub render: RenderLimits,
    /// Largest decoded texture, bytes.
    pub max_texture_bytes: u64,
    /// Largest tessellation (slices, stacks, sides) of a primitive.
    pub max_tessellation: u32,
    /// Largest generated pattern texture side.
    pub max_pattern_size: u32,
    /// Largest `tessellation.max_triangles` a material may ask for.
    pub max_displaced_triangles: usize,
    /// Largest scene file read, bytes (checked before reading).
    pub max_scene_bytes: u64,
}

impl Default for SceneLimits {
    fn default() -> Self {
        SceneLimits {
            render: RenderLimits::default(),
            max_texture_bytes: LoadOptions::DEFAULT_MAX_BYTES,
            max_tessellation: 4096,
            max_pattern_size: 8192,
            max_displaced_triangles: 64_000_000,
            max_scene_bytes: 64 << 20,
        }
    }
}

impl Scene {
    /// Loads a scene file; relative texture and mesh paths are relative to its folder.
    pub fn load(path: &Path) -> Result<Scene> {
        Scene::load_with_limits(path, &SceneLimits::default())
    }

    /// [`Scene::load`] with other limits than [`SceneLimits::default`].
    pub fn load_with_limits(path: &Path, limits: &SceneLimits) -> Result<Scene> {
        let text = read_scene_file(path, limits.max_scene_bytes)?;
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut s = Scene::from_toml(&text, path, &base, limits)?;
        s.input_files.insert(0, path.to_path_buf());
        Ok(s)
    }

    /// Parses scene text. `path` names the scene in errors; relative file
    /// references are resolved against `base_dir`.
    pub fn from_toml(
        text: &str,
        path: &Path,
        base_dir: &Path,
        limits: &SceneLimits,
    ) -> Result<Scene> {
        let file: SceneFile = toml::from_str(text).map_err(|e| {
            let location = e.span().map(|s| location(text, s.start));
            Error::scene(path, location, e.message().trim().to_string())
        })?;
        Resolver {
            text,
            path,
            base: base_dir,
            limits,
        }
        .resolve(file)
    }

    /// Replaces every texture's filter, including per-layer overrides.
    pub fn set_filter(&mut self, filter: Filter) {
        for t in &mut self.textures {
            if let Some(s) = t.sampler_mut() {
                s.filter = filter;
            }
        }
        for m in &mut self.materials {
            for l in &mut m.layers {
                if let Some(s) = &mut l.sampler {
                    s.filter = filter;
                }
            }
        }
    }

    /// Replaces every texture's maximum anisotropy.
    pub fn set_max_aniso(&mut self, max_aniso: f32) {
        for t in &mut self.textures {
            if let Some(s) = t.sampler_mut() {
                s.max_aniso = max_aniso;
            }
        }
        for m in &mut self.materials {
            for l in &mut m.layers {
                if let Some(s) = &mut l.sampler {
                    s.max_aniso = max_aniso;
                }
            }
        }
    }

    /// Rebuilds the pyramids of textures that cut out surfaces (`alpha`
    /// layers of [`AlphaMode::Mask`] materials) so that each level keeps the
    /// fraction of texels passing the cutoff: cut-outs stay solid in the
    /// distance instead of fading away. Loaders call it once materials are set.
    pub fn preserve_alpha_coverage(&mut self) -> Result<()> {
        let mut want: BTreeMap<usize, f32> = BTreeMap::new();
        for m in &self.materials {
            if let AlphaMode::Mask { cutoff } = m.alpha_mode {
                for l in m.layers.iter().filter(|l| l.mode == TextureMode::Alpha) {
                    want.entry(l.texture).or_insert(cutoff);
                }
            }
        }
        for (ti, cutoff) in want {
            if let Some(Texture::Image { pyramid, sampler }) = self.textures.get_mut(ti) {
                if pyramid.base().channels() % 2 != 0 {
                    continue;
                }
                let rebuilt = MipPyramid::build(
                    pyramid.base().clone(),
                    &MipOptions {
                        wrap: [sampler.wrap_u, sampler.wrap_v],
                        alpha_coverage: Some(cutoff),
                        ..MipOptions::default()
                    },
                )?;
                rebuilt.prepare_sampling();
                *pyramid = Arc::new(rebuilt);
            }
        }
        Ok(())
    }

    /// Number of triangles over all objects.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangle_count()).sum()
    }
}

/// Reads a scene file as UTF-8 text: a regular file of at most `max_bytes`
/// (so a device or a FIFO named as a scene cannot make the read endless).
fn read_scene_file(path: &Path, max_bytes: u64) -> Result<String> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"),
        ));
    }
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(Error::Limits(format!(
            "{}: a scene file over {max_bytes} bytes (raise SceneLimits::max_scene_bytes)",
            path.display()
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::scene(
            path,
            None,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// "line L, column C" of byte offset `at`, with the line's text.
fn location(text: &str, at: usize) -> String {
    let at = at.min(text.len());
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    let line_text = text[line_start..].lines().next().unwrap_or("").trim();
    format!("line {line}, column {col} (`{line_text}`)")
}

struct Resolver<'a> {
    text: &'a str,
    path: &'a Path,
    base: &'a Path,
    limits: &'a SceneLimits,
}

fn dv3(v: &V3) -> DVec3 {
    DVec3::new(v[0].0, v[1].0, v[2].0)
}

fn fv3(v: &V3) -> Vec3 {
    dv3(v).as_vec3()
}

fn fv2(v: &V2) -> Vec2 {
    Vec2::new(v[0].0 as f32, v[1].0 as f32)
}

fn filter_of(f: FilterName) -> Filter {
    match f {
        FilterName::Nearest => Filter::Nearest,
        FilterName::Bilinear => Filter::Bilinear,
        FilterName::Trilinear => Filter::Trilinear,
        FilterName::Fpa => Filter::Fpa,
        FilterName::Ewa => Filter::Ewa,
    }
}

fn wrap_of(w: WrapName) -> Wrap {
    match w {
        WrapName::Repeat => Wrap::Repeat,
        WrapName::Mirror => Wrap::MirroredRepeat,
        WrapName::Clamp => Wrap::ClampToEdge,
        WrapName::Border => Wrap::ClampToBorder,
    }
}

impl Resolver<'_> {
    fn err(&self, span_start: Option<usize>, field: &str, message: impl Into<String>) -> Error {
        let loc = match span_start {
            Some(s) => format!("{}: {field}", location(self.text, s)),
            None => field.to_string(),
        };
        Error::scene(self.path, Some(loc), message)
    }

    fn resolve(&self, file: SceneFile) -> Result<Scene> {
        let mut scene = Scene {
            path: self.path.to_path_buf(),
            ..Default::default()
        };

        // Camera
        let c = &file.camera;
        scene.camera = Camera {
            eye: dv3(&c.eye),
            target: dv3(&c.target),
            up: dv3(&c.up),
            fov_y_deg: c.fov_y.0,
            near: c.near.0,
            far: c.far.0,
        };
        let cam = &scene.camera;
        if !(cam.fov_y_deg > 0.0 && cam.fov_y_deg < 180.0) {
            return Err(self.err(None, "camera.fov_y", "expected degrees in (0, 180)"));
        }
        if !(cam.near > 0.0 && cam.far > cam.near) {
            return Err(self.err(None, "camera.near", "expected 0 < near < far"));
        }
        let fwd = cam.target - cam.eye;
        if fwd.length() == 0.0
            || fwd.cross(cam.up).length() <= 1e-12 * fwd.length() * cam.up.length()
        {
            return Err(self.err(
                None,
                "camera.up",
                "eye, target and up must span a frame (target ≠ eye, up not along the view direction)",
            ));
        }

        // Image
        let i = &file.image;
        scene.image = ImageSettings {
            width: i.width,
            height: i.height,
            background: fv3(&i.background),
            encoding: match i.encoding {
                EncodingName::Srgb => Encoding::Srgb,
                EncodingName::Linear => Encoding::Linear,
            },
            spp: i.spp,
        };
        self.limits
            .render
            .check(&scene.image)
            .map_err(|e| match e {
                Error::Parameter(m) => self.err(None, "image", m),
                Error::Limits(m) => Error::Limits(format!("{}: image: {m}", self.path.display())),
                other => other,
            })?;
        scene.a_glob = fv3(&file.ambient.a_glob);
        scene.shading = match file.shading {
            ShadingName::Flat => ShadingMode::Flat,
            ShadingName::Gouraud => ShadingMode::Gouraud,
            ShadingName::GouraudSeparate => ShadingMode::GouraudSeparate,
            ShadingName::Phong => ShadingMode::Phong,
        };
        scene.cull_backfaces = file.cull_backfaces;

        // Textures
        let mut tex_index = BTreeMap::new();
        for (name, t) in &file.textures {
            let start = t.span().start;
            let tex = self.texture(name, t.get_ref(), start, &mut scene.input_files)?;
            tex_index.insert(name.clone(), scene.textures.len());
            scene.textures.push(tex);
            scene.texture_names.push(name.clone());
        }

        // Materials
        let mut mat_index = BTreeMap::new();
        for (name, m) in &file.materials {
            let mat = self.material(
                name,
                m.get_ref(),
                m.span().start,
                &tex_index,
                &scene.textures,
            )?;
            mat_index.insert(name.clone(), scene.materials.len());
            scene.materials.push(mat);
            scene.material_names.push(name.clone());
        }

        scene.preserve_alpha_coverage()?;

        // Objects
        for (k, o) in file.objects.iter().enumerate() {
            if o.get_ref().file.is_some() {
                self.asset_object(k, o.get_ref(), o.span().start, &mat_index, &mut scene)?;
                continue;
            }
            let obj = self.object(
                k,
                o.get_ref(),
                o.span().start,
                &mat_index,
                &mut scene.input_files,
            )?;
            scene.objects.push(obj);
        }

        // Lights
        for (k, l) in file.lights.iter().enumerate() {
            scene.lights.push(self.light(
                k,
                l.get_ref(),
                l.span().start,
                &tex_index,
                &scene.textures,
            )?);
        }
        Ok(scene)
    }

    fn texture(
        &self,
        name: &str,
        t: &TextureDesc,
        at: usize,
        files: &mut Vec<PathBuf>,
    ) -> Result<Texture> {
        let field = format!("textures.{name}");
        let sources =
            t.file.is_some() as u32 + t.procedural.is_some() as u32 + t.pattern.is_some() as u32;
        if sources != 1 {
            return Err(self.err(
                Some(at),
                &field,
                "a texture needs exactly one of `file`, `procedural` or `pattern`",
            ));
        }
        if let Some(p) = &t.procedural {
            p.validate()
                .map_err(|e| self.err(Some(at), &format!("{field}.procedural"), e.to_string()))?;
            return Ok(Texture::Procedural(p.clone()));
        }
        let wrap_u = wrap_of(t.wrap_u.or(t.wrap).unwrap_or_default());
        let wrap_v = wrap_of(t.wrap_v.or(t.wrap).unwrap_or_default());
        let max_aniso = t.max_aniso.map_or(16.0, |v| v.0);
        if !(1.0..=1024.0).contains(&max_aniso) {
            return Err(self.err(
                Some(at),
                &format!("{field}.max_aniso"),
                "expected 1 to 1024",
            ));
        }
        let sampler = Sampler {
            filter: filter_of(t.filter),
            wrap_u,
            wrap_v,
            max_aniso: max_aniso as f32,
            lod_bias: t.lod_bias.map_or(0.0, |v| v.0 as f32),
            ..Sampler::default()
        };
        let image = if let Some(file) = &t.file {
            let path = self.base.join(file);
            let cs = match t.color_space {
                ColorSpaceName::Srgb => ColorSpace::Srgb,
                ColorSpaceName::Linear => ColorSpace::Linear,
            };
            let opts = LoadOptions {
                color_space: Some(cs),
                max_bytes: self.limits.max_texture_bytes,
            };
            files.push(path.clone());
            Image::open(&path, &opts).map_err(|e| match e {
                Error::Limits(m) => Error::Limits(format!(
                    "{}: {field}: {m}; in a scene the limit is SceneLimits::max_texture_bytes",
                    self.path.display()
                )),
                e => self.err(
                    Some(at),
                    &format!("{field}.file"),
                    format!("cannot load texture `{}`: {e}", path.display()),
                ),
            })?
        } else {
            let p = t.pattern.as_ref().expect("one source");
            self.pattern(&field, at, p)?
        };
        let pyramid = MipPyramid::build(
            image,
            &MipOptions {
                wrap: [wrap_u, wrap_v],
                ..MipOptions::default()
            },
        )
        .map_err(|e| self.err(Some(at), &field, e.to_string()))?;
        pyramid.prepare_sampling();
        Ok(Texture::Image {
            pyramid: Arc::new(pyramid),
            sampler,
        })
    }

    fn pattern(&self, field: &str, at: usize, p: &PatternDesc) -> Result<Image> {
        let n = p.size;
        if n == 0 || n > self.limits.max_pattern_size {
            return Err(Error::Limits(format!(
                "{}: {field}.pattern.size = {n}: expected 1 to {} (SceneLimits::max_pattern_size)",
                self.path.display(),
                self.limits.max_pattern_size
            )));
        }
        if p.cells == 0 || p.cells > n {
            return Err(self.err(
                Some(at),
                &format!("{field}.pattern.cells"),
                format!("expected 1 to size ({n})"),
            ));
        }
        let enc = |c: &V3| [0, 1, 2].map(|k| linear_to_srgb8(c[k].0 as f32));
        let (a, b, l) = (enc(&p.color_a), enc(&p.color_b), enc(&p.line_color));
        let cell = (n / p.cells).max(1);
        let mut data = Vec::with_capacity(n as usize * n as usize * 3);
        for j in 0..n {
            for i in 0..n {
                let (ci, cj) = (i / cell, j / cell);
                let c = match p.kind {
                    PatternKind::Checker => {
                        if (ci + cj) % 2 == 0 {
                            a
                        } else {
                            b
                        }
                    }
                    PatternKind::Grid => {
                        if i % cell < p.line || j % cell < p.line {
                            l
                        } else if (ci + cj) % 2 == 0 {
                            a
                        } else {
                            b
                        }
                    }
                    PatternKind::Bricks => {
                        // Rows of bricks twice as wide as high, every other row shifted.
                        let bh = cell / 2;
                        let row = j / bh.max(1);
                        let shift = if row % 2 == 1 { cell / 2 } else { 0 };
                        let x = (i + shift) % cell;
                        if j % bh.max(1) < p.line || x < p.line {
                            l
                        } else if (row + (i + shift) / cell).is_multiple_of(3) {
                            b
                        } else {
                            a
                        }
                    }
                };
                data.extend_from_slice(&c);
            }
        }
        Image::new(n, n, 3, ColorSpace::Srgb, TexelData::U8(data))
    }

    fn material(
        &self,
        name: &str,
        m: &MaterialDesc,
        at: usize,
        tex_index: &BTreeMap<String, usize>,
        textures: &[Texture],
    ) -> Result<Material> {
        let field = format!("materials.{name}");
        let d = Material::default();
        let m_diff = m.m_diff.as_ref().map_or(d.m_diff, fv3);
        let mut mat = Material {
            m_amb: m.m_amb.as_ref().map_or(m_diff, fv3),
            m_diff,
            m_spec: m.m_spec.as_ref().map_or(d.m_spec, fv3),
            m_shi: m.m_shi.map_or(d.m_shi, |v| v.0 as f32),
            m_emi: m.m_emi.as_ref().map_or(d.m_emi, fv3),
            opacity: m.opacity.map_or(1.0, |v| v.0 as f32),
            alpha_mode: match m.alpha_mode {
                Some(AlphaModeName::Opaque) => AlphaMode::Opaque,
                Some(AlphaModeName::Mask) => AlphaMode::Mask {
                    cutoff: m.alpha_cutoff.map_or(0.5, |v| v.0 as f32),
                },
                Some(AlphaModeName::Blend) | None if m.alpha_cutoff.is_some() => AlphaMode::Mask {
                    cutoff: m.alpha_cutoff.map_or(0.5, |v| v.0 as f32),
                },
                Some(AlphaModeName::Blend) | None => AlphaMode::Blend,
            },
            double_sided: m.double_sided,
            unlit: m.unlit,
            layers: Vec::new(),
            tessellation: Tessellation::default(),
        };
        if m.alpha_mode == Some(AlphaModeName::Blend) && m.alpha_cutoff.is_some() {
            return Err(self.err(
                Some(at),
                &format!("{field}.alpha_cutoff"),
                "a cutoff needs alpha_mode = \"mask\" (blend has none)",
            ));
        }
        if let AlphaMode::Mask { cutoff } = mat.alpha_mode {
            if !(0.0..=1.0).contains(&cutoff) {
                return Err(self.err(
                    Some(at),
                    &format!("{field}.alpha_cutoff"),
                    "expected 0 to 1",
                ));
            }
        }
        if let Some(t) = &m.tessellation {
            let max = self.limits.max_displaced_triangles;
            if t.edge_length.0 <= 0.0 {
                return Err(self.err(
                    Some(at),
                    &format!("{field}.tessellation.edge_length"),
                    "expected a length > 0",
                ));
            }
            if t.max_triangles == 0 || t.max_triangles > max as u64 {
                return Err(Error::Limits(format!(
                    "{}: {field}.tessellation.max_triangles = {}: expected 1 to {max} (SceneLimits::max_displaced_triangles)",
                    self.path.display(),
                    t.max_triangles
                )));
            }
            mat.tessellation = Tessellation {
                edge_length: t.edge_length.0 as f32,
                space: match t.space {
                    SpaceName::Screen => LengthSpace::Screen,
                    SpaceName::World => LengthSpace::World,
                },
                max_triangles: t.max_triangles as usize,
            };
        }
        if mat.m_shi < 0.0 {
            return Err(self.err(
                Some(at),
                &format!("{field}.m_shi"),
                "expected a shininess ≥ 0",
            ));
        }
        if !(0.0..=1.0).contains(&mat.opacity) {
            return Err(self.err(Some(at), &format!("{field}.opacity"), "expected 0 to 1"));
        }
        for (k, l) in m.layers.iter().enumerate() {
            let lf = format!("{field}.layers[{k}]");
            let Some(&ti) = tex_index.get(&l.texture) else {
                let known: Vec<&str> = tex_index.keys().map(String::as_str).collect();
                return Err(self.err(
                    Some(at),
                    &format!("{lf}.texture"),
                    format!(
                        "no texture named `{}` (textures: {})",
                        l.texture,
                        known.join(", ")
                    ),
                ));
            };
            let sampler = if l.filter.is_some() || l.wrap.is_some() {
                textures[ti].clone().sampler_mut().map(|s| {
                    let mut s = *s;
                    if let Some(f) = l.filter {
                        s.filter = filter_of(f);
                    }
                    if let Some(w) = l.wrap {
                        s.wrap_u = wrap_of(w);
                        s.wrap_v = wrap_of(w);
                    }
                    s
                })
            } else {
                None
            };
            let mode = match l.mode {
                ModeName::Replace => TextureMode::Replace,
                ModeName::Modulate => TextureMode::Modulate,
                ModeName::Diffuse => TextureMode::Diffuse,
                ModeName::Specular => TextureMode::Specular,
                ModeName::Shininess => TextureMode::Shininess,
                ModeName::Alpha => TextureMode::Alpha,
                ModeName::Bump => TextureMode::Bump,
                ModeName::Normal => TextureMode::Normal,
                ModeName::Displacement => TextureMode::Displacement,
                ModeName::Emission => TextureMode::Emission,
                ModeName::Occlusion => TextureMode::Occlusion,
            };
            mat.layers.push(TextureLayer {
                texture: ti,
                mode,
                uv: UvTransform::new(fv2(&l.scale), fv2(&l.offset), l.rotation.0 as f32),
                sampler,
                factor: l.factor.map_or(1.0, |v| v.0 as f32),
                channel: match l.channel {
                    ChannelName::Auto => Channel::Auto,
                    ChannelName::R => Channel::R,
                    ChannelName::G => Channel::G,
                    ChannelName::B => Channel::B,
                    ChannelName::A => Channel::A,
                    ChannelName::Luminance => Channel::Luminance,
                },
                green: match l.green {
                    GreenName::Gl => GreenAxis::Gl,
                    GreenName::Dx => GreenAxis::Dx,
                },
                midlevel: l.midlevel.0 as f32,
            });
        }
        Ok(mat)
    }

    fn object(
        &self,
        k: usize,
        o: &ObjectDesc,
        at: usize,
        mat_index: &BTreeMap<String, usize>,
        files: &mut Vec<PathBuf>,
    ) -> Result<Object> {
        let field = format!("objects[{k}]");
        let name = o.name.clone().unwrap_or_else(|| field.clone());
        self.check_one_shape(&field, at, o)?;
        let Some(material) = &o.material else {
            return Err(self.err(
                Some(at),
                &format!("{field}.material"),
                "missing: every shape but `file` needs a material",
            ));
        };
        let material = self.material_index(&field, at, material, mat_index)?;
        let max_t = self.limits.max_tessellation;
        let tess = |what: &str, v: u32, min: u32| -> Result<u32> {
            if v < min || v > max_t {
                Err(if v > max_t {
                    Error::Limits(format!(
                        "{}: {field}.{what} = {v}: limited to {max_t} (raise SceneLimits::max_tessellation)",
                        self.path.display()
                    ))
                } else {
                    self.err(
                        Some(at),
                        &format!("{field}.{what}"),
                        format!("expected at least {min}"),
                    )
                })
            } else {
                Ok(v)
            }
        };
        let data = if let Some(p) = &o.plane {
            geometry::plane(
                DVec2::new(p.size[0].0, p.size[1].0),
                DVec2::new(p.uv_repeat[0].0, p.uv_repeat[1].0),
            )
        } else if let Some(b) = &o.cuboid {
            geometry::cuboid(dv3(&b.size))
        } else if let Some(s) = &o.sphere {
            geometry::uv_sphere(
                dv3(&s.center),
                s.radius.0,
                tess("sphere.slices", s.slices, 3)?,
                tess("sphere.stacks", s.stacks, 2)?,
            )
        } else if let Some(c) = &o.cylinder {
            geometry::cylinder(
                c.radius.0,
                c.height.0,
                tess("cylinder.slices", c.slices, 3)?,
                c.caps,
            )
        } else if let Some(t) = &o.torus {
            geometry::torus(
                t.major_radius.0,
                t.minor_radius.0,
                tess("torus.slices", t.slices, 3)?,
                tess("torus.sides", t.sides, 3)?,
            )
        } else {
            let m = o.mesh.as_ref().expect("one shape");
            self.mesh(&field, at, m, files)?
        };
        data.validate().map_err(|e| self.err(Some(at), &field, e))?;
        let transform = object_transform(o);
        Ok(Object {
            name,
            mesh: data.place(&transform),
            material,
        })
    }

    fn check_one_shape(&self, field: &str, at: usize, o: &ObjectDesc) -> Result<()> {
        let shapes = o.plane.is_some() as u32
            + o.cuboid.is_some() as u32
            + o.sphere.is_some() as u32
            + o.cylinder.is_some() as u32
            + o.torus.is_some() as u32
            + o.mesh.is_some() as u32
            + o.file.is_some() as u32;
        if shapes != 1 {
            return Err(self.err(
                Some(at),
                field,
                "an object needs exactly one shape: plane, box, sphere, cylinder, torus, mesh or file",
            ));
        }
        Ok(())
    }

    fn material_index(
        &self,
        field: &str,
        at: usize,
        name: &str,
        mat_index: &BTreeMap<String, usize>,
    ) -> Result<usize> {
        mat_index.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = mat_index.keys().map(String::as_str).collect();
            self.err(
                Some(at),
                &format!("{field}.material"),
                format!(
                    "no material named `{name}` (materials: {})",
                    known.join(", ")
                ),
            )
        })
    }

    /// An object with `file`: the asset's parts become objects placed by
    /// the object's transform, its materials and textures are appended to
    /// the scene's (unless `material` replaces them all), its lights too.
    fn asset_object(
        &self,
        k: usize,
        o: &ObjectDesc,
        at: usize,
        mat_index: &BTreeMap<String, usize>,
        scene: &mut Scene,
    ) -> Result<()> {
        let field = format!("objects[{k}]");
        self.check_one_shape(&field, at, o)?;
        let file = o.file.as_deref().expect("called for file objects");
        let override_material = match &o.material {
            Some(m) => Some(self.material_index(&field, at, m, mat_index)?),
            None => None,
        };
        let path = self.base.join(file);
        let options = AssetOptions {
            max_texture_bytes: self.limits.max_texture_bytes,
            ..AssetOptions::default()
        };
        let asset = Asset::load(&path, &options).map_err(|e| match e {
            Error::Limits(m) => Error::Limits(format!("{field}.file: {m}")),
            e => self.err(
                Some(at),
                &format!("{field}.file"),
                format!("cannot load model `{}`: {e}", path.display()),
            ),
        })?;
        scene.input_files.extend(asset.input_files.iter().cloned());
        scene.warnings.extend(asset.warnings.iter().cloned());
        let name = o.name.clone().unwrap_or_else(|| field.clone());
        let tex_base = scene.textures.len();
        let mat_base = scene.materials.len();
        if override_material.is_none() {
            let stem = crate::assets::file_name(&path);
            for (t, n) in asset.textures.iter().zip(&asset.texture_names) {
                scene.textures.push(t.clone());
                scene.texture_names.push(format!("{name}/{stem}/{n}"));
            }
            for (m, n) in asset.materials.iter().zip(&asset.material_names) {
                let mut m = m.clone();
                for l in &mut m.layers {
                    l.texture += tex_base;
                }
                scene.materials.push(m);
                scene.material_names.push(format!("{name}/{stem}/{n}"));
            }
        }
        let transform = object_transform(o);
        let m = transform.world_from_object();
        for (part, mesh, material) in asset.place(&m) {
            scene.objects.push(Object {
                name: format!("{name}/{part}"),
                mesh,
                material: override_material.unwrap_or(mat_base + material),
            });
        }
        let normal_m = m.inverse().transpose();
        for l in &asset.lights {
            let mut l = *l;
            l.kind = match l.kind {
                LightKind::Point { position } => LightKind::Point {
                    position: m.transform_point3(position.as_dvec3()).as_vec3(),
                },
                LightKind::Directional { direction } => LightKind::Directional {
                    direction: normal_m
                        .transform_vector3(direction.as_dvec3())
                        .normalize_or_zero()
                        .as_vec3(),
                },
                LightKind::Spot {
                    position,
                    direction,
                    cutoff_deg,
                    exponent,
                } => LightKind::Spot {
                    position: m.transform_point3(position.as_dvec3()).as_vec3(),
                    direction: m
                        .transform_vector3(direction.as_dvec3())
                        .normalize_or_zero()
                        .as_vec3(),
                    cutoff_deg,
                    exponent,
                },
            };
            scene.lights.push(l);
        }
        Ok(())
    }

    fn mesh(
        &self,
        field: &str,
        at: usize,
        m: &MeshDesc,
        files: &mut Vec<PathBuf>,
    ) -> Result<MeshData> {
        if let Some(file) = &m.file {
            if !m.positions.is_empty() || !m.indices.is_empty() {
                return Err(self.err(
                    Some(at),
                    &format!("{field}.mesh"),
                    "give either `file` or inline `positions`/`indices`, not both",
                ));
            }
            let path = self.base.join(file);
            files.push(path.clone());
            return load_obj(&path).map_err(|e| {
                self.err(
                    Some(at),
                    &format!("{field}.mesh.file"),
                    format!("cannot load mesh `{}`: {e}", path.display()),
                )
            });
        }
        Ok(MeshData {
            positions: m.positions.iter().map(dv3).collect(),
            normals: m.normals.iter().map(dv3).collect(),
            uvs: m.uvs.iter().map(|v| DVec2::new(v[0].0, v[1].0)).collect(),
            indices: m.indices.clone(),
        })
    }

    fn light(
        &self,
        k: usize,
        l: &LightDesc,
        at: usize,
        tex_index: &BTreeMap<String, usize>,
        textures: &[Texture],
    ) -> Result<Light> {
        let field = format!("lights[{k}]");
        let need = |v: &Option<V3>, what: &str| -> Result<Vec3> {
            v.as_ref().map(fv3).ok_or_else(|| {
                self.err(
                    Some(at),
                    &format!("{field}.{what}"),
                    format!("a {:?} light needs `{what}`", l.kind).to_lowercase(),
                )
            })
        };
        let kind = match l.kind {
            LightType::Point => LightKind::Point {
                position: need(&l.position, "position")?,
            },
            LightType::Directional => LightKind::Directional {
                direction: need(&l.direction, "direction")?,
            },
            LightType::Spot => LightKind::Spot {
                position: need(&l.position, "position")?,
                direction: need(&l.spot_direction, "spot_direction")?,
                cutoff_deg: l.cutoff.0 as f32,
                exponent: l.exponent.0 as f32,
            },
        };
        if let LightKind::Directional { direction } | LightKind::Spot { direction, .. } = kind {
            if direction.length_squared() == 0.0 {
                return Err(self.err(Some(at), &field, "direction must not be zero"));
            }
        }
        if !(0.0..=90.0).contains(&l.cutoff.0) && l.cutoff.0 != 180.0 {
            return Err(self.err(
                Some(at),
                &format!("{field}.cutoff"),
                "expected 0 to 90 degrees, or 180 (no cone)",
            ));
        }
        if l.kc.0 < 0.0 || l.kl.0 < 0.0 || l.kq.0 < 0.0 || l.kc.0 + l.kl.0 + l.kq.0 <= 0.0 {
            return Err(self.err(
                Some(at),
                &format!("{field}.kc"),
                "attenuation kc, kl, kq must be ≥ 0 and not all 0",
            ));
        }
        let projector = match &l.projector {
            None => None,
            Some(p) => {
                let pf = format!("{field}.projector");
                if l.kind != LightType::Spot {
                    return Err(self.err(Some(at), &pf, "only spot lights can project a texture"));
                }
                let Some(&texture) = tex_index.get(&p.texture) else {
                    let known: Vec<&str> = tex_index.keys().map(String::as_str).collect();
                    return Err(self.err(
                        Some(at),
                        &format!("{pf}.texture"),
                        format!(
                            "no texture named `{}` (textures: {})",
                            p.texture,
                            known.join(", ")
                        ),
                    ));
                };
                if !(p.fov_y.0 > 0.0 && p.fov_y.0 < 180.0) {
                    return Err(self.err(
                        Some(at),
                        &format!("{pf}.fov_y"),
                        "expected degrees in (0, 180)",
                    ));
                }
                if p.aspect.0 <= 0.0 {
                    return Err(self.err(Some(at), &format!("{pf}.aspect"), "expected > 0"));
                }
                let up = fv3(&p.up);
                let dir = need(&l.spot_direction, "spot_direction")?;
                if up.cross(dir).length_squared()
                    <= 1e-12 * up.length_squared() * dir.length_squared()
                {
                    return Err(self.err(
                        Some(at),
                        &format!("{pf}.up"),
                        "up must not be zero or along the spot direction",
                    ));
                }
                let sampler = textures[texture].clone().sampler_mut().map(|s| {
                    let mut s = *s;
                    if let Some(f) = p.filter {
                        s.filter = filter_of(f);
                    }
                    // Outside the slide the light is off.
                    s.wrap_u = wrap_of(p.wrap.unwrap_or(WrapName::Border));
                    s.wrap_v = s.wrap_u;
                    s.border = glam::Vec4::ZERO;
                    s
                });
                Some(Projector {
                    texture,
                    fov_y_deg: p.fov_y.0 as f32,
                    aspect: p.aspect.0 as f32,
                    up,
                    sampler,
                })
            }
        };
        Ok(Light {
            projector,
            kind,
            s_amb: fv3(&l.s_amb),
            s_diff: fv3(&l.s_diff),
            s_spec: fv3(&l.s_spec),
            kc: l.kc.0 as f32,
            kl: l.kl.0 as f32,
            kq: l.kq.0 as f32,
        })
    }
}

/// An object's `translate`, `rotate` and `scale`.
fn object_transform(o: &ObjectDesc) -> Transform {
    let scale = match o.scale {
        None => DVec3::ONE,
        Some(ScaleDesc::Uniform(s)) => DVec3::splat(s.0),
        Some(ScaleDesc::PerAxis(v)) => dv3(&v),
    };
    Transform {
        translate: o.translate.as_ref().map_or(DVec3::ZERO, dv3),
        rotate_deg: o.rotate.as_ref().map_or(DVec3::ZERO, dv3),
        scale,
    }
}

/// Loads an OBJ file's geometry (all its parts merged, triangulated, welded;
/// parsed as docs/assets.md says, its MTL libraries not read).
fn load_obj(path: &Path) -> std::result::Result<MeshData, String> {
    if !path.is_file() {
        return Err("no such file".into());
    }
    crate::assets::load_obj_geometry(path, &AssetOptions::default()).map_err(|e| e.to_string())
}
