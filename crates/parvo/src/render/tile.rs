//! The tile loop: tiles in parallel, each one sample position after the
//! other — the visibility pass (opaque triangles into a depth buffer of
//! triangle ids, transparent ones into fragment lists), then the shading of
//! the runs of one material per row, the compositing of the fragments, and
//! the accumulation of the sample positions for the box filter.

use super::composite::{peel, resolve, shade_fragments};
use super::frame::Frame;
use super::scratch::{fragments_over_background, run_end, Scratch};
use super::shade::{shade_run, RunDest};
use super::target::{write_rows, SharedPtr, Target};
use crate::image::TexelData;
use crate::output::PixelFormat;
use crate::raster::{self, Rect, NO_TRIANGLE, SUBPIXEL, TILE_SIZE};
use crate::sampler::TexCoord2D;
use crate::shading::SPAN;
use crate::texture::TextureEvalContext;
use glam::{DVec2, Vec3, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// The finished image's samples and the time the tiles took.
pub(super) struct Tiles {
    /// The image's RGB samples, in the requested format.
    pub(super) data: TexelData,
    /// Tiles rendered.
    pub(super) count: usize,
    /// Pixels of the tiles rendered (the denominator of `covered`).
    pub(super) pixels: u64,
    /// Nanoseconds of the visibility passes, summed over the threads.
    pub(super) raster_ns: u64,
    /// Nanoseconds of the shading passes, summed over the threads.
    pub(super) shade_ns: u64,
    /// Samples (over all sample positions) on which a surface was drawn:
    /// an opaque triangle, or at least one transparent fragment.
    pub(super) covered: u64,
    /// The most A-buffer (depth peeling) passes of any tile and sample
    /// position.
    pub(super) passes: u32,
}

/// Renders the tiles of `frame` that meet its crop window in parallel into
/// a `format` image of the window's size, calling `progress` after each
/// finished tile with (tiles done, tiles in all). Once `cancel` is true,
/// the tiles not yet started are skipped (their pixels stay zero).
///
/// Tiles are always rendered whole, at their place in the full frame, and
/// only the window's part is written: a span's depth steps from its first
/// pixel in the tile, so cutting a tile elsewhere could change a depth
/// tie, and a window's pixels would no longer be the full frame's.
pub(super) fn render_tiles(
    frame: &Frame,
    format: PixelFormat,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
    cancel: Option<&AtomicBool>,
) -> Tiles {
    let crop = frame.crop;
    let (tx0, tx1) = (crop.x0 / TILE_SIZE, crop.x1.div_ceil(TILE_SIZE));
    let (ty0, ty1) = (crop.y0 / TILE_SIZE, crop.y1.div_ceil(TILE_SIZE));
    let tiles_x = frame.bins.tiles_x;
    let list: Vec<usize> = (ty0..ty1)
        .flat_map(|ty| (tx0..tx1).map(move |tx| (ty * tiles_x + tx) as usize))
        .collect();
    let tiles = list.len();
    let pixels: u64 = list
        .iter()
        .map(|&t| {
            let r = tile_rect(tiles_x, frame.width, frame.height, t);
            r.width() as u64 * r.height() as u64
        })
        .sum();
    let done = AtomicUsize::new(0);
    let (w, h) = (crop.width() as usize, crop.height() as usize);
    let c = if frame.scene.image.transparent { 4 } else { 3 };
    let mut out8 = Vec::new();
    let mut out32 = Vec::new();
    let target = match format {
        PixelFormat::U8 => {
            out8 = vec![0u8; w * h * c];
            Target::U8(SharedPtr(out8.as_mut_ptr()))
        }
        PixelFormat::F32 => {
            out32 = vec![0f32; w * h * c];
            Target::F32(SharedPtr(out32.as_mut_ptr()))
        }
    };
    let raster_ns = AtomicU64::new(0);
    let shade_ns = AtomicU64::new(0);
    let covered = AtomicU64::new(0);
    let passes = AtomicU32::new(0);
    list.par_iter()
        .for_each_init(Scratch::default, |scratch, &t| {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return;
            }
            let st = render_tile(frame, t, scratch, &target);
            raster_ns.fetch_add(st.raster_ns, Ordering::Relaxed);
            shade_ns.fetch_add(st.shade_ns, Ordering::Relaxed);
            covered.fetch_add(st.covered, Ordering::Relaxed);
            passes.fetch_max(st.passes, Ordering::Relaxed);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(d, tiles);
            }
        });
    let data = match format {
        PixelFormat::U8 => TexelData::U8(out8),
        PixelFormat::F32 => TexelData::F32(out32),
    };
    Tiles {
        data,
        count: tiles,
        pixels,
        raster_ns: raster_ns.into_inner(),
        shade_ns: shade_ns.into_inner(),
        covered: covered.into_inner(),
        passes: passes.into_inner(),
    }
}

// A row of a tile is one run at the most, and `shade_run` shades up to
// `SPAN` samples.
const _: () = assert!(TILE_SIZE as usize <= SPAN);

