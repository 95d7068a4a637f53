//! The renderer: vertex stage, triangle setup and binning, then tiles in
//! parallel (visibility pass, then one shading pass per visible pixel), with
//! stratified supersampling and a box pixel filter.
//!
//! # Texture derivatives
//!
//! Every triangle carries the screen-space plane equations of `u/w`, `v/w`
//! and `1/w` (see [`crate::raster`]). At a sample, `u = (u/w) / (1/w)` and,
//! differentiating the quotient,
//! `du/dx = (d(u/w)/dx − u · d(1/w)/dx) / (1/w)`, likewise for y, v and the
//! world position. These derivatives are exact at every pixel — no 2x2
//! pixel quads, no differences across triangle edges or across pixels that
//! belong to other triangles — and cost a few multiplies. With `spp = N`
//! samples per pixel each sample's footprint is one sub-pixel: the
//! derivatives are scaled by `1/sqrt(N)`.

// The span loops index several parallel lane arrays with one counter, the
// form that vectorises; iterator zips of five arrays would only obscure it.
#![allow(clippy::needless_range_loop)]

mod interp;

use crate::color::{
    encode_srgb8_row, encode_unorm8_row, srgb8_to_linear, srgb_to_linear, ColorSpace,
};
use crate::displace::{displace, View};
use crate::error::{Error, Result};
use crate::geometry::Mesh;
use crate::image::{Image, TexelData};
use crate::light::{Exponent, LightKind, PreparedLight, PreparedProjector};
use crate::material::{AlphaMode, Channel, GreenAxis, Material, TextureMode};
use crate::output::{Encoding, PixelFormat, RenderLimits};
use crate::raster::{
    self, Bins, Fragment, Homogeneous, Plane, RasterTri, Rect, NO_TRIANGLE, SUBPIXEL, TILE_SIZE,
};
use crate::sampler::TexCoord2D;
use crate::scene::Scene;
use crate::shading::{
    light_sums_span, light_sums_tinted, LightSums, ShadingMode, SpanLighting, SPAN,
};
use crate::tangent::{mikktspace, uv_derivatives};
use crate::texture::{Texture, TextureEvalContext};
use glam::{DMat4, DVec4, Vec3, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// False-colour views of the texture pipeline, instead of the shaded image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum DebugView {
    /// The shaded image.
    #[default]
    Off,
    /// The mip level the first image layer sampled, as a colour ramp.
    MipLevel,
    /// The footprint's anisotropy (probe count) of the first image layer.
    Anisotropy,
    /// Texture coordinates: (fract u, fract v, 0).
    Uv,
    /// The shading normal (after bump or normal mapping), `n/2 + 1/2`.
    Normals,
}

impl DebugView {
    /// All views.
    pub const ALL: [DebugView; 5] = [
        DebugView::Off,
        DebugView::MipLevel,
        DebugView::Anisotropy,
        DebugView::Uv,
        DebugView::Normals,
    ];

    /// The view's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DebugView::Off => "off",
            DebugView::MipLevel => "mip-level",
            DebugView::Anisotropy => "anisotropy",
            DebugView::Uv => "uv",
            DebugView::Normals => "normals",
        }
    }

    /// The view called `name`.
    pub fn from_name(name: &str) -> Option<DebugView> {
        DebugView::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// Per-render options that are not part of the scene.
#[derive(Clone, Copy, Default)]
pub struct RenderOptions<'a> {
    /// A false-colour view instead of the shaded image.
    pub debug: DebugView,
    /// Output sample type.
    pub format: PixelFormat,
    /// Limits checked before allocating.
    pub limits: RenderLimits,
    /// Called after each finished tile with (tiles done, tiles in all).
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
}

/// Where the time of one render went (milliseconds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Vertex stage, triangle setup, clipping and binning.
    pub setup_ms: f64,
    /// Visibility passes (wall time share of the tile phase).
    pub raster_ms: f64,
    /// Shading passes (wall time share of the tile phase).
    pub shade_ms: f64,
    /// From a loaded scene to the finished image.
    pub render_ms: f64,
    /// Scene triangles after setup (degenerate ones skipped).
    pub triangles: usize,
    /// Tiles.
    pub tiles: usize,
}

/// A rendered image and its statistics.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// RGB image: 8-bit (sRGB or linear codes) or linear float.
    pub image: Image,
    /// Timings.
    pub stats: RenderStats,
}

/// Attribute slots of the interpolation planes.
const A_U: usize = 0;
const A_V: usize = 1;
const A_P: usize = 2;
const A_N: usize = 5;
const N_ATTR: usize = 8;

/// The light sums ([`crate::LightSums`]: ambient, diffuse and specular
/// coefficients) per vertex (Gouraud) or per face (flat), in
/// [`Frame::lit`] (not kept for Phong shading).
const L_AMB: usize = 0;
const L_DIFF: usize = 3;
const L_SPEC: usize = 6;
const N_LIT: usize = 9;

/// Tangent-frame slots, for triangles whose material perturbs normals:
/// Blinn's `dP/du`, `dP/dv` (bump) and the MikkTSpace `t`, `b` (normal maps).
const F_PU: usize = 0;
const F_PV: usize = 3;
const F_T: usize = 6;
const F_B: usize = 9;
const N_FRAME: usize = 12;
const NO_FRAME: u32 = u32::MAX;

/// One set-up scene triangle: its material and the planes of `1/w` and
/// `attr/w` for every attribute slot.
#[derive(Clone, Copy, Debug)]
struct TriSetup {
    material: u32,
    /// Index into [`Frame::frames`], or [`NO_FRAME`].
    frame: u32,
    q: Plane,
    attr: [Plane; N_ATTR],
}

/// What the shader needs of a material, decided once per render.
///
/// Layers of one target combine in order by multiplication, each blended
/// towards the texture by its factor: `x ⊗= mix(1, t, factor)`.
struct MaterialPlan {
    m: Material,
    shininess: Exponent,
    /// Layers looked up once per sample (index into `m.layers`).
    sampled: Vec<usize>,
    /// The last `replace` layer: lighting is skipped.
    replace: Option<usize>,
    /// `modulate` layers after the last replace (or all, without one).
    modulate: Vec<usize>,
    diffuse: Vec<usize>,
    specular: Vec<usize>,
    shininess_maps: Vec<usize>,
    alpha: Vec<usize>,
    emission: Vec<usize>,
    occlusion: Vec<usize>,
    /// Normal perturbations (bump and normal layers), in order.
    perturb: Vec<usize>,
    has_bump: bool,
    has_normal_map: bool,
    displace: bool,
    /// Per layer: the channel scalar targets read.
    channels: Vec<Channel>,
    /// Per layer: colour from premultiplied texels (divide by alpha).
    straight: Vec<bool>,
    /// Per layer: the texel's colour is used as it is (not straightened,
    /// factor 1).
    plain: Vec<bool>,
    /// Whether lookups need world positions (procedural textures, bump on
    /// solid textures, projector lights).
    needs_context: bool,
    /// Composited per sample in depth order (blend or mask), not in the
    /// opaque pass.
    transparent: bool,
    /// Alpha test threshold (mask), if any.
    cutoff: Option<f32>,
    /// The first image layer, for the mip-level and anisotropy views.
    debug_layer: Option<usize>,
}

