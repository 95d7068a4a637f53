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
//! derivatives are scaled by `1/sqrt(N)`. The value `u` itself is formed
//! in f64 and handed on in two parts, an even integer and the rest, so
//! that coordinates far from the origin keep their fraction (see
//! [`interp`]).
//!
//! # The stages
//!
//! One file a stage, in pipeline order:
//! [`checks`] (what the renderer refuses), [`plan`] (what the shader needs
//! of each material), [`setup`] (vertex stage, clipping, triangle setup,
//! binning) into the shared [`frame`] record, then [`tile`] (the tile loop
//! and visibility pass) calling [`shade`] (a batch of samples: [`interp`],
//! [`layers`], [`bump`], [`projector`]), [`composite`] (the A-buffer's
//! transparency) and [`target`] (box filter and encoding); [`samples`] places
//! the samples of a pixel, [`debug`] colours the false-colour views and
//! [`scratch`] holds the per-thread buffers.

// The span loops index several parallel lane arrays with one counter, the
// form that vectorises; iterator zips of five arrays would only obscure it.
#![allow(clippy::needless_range_loop)]

mod bump;
mod checks;
mod composite;
mod debug;
mod frame;
mod interp;
mod layers;
mod plan;
mod planes;
mod projector;
mod samples;
mod scratch;
mod setup;
mod shade;
mod shadow;
mod store;
mod target;
mod tile;

pub use checks::allowed_modes;
pub use debug::DebugView;
pub use samples::sample_offsets;

use crate::color::ColorSpace;
use crate::error::Result;
use crate::image::Image;
use crate::light::PreparedLight;
use crate::output::{Crop, Encoding, ImageSettings, PixelFormat, RenderLimits};
use crate::scene::Scene;
use crate::texture::Texture;
use checks::{check_references, check_shading_rules};
use frame::Frame;
use plan::MaterialPlan;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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
    /// Checked before each tile: once it is true, the tiles not yet started
    /// are skipped and [`render`] returns [`Error::Cancelled`] (set it from
    /// another thread, e.g. on Ctrl-C; a tile takes milliseconds).
    ///
    /// [`Error::Cancelled`]: crate::Error::Cancelled
    pub cancel: Option<&'a AtomicBool>,
    /// Keep the lit colour `i_tot` as it is, above 1 too (HDR light, for
    /// float output). By default it is clamped to [0, 1] per sample, as the
    /// lecture's model and classic GL do, before texture modulation,
    /// transparency and the box filter (docs/texture-modes.md).
    pub unclamped_light: bool,
    /// Render only this window of the frame ([`Crop`]): the image is the
    /// window's size, and its pixels are byte for byte those of the full
    /// render (the camera, samples and tiles stay the full frame's). The
    /// memory limit counts the window, not the frame. `None`: the whole frame.
    pub crop: Option<Crop>,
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
    /// Scene triangles after setup (degenerate, culled and clipped-away
    /// ones skipped; those too small to hold a sample counted).
    pub triangles: usize,
    /// Tiles.
    pub tiles: usize,
    /// The fraction of samples on which a surface was drawn (opaque, or
    /// transparent over the background): 0 is a blank frame, the
    /// background only (see [`RenderStats::looks_blank`]).
    pub coverage: f64,
    /// The most A-buffer passes any tile needed at one sample position:
    /// 0 without transparent fragments, 1 while no sample has more than
    /// [`RenderLimits::max_fragments`] layers (see docs/performance.md).
    pub fragment_passes: u32,
}

impl RenderStats {
    /// Whether the frame shows (almost) nothing: fewer than 1 in 10 000
    /// samples, and fewer than 4 pixels' worth, drawn by a surface — a model
    /// seen exactly edge-on, a camera looking away from the scene.
    pub fn looks_blank(&self, width: u32, height: u32) -> bool {
        let pixels = width as f64 * height as f64;
        self.coverage < 1e-4 && self.coverage * pixels < 4.0
    }
}