/// The pixels of tile `t` (row-major, `tiles_x` a row) of a `width x height`
/// image: [`TILE_SIZE`] squares, cut at the right and bottom borders.
fn tile_rect(tiles_x: u32, width: u32, height: u32, t: usize) -> Rect {
    let tx = t as u32 % tiles_x;
    let ty = t as u32 / tiles_x;
    Rect {
        x0: tx * TILE_SIZE,
        y0: ty * TILE_SIZE,
        x1: ((tx + 1) * TILE_SIZE).min(width),
        y1: ((ty + 1) * TILE_SIZE).min(height),
    }
}

/// Renders tile `t` into `target`: per sample position, the visibility
/// pass (depth buffer and fragment lists), then the shading of the runs of
/// each row and the compositing of the fragments; then the box filter.
/// Returns the nanoseconds of the visibility and of the shading passes, the
/// samples covered by a surface and the A-buffer passes.
fn render_tile(frame: &Frame, t: usize, s: &mut Scratch, target: &Target) -> TileStats {
    let rect = tile_rect(frame.bins.tiles_x, frame.width, frame.height, t);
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
    s.tris.begin(frame);
    s.coords.resize(SPAN, TexCoord2D::default());
    s.uv_base.resize(SPAN, DVec2::ZERO);
    s.ctxs.resize(SPAN, TextureEvalContext::default());
    s.w.resize(SPAN, 0.0);
    if s.light.tint.len() < frame.lights.len() {
        s.light.tint.resize(frame.lights.len(), [[1.0; SPAN]; 3]);
    }
    if s.light.vis.len() < frame.lights.len() {
        s.light.vis.resize(frame.lights.len(), [1.0; SPAN]);
    }
    let bin = &frame.bins.bins[t];
    let bin_t = &frame.bins_t.bins[t];
    // A transparent background is black with coverage 0 (premultiplied).
    let transparent = frame.scene.image.transparent;
    let background = if transparent {
        Vec3::ZERO
    } else {
        frame.scene.image.background
    };
    if transparent {
        s.accum_a.resize(n, 0.0);
        s.color_a.resize(n, 0.0);
    }
    let (mut raster_ns, mut shade_ns) = (0u128, 0u128);
    let mut covered = 0u64;
    let mut passes = 0u32;

    for (pass, off) in frame.offsets.iter().enumerate() {
        // The first sample position writes the accumulator instead of adding
        // to it: every row is covered by background and material runs, so
        // every sample is written (no clearing needed). `0 + x == x` except
        // for x = -0, which the encoders give the same code, and which the
        // float output turns into +0 (see `write_rows`).
        let first = pass == 0;
        let ta = Instant::now();
        s.depth[..n].fill(1.0);
        s.ids[..n].fill(NO_TRIANGLE);
        if !bin.is_empty() {
            raster::rasterize_tile(
                rect,
                &frame.store,
                bin,
                *off,
                &mut s.depth[..n],
                &mut s.ids[..n],
            );
        }
        s.frags.clear();
        let mut more = false;
        if !bin_t.is_empty() {
            s.after.clear();
            s.after.resize(n, 0);
            more = peel(frame, rect, bin_t, *off, s);
        }
        let tb = Instant::now();
        // The shading planes of the triangles found (kept for the tile's
        // other sample positions).
        s.tris.hold_ids(frame, &s.ids[..n]);
        s.tris.hold_fragments(frame, &s.frags);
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
                    let r = row * tw + x..row * tw + end;
                    if direct && first {
                        fill_background(&mut s.accum[r.clone()], background);
                    } else if direct {
                        for a in &mut s.accum[r.clone()] {
                            *a += background;
                        }
                    } else {
                        s.color[r.clone()].fill(background);
                    }
                    if transparent {
                        coverage_run(s, r, direct, first, 0.0);
                    }
                } else {
                    // A run of samples with one material (any triangles).
                    let mat = frame.store.material(id);
                    // The material is looked up only where the triangle changes.
                    end = run_end(ids, x + 1, id);
                    while end < tw {
                        let next = ids[end];
                        if next == NO_TRIANGLE || frame.store.material(next) != mat {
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
                    covered += (end - x) as u64;
                    if transparent {
                        coverage_run(s, row * tw + x..row * tw + end, direct, first, 1.0);
                    }
                }
                x = end;
            }
        }
        if !direct {
            // Samples with fragments in front of the background.
            covered += fragments_over_background(&s.frags, &s.ids[..n]);
            if !s.frags.is_empty() {
                s.front.clear();
                s.front.resize(n, Vec4::W);
                let mut pass = 1;
                loop {
                    shade_fragments(frame, rect, sx, sy, s);
                    if !more {
                        break;
                    }
                    more = peel(frame, rect, bin_t, *off, s);
                    if s.frags.is_empty() {
                        break;
                    }
                    s.tris.hold_fragments(frame, &s.frags);
                    pass += 1;
                }
                passes = passes.max(pass);
                let alpha = if transparent {
                    &mut s.color_a[..n]
                } else {
                    &mut []
                };
                resolve(&s.front[..n], &mut s.color[..n], alpha);
            }
            if first {
                s.accum[..n].copy_from_slice(&s.color[..n]);
            } else {
                for (a, c) in s.accum[..n].iter_mut().zip(&s.color[..n]) {
                    *a += *c;
                }
            }
            if transparent && first {
                s.accum_a[..n].copy_from_slice(&s.color_a[..n]);
            } else if transparent {
                for (a, c) in s.accum_a[..n].iter_mut().zip(&s.color_a[..n]) {
                    *a += *c;
                }
            }
        }
        raster_ns += (tb - ta).as_nanos();
        shade_ns += tb.elapsed().as_nanos();
    }

    // Box filter and encode
    let ta = Instant::now();
    let part = Rect {
        x0: rect.x0.max(frame.crop.x0),
        y0: rect.y0.max(frame.crop.y0),
        x1: rect.x1.min(frame.crop.x1),
        y1: rect.y1.min(frame.crop.y1),
    };
    // SAFETY: `target` is the crop window's image (3 or 4 channels as
    // `transparent` says), `part` lies in the window and in `rect`, and this
    // tile owns its rows (tiles are disjoint).
    unsafe {
        write_rows(
            target,
            frame.crop,
            frame.scene.image.encoding,
            frame.spp,
            (rect, part),
            &s.accum[..n],
            transparent.then(|| &s.accum_a[..n]),
        )
    };
    // The tiles this tile's lookups held are freed (if evicted).
    s.cursors.clear();
    s.tris.clear();
    TileStats {
        raster_ns: raster_ns as u64,
        shade_ns: (shade_ns + ta.elapsed().as_nanos()) as u64,
        covered,
        passes,
    }
}