impl MaterialPlan {
    fn new(m: &Material, textures: &[Texture], projectors: bool) -> MaterialPlan {
        let of = |mode: TextureMode| -> Vec<usize> {
            (0..m.layers.len())
                .filter(|&i| m.layers[i].mode == mode)
                .collect()
        };
        let replace = m
            .layers
            .iter()
            .rposition(|l| l.mode == TextureMode::Replace);
        let start = replace.map_or(0, |r| r + 1);
        let modulate: Vec<usize> = (start..m.layers.len())
            .filter(|&i| m.layers[i].mode == TextureMode::Modulate)
            .collect();
        let lit = replace.is_none();
        let keep = |v: Vec<usize>| if lit { v } else { Vec::new() };
        let diffuse = keep(of(TextureMode::Diffuse));
        let specular = keep(of(TextureMode::Specular));
        let shininess_maps = keep(of(TextureMode::Shininess));
        let emission = keep(of(TextureMode::Emission));
        let occlusion = keep(of(TextureMode::Occlusion));
        let perturb: Vec<usize> = keep(
            (0..m.layers.len())
                .filter(|&i| matches!(m.layers[i].mode, TextureMode::Bump | TextureMode::Normal))
                .collect(),
        );
        let (cutoff, alpha, transparent) = match m.alpha_mode {
            AlphaMode::Opaque => (None, Vec::new(), false),
            AlphaMode::Mask { cutoff } => (Some(cutoff), of(TextureMode::Alpha), true),
            AlphaMode::Blend => {
                let alpha = of(TextureMode::Alpha);
                let t = m.opacity < 1.0 || !alpha.is_empty();
                (None, alpha, t)
            }
        };
        let mut sampled: Vec<usize> = replace
            .into_iter()
            .chain(modulate.iter().copied())
            .chain(diffuse.iter().copied())
            .chain(specular.iter().copied())
            .chain(shininess_maps.iter().copied())
            .chain(alpha.iter().copied())
            .chain(emission.iter().copied())
            .chain(occlusion.iter().copied())
            .chain(
                perturb
                    .iter()
                    .copied()
                    .filter(|&i| m.layers[i].mode == TextureMode::Normal),
            )
            .collect();
        sampled.sort_unstable();
        let has_bump = perturb
            .iter()
            .any(|&i| m.layers[i].mode == TextureMode::Bump);
        let has_normal_map = perturb
            .iter()
            .any(|&i| m.layers[i].mode == TextureMode::Normal);
        let needs_context = projectors
            || sampled
                .iter()
                .chain(perturb.iter())
                .any(|&i| textures[m.layers[i].texture].needs_context());
        let channels = m
            .layers
            .iter()
            .map(|l| l.channel.resolve(l.mode, textures[l.texture].has_alpha()))
            .collect();
        let straight: Vec<bool> = m
            .layers
            .iter()
            .map(|l| !l.mode.is_scalar() && textures[l.texture].has_alpha())
            .collect();
        let plain = m
            .layers
            .iter()
            .zip(&straight)
            .map(|(l, &st)| !st && l.factor == 1.0)
            .collect();
        let debug_layer = sampled
            .iter()
            .chain(perturb.iter())
            .copied()
            .find(|&i| matches!(textures[m.layers[i].texture], Texture::Image { .. }));
        MaterialPlan {
            m: m.clone(),
            shininess: Exponent::new(m.m_shi),
            sampled,
            replace,
            modulate,
            diffuse,
            specular,
            shininess_maps,
            alpha,
            emission,
            occlusion,
            perturb,
            has_bump,
            has_normal_map,
            displace: m.has_layer(TextureMode::Displacement),
            channels,
            straight,
            plain,
            needs_context,
            transparent,
            cutoff,
            debug_layer,
        }
    }

    /// Whether samples need (u, v) and its derivatives.
    fn needs_uv(&self, debug: DebugView) -> bool {
        !self.sampled.is_empty() || !self.perturb.is_empty() || debug != DebugView::Off
    }
}

/// The texture modes a shading mode can honour (the lecture: with Gouraud
/// shading only the a-posteriori modulation works, unless the lighting terms
/// are interpolated separately; normal perturbation needs per-pixel lighting).
pub fn allowed_modes(shading: ShadingMode) -> &'static [TextureMode] {
    use TextureMode::*;
    match shading {
        ShadingMode::Gouraud => &[Replace, Modulate, Alpha, Displacement],
        ShadingMode::Flat | ShadingMode::GouraudSeparate => &[
            Replace,
            Modulate,
            Diffuse,
            Specular,
            Alpha,
            Emission,
            Occlusion,
            Displacement,
        ],
        ShadingMode::Phong => &TextureMode::ALL,
    }
}

/// Refuses materials that ask for more than the shading mode can do,
/// naming the material, the layer and the mode.
fn check_shading_rules(scene: &Scene) -> Result<()> {
    let allowed = allowed_modes(scene.shading);
    for (mi, m) in scene.materials.iter().enumerate() {
        if m.unlit {
            continue;
        }
        for (li, l) in m.layers.iter().enumerate() {
            if allowed.contains(&l.mode) {
                continue;
            }
            let name = scene
                .material_names
                .get(mi)
                .cloned()
                .unwrap_or_else(|| format!("#{mi}"));
            let names: Vec<&str> = allowed.iter().map(|m| m.name()).collect();
            let why = match l.mode {
                TextureMode::Bump | TextureMode::Normal | TextureMode::Shininess => {
                    "needs per-pixel lighting"
                }
                _ => "needs the lighting terms interpolated separately",
            };
            let message = format!(
                "material `{name}`, layer {li} (mode `{}`) {why}; shading = \"{}\" allows only {} \
                 (use shading = \"{}\")",
                l.mode.name(),
                scene.shading.name(),
                names.join(", "),
                if matches!(
                    l.mode,
                    TextureMode::Bump | TextureMode::Normal | TextureMode::Shininess
                ) {
                    "phong"
                } else {
                    "gouraud-separate\" or \"phong"
                },
            );
            return Err(if scene.path.as_os_str().is_empty() {
                Error::Parameter(message)
            } else {
                Error::scene(&scene.path, Some("shading".into()), message)
            });
        }
    }
    Ok(())
}

/// Everything the tiles share.
struct Frame<'a> {
    scene: &'a Scene,
    width: u32,
    height: u32,
    spp: u32,
    offsets: Vec<[i64; 2]>,
    footprint: f32,
    plans: Vec<MaterialPlan>,
    lights: Vec<PreparedLight>,
    eye: Vec3,
    a_glob: Vec3,
    debug: DebugView,
    setups: Vec<TriSetup>,
    /// Per set-up triangle, its light-sum planes (flat and Gouraud only).
    lit: Vec<[Plane; N_LIT]>,
    frames: Vec<[Plane; N_FRAME]>,
    /// Material of each set-up triangle (compact, for finding runs).
    materials: Vec<u32>,
    depth_planes: Vec<Plane>,
    /// Opaque triangles, rasterized into the depth buffer.
    raster: Vec<RasterTri>,
    bins: Bins,
    /// Transparent and cut-out triangles, rasterized into fragment lists.
    raster_t: Vec<RasterTri>,
    bins_t: Bins,
}

/// Sample positions inside a pixel in fixed point (0..256 per axis):
/// a `n x n` grid when `spp = n²`, else a rank-1 lattice (stratified in
/// both axes). One sample sits at the pixel centre.
pub fn sample_offsets(spp: u32) -> Vec<[i64; 2]> {
    let to_fixed = |f: f64| ((f * SUBPIXEL as f64).round() as i64).clamp(0, SUBPIXEL - 1);
    let n = (spp as f64).sqrt().round() as u32;
    if n * n == spp {
        let mut v = Vec::with_capacity(spp as usize);
        for sy in 0..n {
            for sx in 0..n {
                v.push([
                    to_fixed((sx as f64 + 0.5) / n as f64),
                    to_fixed((sy as f64 + 0.5) / n as f64),
                ]);
            }
        }
        v
    } else {
        // Generator near spp/φ, coprime with spp.
        let gcd = |mut a: u32, mut b: u32| {
            while b != 0 {
                (a, b) = (b, a % b);
            }
            a
        };
        let mut g = ((spp as f64) / 1.618_033_988_75).round().max(1.0) as u32;
        while gcd(g, spp) != 1 {
            g += 1;
        }
        (0..spp)
            .map(|k| {
                [
                    to_fixed((k as f64 + 0.5) / spp as f64),
                    to_fixed(((k * g % spp) as f64 + 0.5) / spp as f64),
                ]
            })
            .collect()
    }
}

