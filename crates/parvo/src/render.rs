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

use crate::color::{linear_to_srgb8, unorm8, ColorSpace};
use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use crate::light::{Exponent, PreparedLight};
use crate::material::{Material, TextureMode};
use crate::math::{look_at, perspective};
use crate::raster::{
    self, Bins, Homogeneous, Plane, RasterTri, Rect, NO_TRIANGLE, SUBPIXEL, TILE_SIZE,
};
use crate::sampler::TexCoord2D;
use crate::scene::Scene;
use crate::shading::{light_sums, light_sums_span, ShadingMode, SpanLighting, SPAN};
use crate::texture::{Texture, TextureEvalContext};
use glam::{DMat4, DVec3, DVec4, Vec3, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// A perspective camera: `gluLookAt(eye, target, up)` and
/// `gluPerspective(fov_y, aspect = W/H, near, far)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: DVec3,
    /// Point looked at.
    pub target: DVec3,
    /// Up direction.
    pub up: DVec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f64,
    /// Near plane distance.
    pub near: f64,
    /// Far plane distance.
    pub far: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: 100.0,
        }
    }
}

impl Camera {
    /// `camera_from_world` (gluLookAt).
    pub fn view(&self) -> DMat4 {
        look_at(self.eye, self.target, self.up)
    }

    /// `clip_from_camera` (gluPerspective) for `aspect = width / height`.
    pub fn projection(&self, aspect: f64) -> DMat4 {
        perspective(self.fov_y_deg, aspect, self.near, self.far)
    }
}

/// How linear colour becomes output values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Encoding {
    /// 8-bit output is sRGB-encoded (exact IEC 61966-2-1 curve).
    #[default]
    Srgb,
    /// 8-bit output is `floor(255 c + 0.5)` (classic GL, no conversion).
    Linear,
}

/// The sample type of the rendered image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum PixelFormat {
    /// 8-bit RGB, clamped and encoded per [`Encoding`] (PNG).
    #[default]
    U8,
    /// Linear float RGB, unclamped (EXR).
    F32,
}

/// Image settings of a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour where no geometry is (linear RGB).
    pub background: Vec3,
    /// 8-bit output encoding.
    pub encoding: Encoding,
    /// Samples per pixel (stratified, box filter).
    pub spp: u32,
}

impl Default for ImageSettings {
    fn default() -> Self {
        ImageSettings {
            width: 640,
            height: 360,
            background: Vec3::ZERO,
            encoding: Encoding::Srgb,
            spp: 1,
        }
    }
}

/// Limits checked before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderLimits {
    /// Largest image side.
    pub max_side: u32,
    /// Largest samples per pixel.
    pub max_spp: u32,
    /// Largest frame memory (output image + per-tile buffers), bytes.
    pub max_bytes: u64,
}

impl Default for RenderLimits {
    fn default() -> Self {
        RenderLimits {
            max_side: 32768,
            max_spp: 4096,
            max_bytes: 4 << 30,
        }
    }
}

impl RenderLimits {
    /// Checks `image` against the limits: `Error::Parameter` for a zero
    /// size, `Error::Limits` for anything too large.
    pub fn check(&self, image: &ImageSettings) -> Result<()> {
        let (w, h, spp) = (image.width, image.height, image.spp);
        if w == 0 || h == 0 || spp == 0 {
            return Err(Error::Parameter(format!(
                "image {w}x{h} with {spp} samples per pixel: all must be at least 1"
            )));
        }
        if w > self.max_side || h > self.max_side {
            return Err(Error::Limits(format!(
                "image {w}x{h}: sides are limited to {} pixels",
                self.max_side
            )));
        }
        if spp > self.max_spp {
            return Err(Error::Limits(format!(
                "{spp} samples per pixel: limited to {}",
                self.max_spp
            )));
        }
        let bytes = frame_bytes(w, h);
        if bytes > self.max_bytes {
            return Err(Error::Limits(format!(
                "image {w}x{h} needs about {} MiB of frame memory, more than the limit of {} MiB",
                bytes >> 20,
                self.max_bytes >> 20
            )));
        }
        Ok(())
    }
}