/// A rendered image and its statistics.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// RGB image: 8-bit (sRGB or linear codes) or linear float; RGBA with a
    /// transparent background ([`crate::ImageSettings::transparent`]).
    pub image: Image,
    /// Timings.
    pub stats: RenderStats,
    /// What the render met that the caller should hear of (lookups in
    /// missing UDIM tiles).
    pub warnings: Vec<String>,
}

/// The textures some lookup samples with the `area` filter: by their own
/// sampler or by a layer's.
fn area_textures(scene: &Scene) -> std::collections::BTreeSet<usize> {
    use crate::sampling::Filter;
    let mut out = std::collections::BTreeSet::new();
    for (i, t) in scene.textures.iter().enumerate() {
        if let Texture::Image { sampler, .. } = t {
            if sampler.filter == Filter::Area {
                out.insert(i);
            }
        }
    }
    for m in &scene.materials {
        for l in &m.layers {
            if l.sampler.is_some_and(|s| s.filter == Filter::Area) {
                out.insert(l.texture);
            }
        }
    }
    out
}

/// Renders `scene`.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<Rendered> {
    let t0 = Instant::now();
    let (width, height) = (scene.image.width, scene.image.height);
    // The frame's sides and samples against the limits, then its memory:
    // the crop window's.
    let sides = RenderLimits {
        max_bytes: u64::MAX,
        ..options.limits
    };
    sides.check(&scene.image)?;
    let crop = options.crop.unwrap_or(Crop::full(width, height));
    crop.check(width, height)?;
    let img = ImageSettings {
        width: crop.width(),
        height: crop.height(),
        ..scene.image
    };
    options.limits.check(&img)?;
    check_references(scene)?;
    check_shading_rules(scene)?;
    // The sampler's copies of the textures (made at load for loaded scenes),
    // and the `area` filter's tables of the textures it samples, counted
    // against the memory limit with the frame.
    let mut area_bytes = 0u64;
    let area_users = area_textures(scene);
    for (i, t) in scene.textures.iter().enumerate() {
        if let Texture::Image { pyramid, .. } = t {
            pyramid.prepare_sampling();
            if area_users.contains(&i) {
                area_bytes += pyramid.area_tables_byte_size();
            }
        }
    }
    let frame = crate::output::frame_bytes(&img);
    if area_bytes > 0 && frame + area_bytes > options.limits.max_bytes {
        return Err(crate::Error::Limits(format!(
            "the area filter's prefix tables need {} MiB (with {} MiB of frame memory), \
             more than the limit of {} MiB (use another filter, or smaller textures)",
            area_bytes >> 20,
            frame >> 20,
            options.limits.max_bytes >> 20
        )));
    }
    for &i in &area_users {
        if let Some(Texture::Image { pyramid, .. }) = scene.textures.get(i) {
            pyramid.prepare_area_sampling();
        }
    }

    // Camera and lights
    let view = scene.camera.view();
    let proj = scene.camera.projection(width as f64 / height as f64);
    let clip_from_world = proj * view;
    let eye = scene.camera.eye.as_vec3();
    let lights: Vec<PreparedLight> = scene.lights.iter().map(|l| l.prepare()).collect();
    let shadow_bytes = shadow::shadow_bytes(&scene.lights);
    if shadow_bytes > 0 {
        let frame = crate::output::frame_bytes(&img);
        if frame.saturating_add(shadow_bytes) > options.limits.max_bytes {
            return Err(crate::Error::Limits(format!(
                "the shadow maps need {} MiB (with {} MiB of frame memory), more than the limit \
                 of {} MiB (lower the lights' shadow_map_size)",
                shadow_bytes >> 20,
                frame >> 20,
                options.limits.max_bytes >> 20
            )));
        }
    }
    let shadows = shadow::build(scene);
    let projectors = lights.iter().any(|l| l.projector.is_some());
    let plans: Vec<MaterialPlan> = scene
        .materials
        .iter()
        .map(|m| MaterialPlan::new(m, &scene.textures, projectors))
        .collect();

    // Vertex stage, triangle setup and binning
    let offsets = sample_offsets(img.spp);
    let tris = setup::setup(scene, &plans, clip_from_world, &offsets)?;
    let max_fragments = abuffer_check(tris.any_transparent, &img, &options.limits)?;
    let triangles = tris.snapped;
    let setup_ms = ms(t0);

    let frame = Frame {
        scene,
        width,
        height,
        crop: crate::raster::Rect {
            x0: crop.x0,
            y0: crop.y0,
            x1: crop.x1,
            y1: crop.y1,
        },
        spp: img.spp,
        offsets,
        footprint: 1.0 / (img.spp as f32).sqrt(),
        plans,
        lights,
        eye,
        a_glob: scene.a_glob,
        clamp_light: !options.unclamped_light,
        debug: options.debug,
        displaced: tris.displaced,
        obj_frames: tris.obj_frames,
        store: tris.store,
        bins: tris.bins,
        bins_t: tris.bins_t,
        max_fragments,
        shadows,
    };

    // Tiles in parallel
    let t1 = Instant::now();
    let tiles = tile::render_tiles(&frame, options.format, options.progress, options.cancel);
    if options.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
        return Err(crate::Error::Cancelled);
    }
    let tile_ms = ms(t1);
    // A texture tile that could not be read (a texture read through the
    // cache) was sampled as zero: the render fails with the file's error.
    let mut warnings = Vec::new();
    for t in &scene.textures {
        if let Texture::Image { pyramid, .. } = t {
            if let Some(e) = pyramid.take_error() {
                return Err(e);
            }
            warnings.extend(pyramid.take_warning());
        }
    }
    let (raster_ns, shade_ns) = (tiles.raster_ns, tiles.shade_ns);
    let space = match (options.format, img.encoding) {
        (PixelFormat::U8, Encoding::Srgb) => ColorSpace::Srgb,
        _ => ColorSpace::Linear,
    };
    let channels = if img.transparent { 4 } else { 3 };
    let image = Image::new(img.width, img.height, channels, space, tiles.data)?;
    let total_ns = (raster_ns + shade_ns).max(1) as f64;
    let stats = RenderStats {
        setup_ms,
        raster_ms: tile_ms * raster_ns as f64 / total_ns,
        shade_ms: tile_ms * shade_ns as f64 / total_ns,
        render_ms: ms(t0),
        triangles,
        tiles: tiles.count,
        coverage: tiles.covered as f64 / (tiles.pixels as f64 * img.spp as f64),
        fragment_passes: tiles.passes,
    };
    Ok(Rendered {
        image,
        stats,
        warnings,
    })
}