/// Renders `scene`.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<Rendered> {
    let t0 = Instant::now();
    let img = scene.image;
    options.limits.check(&img)?;
    check_references(scene)?;
    check_shading_rules(scene)?;
    let (width, height) = (img.width, img.height);
    // The sampler's copies of the textures (made at load for loaded scenes).
    for t in &scene.textures {
        if let Texture::Image { pyramid, .. } = t {
            pyramid.prepare_sampling();
        }
    }

    // Camera and lights
    let view = scene.camera.view();
    let proj = scene.camera.projection(width as f64 / height as f64);
    let clip_from_world = proj * view;
    let eye = scene.camera.eye.as_vec3();
    let lights: Vec<PreparedLight> = scene.lights.iter().map(|l| l.prepare()).collect();
    let projectors = lights.iter().any(|l| l.projector.is_some());
    let plans: Vec<MaterialPlan> = scene
        .materials
        .iter()
        .map(|m| MaterialPlan::new(m, &scene.textures, projectors))
        .collect();

    // Displacement: tessellate and move the geometry first
    let dview = View {
        clip_from_world,
        width,
        height,
    };
    let displaced: Vec<Option<Mesh>> = scene
        .objects
        .par_iter()
        .map(|o| {
            let plan = &plans[o.material];
            if !plan.displace {
                return Ok(None);
            }
            displace(&o.mesh, &plan.m, &scene.textures, &dview)
                .map(Some)
                .map_err(|e| match e {
                    Error::Limits(m) => Error::Limits(format!("object `{}`: {m}", o.name)),
                    e => e,
                })
        })
        .collect::<Result<_>>()?;
    let meshes: Vec<&Mesh> = scene
        .objects
        .iter()
        .zip(&displaced)
        .map(|(o, d)| d.as_ref().unwrap_or(&o.mesh))
        .collect();

    // Tangent frames for the objects whose material perturbs normals
    let shading = scene.shading;
    let obj_frames: Vec<ObjectFrames> = scene
        .objects
        .par_iter()
        .zip(meshes.par_iter())
        .map(|(o, mesh)| {
            let plan = &plans[o.material];
            let phong = shading == ShadingMode::Phong;
            ObjectFrames {
                bump: (phong && plan.has_bump).then(|| uv_derivatives(mesh)),
                mikk: (phong && plan.has_normal_map).then(|| mikktspace(mesh)),
            }
        })
        .collect();

    // Triangle setup, in parallel chunks, concatenated in order
    let ctx = SetupCtx {
        clip_from_world,
        width,
        height,
        cull: scene.cull_backfaces,
        mode: shading,
        lights: &lights,
        textures: &scene.textures,
        plans: &plans,
        eye,
        a_glob: scene.a_glob,
    };
    let work: Vec<(usize, usize, usize)> = meshes
        .iter()
        .enumerate()
        .flat_map(|(o, mesh)| {
            let n = mesh.indices.len();
            (0..n.div_ceil(SETUP_CHUNK))
                .map(move |c| (o, c * SETUP_CHUNK, ((c + 1) * SETUP_CHUNK).min(n)))
        })
        .collect();
    let chunks: Vec<SetupChunk> = work
        .par_iter()
        .map(|&(o, a, b)| {
            let obj = &scene.objects[o];
            setup_chunk(&ctx, meshes[o], obj.material, &obj_frames[o], a, b)
        })
        .collect();
    // Exact capacities: growing these by doubling copied every triangle's
    // setup several times into fresh pages (a third of the setup time of a
    // million-triangle mesh went to those copies and their page faults).
    let total = |f: fn(&SetupChunk) -> usize| chunks.iter().map(f).sum::<usize>();
    let mut setups = Vec::with_capacity(total(|c| c.setups.len()));
    let mut lit = Vec::with_capacity(total(|c| c.lit.len()));
    let mut frames = Vec::with_capacity(total(|c| c.frames.len()));
    let mut depth_planes = Vec::with_capacity(total(|c| c.depth.len()));
    let mut rasters = Vec::with_capacity(total(|c| c.rasters.len()));
    for c in chunks {
        let base = setups.len() as u32;
        let fbase = frames.len() as u32;
        setups.extend(c.setups.into_iter().map(|mut s| {
            if s.frame != NO_FRAME {
                s.frame += fbase;
            }
            s
        }));
        lit.extend(c.lit);
        frames.extend(c.frames);
        depth_planes.extend(c.depth);
        rasters.extend(c.rasters.into_iter().map(|mut t| {
            t.tri += base;
            t
        }));
    }
    let transparent = |t: &RasterTri| plans[setups[t.tri as usize].material as usize].transparent;
    let n_t = rasters.iter().filter(|t| transparent(t)).count();
    let mut raster_t = Vec::with_capacity(n_t);
    let mut raster = Vec::with_capacity(rasters.len() - n_t);
    for t in rasters {
        if transparent(&t) {
            raster_t.push(t);
        } else {
            raster.push(t);
        }
    }
    let bins = Bins::new(&raster, width, height);
    let bins_t = Bins::new(&raster_t, width, height);
    let setup_ms = ms(t0);

    let materials = setups.iter().map(|t| t.material).collect();
    let frame = Frame {
        scene,
        materials,
        width,
        height,
        spp: img.spp,
        offsets: sample_offsets(img.spp),
        footprint: 1.0 / (img.spp as f32).sqrt(),
        plans,
        lights,
        eye,
        a_glob: scene.a_glob,
        debug: options.debug,
        setups,
        lit,
        frames,
        depth_planes,
        raster,
        bins,
        raster_t,
        bins_t,
    };

    // Tiles in parallel
    let t1 = Instant::now();
    let tiles = (frame.bins.tiles_x * frame.bins.tiles_y) as usize;
    let done = AtomicUsize::new(0);
    let (w, h) = (width as usize, height as usize);
    let mut out8 = Vec::new();
    let mut out32 = Vec::new();
    let target = match options.format {
        PixelFormat::U8 => {
            out8 = vec![0u8; w * h * 3];
            Target::U8(SharedPtr(out8.as_mut_ptr()))
        }
        PixelFormat::F32 => {
            out32 = vec![0f32; w * h * 3];
            Target::F32(SharedPtr(out32.as_mut_ptr()))
        }
    };
    let raster_ns = AtomicU64::new(0);
    let shade_ns = AtomicU64::new(0);
    (0..tiles)
        .into_par_iter()
        .for_each_init(Scratch::default, |scratch, t| {
            let (r, sh) = render_tile(&frame, t, scratch, &target);
            raster_ns.fetch_add(r, Ordering::Relaxed);
            shade_ns.fetch_add(sh, Ordering::Relaxed);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = options.progress {
                p(d, tiles);
            }
        });
    let tile_ms = ms(t1);
    let (raster_ns, shade_ns) = (raster_ns.into_inner(), shade_ns.into_inner());
    let data = match options.format {
        PixelFormat::U8 => TexelData::U8(out8),
        PixelFormat::F32 => TexelData::F32(out32),
    };
    let space = match (options.format, img.encoding) {
        (PixelFormat::U8, Encoding::Srgb) => ColorSpace::Srgb,
        _ => ColorSpace::Linear,
    };
    let image = Image::new(width, height, 3, space, data)?;
    let total_ns = (raster_ns + shade_ns).max(1) as f64;
    let stats = RenderStats {
        setup_ms,
        raster_ms: tile_ms * raster_ns as f64 / total_ns,
        shade_ms: tile_ms * shade_ns as f64 / total_ns,
        render_ms: ms(t0),
        triangles: frame.setups.len(),
        tiles,
    };
    Ok(Rendered { image, stats })
}

/// Refuses scenes built in code whose indices point nowhere (files are
/// checked when loaded), so that rendering never panics.
fn check_references(scene: &Scene) -> Result<()> {
    let nt = scene.textures.len();
    for (i, m) in scene.materials.iter().enumerate() {
        for l in &m.layers {
            if l.texture >= nt {
                return Err(Error::Parameter(format!(
                    "material {i}: layer texture {} of {nt}",
                    l.texture
                )));
            }
        }
    }
    for (i, l) in scene.lights.iter().enumerate() {
        if let Some(p) = &l.projector {
            if p.texture >= nt {
                return Err(Error::Parameter(format!(
                    "light {i}: projector texture {} of {nt}",
                    p.texture
                )));
            }
            if !matches!(l.kind, LightKind::Spot { .. }) {
                return Err(Error::Parameter(format!(
                    "light {i}: only spot lights can project a texture"
                )));
            }
        }
    }
    for o in &scene.objects {
        let mesh = &o.mesh;
        let n = mesh.positions.len();
        if o.material >= scene.materials.len() {
            return Err(Error::Parameter(format!(
                "object `{}`: material {} of {}",
                o.name,
                o.material,
                scene.materials.len()
            )));
        }
        if mesh.normals.len() != n || mesh.uvs.len() != n {
            return Err(Error::Parameter(format!(
                "object `{}`: {n} positions but {} normals and {} uvs",
                o.name,
                mesh.normals.len(),
                mesh.uvs.len()
            )));
        }
        if !mesh.tangents.is_empty() && mesh.tangents.len() != n {
            return Err(Error::Parameter(format!(
                "object `{}`: {n} positions but {} tangents",
                o.name,
                mesh.tangents.len()
            )));
        }
        if mesh.indices.iter().flatten().any(|&i| i as usize >= n) {
            return Err(Error::Parameter(format!(
                "object `{}`: a triangle index is out of range ({n} vertices)",
                o.name
            )));
        }
    }
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1000.0
}

const SETUP_CHUNK: usize = 1024;

/// Per-corner tangent frames of one object (only what its material needs).
struct ObjectFrames {
    bump: Option<Vec<[[Vec3; 2]; 3]>>,
    mikk: Option<Vec<[Vec4; 3]>>,
}

struct SetupCtx<'a> {
    clip_from_world: DMat4,
    width: u32,
    height: u32,
    cull: bool,
    mode: ShadingMode,
    lights: &'a [PreparedLight],
    textures: &'a [Texture],
    plans: &'a [MaterialPlan],
    eye: Vec3,
    a_glob: Vec3,
}