/// What [`render_tile`] reports.
struct TileStats {
    raster_ns: u64,
    shade_ns: u64,
    covered: u64,
    /// The most A-buffer passes of one sample position (0 without fragments).
    passes: u32,
}

/// The coverage `a` (0 background, 1 opaque) of the samples `r` of this
/// sample position: into the accumulator without fragments (written at the
/// first position, else added), else beside `s.color` for compositing.
fn coverage_run(s: &mut Scratch, r: std::ops::Range<usize>, direct: bool, first: bool, a: f32) {
    if !direct {
        s.color_a[r].fill(a);
    } else if first {
        s.accum_a[r].fill(a);
    } else {
        for v in &mut s.accum_a[r] {
            *v += a;
        }
    }
}

/// `accum.fill(background)`; for a grey background (black, the common case)
/// a fill of the floats, which vectorises (`Vec3` is three f32).
#[inline]
fn fill_background(accum: &mut [Vec3], background: Vec3) {
    const _: () = assert!(std::mem::size_of::<Vec3>() == 3 * std::mem::size_of::<f32>());
    let [r, g, b] = background.to_array().map(f32::to_bits);
    if r == g && g == b {
        // SAFETY: `Vec3` is `repr(C)`, three f32 without padding, so a
        // slice of n of them is 3 n contiguous f32.
        let flat = unsafe {
            std::slice::from_raw_parts_mut(accum.as_mut_ptr() as *mut f32, 3 * accum.len())
        };
        flat.fill(background.x);
    } else {
        accum.fill(background);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn background_fills_match_a_fill_of_vec3() {
        for bg in [
            Vec3::ZERO,
            Vec3::splat(0.25),
            Vec3::splat(-0.0),
            Vec3::new(0.03, 0.035, 0.05),
            Vec3::new(0.0, -0.0, 0.0),
        ] {
            let mut a = vec![Vec3::new(7.0, 8.0, 9.0); 13];
            let mut b = a.clone();
            fill_background(&mut a[2..11], bg);
            b[2..11].fill(bg);
            let bits = |v: &[Vec3]| -> Vec<[u32; 3]> {
                v.iter().map(|c| c.to_array().map(f32::to_bits)).collect()
            };
            assert_eq!(bits(&a), bits(&b), "background {bg}");
        }
    }

    #[test]
    fn tiles_are_cut_at_the_image_borders() {
        // 130 x 70 pixels: 3 x 2 tiles, the last column 2 pixels wide, the
        // last row 6 pixels high.
        let r = |t| {
            let r = tile_rect(3, 130, 70, t);
            [r.x0, r.y0, r.x1, r.y1]
        };
        assert_eq!(r(0), [0, 0, 64, 64]);
        assert_eq!(r(1), [64, 0, 128, 64]);
        assert_eq!(r(2), [128, 0, 130, 64]);
        assert_eq!(r(3), [0, 64, 64, 70]);
        assert_eq!(r(5), [128, 64, 130, 70]);
        // An image of whole tiles is not cut.
        let last = tile_rect(2, 128, 64, 1);
        assert_eq!([last.x0, last.y0, last.x1, last.y1], [64, 0, 128, 64]);
        // A 1 x 1 image is one 1 x 1 tile.
        let one = tile_rect(1, 1, 1, 0);
        assert_eq!((one.width(), one.height()), (1, 1));
    }
}