/// Upper bound of the frame memory: float RGB output, plus the per-tile
/// results before assembly.
fn frame_bytes(w: u32, h: u32) -> u64 {
    w as u64 * h as u64 * 12 * 2
}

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
const A_AD: usize = 8;
const A_SP: usize = 11;
const N_ATTR: usize = 14;

/// One set-up scene triangle: its material and the planes of `1/w` and
/// `attr/w` for every attribute slot.
#[derive(Clone, Copy, Debug)]
struct TriSetup {
    material: u32,
    q: Plane,
    attr: [Plane; N_ATTR],
}

/// What the shader needs of a material, decided once per render.
struct MaterialPlan {
    m: Material,
    shininess: Exponent,
    /// Layers to sample (index into `m.layers`).
    sampled: Vec<usize>,
    /// The last `replace` layer: lighting is skipped.
    replace: Option<usize>,
    /// `diffuse` layers (before any replace).
    diffuse: Vec<usize>,
    /// `modulate` layers after the last replace (or all, without one).
    modulate: Vec<usize>,
    /// Whether any sampled texture needs positions (procedural).
    needs_context: bool,
}

impl MaterialPlan {
    fn new(m: &Material, textures: &[Texture]) -> MaterialPlan {
        let replace = m
            .layers
            .iter()
            .rposition(|l| l.mode == TextureMode::Replace);
        let start = replace.map_or(0, |r| r + 1);
        let diffuse: Vec<usize> = if replace.is_some() {
            Vec::new()
        } else {
            (0..m.layers.len())
                .filter(|&i| m.layers[i].mode == TextureMode::Diffuse)
                .collect()
        };
        let modulate: Vec<usize> = (start..m.layers.len())
            .filter(|&i| m.layers[i].mode == TextureMode::Modulate)
            .collect();
        let mut sampled: Vec<usize> = replace
            .into_iter()
            .chain(diffuse.clone())
            .chain(modulate.clone())
            .collect();
        sampled.sort_unstable();
        let needs_context = sampled
            .iter()
            .any(|&i| textures[m.layers[i].texture].needs_context());
        MaterialPlan {
            m: m.clone(),
            shininess: Exponent::new(m.m_shi),
            sampled,
            replace,
            diffuse,
            modulate,
            needs_context,
        }
    }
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
    setups: Vec<TriSetup>,
    /// Material of each set-up triangle (compact, for finding runs).
    materials: Vec<u32>,
    depth_planes: Vec<Plane>,
    raster: Vec<RasterTri>,
    bins: Bins,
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
    let (width, height) = (img.width, img.height);

    // Camera and lights
    let view = scene.camera.view();
    let proj = scene.camera.projection(width as f64 / height as f64);
    let clip_from_world = proj * view;
    let eye = scene.camera.eye.as_vec3();
    let lights: Vec<PreparedLight> = scene.lights.iter().map(|l| l.prepare()).collect();
    let plans: Vec<MaterialPlan> = scene
        .materials
        .iter()
        .map(|m| MaterialPlan::new(m, &scene.textures))
        .collect();