impl SetupCtx<'_> {
    /// Per-vertex (or per-face) light sums, projector lights looked up at
    /// the finest level (no footprint is known per vertex).
    fn lit(&self, plan: &MaterialPlan, p: Vec3, n: Vec3) -> LightSums {
        light_sums_tinted(
            self.lights,
            self.a_glob,
            p,
            n,
            self.eye,
            plan.shininess,
            |li| match &self.lights[li].projector {
                Some(pr) => projector_tint(self.textures, pr, p, Vec3::ZERO, Vec3::ZERO),
                None => Vec3::ONE,
            },
        )
    }
}

/// The colour a projector casts on world point `p` (black behind it and
/// outside its slide, with the default border wrap).
fn projector_tint(
    textures: &[Texture],
    pr: &PreparedProjector,
    p: Vec3,
    dpdx: Vec3,
    dpdy: Vec3,
) -> Vec3 {
    match pr.coords(p, dpdx, dpdy) {
        None => Vec3::ZERO,
        Some(uv) => {
            let ctx = TextureEvalContext {
                p,
                dpdx,
                dpdy,
                n: Vec3::ZERO,
                uv,
            };
            textures[pr.texture]
                .eval(pr.sampler.as_ref(), &ctx)
                .truncate()
        }
    }
}

struct SetupChunk {
    setups: Vec<TriSetup>,
    lit: Vec<[Plane; N_LIT]>,
    frames: Vec<[Plane; N_FRAME]>,
    depth: Vec<Plane>,
    rasters: Vec<RasterTri>,
}

fn setup_chunk(
    ctx: &SetupCtx,
    mesh: &Mesh,
    material: usize,
    obj_frames: &ObjectFrames,
    a: usize,
    b: usize,
) -> SetupChunk {
    let plan = &ctx.plans[material];
    let mut out = SetupChunk {
        setups: Vec::with_capacity(b - a),
        lit: Vec::new(),
        frames: Vec::new(),
        depth: Vec::with_capacity(b - a),
        rasters: Vec::with_capacity(b - a),
    };
    let per_vertex_light = matches!(
        ctx.mode,
        ShadingMode::Gouraud | ShadingMode::GouraudSeparate
    );
    let double_sided = plan.m.double_sided;
    for (t, idx) in mesh.indices[a..b].iter().enumerate() {
        let t = a + t;
        let vi = idx.map(|i| i as usize);
        let p = vi.map(|i| mesh.positions[i]);
        let clip =
            p.map(|p| ctx.clip_from_world * DVec4::new(p.x as f64, p.y as f64, p.z as f64, 1.0));
        // Degenerate in world space: skip.
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        if face.length_squared() == 0.0 {
            continue;
        }
        let Some(hom) = Homogeneous::new(&clip, ctx.width, ctx.height) else {
            continue;
        };
        let Some(poly) = raster::clip::clip_triangle(&clip) else {
            continue;
        };
        let id = out.setups.len() as u32;
        let before = out.rasters.len();
        raster::snap_polygon(&poly, ctx.width, ctx.height, ctx.cull, id, &mut out.rasters);
        if out.rasters.len() == before {
            continue;
        }
        let back = face.dot(ctx.eye - p[0]) < 0.0;
        let flip = if back && double_sided { -1.0 } else { 1.0 };
        let n = vi.map(|i| mesh.normals[i] * flip);
        let uv = vi.map(|i| mesh.uvs[i]);
        let f = |g: &dyn Fn(usize) -> f32| hom.plane([g(0) as f64, g(1) as f64, g(2) as f64]);
        let mut attr = [Plane::default(); N_ATTR];
        attr[A_U] = f(&|k| uv[k].x);
        attr[A_V] = f(&|k| uv[k].y);
        for c in 0..3 {
            attr[A_P + c] = f(&|k| p[k][c]);
            attr[A_N + c] = f(&|k| n[k][c]);
        }
        let q = hom.q();
        let mut lp = [Plane::default(); N_LIT];
        match ctx.mode {
            ShadingMode::Phong => {}
            _ if per_vertex_light => {
                let lit = [0, 1, 2].map(|k| ctx.lit(plan, p[k], n[k].normalize_or_zero()));
                for c in 0..3 {
                    lp[L_AMB + c] = f(&|k| lit[k].amb[c]);
                    lp[L_DIFF + c] = f(&|k| lit[k].diff[c]);
                    lp[L_SPEC + c] = f(&|k| lit[k].spec[c]);
                }
            }
            _ => {
                // Flat: the face normal, lit at the centroid.
                let face_n = face.normalize_or_zero() * flip;
                let centroid = (p[0] + p[1] + p[2]) / 3.0;
                let lit = ctx.lit(plan, centroid, face_n);
                for c in 0..3 {
                    lp[L_AMB + c] = q.scaled(lit.amb[c] as f64);
                    lp[L_DIFF + c] = q.scaled(lit.diff[c] as f64);
                    lp[L_SPEC + c] = q.scaled(lit.spec[c] as f64);
                    attr[A_N + c] = q.scaled(face_n[c] as f64);
                }
            }
        }
        // Tangent frames
        let mut frame = NO_FRAME;
        if obj_frames.bump.is_some() || obj_frames.mikk.is_some() {
            let mut fr = [Plane::default(); N_FRAME];
            if let Some(d) = &obj_frames.bump {
                let d = &d[t];
                for c in 0..3 {
                    fr[F_PU + c] = f(&|k| d[k][0][c]);
                    fr[F_PV + c] = f(&|k| d[k][1][c]);
                }
            }
            if let Some(m) = &obj_frames.mikk {
                let m = &m[t];
                let tb = [0, 1, 2].map(|k| {
                    let tv = m[k].truncate();
                    (tv, m[k].w * n[k].cross(tv))
                });
                for c in 0..3 {
                    fr[F_T + c] = f(&|k| tb[k].0[c]);
                    fr[F_B + c] = f(&|k| tb[k].1[c]);
                }
            }
            frame = out.frames.len() as u32;
            out.frames.push(fr);
        }
        // Window depth z_ndc/2 + 1/2 is linear in screen space.
        let zn = hom.plane([clip[0].z, clip[1].z, clip[2].z]);
        out.depth.push(Plane {
            a: 0.5 * zn.a,
            b: 0.5 * zn.b,
            c: 0.5 * zn.c + 0.5,
        });
        if ctx.mode != ShadingMode::Phong {
            out.lit.push(lp);
        }
        out.setups.push(TriSetup {
            material: material as u32,
            frame,
            q,
            attr,
        });
    }
    out
}

/// One batch of up to [`SPAN`] samples of one material, anywhere in the tile.
struct Batch {
    len: usize,
    ids: [u32; SPAN],
    x: [f64; SPAN],
    y: [f64; SPAN],
    /// Linear colour and coverage (alpha) per sample.
    out: [Vec4; SPAN],
}

impl Default for Batch {
    fn default() -> Self {
        Batch {
            len: 0,
            ids: [0; SPAN],
            x: [0.0; SPAN],
            y: [0.0; SPAN],
            out: [Vec4::ZERO; SPAN],
        }
    }
}

/// Per-thread buffers, reused across tiles.
#[derive(Default)]
struct Scratch {
    depth: Vec<f32>,
    ids: Vec<u32>,
    accum: Vec<Vec3>,
    /// This sample position's colour per pixel of the tile.
    color: Vec<Vec3>,
    frags: Vec<Fragment>,
    frag_rgba: Vec<Vec4>,
    order: Vec<u32>,
    batch: Box<Batch>,
    coords: Vec<TexCoord2D>,
    ctxs: Vec<TextureEvalContext>,
    tex: Vec<Vec<Vec4>>,
    w: Vec<f32>,
    light: Box<SpanLighting>,
}

/// The output image's samples, written by all tiles at once.
#[derive(Clone, Copy)]
struct SharedPtr<T>(*mut T);

// SAFETY: the pointer is only used by `write_rows`, where every tile writes
// only the rows of its own rectangle; tiles are disjoint, so no two threads
// ever touch the same element, and the buffer outlives the parallel loop.
unsafe impl<T> Send for SharedPtr<T> {}
unsafe impl<T> Sync for SharedPtr<T> {}

enum Target {
    U8(SharedPtr<u8>),
    F32(SharedPtr<f32>),
}

/// The `rect.width() * 3` samples of row `row` of `rect` in a `width`-wide
/// RGB image.
///
/// # Safety
/// `ptr` must point to a `width x height x 3` buffer containing `rect`, and
/// no other thread may access this row of `rect` at the same time.
unsafe fn row_slice<'a, T>(ptr: SharedPtr<T>, width: u32, rect: Rect, row: u32) -> &'a mut [T] {
    let start = ((rect.y0 + row) as usize * width as usize + rect.x0 as usize) * 3;
    // SAFETY: in bounds by the caller's contract; exclusive because tiles are disjoint.
    unsafe { std::slice::from_raw_parts_mut(ptr.0.add(start), rect.width() as usize * 3) }
}