/// The A-buffer's fragments per sample and pass, after checking that its
/// scratch memory (per worker thread, when any triangle is `transparent`)
/// fits in the memory limit with the frame.
fn abuffer_check(
    transparent: bool,
    img: &crate::output::ImageSettings,
    limits: &RenderLimits,
) -> Result<usize> {
    let cap = limits.max_fragments.max(1) as usize;
    if !transparent {
        return Ok(cap);
    }
    let tile = (crate::raster::TILE_SIZE as u64).pow(2);
    let threads = rayon::current_num_threads() as u64;
    let per_thread = tile * cap as u64 * composite::BYTES_PER_FRAGMENT;
    let frame = crate::output::frame_bytes(img);
    let bytes = per_thread.saturating_mul(threads).saturating_add(frame);
    if bytes > limits.max_bytes {
        return Err(crate::Error::Limits(format!(
            "the A-buffer of transparent surfaces needs {} MiB ({} fragments per sample, \
             {threads} threads) with {} MiB of frame memory, more than the limit of {} MiB \
             (lower RenderLimits::max_fragments; more layers are then peeled in more passes)",
            (per_thread * threads) >> 20,
            cap,
            frame >> 20,
            limits.max_bytes >> 20
        )));
    }
    Ok(cap)
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1000.0
}