    // Triangle setup, in parallel chunks, concatenated in order
    let mode = scene.shading;
    let ctx = SetupCtx {
        clip_from_world,
        width,
        height,
        cull: scene.cull_backfaces,
        mode,
        lights: &lights,
        plans: &plans,
        eye,
        a_glob: scene.a_glob,
    };
    let work: Vec<(usize, usize, usize)> = scene
        .objects
        .iter()
        .enumerate()
        .flat_map(|(o, obj)| {
            let n = obj.mesh.indices.len();
            (0..n.div_ceil(SETUP_CHUNK))
                .map(move |c| (o, c * SETUP_CHUNK, ((c + 1) * SETUP_CHUNK).min(n)))
        })
        .collect();
    let chunks: Vec<(Vec<TriSetup>, Vec<Plane>, Vec<RasterTri>)> = work
        .par_iter()
        .map(|&(o, a, b)| setup_chunk(&ctx, scene, o, a, b))
        .collect();
    let mut setups = Vec::new();
    let mut depth_planes = Vec::new();
    let mut rasters = Vec::new();
    for (s, d, r) in chunks {
        let base = setups.len() as u32;
        setups.extend(s);
        depth_planes.extend(d);
        rasters.extend(r.into_iter().map(|mut t| {
            t.tri += base;
            t
        }));
    }
    let bins = Bins::new(&rasters, width, height);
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
        setups,
        depth_planes,
        raster: rasters,
        bins,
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
    for (i, m) in scene.materials.iter().enumerate() {
        for l in &m.layers {
            if l.texture >= scene.textures.len() {
                return Err(Error::Parameter(format!(
                    "material {i}: layer texture {} of {}",
                    l.texture,
                    scene.textures.len()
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

struct SetupCtx<'a> {
    clip_from_world: DMat4,
    width: u32,
    height: u32,
    cull: bool,
    mode: ShadingMode,
    lights: &'a [PreparedLight],
    plans: &'a [MaterialPlan],
    eye: Vec3,
    a_glob: Vec3,
}

impl SetupCtx<'_> {
    /// Per-vertex (or per-face) lighting without textures: (ambient +
    /// diffuse, specular), each with the material colours applied.
    fn lit(&self, plan: &MaterialPlan, p: Vec3, n: Vec3) -> (Vec3, Vec3) {
        let m = &plan.m;
        if m.unlit {
            return (m.m_diff, Vec3::ZERO);
        }
        let s = light_sums(self.lights, self.a_glob, p, n, self.eye, plan.shininess);
        (m.m_amb * s.amb + m.m_diff * s.diff, m.m_spec * s.spec)
    }
}

fn setup_chunk(
    ctx: &SetupCtx,
    scene: &Scene,
    object: usize,
    a: usize,
    b: usize,
) -> (Vec<TriSetup>, Vec<Plane>, Vec<RasterTri>) {
    let obj = &scene.objects[object];
    let mesh = &obj.mesh;
    let plan = &ctx.plans[obj.material];
    let mut setups = Vec::with_capacity(b - a);
    let mut depth = Vec::with_capacity(b - a);
    let mut rasters = Vec::with_capacity(b - a);
    let per_vertex_light = matches!(
        ctx.mode,
        ShadingMode::Gouraud | ShadingMode::GouraudSeparate
    );
    for idx in &mesh.indices[a..b] {
        let vi = idx.map(|i| i as usize);
        let p = vi.map(|i| mesh.positions[i]);
        let clip =
            p.map(|p| ctx.clip_from_world * DVec4::new(p.x as f64, p.y as f64, p.z as f64, 1.0));
        // Degenerate in world space: skip.
        if (p[1] - p[0]).cross(p[2] - p[0]).length_squared() == 0.0 {
            continue;
        }
        let Some(hom) = Homogeneous::new(&clip, ctx.width, ctx.height) else {
            continue;
        };
        let Some(poly) = raster::clip::clip_triangle(&clip) else {
            continue;
        };
        let id = setups.len() as u32;
        let before = rasters.len();
        raster::snap_polygon(&poly, ctx.width, ctx.height, ctx.cull, id, &mut rasters);
        if rasters.len() == before {
            continue;
        }
        let n = vi.map(|i| mesh.normals[i]);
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
        match ctx.mode {
            ShadingMode::Phong => {}
            _ if per_vertex_light => {
                let lit = [0, 1, 2].map(|k| ctx.lit(plan, p[k], n[k].normalize_or_zero()));
                for c in 0..3 {
                    attr[A_AD + c] = f(&|k| lit[k].0[c]);
                    attr[A_SP + c] = f(&|k| lit[k].1[c]);
                }
            }
            _ => {
                // Flat: the face normal, lit at the centroid.
                let face_n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                let centroid = (p[0] + p[1] + p[2]) / 3.0;
                let (ad, sp) = ctx.lit(plan, centroid, face_n);
                for c in 0..3 {
                    attr[A_AD + c] = q.scaled(ad[c] as f64);
                    attr[A_SP + c] = q.scaled(sp[c] as f64);
                    attr[A_N + c] = q.scaled(face_n[c] as f64);
                }
            }
        }
        // Window depth z_ndc/2 + 1/2 is linear in screen space.
        let zn = hom.plane([clip[0].z, clip[1].z, clip[2].z]);
        depth.push(Plane {
            a: 0.5 * zn.a,
            b: 0.5 * zn.b,
            c: 0.5 * zn.c + 0.5,
        });
        setups.push(TriSetup {
            material: obj.material as u32,
            q,
            attr,
        });
    }
    (setups, depth, rasters)
}

/// Per-thread buffers, reused across tiles.
#[derive(Default)]
struct Scratch {
    depth: Vec<f32>,
    ids: Vec<u32>,
    accum: Vec<Vec3>,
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
    s.accum.clear();
    s.accum.resize(n, Vec3::ZERO);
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
        layer.resize(TILE_SIZE as usize, Vec4::ZERO);
    }
    s.coords.resize(TILE_SIZE as usize, TexCoord2D::default());
    s.ctxs
        .resize(TILE_SIZE as usize, TextureEvalContext::default());
    s.w.resize(TILE_SIZE as usize, 0.0);
    let bin = &frame.bins.bins[t];
    let background = frame.scene.image.background;
    let (mut raster_ns, mut shade_ns) = (0u128, 0u128);

    for off in &frame.offsets {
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
        let tb = Instant::now();
        let (sx, sy) = (
            off[0] as f64 / SUBPIXEL as f64,
            off[1] as f64 / SUBPIXEL as f64,
        );
        for row in 0..th {
            let y = (rect.y0 as usize + row) as f64 + sy;
            let mut x = 0usize;
            while x < tw {
                let id = s.ids[row * tw + x];
                let mut end = x + 1;
                if id == NO_TRIANGLE {
                    while end < tw && s.ids[row * tw + end] == NO_TRIANGLE {
                        end += 1;
                    }
                    for a in &mut s.accum[row * tw + x..row * tw + end] {
                        *a += background;
                    }
                } else {
                    // A run of samples with one material (any triangles).
                    let mat = frame.materials[id as usize];
                    while end < tw {
                        let next = s.ids[row * tw + end];
                        if next == NO_TRIANGLE || frame.materials[next as usize] != mat {
                            break;
                        }
                        end += 1;
                    }
                    let x0 = (rect.x0 as usize + x) as f64 + sx;
                    shade_run(frame, mat, row * tw + x, x0, y, end - x, s);
                }
                x = end;
            }
        }
        raster_ns += (tb - ta).as_nanos();
        shade_ns += tb.elapsed().as_nanos();
    }

    // Box filter and encode
    let ta = Instant::now();
    let inv = 1.0 / frame.spp as f32;
    for row in 0..th {
        let acc = &s.accum[row * tw..(row + 1) * tw];
        match *target {
            Target::U8(ptr) => {
                // SAFETY: this tile owns this row of `rect` (tiles are disjoint).
                let out = unsafe { row_slice(ptr, frame.width, rect, row as u32) };
                let px = out.chunks_exact_mut(3).zip(acc);
                match frame.scene.image.encoding {
                    Encoding::Srgb => {
                        for (o, c) in px {
                            let c = *c * inv;
                            o[0] = linear_to_srgb8(c.x);
                            o[1] = linear_to_srgb8(c.y);
                            o[2] = linear_to_srgb8(c.z);
                        }
                    }
                    Encoding::Linear => {
                        for (o, c) in px {
                            let c = *c * inv;
                            o[0] = unorm8(c.x);
                            o[1] = unorm8(c.y);
                            o[2] = unorm8(c.z);
                        }
                    }
                }
            }
            Target::F32(ptr) => {
                // SAFETY: as above.
                let out = unsafe { row_slice(ptr, frame.width, rect, row as u32) };
                for (o, c) in out.chunks_exact_mut(3).zip(acc) {
                    let c = *c * inv;
                    o.copy_from_slice(&[c.x, c.y, c.z]);
                }
            }
        }
    }
    (
        raster_ns as u64,
        (shade_ns + ta.elapsed().as_nanos()) as u64,
    )
}

/// Shades a run of `len` consecutive samples on one row that share a
/// material (their triangles are `s.ids[at..at + len]`), starting at film
/// position (`x0`, `y`), adding the colours to `s.accum[at..]`.
#[inline(never)]
fn shade_run(
    frame: &Frame,
    material: u32,
    at: usize,
    x0: f64,
    y: f64,
    len: usize,
    s: &mut Scratch,
) {
    let plan = &frame.plans[material as usize];
    let m = &plan.m;
    let fp = frame.footprint;
    let len = len.min(SPAN);

    // Interpolation: 1/w, uv and its derivatives, per sample from its own triangle
    for k in 0..len {
        let tri = &frame.setups[s.ids[at + k] as usize];
        let xk = x0 + k as f64;
        let q = tri.q.at(xk, y);
        let w = (1.0 / q) as f32;
        s.w[k] = w;
        if !plan.sampled.is_empty() {
            let (qa, qb) = (tri.q.a as f32, tri.q.b as f32);
            let (pu, pv) = (&tri.attr[A_U], &tri.attr[A_V]);
            let u = (pu.at(xk, y) as f32) * w;
            let v = (pv.at(xk, y) as f32) * w;
            s.coords[k] = TexCoord2D {
                u,
                v,
                dudx: (pu.a as f32 - u * qa) * w * fp,
                dvdx: (pv.a as f32 - v * qa) * w * fp,
                dudy: (pu.b as f32 - u * qb) * w * fp,
                dvdy: (pv.b as f32 - v * qb) * w * fp,
            };
        }
    }

    // Texture lookups, one batch per layer
    if !plan.sampled.is_empty() {
        if plan.needs_context {
            fill_contexts(frame, at, x0, y, len, fp, s);
        }
        for &li in &plan.sampled {
            let layer = &m.layers[li];
            let tex = &frame.scene.textures[layer.texture];
            let out = &mut s.tex[li][..len];
            let identity = layer.uv.is_identity();
            match tex {
                Texture::Image { pyramid, sampler } => {
                    let sampler = layer.sampler.as_ref().unwrap_or(sampler);
                    if identity {
                        sampler.sample_batch(pyramid, &s.coords[..len], out);
                    } else {
                        let mut tmp = [TexCoord2D::default(); SPAN];
                        for k in 0..len {
                            tmp[k] = layer.uv.apply(s.coords[k]);
                        }
                        sampler.sample_batch(pyramid, &tmp[..len], out);
                    }
                }
                Texture::Procedural(p) => {
                    for k in 0..len {
                        let mut c = s.ctxs[k];
                        if !identity {
                            c.uv = layer.uv.apply(c.uv);
                        }
                        out[k] = p.eval(&c);
                    }
                }
            }
        }
    }

    let acc = &mut s.accum[at..at + len];
    // Replace: lighting is not evaluated at all.
    if let Some(r) = plan.replace {
        let tex = &s.tex[r];
        if plan.modulate.is_empty() {
            for k in 0..len {
                acc[k] += tex[k].truncate();
            }
        } else {
            for k in 0..len {
                let mut c = tex[k].truncate();
                for &mi in &plan.modulate {
                    c *= s.tex[mi][k].truncate();
                }
                acc[k] += c;
            }
        }
        return;
    }

    let diffuse_tex = |k: usize| {
        let mut t = Vec3::ONE;
        for &di in &plan.diffuse {
            t *= s.tex[di][k].truncate();
        }
        t
    };
    let modulate = |k: usize, mut c: Vec3| {
        for &mi in &plan.modulate {
            c *= s.tex[mi][k].truncate();
        }
        c
    };

    if m.unlit {
        for k in 0..len {
            acc[k] += modulate(k, m.m_diff * diffuse_tex(k));
        }
        return;
    }

    let sl = &mut s.light;
    match frame.scene.shading {
        ShadingMode::Phong => {
            // Position and normal: per triangle sub-run, a value at its first
            // sample (f64) and an f32 step (these need no more precision).
            let mut k0 = 0;
            while k0 < len {
                let id = s.ids[at + k0];
                let mut k1 = k0 + 1;
                while k1 < len && s.ids[at + k1] == id {
                    k1 += 1;
                }
                let tri = &frame.setups[id as usize];
                let xk = x0 + k0 as f64;
                for c in 0..3 {
                    let (pp, pn) = (&tri.attr[A_P + c], &tri.attr[A_N + c]);
                    let (p0, pa) = (pp.at(xk, y) as f32, pp.a as f32);
                    let (n0, na) = (pn.at(xk, y) as f32, pn.a as f32);
                    let (lp, ln) = (&mut sl.p[c], &mut sl.n[c]);
                    for k in k0..k1 {
                        let j = (k - k0) as f32;
                        lp[k] = (p0 + pa * j) * s.w[k];
                        ln[k] = n0 + na * j;
                    }
                }
                k0 = k1;
            }
            light_sums_span(
                &frame.lights,
                frame.a_glob,
                frame.eye,
                plan.shininess,
                sl,
                len,
            );
            for k in 0..len {
                let t = diffuse_tex(k);
                let amb = Vec3::new(sl.amb[0][k], sl.amb[1][k], sl.amb[2][k]);
                let diff = Vec3::new(sl.diff[0][k], sl.diff[1][k], sl.diff[2][k]);
                let spec = Vec3::new(sl.spec[0][k], sl.spec[1][k], sl.spec[2][k]);
                let c = m.m_emi + (m.m_amb * t) * amb + (m.m_diff * t) * diff + m.m_spec * spec;
                acc[k] += modulate(k, c);
            }
        }
        mode => {
            let separate = mode != ShadingMode::Gouraud;
            for k in 0..len {
                let tri = &frame.setups[s.ids[at + k] as usize];
                let xk = x0 + k as f64;
                let w = s.w[k];
                let g = |i: usize| tri.attr[i].at(xk, y) as f32 * w;
                let a = Vec3::new(g(A_AD), g(A_AD + 1), g(A_AD + 2));
                let sc = Vec3::new(g(A_SP), g(A_SP + 1), g(A_SP + 2));
                let t = diffuse_tex(k);
                let c = if separate {
                    m.m_emi + a * t + sc
                } else {
                    (m.m_emi + a + sc) * t
                };
                acc[k] += modulate(k, c);
            }
        }
    }
}

/// Full evaluation contexts (world position, its derivatives, normal) for
/// procedural textures, from the same plane equations.
fn fill_contexts(frame: &Frame, at: usize, x0: f64, y: f64, len: usize, fp: f32, s: &mut Scratch) {
    for k in 0..len {
        let tri = &frame.setups[s.ids[at + k] as usize];
        let xk = x0 + k as f64;
        let (qa, qb) = (tri.q.a as f32, tri.q.b as f32);
        let w = s.w[k];
        let mut p = Vec3::ZERO;
        let mut dpdx = Vec3::ZERO;
        let mut dpdy = Vec3::ZERO;
        let mut n = Vec3::ZERO;
        for c in 0..3 {
            let pl = &tri.attr[A_P + c];
            let v = pl.at(xk, y) as f32 * w;
            p[c] = v;
            dpdx[c] = (pl.a as f32 - v * qa) * w * fp;
            dpdy[c] = (pl.b as f32 - v * qb) * w * fp;
            n[c] = tri.attr[A_N + c].at(xk, y) as f32;
        }
        s.ctxs[k] = TextureEvalContext {
            p,
            dpdx,
            dpdy,
            n: n.normalize_or_zero(),
            uv: s.coords[k],
        };
    }
}