fn tile_rect(frame: &Frame, t: usize) -> Rect {
    let tx = t as u32 % frame.bins.tiles_x;
    let ty = t as u32 / frame.bins.tiles_x;
    Rect {
        x0: tx * TILE_SIZE,
        y0: ty * TILE_SIZE,
        x1: ((tx + 1) * TILE_SIZE).min(frame.width),
        y1: ((ty + 1) * TILE_SIZE).min(frame.height),
    }
}

fn render_tile(frame: &Frame, t: usize, s: &mut Scratch, target: &Target) -> (u64, u64) {
    let rect = tile_rect(frame, t);
    let (tw, th) = (rect.width() as usize, rect.height() as usize);
    let n = tw * th;
    s.depth.resize(n, 1.0);
    s.ids.resize(n, NO_TRIANGLE);
    // Not cleared: the first sample position writes every sample (below).
    s.accum.resize(n, Vec3::ZERO);
    s.color.resize(n, Vec3::ZERO);
    let max_layers = frame
        .plans
        .iter()
        .map(|p| p.m.layers.len())
        .max()
        .unwrap_or(0);
    if s.tex.len() < max_layers {
        s.tex.resize(max_layers, Vec::new());
    }
    for layer in &mut s.tex {
        layer.resize(SPAN, Vec4::ZERO);
    }
    s.coords.resize(SPAN, TexCoord2D::default());
    s.ctxs.resize(SPAN, TextureEvalContext::default());
    s.w.resize(SPAN, 0.0);
    if s.light.tint.len() < frame.lights.len() {
        s.light.tint.resize(frame.lights.len(), [[1.0; SPAN]; 3]);
    }
    let bin = &frame.bins.bins[t];
    let bin_t = &frame.bins_t.bins[t];
    let background = frame.scene.image.background;
    let (mut raster_ns, mut shade_ns) = (0u128, 0u128);

    for (pass, off) in frame.offsets.iter().enumerate() {
        // The first sample position writes the accumulator instead of adding
        // to it: every row is covered by background and material runs, so
        // every sample is written (no clearing needed). `0 + x == x` except
        // for x = -0, which the encoders give the same code, and which the
        // float output turns into +0 (see the end).
        let first = pass == 0;
        let ta = Instant::now();
        s.depth[..n].fill(1.0);
        s.ids[..n].fill(NO_TRIANGLE);
        if !bin.is_empty() {
            raster::rasterize_tile(
                rect,
                &frame.raster,
                bin,
                &frame.depth_planes,
                *off,
                &mut s.depth[..n],
                &mut s.ids[..n],
            );
        }
        s.frags.clear();
        if !bin_t.is_empty() {
            raster::rasterize_fragments(
                rect,
                &frame.raster_t,
                bin_t,
                &frame.depth_planes,
                *off,
                &s.depth[..n],
                &mut s.frags,
            );
        }
        let tb = Instant::now();
        // Without fragments, colours go straight into the accumulator.
        let direct = s.frags.is_empty();
        let (sx, sy) = (
            off[0] as f64 / SUBPIXEL as f64,
            off[1] as f64 / SUBPIXEL as f64,
        );
        for row in 0..th {
            let y = (rect.y0 as usize + row) as f64 + sy;
            let mut x = 0usize;
            while x < tw {
                let ids = &s.ids[row * tw..(row + 1) * tw];
                let id = ids[x];
                let mut end;
                if id == NO_TRIANGLE {
                    end = run_end(ids, x + 1, NO_TRIANGLE);
                    if direct && first {
                        s.accum[row * tw + x..row * tw + end].fill(background);
                    } else if direct {
                        for a in &mut s.accum[row * tw + x..row * tw + end] {
                            *a += background;
                        }
                    } else {
                        s.color[row * tw + x..row * tw + end].fill(background);
                    }
                } else {
                    // A run of samples with one material (any triangles).
                    let mat = frame.materials[id as usize];
                    // The material is looked up only where the triangle changes.
                    end = run_end(ids, x + 1, id);
                    while end < tw {
                        let next = ids[end];
                        if next == NO_TRIANGLE || frame.materials[next as usize] != mat {
                            break;
                        }
                        end = run_end(ids, end + 1, next);
                    }
                    let x0 = (rect.x0 as usize + x) as f64 + sx;
                    let dest = match (direct, first) {
                        (true, true) => RunDest::Write,
                        (true, false) => RunDest::Add,
                        (false, _) => RunDest::Color,
                    };
                    shade_run(frame, mat, row * tw + x, x0, y, end - x, dest, s);
                }
                x = end;
            }
        }
        if !direct {
            if !s.frags.is_empty() {
                shade_fragments(frame, rect, sx, sy, s);
            }
            if first {
                s.accum[..n].copy_from_slice(&s.color[..n]);
            } else {
                for (a, c) in s.accum[..n].iter_mut().zip(&s.color[..n]) {
                    *a += *c;
                }
            }
        }
        raster_ns += (tb - ta).as_nanos();
        shade_ns += tb.elapsed().as_nanos();
    }

    // Box filter and encode
    let ta = Instant::now();
    let inv = 1.0 / frame.spp as f32;
    for row in 0..th {
        let acc = vec3_floats(&s.accum[row * tw..(row + 1) * tw]);
        match *target {
            Target::U8(ptr) => {
                // SAFETY: this tile owns this row of `rect` (tiles are disjoint).
                let out = unsafe { row_slice(ptr, frame.width, rect, row as u32) };
                match frame.scene.image.encoding {
                    Encoding::Srgb => encode_srgb8_row(acc, inv, out),
                    Encoding::Linear => encode_unorm8_row(acc, inv, out),
                }
            }
            Target::F32(ptr) => {
                // SAFETY: as above.
                let out = unsafe { row_slice(ptr, frame.width, rect, row as u32) };
                // `+ 0.0`: a sum that starts at +0 is never -0, so adding +0
                // makes the written-then-added sum exactly the sum from 0.
                for (o, &c) in out.iter_mut().zip(acc) {
                    *o = (c + 0.0) * inv;
                }
            }
        }
    }
    (
        raster_ns as u64,
        (shade_ns + ta.elapsed().as_nanos()) as u64,
    )
}

/// The end of the run of `v` in `ids` from `from`: the first index at or
/// after `from` whose id is not `v`, or `ids.len()`. Eight ids at a time
/// (a branch-free comparison that vectorises), then one at a time.
#[inline(always)]
fn run_end(ids: &[u32], from: usize, v: u32) -> usize {
    let mut i = from;
    while let Some(c) = ids.get(i..i + 8) {
        if c.iter().fold(0, |m, &id| m | (id ^ v)) != 0 {
            break;
        }
        i += 8;
    }
    while i < ids.len() && ids[i] == v {
        i += 1;
    }
    i
}

/// `k as f64` for every lane `k`.
const LANE_F64: [f64; SPAN] = {
    let mut t = [0.0; SPAN];
    let mut k = 0;
    while k < SPAN {
        t[k] = k as f64;
        k += 1;
    }
    t
};

/// Where [`shade_run`] puts its colours.
#[derive(Clone, Copy, PartialEq, Eq)]
enum RunDest {
    /// Written to `s.accum` (the first sample position, without fragments).
    Write,
    /// Added to `s.accum` (later sample positions, without fragments).
    Add,
    /// Written to `s.color` (to be composited with fragments).
    Color,
}

/// Shades a run of `len` consecutive opaque samples on one row that share a
/// material (their triangles are `s.ids[at..at + len]`), starting at film
/// position (`x0`, `y`), into `s.accum[at..]` or `s.color[at..]` (`dest`).
#[allow(clippy::too_many_arguments)]
fn shade_run(
    frame: &Frame,
    material: u32,
    at: usize,
    x0: f64,
    y: f64,
    len: usize,
    dest: RunDest,
    s: &mut Scratch,
) {
    let len = len.min(SPAN);
    let b = &mut *s.batch;
    b.len = len;
    b.ids[..len].copy_from_slice(&s.ids[at..at + len]);
    // `k as f64` from a table: the conversion from usize does not vectorise.
    for k in 0..len {
        b.x[k] = x0 + LANE_F64[k];
    }
    b.y[..len].fill(y);
    shade_batch(frame, material, s);
    let out = &s.batch.out[..len];
    match dest {
        RunDest::Write => {
            for (a, o) in s.accum[at..at + len].iter_mut().zip(out) {
                *a = o.truncate();
            }
        }
        RunDest::Add => {
            for (a, o) in s.accum[at..at + len].iter_mut().zip(out) {
                *a += o.truncate();
            }
        }
        RunDest::Color => {
            for (c, o) in s.color[at..at + len].iter_mut().zip(out) {
                *c = o.truncate();
            }
        }
    }
}

// `vec3_floats` relies on this layout.
const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);

/// The channels of `v` as one flat slice (x, y, z, x, ...).
fn vec3_floats(v: &[Vec3]) -> &[f32] {
    // SAFETY: glam's `Vec3` is `#[repr(C)] { x, y, z: f32 }` (12 bytes,
    // align 4, checked above), so `v` is `3 * v.len()` consecutive f32s,
    // borrowed for the same lifetime.
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f32, v.len() * 3) }
}

/// Shades the fragments of transparent and cut-out triangles, then
/// composites them over the opaque colour, front to back per sample:
/// `c = Σ_i T_i α_i c_i + T_n c_opaque`, `T_i = Π_{j<i} (1 − α_j)`.
/// Fragments are ordered by depth (then triangle), so the result does not
/// depend on the order the triangles come in.
fn shade_fragments(frame: &Frame, rect: Rect, sx: f64, sy: f64, s: &mut Scratch) {
    let tw = rect.width();
    // Shade in (material, triangle, sample) order, a batch at a time.
    s.frags
        .sort_unstable_by_key(|f| (frame.materials[f.tri as usize], f.tri, f.at));
    let nf = s.frags.len();
    s.frag_rgba.resize(nf, Vec4::ZERO);
    let mut i = 0;
    while i < nf {
        let mat = frame.materials[s.frags[i].tri as usize];
        let mut j = i;
        {
            let b = &mut *s.batch;
            while j < nf && j - i < SPAN && frame.materials[s.frags[j].tri as usize] == mat {
                let f = s.frags[j];
                let k = j - i;
                b.ids[k] = f.tri;
                b.x[k] = (rect.x0 + f.at % tw) as f64 + sx;
                b.y[k] = (rect.y0 + f.at / tw) as f64 + sy;
                j += 1;
            }
            b.len = j - i;
        }
        shade_batch(frame, mat, s);
        s.frag_rgba[i..j].copy_from_slice(&s.batch.out[..j - i]);
        i = j;
    }
    // Composite each sample's fragments front to back.
    s.order.clear();
    s.order.extend(0..nf as u32);
    let frags = &s.frags;
    s.order.sort_unstable_by_key(|&k| {
        let f = &frags[k as usize];
        (f.at, f.z.to_bits(), f.tri)
    });
    let mut g = 0;
    while g < nf {
        let at = frags[s.order[g] as usize].at;
        let mut c = Vec3::ZERO;
        let mut transmit = 1.0f32;
        while g < nf && frags[s.order[g] as usize].at == at {
            let rgba = s.frag_rgba[s.order[g] as usize];
            let a = rgba.w.clamp(0.0, 1.0);
            c += (transmit * a) * rgba.truncate();
            transmit *= 1.0 - a;
            g += 1;
        }
        let o = &mut s.color[at as usize];
        *o = c + transmit * *o;
    }
}

/// `mix(1, t, f) = f t + (1 − f)`: a layer's value blended by its factor
/// (exactly `t` for `f = 1`).
#[inline(always)]
fn blend1(t: f32, f: f32) -> f32 {
    f * t + (1.0 - f)
}

/// A colour layer's value at lane `k`, straight (not premultiplied) and
/// blended by the layer's factor.
#[inline(always)]
fn layer_color(plan: &MaterialPlan, tex: &[Vec<Vec4>], li: usize, k: usize) -> Vec3 {
    let t = tex[li][k];
    if plan.plain[li] {
        return t.truncate();
    }
    let mut rgb = t.truncate();
    if plan.straight[li] && t.w > 0.0 {
        rgb /= t.w;
    }
    let f = plan.m.layers[li].factor;
    f * rgb + Vec3::splat(1.0 - f)
}

/// A scalar layer's value at lane `k`, blended by the layer's factor.
#[inline(always)]
fn layer_scalar(plan: &MaterialPlan, tex: &[Vec<Vec4>], li: usize, k: usize) -> f32 {
    blend1(plan.channels[li].pick(tex[li][k]), plan.m.layers[li].factor)
}

/// Looks up `layer` at `coords` (the mesh's uvs; the layer's transform is
/// applied here), with `ctxs` for procedural textures.
fn lookup_layer(
    texture: &Texture,
    layer: &crate::material::TextureLayer,
    coords: &[TexCoord2D],
    ctxs: &[TextureEvalContext],
    out: &mut [Vec4],
) {
    let len = coords.len().min(out.len());
    let identity = layer.uv.is_identity();
    match texture {
        Texture::Image { pyramid, sampler } => {
            let sampler = layer.sampler.as_ref().unwrap_or(sampler);
            if identity {
                sampler.sample_batch(pyramid, &coords[..len], &mut out[..len]);
            } else {
                let mut tmp = [TexCoord2D::default(); SPAN];
                for k in 0..len.min(SPAN) {
                    tmp[k] = layer.uv.apply(coords[k]);
                }
                sampler.sample_batch(pyramid, &tmp[..len], &mut out[..len]);
            }
        }
        Texture::Procedural(p) => {
            for k in 0..len.min(ctxs.len()) {
                let mut c = ctxs[k];
                c.uv = layer.uv.apply(coords[k]);
                out[k] = p.eval(&c);
            }
        }
    }
}

/// A 3-vector attribute of planes `planes[i..i + 3]` at (x, y), times `w`.
#[inline(always)]
fn plane_vec(planes: &[Plane], i: usize, x: f64, y: f64, w: f32) -> Vec3 {
    Vec3::new(
        planes[i].at(x, y) as f32,
        planes[i + 1].at(x, y) as f32,
        planes[i + 2].at(x, y) as f32,
    ) * w
}

/// Shades the samples of `s.batch` (one material), writing `s.batch.out`.
#[inline(never)]
fn shade_batch(frame: &Frame, material: u32, s: &mut Scratch) {
    let plan = &frame.plans[material as usize];
    let m = &plan.m;
    let fp = frame.footprint;
    let debug = frame.debug;
    let textures = &frame.scene.textures;
    let Scratch {
        batch,
        coords,
        ctxs,
        tex,
        w: ws,
        light: sl,
        ..
    } = s;
    let b = &mut **batch;
    let len = b.len.min(SPAN);

    // Interpolation: 1/w, uv and its derivatives, per sub-run of one triangle
    let needs_uv = plan.needs_uv(debug);
    let mut k0 = 0;
    while k0 < len {
        let id = b.ids[k0];
        let k1 = run_end(&b.ids[..len], k0 + 1, id);
        let tri = &frame.setups[id as usize];
        let planes = interp::UvPlanes {
            q: &tri.q,
            uv: needs_uv.then_some((&tri.attr[A_U], &tri.attr[A_V])),
        };
        let r = k0..k1;
        interp::interpolate(
            planes,
            fp,
            &b.x[r.clone()],
            &b.y[r.clone()],
            &mut ws[r.clone()],
            &mut coords[r],
        );
        k0 = k1;
    }
    if plan.needs_context {
        fill_contexts(frame, b, len, fp, ws, coords, ctxs);
    }

    // Texture lookups, one batch per layer
    for &li in &plan.sampled {
        let layer = &m.layers[li];
        lookup_layer(
            &textures[layer.texture],
            layer,
            &coords[..len],
            &ctxs[..len],
            &mut tex[li][..len],
        );
    }

    let phong = frame.scene.shading == ShadingMode::Phong;
    let lit = !m.unlit && plan.replace.is_none();

    // Position and normal for per-pixel lighting: per triangle sub-run, a
    // value at its first sample (f64) and an f32 step.
    if phong && (lit || debug == DebugView::Normals) {
        let mut k0 = 0;
        while k0 < len {
            let id = b.ids[k0];
            let mut k1 = k0 + 1;
            while k1 < len && b.ids[k1] == id && b.y[k1] == b.y[k0] && b.x[k1] == b.x[k1 - 1] + 1.0
            {
                k1 += 1;
            }
            let tri = &frame.setups[id as usize];
            let (xk, y) = (b.x[k0], b.y[k0]);
            for c in 0..3 {
                let (pp, pn) = (&tri.attr[A_P + c], &tri.attr[A_N + c]);
                let (p0, pa) = (pp.at(xk, y) as f32, pp.a as f32);
                let (n0, na) = (pn.at(xk, y) as f32, pn.a as f32);
                let (lp, ln) = (&mut sl.p[c], &mut sl.n[c]);
                for k in k0..k1 {
                    let j = (k - k0) as f32;
                    lp[k] = (p0 + pa * j) * ws[k];
                    ln[k] = n0 + na * j;
                }
            }
            k0 = k1;
        }
        if !plan.perturb.is_empty() {
            perturb_normals(frame, plan, b, len, ws, coords, ctxs, tex, sl);
        }
    }

    // Coverage
    let mut alpha = [1.0f32; SPAN];
    if plan.transparent {
        for k in 0..len {
            let mut a = m.opacity;
            for &li in &plan.alpha {
                a *= layer_scalar(plan, tex, li, k);
            }
            alpha[k] = match plan.cutoff {
                Some(c) => (a >= c) as u32 as f32,
                None => a,
            };
        }
    }

    // The maps' products are plain functions, inlined: as closures they were
    // called out of line per sample and returned through memory.
    let only_diffuse =
        plan.specular.is_empty() && plan.emission.is_empty() && plan.occlusion.is_empty();

    let out = &mut b.out;
    if let Some(r) = plan.replace {
        // Replace: lighting is not evaluated at all.
        if plan.modulate.is_empty() && plan.plain[r] {
            // The texel's colour as it is (`layer_color` of a plain layer).
            for (o, (t, &a)) in out[..len].iter_mut().zip(tex[r][..len].iter().zip(&alpha)) {
                *o = t.truncate().extend(a);
            }
        } else if plan.modulate.is_empty() {
            for k in 0..len {
                out[k] = layer_color(plan, tex, r, k).extend(alpha[k]);
            }
        } else {
            for k in 0..len {
                out[k] = modulated(plan, tex, k, layer_color(plan, tex, r, k)).extend(alpha[k]);
            }
        }
    } else if m.unlit {
        for k in 0..len {
            let td = color_product(plan, tex, &plan.diffuse, k);
            out[k] = modulated(plan, tex, k, m.m_diff * td).extend(alpha[k]);
        }
    } else if phong {
        // Shininess maps and projector lights, then the lights.
        let per_lane_shi = !plan.shininess_maps.is_empty();
        if per_lane_shi {
            for k in 0..len {
                let mut e = m.m_shi;
                for &li in &plan.shininess_maps {
                    e *= layer_scalar(plan, tex, li, k);
                }
                sl.shi[k] = e.max(0.0);
            }
        }
        for (li, l) in frame.lights.iter().enumerate() {
            if let Some(pr) = &l.projector {
                for k in 0..len {
                    let c = &ctxs[k];
                    let t = projector_tint(textures, pr, c.p, c.dpdx, c.dpdy);
                    for ch in 0..3 {
                        sl.tint[li][ch][k] = t[ch];
                    }
                }
            }
        }
        light_sums_span(
            &frame.lights,
            frame.a_glob,
            frame.eye,
            (!per_lane_shi).then_some(plan.shininess),
            sl,
            len,
        );
        for k in 0..len {
            let amb = Vec3::new(sl.amb[0][k], sl.amb[1][k], sl.amb[2][k]);
            let diff = Vec3::new(sl.diff[0][k], sl.diff[1][k], sl.diff[2][k]);
            let spec = Vec3::new(sl.spec[0][k], sl.spec[1][k], sl.spec[2][k]);
            let c = total(plan, tex, k, only_diffuse, amb, diff, spec);
            out[k] = modulated(plan, tex, k, c).extend(alpha[k]);
        }
    } else {
        // Flat and Gouraud: the light sums interpolated from the vertices.
        let separate = frame.scene.shading != ShadingMode::Gouraud;
        for k in 0..len {
            let lp = &frame.lit[b.ids[k] as usize];
            let (x, y, w) = (b.x[k], b.y[k], ws[k]);
            let amb = plane_vec(lp, L_AMB, x, y, w);
            let diff = plane_vec(lp, L_DIFF, x, y, w);
            let spec = plane_vec(lp, L_SPEC, x, y, w);
            let c = if separate {
                total(plan, tex, k, only_diffuse, amb, diff, spec)
            } else {
                m.m_emi + m.m_amb * amb + m.m_diff * diff + m.m_spec * spec
            };
            out[k] = modulated(plan, tex, k, c).extend(alpha[k]);
        }
    }

    if debug != DebugView::Off {
        for k in 0..len {
            let c = match debug {
                DebugView::Off => unreachable!("handled above"),
                DebugView::Uv => {
                    let c = coords[k];
                    Vec3::new(c.u.rem_euclid(1.0), c.v.rem_euclid(1.0), 0.0)
                }
                DebugView::Normals => {
                    let n = if phong {
                        Vec3::new(sl.n[0][k], sl.n[1][k], sl.n[2][k])
                    } else {
                        let tri = &frame.setups[b.ids[k] as usize];
                        plane_vec(&tri.attr, A_N, b.x[k], b.y[k], ws[k])
                    };
                    let n = n.normalize_or_zero();
                    srgb_color(n * 0.5 + Vec3::splat(0.5))
                }
                DebugView::MipLevel | DebugView::Anisotropy => {
                    debug_footprint(frame, plan, debug, coords[k])
                }
            };
            out[k] = c.extend(out[k].w);
        }
    }
}

/// `c` times the `modulate` layers at lane `k`.
#[inline(always)]
fn modulated(plan: &MaterialPlan, tex: &[Vec<Vec4>], k: usize, c: Vec3) -> Vec3 {
    if plan.modulate.is_empty() {
        c
    } else {
        c * color_product(plan, tex, &plan.modulate, k)
    }
}

/// The product of the colour layers `list` at lane `k` (1 without any).
#[inline(always)]
fn color_product(plan: &MaterialPlan, tex: &[Vec<Vec4>], list: &[usize], k: usize) -> Vec3 {
    let mut t = Vec3::ONE;
    for &li in list {
        t *= layer_color(plan, tex, li, k);
    }
    t
}

/// `i_tot = m_emi ⊗ t_e + (m_amb ⊗ t_d t_o) ⊗ A + (m_diff ⊗ t_d) ⊗ D + (m_spec ⊗ t_s) ⊗ S`
/// at lane `k`, with the maps' products `t_x` (only the diffuse one when
/// `only_diffuse`).
#[inline(always)]
fn total(
    plan: &MaterialPlan,
    tex: &[Vec<Vec4>],
    k: usize,
    only_diffuse: bool,
    amb: Vec3,
    diff: Vec3,
    spec: Vec3,
) -> Vec3 {
    let m = &plan.m;
    let td = color_product(plan, tex, &plan.diffuse, k);
    if only_diffuse {
        m.m_emi + (m.m_amb * td) * amb + (m.m_diff * td) * diff + m.m_spec * spec
    } else {
        let mut to = 1.0;
        for &li in &plan.occlusion {
            to *= layer_scalar(plan, tex, li, k);
        }
        m.m_emi * color_product(plan, tex, &plan.emission, k)
            + (m.m_amb * td * to) * amb
            + (m.m_diff * td) * diff
            + (m.m_spec * color_product(plan, tex, &plan.specular, k)) * spec
    }
}

/// Linear colour that displays as sRGB colour `c`.
fn srgb_color(c: Vec3) -> Vec3 {
    Vec3::new(
        srgb_to_linear(c.x.clamp(0.0, 1.0)),
        srgb_to_linear(c.y.clamp(0.0, 1.0)),
        srgb_to_linear(c.z.clamp(0.0, 1.0)),
    )
}

/// Colours of mip levels 0, 1, 2, ... in the mip-level view (sRGB).
const LEVEL_COLORS: [[f32; 3]; 8] = [
    [0.85, 0.85, 0.85],
    [0.20, 0.40, 0.95],
    [0.10, 0.75, 0.85],
    [0.20, 0.80, 0.25],
    [0.95, 0.85, 0.15],
    [0.95, 0.50, 0.10],
    [0.90, 0.15, 0.15],
    [0.70, 0.20, 0.80],
];

/// The mip-level or anisotropy view of the first image layer at `tc`.
fn debug_footprint(frame: &Frame, plan: &MaterialPlan, view: DebugView, tc: TexCoord2D) -> Vec3 {
    let Some(li) = plan.debug_layer else {
        return srgb_color(Vec3::splat(0.35));
    };
    let layer = &plan.m.layers[li];
    let Texture::Image { pyramid, sampler } = &frame.scene.textures[layer.texture] else {
        return srgb_color(Vec3::splat(0.35));
    };
    let sampler = layer.sampler.as_ref().unwrap_or(sampler);
    let tc = layer.uv.apply(tc);
    if view == DebugView::MipLevel {
        let (_, info) = sampler.sample_with_info(pyramid, tc);
        let lod = info.lod.clamp(0.0, (LEVEL_COLORS.len() - 1) as f32);
        let i = (lod as usize).min(LEVEL_COLORS.len() - 2);
        let f = lod - i as f32;
        let (a, c) = (Vec3::from(LEVEL_COLORS[i]), Vec3::from(LEVEL_COLORS[i + 1]));
        srgb_color(a + f * (c - a))
    } else {
        // The footprint's axis ratio in texels: singular values of the
        // Jacobian [[du/dx, du/dy], [dv/dx, dv/dy]] scaled to texels.
        let base = pyramid.base();
        let (wd, ht) = (base.width() as f32, base.height() as f32);
        let (a, bb, c, d) = (tc.dudx * wd, tc.dudy * wd, tc.dvdx * ht, tc.dvdy * ht);
        let (p, q) = (a * a + bb * bb, c * c + d * d);
        let r = a * c + bb * d;
        let mean = 0.5 * (p + q);
        let disc = (0.25 * (p - q) * (p - q) + r * r).sqrt();
        let (l1, l2) = (mean + disc, (mean - disc).max(0.0));
        let ratio = if l2 > 0.0 { (l1 / l2).sqrt() } else { 64.0 };
        let t = (ratio.max(1.0).log2() / 4.0).clamp(0.0, 1.0);
        let [r8, g8, b8] = crate::color::heat_ramp(t);
        Vec3::new(
            srgb8_to_linear(r8),
            srgb8_to_linear(g8),
            srgb8_to_linear(b8),
        )
    }
}

/// Blinn's bump mapping and tangent-space normal maps, layer by layer, on
/// the lanes' normals `sl.n` (see docs/bump.md).
///
/// Bump: with `n̂` the unit normal and the offset surface `P' = P + h n̂`,
/// `P'_u ≈ P_u + h_u n̂`, `P'_v ≈ P_v + h_v n̂` (the `h n̂_u` terms are
/// dropped, as Blinn does), so
/// `N' = P'_u × P'_v = P_u × P_v + h_u (n̂ × P_v) + h_v (P_u × n̂)`.
/// `P_u × P_v` is replaced by `|P_u × P_v| n̂` so that smooth normals stay
/// smooth, and the perturbation's sign follows the uv orientation (mirrored
/// uvs). `h_u`, `h_v` are central differences over half the footprint
/// (at least half a texel), so bumps fade with the filtered texture.
///
/// Normal maps: `n' = normalize(m_x t + m_y b + m_z n̂)` with
/// `m = 2 c − 1` (green negated for DirectX maps, x and y scaled by the
/// layer factor as glTF's `normalTexture.scale`) and the interpolated
/// MikkTSpace `t`, `b = w n × t`.
#[allow(clippy::too_many_arguments)]
fn perturb_normals(
    frame: &Frame,
    plan: &MaterialPlan,
    b: &Batch,
    len: usize,
    ws: &[f32],
    coords: &[TexCoord2D],
    ctxs: &[TextureEvalContext],
    tex: &mut [Vec<Vec4>],
    sl: &mut SpanLighting,
) {
    let textures = &frame.scene.textures;
    let mut n = [Vec3::ZERO; SPAN];
    for k in 0..len {
        n[k] = Vec3::new(sl.n[0][k], sl.n[1][k], sl.n[2][k]).normalize_or_zero();
    }
    let frame_of = |k: usize| {
        let tri = &frame.setups[b.ids[k] as usize];
        (tri.frame != NO_FRAME).then(|| &frame.frames[tri.frame as usize])
    };
    for &li in &plan.perturb {
        let layer = &plan.m.layers[li];
        let texture = &textures[layer.texture];
        match layer.mode {
            TextureMode::Normal => {
                let green = if layer.green == GreenAxis::Dx {
                    -1.0
                } else {
                    1.0
                };
                for k in 0..len {
                    let Some(fr) = frame_of(k) else { continue };
                    let (x, y, w) = (b.x[k], b.y[k], ws[k]);
                    let t = plane_vec(fr, F_T, x, y, w);
                    let bt = plane_vec(fr, F_B, x, y, w);
                    let c = tex[li][k];
                    let mx = (2.0 * c.x - 1.0) * layer.factor;
                    let my = (2.0 * c.y - 1.0) * layer.factor * green;
                    let mz = 2.0 * c.z - 1.0;
                    let np = (mx * t + my * bt + mz * n[k]).normalize_or_zero();
                    if np != Vec3::ZERO {
                        n[k] = np;
                    }
                }
            }
            TextureMode::Bump => {
                // Finite-difference steps: half the footprint's extent, at
                // least half a texel of the finest level.
                let (tw, th) = match texture {
                    Texture::Image { pyramid, .. } => {
                        let base = pyramid.base();
                        (base.width() as f32, base.height() as f32)
                    }
                    Texture::Procedural(_) => (4096.0, 4096.0),
                };
                let [a, _, c, _] = layer.uv.m;
                let [_, bb, _, d] = layer.uv.m;
                let su = (a * a + c * c).sqrt().max(1e-12);
                let sv = (bb * bb + d * d).sqrt().max(1e-12);
                let mut du = [0.0f32; SPAN];
                let mut dv = [0.0f32; SPAN];
                let mut pu = [Vec3::ZERO; SPAN];
                let mut pv = [Vec3::ZERO; SPAN];
                let mut shifted = [[TexCoord2D::default(); SPAN]; 4];
                let mut sctx = [[TextureEvalContext::default(); SPAN]; 4];
                let solid = texture.needs_context();
                for k in 0..len {
                    let tc = coords[k];
                    du[k] = (0.5 * (tc.dudx.abs() + tc.dudy.abs())).max(0.5 / (tw * su));
                    dv[k] = (0.5 * (tc.dvdx.abs() + tc.dvdy.abs())).max(0.5 / (th * sv));
                    if let Some(fr) = frame_of(k) {
                        let (x, y, w) = (b.x[k], b.y[k], ws[k]);
                        pu[k] = plane_vec(fr, F_PU, x, y, w);
                        pv[k] = plane_vec(fr, F_PV, x, y, w);
                    }
                    let steps = [
                        (du[k], 0.0, pu[k] * du[k]),
                        (-du[k], 0.0, -pu[k] * du[k]),
                        (0.0, dv[k], pv[k] * dv[k]),
                        (0.0, -dv[k], -pv[k] * dv[k]),
                    ];
                    for (j, (eu, ev, ep)) in steps.into_iter().enumerate() {
                        shifted[j][k] = TexCoord2D {
                            u: tc.u + eu,
                            v: tc.v + ev,
                            ..tc
                        };
                        if solid {
                            let mut cx = ctxs[k];
                            cx.p += ep;
                            sctx[j][k] = cx;
                        }
                    }
                }
                let mut h = [[Vec4::ZERO; SPAN]; 4];
                for j in 0..4 {
                    lookup_layer(
                        texture,
                        layer,
                        &shifted[j][..len],
                        if solid { &sctx[j][..len] } else { &ctxs[..len] },
                        &mut h[j][..len],
                    );
                }
                let ch = plan.channels[li];
                for k in 0..len {
                    if frame_of(k).is_none() {
                        continue;
                    }
                    let hu = layer.factor * (ch.pick(h[0][k]) - ch.pick(h[1][k])) / (2.0 * du[k]);
                    let hv = layer.factor * (ch.pick(h[2][k]) - ch.pick(h[3][k])) / (2.0 * dv[k]);
                    let nk = n[k];
                    let cross = pu[k].cross(pv[k]);
                    let sign = if cross.dot(nk) < 0.0 { -1.0 } else { 1.0 };
                    let np =
                        cross.length() * nk + sign * (hu * nk.cross(pv[k]) + hv * pu[k].cross(nk));
                    let np = np.normalize_or_zero();
                    if np != Vec3::ZERO {
                        n[k] = np;
                    }
                }
            }
            _ => {}
        }
    }
    for k in 0..len {
        for c in 0..3 {
            sl.n[c][k] = n[k][c];
        }
    }
}

/// Full evaluation contexts (world position, its derivatives, normal) for
/// procedural textures and projectors, from the same plane equations.
fn fill_contexts(
    frame: &Frame,
    b: &Batch,
    len: usize,
    fp: f32,
    ws: &[f32],
    coords: &[TexCoord2D],
    ctxs: &mut [TextureEvalContext],
) {
    for k in 0..len {
        let tri = &frame.setups[b.ids[k] as usize];
        let (x, y) = (b.x[k], b.y[k]);
        let (qa, qb) = (tri.q.a as f32, tri.q.b as f32);
        let w = ws[k];
        let mut p = Vec3::ZERO;
        let mut dpdx = Vec3::ZERO;
        let mut dpdy = Vec3::ZERO;
        let mut n = Vec3::ZERO;
        for c in 0..3 {
            let pl = &tri.attr[A_P + c];
            let v = pl.at(x, y) as f32 * w;
            p[c] = v;
            dpdx[c] = (pl.a as f32 - v * qa) * w * fp;
            dpdy[c] = (pl.b as f32 - v * qb) * w * fp;
            n[c] = tri.attr[A_N + c].at(x, y) as f32;
        }
        ctxs[k] = TextureEvalContext {
            p,
            dpdx,
            dpdy,
            n: n.normalize_or_zero(),
            uv: coords[k],
        };
    }
}
